//! `cargo run --release -p pneutronic-reference --example fixed_step_order
//! [ALGORITHM ...]`: the fixed-step interpolating algorithms at h = 2, 1,
//! 0.5, 0.25 ms against the monolithic reference (rtol 1e-9, where the
//! reference agrees with itself), as the convergence study judges them,
//! and their order of convergence: the ratio of the trial-1 gap from one
//! step to the next (second order: about 4 per halving).
//!
//! The trial-1 gap runs up to the earlier AR -> AL switch of the two runs,
//! the first discrete decision that may flip: before it both runs see the
//! same commands, so the gap is the coupling error of the continuous
//! dynamics and of the switch instants, not of a count that fell the other
//! way. "same switch" says whether that decision fell in the same sample.

use pneutronic::Algorithm;
use pneutronic_reference::compare::first_trial;
use pneutronic_reference::convergence::{stop_gaps, trajectory_gap, STEPS};
use pneutronic_reference::cosim;
use pneutronic_reference::reference::{run, Config};
use pneutronic_reference::run::Run;

/// Largest |c - r| at the rows of `r` up to `until` that are points of `c`
/// (step `h`), and where it is.
fn gap_until(c: &Run, r: &Run, h: f64, until: f64) -> (f64, f64) {
    let mut worst = (0.0, 0.0);
    for &(t, y) in r.trace.iter().take_while(|(t, _)| *t <= until + 1e-12) {
        let k = (t / h).round();
        if (k * h - t).abs() > 1e-9 {
            continue;
        }
        if let Some(&(tc, yc)) = c.trace.get(k as usize) {
            let d = (yc - y).abs();
            if (tc - t).abs() < 1e-9 && d > worst.0 {
                worst = (d, t);
            }
        }
    }
    worst
}

