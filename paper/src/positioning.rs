//! The positioning result of a run, computed from the recorded signals of
//! the controller and the load: the `positioning` object of summary.json.
//!
//! What is read where (controller phases of Table 1 / Fig. 3: 0 Reference,
//! 1 AR, 2 AL, 3 S, 4 RR, 5 Piezo, 6 Done, 7 Failed):
//! - a trial k is an AL segment followed by an S segment; the controller
//!   evaluates the stop at the sample that ends S, so the row where S ends
//!   carries its measurement: the transducer reading `y_q` (= y_stop,k)
//!   and ε_k = y_p - y_stop,k (`epsilon`). y_f,k is `y_f` during the AL
//!   segment (it is updated only after the evaluation).
//! - the trial accepted for the piezo phase is the last one whose S ends
//!   in Piezo; its |ε_k| is the gross (pneumatic) error ε_p*.
//! - the final errors are those of the last row: |y_load - y_p| (the true
//!   load position) and |y_q - y_p| (what the transducer reports).

use serde::Serialize;

/// Controller phase numbers (the controller FMU's `phase` output).
pub mod phase {
    pub const REFERENCE: i64 = 0;
    pub const AR: i64 = 1;
    pub const AL: i64 = 2;
    pub const S: i64 = 3;
    pub const RR: i64 = 4;
    pub const PIEZO: i64 = 5;
    pub const DONE: i64 = 6;
    pub const FAILED: i64 = 7;

    pub fn name(p: i64) -> &'static str {
        match p {
            REFERENCE => "Reference",
            AR => "AR",
            AL => "AL",
            S => "S",
            RR => "RR",
            PIEZO => "Piezo",
            DONE => "Done",
            FAILED => "Failed",
            _ => "?",
        }
    }
}

/// The signals the extraction needs, one value per communication point.
#[derive(Debug, Clone, Copy)]
pub struct Signals<'a> {
    pub time: &'a [f64],
    pub phase: &'a [f64],
    pub trial: &'a [f64],
    pub y_f: &'a [f64],
    pub epsilon: &'a [f64],
    pub y_q: &'a [f64],
    /// The true load position (the controller's input before quantising).
    pub y_load: &'a [f64],
}

/// A run of equal phase: rows `first..=last`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segment {
    pub phase: i64,
    pub first: usize,
    pub last: usize,
}

/// The phase as a run of segments.
pub fn segments(phase: &[f64]) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for (i, &p) in phase.iter().enumerate() {
        let p = p.round() as i64;
        match out.last_mut() {
            Some(s) if s.phase == p => s.last = i,
            _ => out.push(Segment {
                phase: p,
                first: i,
                last: i,
            }),
        }
    }
    out
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trial {
    pub k: i64,
    /// Braking start y_f,k [m] (AR -> AL switch).
    pub y_f_m: f64,
    /// Time of the first AL row [s]: the communication point that ends
    /// the step in which the controller switched AR -> AL.
    pub t_brake_s: f64,
    /// Stop position as the controller measured it (transducer) [m].
    pub y_stop_m: f64,
    /// ε_k = y_p - y_stop,k [m], signed (> 0: stopped short).
    pub error_m: f64,
    /// True load position in the row where the measurement shows [m]
    /// (one communication step after the load position the controller
    /// sampled; the stage may have begun its correction in that step).
    pub y_stop_true_m: f64,
    /// Time of the row where the measurement shows (end of S) [s].
    pub t_stop_s: f64,
    /// The trial was accepted for the piezo phase.
    pub accepted: bool,
}

/// How the positioning ended, as the run's status names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum End {
    /// The controller reached Done.
    #[serde(rename = "done")]
    Done,
    /// The controller gave up (phase Failed).
    #[serde(rename = "positioning failed")]
    Failed,
    /// Neither at the stop time: the run was too short, or the controller
    /// was still trying.
    #[serde(rename = "not done by stop time")]
    NotDone,
}

