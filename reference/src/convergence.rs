//! The convergence study: every built-in coupling algorithm at the
//! communication steps [`STEPS`] against the monolithic reference, judged
//! as the main job's report judges a run: trials, each trial's stop
//! against the reference's, the largest gap of the load trajectory over
//! the whole run (not only the final position, which the piezo loop pulls
//! to the target whatever the coupling error), doSteps and wall time.
//!
//! The algorithms use the FMUs' capabilities as the FMUs declare them
//! (output derivatives, input interpolation): with FMUs that declare none,
//! the interpolating algorithms fall back to what any FMU allows, and the
//! same study improves by itself when FMUs that declare them are used.

use std::fmt::Write as _;

use serde::Serialize;

use pneutronic::Algorithm;

use crate::compare::first_trial;
use crate::cosim;
use crate::reference::Config;
use crate::run::Run;

/// Communication steps of the study [s].
pub const STEPS: [f64; 4] = [2e-3, 1e-3, 5e-4, 2.5e-4];

/// One algorithm at one step.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub algorithm: String,
    pub step_s: f64,
    /// `None` when the run failed (then `error` says why).
    pub trials: Option<i64>,
    /// |co-simulation - reference| of the load position at the sample
    /// instant of each trial's stop, for the trials both runs have [m].
    pub stop_gaps_m: Vec<f64>,
    /// Largest |Δ y_load| over the whole run at the reference's rows that
    /// are communication points [m].
    pub trajectory_gap_m: Option<f64>,
    /// The same up to the earlier AR -> AL switch of trial 1, while the
    /// same commands drive both runs: the coupling error on the continuous
    /// dynamics alone (after it, different decisions shift whole trials
    /// in time and dominate the whole-run gap) [m].
    pub first_trial_gap_m: Option<f64>,
    pub final_gap_m: Option<f64>,
    pub do_steps: u64,
    pub wall_time_s: f64,
    pub error: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Study {
    pub reference_trials: i64,
    pub rows: Vec<Row>,
}

/// The value of `trace` at the row before time `t` (the sample the
/// controller took when it decided what shows at `t`).
fn sampled_before(trace: &[(f64, f64)], t: f64) -> Option<f64> {
    let i = trace.iter().position(|(ti, _)| (ti - t).abs() < 1e-9)?;
    trace.get(i.checked_sub(1)?).map(|&(_, y)| y)
}

/// Largest |c - r| at the rows of `r` that are points of `c` (step `h`).
pub fn trajectory_gap(c: &Run, r: &Run, h: f64) -> Option<f64> {
    let mut gap: Option<f64> = None;
    for &(t, y) in &r.trace {
        let k = (t / h).round();
        if (k * h - t).abs() > 1e-9 {
            continue;
        }
        let Some(&(tc, yc)) = c.trace.get(k as usize) else {
            continue;
        };
        if (tc - t).abs() < 1e-9 {
            gap = Some(gap.unwrap_or(0.0).max((yc - y).abs()));
        }
    }
    gap
}

/// Per trial both runs have: the gap of the sampled stop position.
pub fn stop_gaps(c: &Run, r: &Run) -> Vec<f64> {
    c.trials_detail
        .iter()
        .zip(&r.trials_detail)
        .filter_map(|(a, b)| {
            let ya = sampled_before(&c.trace, a.t_stop_s)?;
            let yb = sampled_before(&r.trace, b.t_stop_s)?;
            Some((ya - yb).abs())
        })
        .collect()
}

/// Run the study against the reference run `reference` of `config`.
pub fn study(config: &Config, reference: &Run) -> Study {
    study_of(config, reference, &Algorithm::ALL, &STEPS)
}

