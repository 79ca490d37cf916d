//! `cargo run --release -p pneutronic-reference --example whole_run_gap [-- MODE]`:
//! how close the adaptive co-simulation comes to the monolithic reference
//! over the whole paper run.
//!
//! - `reference TOL...`: the reference at each solver tolerance, each
//!   against the next tighter one (is the reference converged?), with
//!   its cost.
//! - `cosim REF_TOL H FMU_TOL:COUPLING_TOL[:MIN_SUBSTEP]...`: `adaptive`
//!   at step `H` with each pair of tolerances (FMU_TOL: `-` for each
//!   FMU's own DefaultExperiment tolerance, a number for all, or
//!   `instance=number,...`), and the smallest substep [s] if given,
//!   against the reference at `REF_TOL`: trials, stops, the
//!   whole-run gap, the first instant the gap passes 0.1 µm and 10 µm.
//! - no mode: `reference 1e-8 1e-9 1e-10`.
//!
//! A sampled, quantised controller turns a sub-micrometre difference at a
//! decision sample into a decision one sample apart; from there on the
//! runs differ by the motion of one sample. So the first instant past
//! 0.1 µm shows where the runs part, and the whole-run gap whether a
//! decision moved.

use pneutronic::Algorithm;
use pneutronic_reference::convergence::stop_gaps;
use pneutronic_reference::cosim;
use pneutronic_reference::reference::{run, Config};
use pneutronic_reference::run::Run;

/// Largest |a - b| at the times both traces share (to 1 ns), and the
/// first shared times where the gap passes 0.1 µm and 10 µm.
fn shared_gap(a: &Run, b: &Run) -> (f64, Option<f64>, Option<f64>) {
    let mut gap: f64 = 0.0;
    let (mut past_small, mut past_large) = (None, None);
    let mut j = 0;
    for &(t, y) in &a.trace {
        while j < b.trace.len() && b.trace[j].0 < t - 1e-9 {
            j += 1;
        }
        if let Some(&(tb, yb)) = b.trace.get(j) {
            if (tb - t).abs() < 1e-9 {
                let d = (yb - y).abs();
                gap = gap.max(d);
                if d > 0.1e-6 && past_small.is_none() {
                    past_small = Some(t);
                }
                if d > 10e-6 && past_large.is_none() {
                    past_large = Some(t);
                }
            }
        }
    }
    (gap, past_small, past_large)
}

fn when(t: Option<f64>) -> String {
    t.map_or("never".into(), |t| format!("{t:.4} s"))
}

fn number(s: &str) -> Result<f64, String> {
    s.parse().map_err(|_| format!("'{s}' is not a number"))
}

fn reference(tolerances: &[f64]) -> Result<(), Box<dyn std::error::Error>> {
    let runs: Vec<(f64, Run)> = tolerances
        .iter()
        .map(|&tolerance| {
            run(&Config {
                tolerance,
                ..Config::default()
            })
            .map(|r| (tolerance, r))
        })
        .collect::<Result<_, _>>()?;
    for (k, (tolerance, r)) in runs.iter().enumerate() {
        print!(
            "reference rtol {tolerance:e}: {} trials, stops [mm] {}, final {:.5} mm, wall {:.2} s",
            r.trials,
            r.stops_mm(),
            r.final_m * 1e3,
            r.wall_time_s
        );
        if let Some((tight_tol, tight)) = runs.get(k + 1) {
            let (gap, small, large) = shared_gap(r, tight);
            print!(
                "; whole-run gap to rtol {tight_tol:e}: {:.4} µm (past 0.1 µm {}, past 10 µm {})",
                gap * 1e6,
                when(small),
                when(large)
            );
        }
        println!();
    }
    Ok(())
}

fn cosim(ref_tol: f64, h: f64, pairs: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let config = Config {
        tolerance: ref_tol,
        ..Config::default()
    };
    let r = run(&config)?;
    println!(
        "reference rtol {ref_tol:e}: {} trials, stops [mm] {}",
        r.trials,
        r.stops_mm()
    );
    println!(
        "{:>8} {:>10} {:>7} {:>14} {:>15} {:>12} {:>12} {:>10} {:>8}",
        "FMU tol",
        "coupling",
        "trials",
        "max stop µm",
        "whole-run µm",
        "past 0.1 µm",
        "past 10 µm",
        "doSteps",
        "wall s"
    );
    for pair in pairs {
        let fields: Vec<&str> = pair.split(':').collect();
        let (fmu, coupling, min) = match fields[..] {
            [f, c] => (f, c, None),
            [f, c, m] => (f, c, Some(number(m)?)),
            _ => {
                return Err(format!("'{pair}': expected FMU_TOL:COUPLING_TOL[:MIN_SUBSTEP]").into())
            }
        };
        // `-`, a number for every instance, or `instance=number,...`.
        let mut fmu_tol = None;
        let mut per_instance = std::collections::BTreeMap::new();
        for part in fmu.split(',').filter(|p| *p != "-") {
            match part.split_once('=') {
                Some((name, tol)) => {
                    per_instance.insert(name.to_string(), number(tol)?);
                }
                None => fmu_tol = Some(number(part)?),
            }
        }
        let coupling_tol = number(coupling)?;
        let c = cosim::run_tuned(&config, h, Algorithm::Adaptive, |o| {
            o.tolerance = fmu_tol;
            o.instance_tolerances = per_instance;
            o.coupling_tolerance = Some(coupling_tol);
            o.min_substep = min;
        })?;
        let stop = stop_gaps(&c.run, &r).into_iter().fold(0.0, f64::max);
        let (gap, small, large) = shared_gap(&c.run, &r);
        println!(
            "{fmu:>8} {coupling_tol:>10e} {:>7} {:>14.3} {:>15.3} {:>12} {:>12} {:>10} {:>8.2}",
            c.run.trials,
            stop * 1e6,
            gap * 1e6,
            when(small),
            when(large),
            c.do_steps,
            c.run.wall_time_s
        );
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None => reference(&[1e-8, 1e-9, 1e-10]),
        Some("reference") => {
            let tols: Vec<f64> = args[1..]
                .iter()
                .map(|s| number(s))
                .collect::<Result<_, _>>()?;
            reference(&tols)
        }
        Some("cosim") if args.len() >= 4 => cosim(number(&args[1])?, number(&args[2])?, &args[3..]),
        Some(other) => Err(format!(
            "unknown mode '{other}': reference TOL... | cosim REF_TOL H FMU_TOL:COUPLING_TOL..."
        )
        .into()),
    }
}