impl End {
    /// The status text of summary.json, the report and stderr.
    pub fn text(self) -> &'static str {
        match self {
            End::Done => "done",
            End::Failed => "positioning failed",
            End::NotDone => "not done by stop time",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Positioning {
    /// Done, Failed, or neither at the stop time.
    pub end: End,
    /// Pneumatic trials started.
    pub trials: i64,
    /// |ε| of the trial accepted for the piezo phase [m] (None: none was).
    pub gross_error_m: Option<f64>,
    /// |y_load - y_p| at the end of the run [m].
    pub final_error_m: f64,
    /// |y_q - y_p| at the end of the run [m].
    pub final_error_measured_m: f64,
    /// From the start of the run to the first Done sample [s].
    pub time_to_done_s: Option<f64>,
    pub done: bool,
    /// True when the controller gave up (phase Failed).
    pub failed: bool,
    pub target_m: f64,
    pub trials_detail: Vec<Trial>,
}

/// The positioning result of `s` for the target `y_p`.
pub fn extract(s: &Signals, y_p: f64) -> Positioning {
    let n = s.time.len();
    assert!(
        [s.phase, s.trial, s.y_f, s.epsilon, s.y_q, s.y_load]
            .iter()
            .all(|c| c.len() == n),
        "every signal has one value per time"
    );
    let segs = segments(s.phase);
    let mut detail = Vec::new();
    for w in segs.windows(3) {
        let (al, stop, next) = (w[0], w[1], w[2]);
        if al.phase != phase::AL || stop.phase != phase::S {
            continue;
        }
        let at = next.first;
        detail.push(Trial {
            k: s.trial[at].round() as i64,
            y_f_m: s.y_f[al.first],
            t_brake_s: s.time[al.first],
            y_stop_m: s.y_q[at],
            error_m: s.epsilon[at],
            y_stop_true_m: s.y_load[at],
            t_stop_s: s.time[at],
            accepted: next.phase == phase::PIEZO,
        });
    }
    // Only the last trial that went to Piezo counts as accepted (a piezo
    // phase that saturates sends the slide back for another trial).
    if let Some(last) = detail.iter().rposition(|t| t.accepted) {
        for (i, t) in detail.iter_mut().enumerate() {
            t.accepted = i == last;
        }
    }
    let last_phase = s
        .phase
        .last()
        .map_or(phase::REFERENCE, |p| p.round() as i64);
    let done_at = s.phase.iter().position(|p| p.round() as i64 == phase::DONE);
    let t0 = s.time.first().copied().unwrap_or(0.0);
    let end = match last_phase {
        phase::DONE => End::Done,
        phase::FAILED => End::Failed,
        _ => End::NotDone,
    };
    Positioning {
        end,
        trials: s.trial.iter().fold(0.0f64, |a, &b| a.max(b)).round() as i64,
        gross_error_m: detail.iter().find(|t| t.accepted).map(|t| t.error_m.abs()),
        final_error_m: s.y_load.last().map_or(f64::NAN, |y| (y - y_p).abs()),
        final_error_measured_m: s.y_q.last().map_or(f64::NAN, |y| (y - y_p).abs()),
        time_to_done_s: done_at.map(|i| s.time[i] - t0),
        done: last_phase == phase::DONE,
        failed: last_phase == phase::FAILED,
        target_m: y_p,
        trials_detail: detail,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Columns: (phase, trial, y_f, epsilon, y_q, y_load).
    type Row = (i64, i64, f64, f64, f64, f64);

    /// A hand-made run: Reference, trial 1 (AL at 0.22, stops at 0.266:
    /// overshoot), RR, S, trial 2 (AL at 0.204, stops 0.24995: accepted),
    /// Piezo, Done.
    fn table() -> Vec<Row> {
        let y_p = 0.25;
        let mut rows = vec![(0, 0, 0.22, 0.0, 0.0003, 0.0003)];
        rows.push((1, 1, 0.22, 0.0, 0.1, 0.1));
        rows.push((2, 1, 0.22, 0.0, 0.2201, 0.2201));
        rows.push((2, 1, 0.22, 0.0, 0.25, 0.25));
        rows.push((3, 1, 0.22, 0.0, 0.26625, 0.266251));
        // the S ends: measured, learned, RR begins
        rows.push((4, 1, 0.20375, y_p - 0.26625, 0.26625, 0.266252));
        rows.push((3, 1, 0.20375, y_p - 0.26625, 0.1993, 0.1993));
        rows.push((1, 2, 0.20375, y_p - 0.26625, 0.1582, 0.1582));
        rows.push((2, 2, 0.20375, y_p - 0.26625, 0.2039, 0.2039));
        rows.push((3, 2, 0.20375, y_p - 0.26625, 0.24995, 0.249949));
        rows.push((5, 2, 0.20375, y_p - 0.24995, 0.24995, 0.249948));
        rows.push((5, 2, 0.20375, y_p - 0.24995, 0.249975, 0.24998));
        rows.push((6, 2, 0.20375, y_p - 0.24995, 0.25, 0.250007));
        rows.push((6, 2, 0.20375, y_p - 0.24995, 0.25, 0.250008));
        rows
    }

    fn run(rows: &[Row]) -> Positioning {
        let col = |f: fn(&Row) -> f64| rows.iter().map(f).collect::<Vec<_>>();
        let time: Vec<f64> = (0..rows.len()).map(|i| 0.5 + 0.1 * i as f64).collect();
        let (ph, k, yf, e, yq, yl) = (
            col(|r| r.0 as f64),
            col(|r| r.1 as f64),
            col(|r| r.2),
            col(|r| r.3),
            col(|r| r.4),
            col(|r| r.5),
        );
        extract(
            &Signals {
                time: &time,
                phase: &ph,
                trial: &k,
                y_f: &yf,
                epsilon: &e,
                y_q: &yq,
                y_load: &yl,
            },
            0.25,
        )
    }

    #[test]
    fn trials_are_read_where_the_stop_is_measured() {
        let p = run(&table());
        assert_eq!(p.trials, 2);
        assert_eq!(p.trials_detail.len(), 2, "the S after RR is no trial stop");
        let (t1, t2) = (&p.trials_detail[0], &p.trials_detail[1]);
        assert_eq!((t1.k, t1.y_f_m, t1.y_stop_m), (1, 0.22, 0.26625));
        assert!((t1.error_m - (0.25 - 0.26625)).abs() < 1e-15 && !t1.accepted);
        assert_eq!(t1.y_stop_true_m, 0.266252);
        assert_eq!((t2.k, t2.y_f_m, t2.y_stop_m), (2, 0.20375, 0.24995));
        assert!(t2.accepted);
        assert!((t1.t_stop_s - 1.0).abs() < 1e-12, "{}", t1.t_stop_s);
        assert!((t1.t_brake_s - 0.7).abs() < 1e-12 && (t2.t_brake_s - 1.3).abs() < 1e-12);
    }

    #[test]
    fn gross_final_and_done() {
        let p = run(&table());
        assert!((p.gross_error_m.unwrap() - 0.05e-3).abs() < 1e-12);
        assert!(
            (p.final_error_m - 0.008e-3).abs() < 1e-12,
            "{}",
            p.final_error_m
        );
        assert_eq!(p.final_error_measured_m, 0.0);
        assert!(p.done && !p.failed);
        assert_eq!(p.end, End::Done);
        // first Done row is row 12: t = 0.5 + 1.2, from the start 0.5
        assert!((p.time_to_done_s.unwrap() - 1.2).abs() < 1e-12);
    }

    #[test]
    fn a_run_cut_before_the_end_is_not_done_and_has_no_gross_error() {
        let rows = table();
        let p = run(&rows[..8]); // stops in AR of trial 2
        assert!(!p.done && p.time_to_done_s.is_none() && p.gross_error_m.is_none());
        assert_eq!(p.end, End::NotDone);
        assert_eq!(p.end.text(), "not done by stop time");
        assert_eq!(p.trials, 2);
        assert_eq!(p.trials_detail.len(), 1);
        assert!((p.final_error_m - (0.25 - 0.1582)).abs() < 1e-12);
    }

    #[test]
    fn a_run_that_ends_in_failed_says_so() {
        let mut rows = table();
        rows.truncate(8);
        rows.push((7, 2, 0.20375, 0.25 - 0.26625, 0.2, 0.2));
        let p = run(&rows);
        assert!(p.failed && !p.done);
        assert_eq!(p.end, End::Failed);
        assert_eq!(p.end.text(), "positioning failed");
        let json = serde_json::to_value(&p).unwrap();
        assert_eq!(json["end"], "positioning failed");
    }

    #[test]
    fn only_the_last_piezo_attempt_is_accepted() {
        // Piezo saturates after trial 1 (back to RR), trial 2 accepted.
        let mut rows = table();
        rows[5].0 = 5; // S of trial 1 ends in Piezo ...
        rows.insert(6, (4, 1, 0.20375, 0.25 - 0.26625, 0.26625, 0.266252)); // ... then RR
        let p = run(&rows);
        assert_eq!(p.trials_detail.len(), 2);
        assert!(!p.trials_detail[0].accepted && p.trials_detail[1].accepted);
        assert!((p.gross_error_m.unwrap() - 0.05e-3).abs() < 1e-12);
    }

    #[test]
    fn segments_of_a_phase_signal() {
        let s = segments(&[0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 3.0]);
        assert_eq!(
            s,
            vec![
                Segment {
                    phase: 0,
                    first: 0,
                    last: 1
                },
                Segment {
                    phase: 1,
                    first: 2,
                    last: 2
                },
                Segment {
                    phase: 2,
                    first: 3,
                    last: 5
                },
                Segment {
                    phase: 3,
                    first: 6,
                    last: 6
                },
            ]
        );
        assert!(segments(&[]).is_empty());
    }
}
