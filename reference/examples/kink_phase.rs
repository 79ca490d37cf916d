//! `cargo run --release -p pneutronic-reference --example kink_phase
//! [ALGORITHM [L_A ...]]`: how the trial-1 gap of a fixed-step
//! interpolating algorithm (default gauss-seidel-interpolating) shrinks per
//! halving of the step when the valves' kinks fall elsewhere in the grid.
//!
//! The port length l_a of both valves (paper value 0.6 mm; default list
//! 0.3 ... 0.8 mm) sets the overlap (l_s + l_a)/2 the spool travels before
//! an exhaust edge opens, and so where inside a communication step the
//! section's kink falls. At the paper's value the exhaust of chamber 2
//! opens 0.6 ms after a millisecond mark, and both the 1 ms and the 0.5 ms
//! grid end a step 0.4 ms after it: one piece of the same length in both,
//! whose error sets both gaps (ratio 1.06).
//!
//! `REF_TOL` (default 1e-9) is the reference's rtol, `FMU_TOLERANCE` the
//! FMUs' (default: the system's). At the defaults, gaps below a few nm are
//! the reference's own error; with both at 1e-11 the floor is about 0.1 nm.

use pneutronic::Algorithm;
use pneutronic_reference::compare::first_trial;
use pneutronic_reference::cosim;
use pneutronic_reference::reference::{run, Config};

const STEPS: [f64; 4] = [1e-3, 5e-4, 2.5e-4, 1.25e-4];

fn env_number(name: &str) -> Option<f64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let algorithm = match args.first() {
        Some(name) => Algorithm::parse(name).ok_or(format!("unknown algorithm {name}"))?,
        None => Algorithm::GaussSeidelInterpolating,
    };
    let port_lengths: Vec<String> = if args.len() > 1 {
        args[1..].to_vec()
    } else {
        ["3e-4", "4e-4", "5e-4", "6e-4", "7e-4", "8e-4"]
            .map(String::from)
            .to_vec()
    };
    let reference_tolerance = env_number("REF_TOL").unwrap_or(1e-9);
    let fmu_tolerance = env_number("FMU_TOLERANCE");
    println!(
        "{} trial-1 gap [µm] (ratio to the step before), reference rtol {reference_tolerance:e}, FMUs {}",
        algorithm.name(),
        fmu_tolerance.map_or("as the system".to_string(), |t| format!("{t:e}"))
    );
    for l_a in &port_lengths {
        let mut config = Config {
            tolerance: reference_tolerance,
            ..Config::default()
        };
        for valve in ["dpa", "dpf"] {
            config.sets.push((format!("{valve}.l_a"), l_a.clone()));
        }
        let r = run(&config)?;
        let mut line = format!("l_a = {l_a} m ({} trials):", r.trials);
        let mut previous: Option<f64> = None;
        for h in STEPS {
            let c = cosim::run_tuned(&config, h, algorithm, |o| {
                if fmu_tolerance.is_some() {
                    o.tolerance = fmu_tolerance;
                }
            })?;
            let Some(first) = first_trial(&c.run, &r, h) else {
                line += &format!("  {} ms: -", h * 1e3);
                continue;
            };
            let gap = first.trajectory_gap_m;
            let ratio = previous.map_or("-".to_string(), |p| format!("{:.2}", p / gap));
            line += &format!("  {} ms: {:.4} (x{ratio})", h * 1e3, gap * 1e6);
            previous = Some(gap);
        }
        println!("{line}");
    }
    Ok(())
}