/// The sample before the earlier first AL row of the two runs: the last
/// point both runs reach under the same commands.
fn first_switch(c: &Run, r: &Run) -> Option<f64> {
    let tc = c.trials_detail.first()?.t_brake_s;
    let tr = r.trials_detail.first()?.t_brake_s;
    Some(tc.min(tr) - 1e-3)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let names: Vec<String> = std::env::args().skip(1).collect();
    let algorithms: Vec<Algorithm> = if names.is_empty() {
        vec![
            Algorithm::GaussSeidelInterpolating,
            Algorithm::JacobiExtrapolating,
        ]
    } else {
        names
            .iter()
            .map(|n| Algorithm::parse(n).ok_or(format!("unknown algorithm {n}")))
            .collect::<Result<_, _>>()?
    };
    let config = Config {
        tolerance: 1e-9,
        ..Config::default()
    };
    let r = run(&config)?;
    println!(
        "reference rtol {:e}: {} trials, stops [mm] {}",
        config.tolerance,
        r.trials,
        r.stops_mm()
    );
    println!(
        "{:<28} {:>6} {:>6} {:>11} {:>6} {:>8} {:>12} {:>8} {:>7}  stop gaps [µm]",
        "algorithm",
        "h [ms]",
        "trials",
        "trial-1 µm",
        "ratio",
        "same sw",
        "whole µm",
        "doSteps",
        "wall s"
    );
    if std::env::var_os("SELF").is_some() {
        return self_convergence(&config, &r, &algorithms);
    }
    for algorithm in algorithms {
        let mut previous: Option<f64> = None;
        let mut steps = STEPS.to_vec();
        if std::env::var_os("FINER").is_some() {
            steps.extend([1.25e-4, 6.25e-5]);
        }
        for h in steps {
            let fmu_tolerance: Option<f64> = std::env::var("FMU_TOLERANCE")
                .ok()
                .and_then(|v| v.parse().ok());
            let c = match cosim::run_tuned(&config, h, algorithm, |o| {
                if fmu_tolerance.is_some() {
                    o.tolerance = fmu_tolerance;
                }
            }) {
                Ok(c) => c,
                Err(e) => {
                    println!("{:<28} {:>6} error: {e}", algorithm.name(), h * 1e3);
                    continue;
                }
            };
            let f = first_trial(&c.run, &r, h);
            let until = first_switch(&c.run, &r);
            let worst = until.map(|u| gap_until(&c.run, &r, h, u));
            let gap = worst.map(|w| w.0);
            if std::env::var_os("DETAIL").is_some() {
                let tr = &c.trace;
                for (k, name) in tr.columns.iter().enumerate() {
                    if name.ends_with("y_load") || name.ends_with(".y") {
                        continue;
                    }
                    let v = &tr.values[k];
                    let changes: Vec<String> = (1..v.len())
                        .filter(|&j| v[j] != v[j - 1] && tr.time[j] < 0.2)
                        .take(12)
                        .map(|j| format!("{:.4}:{:.4}", tr.time[j], v[j]))
                        .collect();
                    println!("  {name}: {}", changes.join(" "));
                }
                if let (Some(u), Some(w)) = (until, worst) {
                    let profile: Vec<String> = (1..)
                        .map(|k| k as f64 * 0.02)
                        .take_while(|&x| x < u)
                        .map(|x| {
                            format!(
                                "{:.0}ms:{:.2}",
                                x * 1e3,
                                gap_until(&c.run, &r, h, x).0 * 1e6
                            )
                        })
                        .collect();
                    println!(
                        "  h {} ms: trial-1 gap {:.3} µm at t = {:.4} s (switch sample {u:.4} s); running max {}",
                        h * 1e3,
                        w.0 * 1e6,
                        w.1,
                        profile.join(" ")
                    );
                }
            }
            let ratio = match (previous, gap) {
                (Some(p), Some(g)) if g > 0.0 => format!("{:.2}", p / g),
                _ => "-".into(),
            };
            previous = gap;
            let stops: Vec<String> = stop_gaps(&c.run, &r)
                .iter()
                .map(|g| format!("{:.1}", g * 1e6))
                .collect();
            println!(
                "{:<28} {:>6} {:>6} {:>11} {:>6} {:>8} {:>12} {:>8} {:>7.2}  {}",
                algorithm.name(),
                h * 1e3,
                c.run.trials,
                gap.map_or("-".into(), |g| format!("{:.3}", g * 1e6)),
                ratio,
                f.as_ref()
                    .map_or("-".into(), |f| f.same_switch_sample.to_string()),
                trajectory_gap(&c.run, &r, h).map_or("-".into(), |g| format!("{:.1}", g * 1e6)),
                c.do_steps,
                c.run.wall_time_s,
                stops.join(" ")
            );
        }
    }
    Ok(())
}

/// The coupling error without the reference: each run against the run at
/// half its step, up to the reference's first switch sample (both runs
/// under the same commands), at the points of the coarser run. Second
/// order: the difference shrinks about 4x per halving.
fn self_convergence(
    config: &Config,
    r: &Run,
    algorithms: &[Algorithm],
) -> Result<(), Box<dyn std::error::Error>> {
    let until = r.trials_detail.first().ok_or("no trial")?.t_brake_s - 2e-3;
    for &algorithm in algorithms {
        let mut runs = Vec::new();
        for h in [2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5] {
            runs.push((h, cosim::run_with(config, h, algorithm)?.run));
        }
        let mut previous: Option<f64> = None;
        for w in runs.windows(2) {
            let ((h, a), (_, b)) = (&w[0], &w[1]);
            // b's points at a's instants: every second one.
            let mut gap: f64 = 0.0;
            for (k, &(t, y)) in a.trace.iter().enumerate() {
                if t > until {
                    break;
                }
                if let Some(&(tb, yb)) = b.trace.get(2 * k) {
                    if (tb - t).abs() < 1e-9 {
                        gap = gap.max((y - yb).abs());
                    }
                }
            }
            let ratio = previous.map_or("-".into(), |p| format!("{:.2}", p / gap));
            previous = Some(gap);
            println!(
                "{:<28} h {:>6} ms vs h/2: {:>10.4} µm  ratio {ratio}",
                algorithm.name(),
                h * 1e3,
                gap * 1e6
            );
        }
    }
    Ok(())
}
