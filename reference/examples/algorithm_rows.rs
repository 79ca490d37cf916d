//! `cargo run --release -p pneutronic-reference --example algorithm_rows
//! [-- ALGORITHM[,ALGORITHM...] [H...]]`: rows of the convergence study
//! (as `cargo xtask run` writes them to out/reference.json) for the named
//! algorithms at the given communication steps [s] (default: every
//! algorithm, the study's steps), against the reference over the whole
//! run. Each row takes a fraction of a second: check one algorithm without
//! the whole main job.

use pneutronic::Algorithm;
use pneutronic_reference::convergence::{study_of, STEPS};
use pneutronic_reference::reference::{run, Config};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let algorithms: Vec<Algorithm> = match args.next() {
        None => Algorithm::ALL.to_vec(),
        Some(names) => names
            .split(',')
            .map(|n| Algorithm::parse(n).ok_or_else(|| format!("no algorithm {n:?}")))
            .collect::<Result<_, _>>()?,
    };
    let steps: Vec<f64> = args
        .map(|h| h.parse::<f64>().map_err(|e| format!("step {h:?}: {e}")))
        .collect::<Result<_, _>>()?;
    let steps = if steps.is_empty() {
        STEPS.to_vec()
    } else {
        steps
    };
    let config = Config::default();
    let reference = run(&config)?;
    print!(
        "{}",
        study_of(&config, &reference, &algorithms, &steps).table()
    );
    Ok(())
}
