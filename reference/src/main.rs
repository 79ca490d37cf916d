//! `cargo run --release -p pneutronic-reference [-- OUTPUT.json]`: run the
//! monolithic reference and the co-simulation at h = 1, 0.5 and 0.25 ms, and
//! the convergence study (every algorithm at h = 2, 1, 0.5, 0.25 ms), print
//! the comparison table and write the figures as JSON (default
//! `out/reference.json`).

use std::path::PathBuf;
use std::process::ExitCode;

use pneutronic_paper::Scenario;
use pneutronic_reference::compare::{compare, DEFAULT_STEP};
use pneutronic_reference::convergence::study;
use pneutronic_reference::reference::Config;

const USAGE: &str =
    "usage: pneutronic-reference [OUTPUT.json] [--scenario NAME] [--set instance.variable=value]...
  runs the monolithic reference and the co-simulation (h = 1, 0.5, 0.25 ms) of the
  paper system, and the convergence study (every --algorithm of `pneutronic run` at
  h = 2, 1, 0.5, 0.25 ms), prints the comparison, writes it to OUTPUT.json (default
  out/reference.json). --scenario as `pneutronic run`'s: paper-experiment (the
  default) or paper-simulation. FMUs: $PNEUTRONIC_FMU_DIRS (colon-separated) or dist/.";

fn main() -> ExitCode {
    let mut output = PathBuf::from("out/reference.json");
    let mut config = Config::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                return ExitCode::SUCCESS;
            }
            "--scenario" => match args.next().as_deref().map(Scenario::parse) {
                Some(Some(s)) => config.scenario = Some(s),
                _ => {
                    eprintln!("--scenario needs paper-experiment or paper-simulation\n{USAGE}");
                    return ExitCode::FAILURE;
                }
            },
            "--set" => match args.next().as_deref().and_then(|s| s.split_once('=')) {
                Some((k, v)) => config.sets.push((k.to_string(), v.to_string())),
                None => {
                    eprintln!("--set needs instance.variable=value\n{USAGE}");
                    return ExitCode::FAILURE;
                }
            },
            _ if a.starts_with('-') => {
                eprintln!("unknown option {a}\n{USAGE}");
                return ExitCode::FAILURE;
            }
            _ => output = PathBuf::from(a),
        }
    }
    let result = compare(
        &config,
        &[DEFAULT_STEP, DEFAULT_STEP / 2.0, DEFAULT_STEP / 4.0],
    )
    .map(|mut c| {
        c.convergence = Some(study(&config, &c.reference));
        c
    });
    match result.and_then(|c| c.write_json(&output).map(|_| c)) {
        Ok(c) => {
            print!("{}", c.table());
            eprintln!("figures written to {}", output.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("pneutronic-reference: {e}");
            ExitCode::FAILURE
        }
    }
}
