//! The monolithic reference run: the plant of [`crate::plant`] integrated
//! from sample to sample with the controller's commands held, the
//! controller (the `controller` crate's BEC program, plain Rust) stepped at
//! every sample instant t_k = t0 + k·T_s with the load position y_load(t_k).
//!
//! This is what the co-simulation does under Gauss-Seidel with the
//! controller first in the order (its outputs from y(t_k) drive the plant
//! over [t_k, t_k + h]), without the communication step: the couplings
//! inside the plant are exact, only the controller is sampled, as in the
//! real system.

use std::time::Instant;

use controller::bec::Bec;
use fmu_export::{Logger, StepContext, StepOutcome};

use crate::plant::Plant;
use crate::startup::Fmus;
use crate::trials::{Observation, Run, TrialLog};
use crate::Error;

/// What a run is told.
#[derive(Debug, Clone)]
pub struct Config {
    /// Stop time [s] (positioning.ssd: 5 s).
    pub stop_time: f64,
    /// Relative tolerance of the solver. The co-simulation's is the
    /// smallest DefaultExperiment tolerance of the FMUs, 1e-7 (valve and
    /// cylinder), which the master passes to every FMU.
    pub tolerance: f64,
    /// `instance.variable = value` settings, as the master's `--set`.
    pub sets: Vec<(String, String)>,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            stop_time: 5.0,
            tolerance: 1e-7,
            sets: Vec::new(),
        }
    }
}

/// The FMU structs, the plant and the controller at t0, ready to run.
pub struct Start {
    pub fmus: Fmus,
    pub plant: Plant,
    pub bec: Bec,
}

/// Start-up from the FMUs' own `initialize` (see [`Fmus::initialize`]).
pub fn start(config: &Config) -> Result<Start, Error> {
    let logger = Logger::silent();
    let cx = StepContext::new(config.tolerance, &logger);
    let mut fmus = Fmus::paper()?;
    fmus.apply(&config.sets)?;
    fmus.initialize(&cx, 0.0)?;
    let plant = Plant::from_fmus(&fmus);
    // The same call as the controller FMU's `initialize`.
    let bec = Bec::new(fmus.bec.settings(), fmus.bec.y);
    Ok(Start { fmus, plant, bec })
}

/// Run the monolithic reference to the stop time.
pub fn run(config: &Config) -> Result<Run, Error> {
    let wall = Instant::now();
    let Start {
        mut plant, mut bec, ..
    } = start(config)?;
    let logger = Logger::silent();
    let cx = StepContext::new(config.tolerance, &logger);
    let ts = bec.settings().ts;
    let periods = config.stop_time / ts;
    let n = periods.round();
    if (periods - n).abs() > 1e-9 * n.max(1.0) {
        return Err(Error::new(format!(
            "stop time {} is not a whole number of sample periods T_s = {ts}",
            config.stop_time
        )));
    }
    let mut log = TrialLog::default();
    let mut trace = Vec::with_capacity(n as usize + 1);
    for k in 0..n as u64 {
        // Times by multiplication, as the master's and the controller's.
        let t = k as f64 * ts;
        let y = plant.y_load();
        trace.push((t, y));
        let before = Observation::of(&bec);
        bec.sample(y);
        log.observe(t, y, &before, &Observation::of(&bec));
        let t_next = (k + 1) as f64 * ts;
        match plant.advance(&cx, t, t_next - t, bec.signals().into()) {
            Ok(StepOutcome::Completed) => {}
            Ok(StepOutcome::Terminated { at, reason }) => {
                return Err(Error::new(format!(
                    "reference: the plant terminated at t = {at}: {reason}"
                )))
            }
            Err(e) => return Err(Error::new(format!("reference: t = {t}: {e}"))),
        }
    }
    trace.push((n * ts, plant.y_load()));
    Ok(Run {
        final_m: plant.y_load(),
        final_phase: bec.phase().code(),
        done: bec.phase() == controller::bec::Phase::Done,
        trials: bec.trial(),
        time_to_done_s: log.time_to_done,
        trials_detail: log.trials,
        wall_time_s: wall.elapsed().as_secs_f64(),
        trace,
    })
}
