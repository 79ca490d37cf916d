//! What a run of the positioning experiment is judged by: the final load
//! position, the trials and, per trial, the braking start y_f,k used and
//! the stop position measured. Built the same way from the reference's
//! controller and from the co-simulation's recorded `bec.*` outputs, so the
//! two are compared like for like.

use controller::bec::Phase;
use serde::Serialize;

/// The controller's published outputs at one instant (after a sample).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Phase code (0 Reference ... 6 Done, 7 Failed).
    pub phase: i32,
    pub trial: u32,
    /// Braking start of the current / next trial [m].
    pub y_f: f64,
    /// Gross error of the last trial ε_k [m].
    pub epsilon: f64,
    /// Quantised load position of the last sample [m].
    pub y_q: f64,
}

impl Observation {
    pub fn of(b: &controller::bec::Bec) -> Self {
        Self {
            phase: b.phase().code(),
            trial: b.trial(),
            y_f: b.y_f(),
            epsilon: b.epsilon(),
            y_q: b.y_q(),
        }
    }
}

/// One pneumatic trial, measured at rest with the brake clamped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Trial {
    pub k: u32,
    /// Braking start the trial used [m].
    pub y_f_m: f64,
    /// Stop position as the transducer measured it [m].
    pub y_stop_m: f64,
    /// True load position at that sample [m].
    pub y_stop_true_m: f64,
    /// Gross error ε_k = y_p - y_stop [m].
    pub error_m: f64,
    /// Sample at which the trial switched AR -> AL (braking start) [s].
    pub t_al_s: f64,
    /// Time of the measurement [s].
    pub t_s: f64,
}

/// A run's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// Load position y_load at the stop time [m].
    pub final_m: f64,
    /// Phase at the stop time.
    pub final_phase: i32,
    pub done: bool,
    pub trials: u32,
    /// First instant the controller reported Done [s].
    pub time_to_done_s: Option<f64>,
    pub trials_detail: Vec<Trial>,
    pub wall_time_s: f64,
    /// (t, y_load) at every sample instant (reference) or communication
    /// point (co-simulation), for comparing trajectories.
    #[serde(skip)]
    pub trace: Vec<(f64, f64)>,
}

/// Collects the trials from consecutive observations.
#[derive(Debug, Clone, Default)]
pub struct TrialLog {
    pub trials: Vec<Trial>,
    pub time_to_done: Option<f64>,
    /// AR -> AL sample of the trial under way.
    t_al: f64,
}

impl TrialLog {
    /// `before` and `after` a sample at time `t` with the true load
    /// position `y_true` there. A trial ends where S is left for Piezo or
    /// RR (Fig. 4: the error is measured, then either the piezo takes over
    /// or y_f is learned and the slide retracts); `before` holds the y_f
    /// the trial ran with (learning replaces it in that very sample).
    pub fn observe(&mut self, t: f64, y_true: f64, before: &Observation, after: &Observation) {
        if before.phase == Phase::Ar.code() && after.phase == Phase::Al.code() {
            self.t_al = t;
        }
        let measured = before.phase == Phase::S.code()
            && (after.phase == Phase::Piezo.code() || after.phase == Phase::Rr.code());
        if measured {
            self.trials.push(Trial {
                k: after.trial,
                y_f_m: before.y_f,
                y_stop_m: after.y_q,
                y_stop_true_m: y_true,
                error_m: after.epsilon,
                t_al_s: self.t_al,
                t_s: t,
            });
        }
        if self.time_to_done.is_none() && after.phase == Phase::Done.code() {
            self.time_to_done = Some(t);
        }
    }
}
