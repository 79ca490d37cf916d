//! What a run of the positioning experiment is judged by: the final load
//! position, and the trials as the paper crate reads them from the
//! controller's outputs ([`pneutronic_paper::positioning`]): one
//! extraction for the reference, the co-simulation and `pneutronic run`,
//! so the two runs are compared like for like.
//!
//! Both runs give their signals the shape of the master's trace: one row
//! per communication point (the reference: per sample instant), holding
//! the controller's outputs after its last sample and the load position
//! there. A value the controller computes at a sample thus shows one row
//! later, in both runs alike.

use serde::Serialize;

use controller::bec::Bec;
use pneutronic_paper::positioning::{Positioning, Signals, Trial};

/// A run's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// Load position y_load at the stop time [m].
    pub final_m: f64,
    /// Phase at the stop time.
    pub final_phase: i64,
    pub done: bool,
    pub trials: i64,
    /// From the start to the first row the controller reports Done [s].
    pub time_to_done_s: Option<f64>,
    pub trials_detail: Vec<Trial>,
    pub wall_time_s: f64,
    /// (t, y_load) at every row, for comparing trajectories.
    #[serde(skip)]
    pub trace: Vec<(f64, f64)>,
}

impl Run {
    /// From the extraction `p` of a run's rows (`time`, `phase`, `y_load`).
    pub fn new(
        p: Positioning,
        time: &[f64],
        phase: &[f64],
        y_load: &[f64],
        wall_time_s: f64,
    ) -> Self {
        Self {
            final_m: y_load.last().copied().unwrap_or(f64::NAN),
            final_phase: phase.last().map_or(0, |p| p.round() as i64),
            done: p.done,
            trials: p.trials,
            time_to_done_s: p.time_to_done_s,
            trials_detail: p.trials_detail,
            wall_time_s,
            trace: time.iter().copied().zip(y_load.iter().copied()).collect(),
        }
    }

    /// Each trial's true stop position in mm (4 decimals), space-separated:
    /// how the examples print them.
    pub fn stops_mm(&self) -> String {
        self.trials_detail
            .iter()
            .map(|t| format!("{:.4}", t.y_stop_true_m * 1e3))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The reference's rows, column by column (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct Rows {
    pub time: Vec<f64>,
    pub phase: Vec<f64>,
    pub trial: Vec<f64>,
    pub y_f: Vec<f64>,
    pub epsilon: Vec<f64>,
    pub y_q: Vec<f64>,
    pub y_load: Vec<f64>,
}

impl Rows {
    /// A row at `t`: the outputs of `bec` now, the load at `y_load`.
    pub fn push(&mut self, t: f64, bec: &Bec, y_load: f64) {
        self.time.push(t);
        self.phase.push(bec.phase().code() as f64);
        self.trial.push(bec.trial() as f64);
        self.y_f.push(bec.y_f());
        self.epsilon.push(bec.epsilon());
        self.y_q.push(bec.y_q());
        self.y_load.push(y_load);
    }

    pub fn signals(&self) -> Signals<'_> {
        Signals {
            time: &self.time,
            phase: &self.phase,
            trial: &self.trial,
            y_f: &self.y_f,
            epsilon: &self.epsilon,
            y_q: &self.y_q,
            y_load: &self.y_load,
        }
    }
}