/// The study of some algorithms at some steps (as [`study`]).
pub fn study_of(
    config: &Config,
    reference: &Run,
    algorithms: &[Algorithm],
    steps: &[f64],
) -> Study {
    let mut rows = Vec::new();
    for &algorithm in algorithms {
        for &h in steps {
            rows.push(match cosim::run_with(config, h, algorithm) {
                Ok(c) => Row {
                    algorithm: algorithm.name().to_string(),
                    step_s: h,
                    trials: Some(c.run.trials),
                    stop_gaps_m: stop_gaps(&c.run, reference),
                    trajectory_gap_m: trajectory_gap(&c.run, reference, h),
                    first_trial_gap_m: first_trial(&c.run, reference, h)
                        .map(|f| f.trajectory_gap_m),
                    final_gap_m: Some((c.run.final_m - reference.final_m).abs()),
                    do_steps: c.do_steps,
                    wall_time_s: c.run.wall_time_s,
                    error: None,
                },
                Err(e) => Row {
                    algorithm: algorithm.name().to_string(),
                    step_s: h,
                    trials: None,
                    stop_gaps_m: Vec::new(),
                    trajectory_gap_m: None,
                    first_trial_gap_m: None,
                    final_gap_m: None,
                    do_steps: 0,
                    wall_time_s: 0.0,
                    error: Some(e.to_string()),
                },
            });
        }
    }
    Study {
        reference_trials: reference.trials,
        rows,
    }
}

impl Study {
    /// The table (gaps in µm), one line per algorithm and step.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "convergence (reference: {} trials); gaps in µm",
            self.reference_trials
        );
        let _ = writeln!(
            s,
            "{:<28} {:>6} {:>7} {:>12} {:>10} {:>8} {:>9} {:>8}  stop gap per trial",
            "algorithm",
            "h [ms]",
            "trials",
            "trajectory",
            "trial 1",
            "final",
            "doSteps",
            "wall [s]"
        );
        for r in &self.rows {
            let um = |x: Option<f64>| x.map_or("-".into(), |x| format!("{:.2}", x * 1e6));
            let stops: Vec<String> = r
                .stop_gaps_m
                .iter()
                .map(|g| format!("{:.1}", g * 1e6))
                .collect();
            let _ = writeln!(
                s,
                "{:<28} {:>6} {:>7} {:>12} {:>10} {:>8} {:>9} {:>8.2}  {}{}",
                r.algorithm,
                r.step_s * 1e3,
                r.trials.map_or("-".into(), |t| t.to_string()),
                um(r.trajectory_gap_m),
                um(r.first_trial_gap_m),
                um(r.final_gap_m),
                r.do_steps,
                r.wall_time_s,
                stops.join(" / "),
                r.error
                    .as_deref()
                    .map_or(String::new(), |e| format!("  error: {e}"))
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(trace: Vec<(f64, f64)>) -> Run {
        Run {
            final_m: trace.last().map_or(f64::NAN, |r| r.1),
            final_phase: 0,
            done: false,
            trials: 0,
            time_to_done_s: None,
            trials_detail: Vec::new(),
            wall_time_s: 0.0,
            trace,
        }
    }

    #[test]
    fn the_trajectory_gap_is_taken_at_the_points_both_runs_have() {
        // Reference every 1 ms, co-simulation every 2 ms: only t = 0, 2,
        // 4 ms are compared; the large gap at 3 ms is no point of the
        // co-simulation.
        let r = run(vec![
            (0.0, 0.0),
            (1e-3, 1.0),
            (2e-3, 2.0),
            (3e-3, 3.0),
            (4e-3, 4.0),
        ]);
        let c = run(vec![(0.0, 0.0), (2e-3, 2.5), (4e-3, 3.75)]);
        let g = trajectory_gap(&c, &r, 2e-3).unwrap();
        assert!((g - 0.5).abs() < 1e-15, "{g}");
        // A co-simulation that stopped early is compared where it got.
        let short = run(vec![(0.0, 0.0), (2e-3, 2.0)]);
        assert_eq!(trajectory_gap(&short, &r, 2e-3), Some(0.0));
    }
}
