//! `cargo run --release -p pneutronic-reference --example whole_run_gap`:
//! how close the adaptive co-simulation comes to the monolithic reference
//! over the whole paper run, by coupling tolerance, beside how far the
//! reference moves from itself when its own solver tolerance tightens.
//!
//! The reference's self-gap is the floor: a sampled, quantised controller
//! turns a sub-micrometre difference at a decision sample into a decision
//! one sample apart, and from there on the two runs differ by the motion
//! of one sample. A co-simulation cannot be held to less than that.

use pneutronic::Algorithm;
use pneutronic_reference::convergence::{stop_gaps, trajectory_gap};
use pneutronic_reference::cosim;
use pneutronic_reference::reference::{run, Config};
use pneutronic_reference::run::Run;

/// Largest |a - b| at the times both traces share (to 1 ns), and the
/// first shared time where the gap passes 10 µm (None: it never does).
fn shared_gap(a: &Run, b: &Run) -> (f64, Option<f64>) {
    let mut gap: f64 = 0.0;
    let mut first_past_10_um = None;
    let mut j = 0;
    for &(t, y) in &a.trace {
        while j < b.trace.len() && b.trace[j].0 < t - 1e-9 {
            j += 1;
        }
        if let Some(&(tb, yb)) = b.trace.get(j) {
            if (tb - t).abs() < 1e-9 {
                let d = (yb - y).abs();
                gap = gap.max(d);
                if d > 10e-6 && first_past_10_um.is_none() {
                    first_past_10_um = Some(t);
                }
            }
        }
    }
    (gap, first_past_10_um)
}

fn when(t: Option<f64>) -> String {
    t.map_or("never".into(), |t| format!("from t = {t:.3} s"))
}

fn stops(r: &Run) -> String {
    r.trials_detail
        .iter()
        .map(|t| format!("{:.4}", t.y_stop_true_m * 1e3))
        .collect::<Vec<_>>()
        .join(" ")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = Config::default();
    let r = run(&config)?;
    println!(
        "reference rtol {:e}: {} trials, stops [mm] {}",
        config.tolerance,
        r.trials,
        stops(&r)
    );
    let mut tightest = None;
    for tolerance in [
        config.tolerance * 10.0,
        config.tolerance / 10.0,
        config.tolerance / 100.0,
    ] {
        let tight = run(&Config {
            tolerance,
            ..Config::default()
        })?;
        let (gap, past) = shared_gap(&tight, &r);
        println!(
            "reference rtol {tolerance:e}: {} trials, stops [mm] {}, whole-run gap to rtol {:e}: {:.2} µm (past 10 µm {})",
            tight.trials,
            stops(&tight),
            config.tolerance,
            gap * 1e6,
            when(past)
        );
        tightest = Some((tolerance, tight));
    }
    let (tightest_tol, tightest) = tightest.expect("three tolerances were run");
    println!(
        "\n{:>14} {:>7} {:>16} {:>18} {:>20} {:>20} {:>10} {:>8}",
        "coupling tol",
        "trials",
        "max stop gap µm",
        "whole-run gap µm",
        "past 10 µm",
        "gap to tightest µm",
        "doSteps",
        "wall s"
    );
    let h = 1e-3;
    // Tighter than 1e-5 the substeps reach the smallest one (1/128 of h)
    // around every valve event and a run takes minutes.
    for tolerance in [1e-4, 3e-5, 1e-5] {
        let c = cosim::run_tuned(&config, h, Algorithm::Adaptive, |o| {
            o.coupling_tolerance = Some(tolerance)
        })?;
        let stop = stop_gaps(&c.run, &r).into_iter().fold(0.0, f64::max);
        let gap = trajectory_gap(&c.run, &r, h).unwrap_or(f64::NAN);
        let (_, past) = shared_gap(&c.run, &r);
        let to_tightest = trajectory_gap(&c.run, &tightest, h).unwrap_or(f64::NAN);
        println!(
            "{tolerance:>14e} {:>7} {:>16.3} {:>18.3} {:>20} {:>20.3} {:>10} {:>8.2}",
            c.run.trials,
            stop * 1e6,
            gap * 1e6,
            when(past),
            to_tightest * 1e6,
            c.do_steps,
            c.run.wall_time_s
        );
    }
    println!("(gap to tightest: against the reference at rtol {tightest_tol:e})");
    Ok(())
}
