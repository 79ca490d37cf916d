//! The monolithic reference run: the plant of [`crate::plant`] integrated
//! from sample to sample with the controller's commands held, the
//! controller (the `controller` crate's BEC program, plain Rust) stepped at
//! every sample instant t_k = t0 + k·T_s with the load position y_load(t_k).
//!
//! This is what the co-simulation does under Gauss-Seidel with the
//! controller first in the order (its outputs from y(t_k) drive the plant
//! over [t_k, t_k + h]), without the communication step: the couplings
//! inside the plant are exact, only the controller is sampled, as in the
//! real system. Its braking timer (`timer_switch`) fires at its instant
//! between two samples, where the plant's integration is split.

use std::path::PathBuf;
use std::time::Instant;

use controller::bec::Bec;
use fmu_export::{Logger, StepContext, StepOutcome};
use pneutronic::SystemDescription;
use pneutronic_paper::positioning::extract;
use pneutronic_paper::Scenario;

use crate::plant::Plant;
use crate::run::{Rows, Run};
use crate::startup::{Fmus, System};
use crate::Error;

/// What a run is told.
#[derive(Debug, Clone)]
pub struct Config {
    /// Stop time [s] (positioning.ssd: 5 s).
    pub stop_time: f64,
    /// Relative tolerance of the solver. 1e-9: converged over the whole
    /// run, where 1e-7 is not. The controller's decisions sit on knife
    /// edges (25 µm counts sampled every T_s), and at 1e-7 one falls a
    /// sample apart at t = 1.41 s: 554 µm from the run at 1e-8. 1e-8 and
    /// 1e-9 differ by 0.24 µm over the run, 1e-9 and 1e-10 by 0.12 µm,
    /// 1e-10 and 1e-11 by 0.0005 µm; the run takes 0.37 s at 1e-9 against
    /// 0.43 s at 1e-7 and 0.62 s at 1e-10 (release build,
    /// `examples/whole_run_gap.rs`).
    pub tolerance: f64,
    /// The scenario bound to positioning.ssd, as `pneutronic run
    /// --scenario` binds it (default: the paper's experiment, as there).
    pub scenario: Option<Scenario>,
    /// `instance.variable = value` settings, as the master's `--set`.
    pub sets: Vec<(String, String)>,
    /// Where the FMUs are, whose descriptions the master's wiring reads
    /// (None: [`crate::cosim::fmu_dir`]).
    pub fmu_dir: Option<PathBuf>,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            stop_time: 5.0,
            tolerance: 1e-9,
            scenario: Some(Scenario::PaperExperiment),
            sets: Vec::new(),
            fmu_dir: None,
        }
    }
}

impl Config {
    pub fn fmu_dir(&self) -> Result<PathBuf, Error> {
        match &self.fmu_dir {
            Some(d) => Ok(d.clone()),
            None => crate::cosim::fmu_dir(),
        }
    }

    /// The system both runs are made of: the embedded positioning.ssd,
    /// its FMUs in [`Self::fmu_dir`], the scenario bound at system level.
    pub fn system(&self) -> Result<SystemDescription, Error> {
        let err = |e: pneutronic::Error| Error::new(e.to_string());
        let mut system = SystemDescription::positioning(&self.fmu_dir()?).map_err(err)?;
        if let Some(s) = self.scenario {
            s.apply(&mut system).map_err(err)?;
        }
        Ok(system)
    }
}

/// The FMU structs, the plant and the controller at t0, ready to run.
pub struct Start {
    pub fmus: Fmus,
    pub plant: Plant,
    pub bec: Bec,
}

/// Start-up from the FMUs' own `initialize`, in the master's order, of
/// the system as the master wires it (see [`Fmus::initialized`]).
pub fn start(config: &Config) -> Result<Start, Error> {
    let logger = Logger::silent();
    let cx = StepContext::new(config.tolerance, &logger);
    let system = System::of(&config.system()?, &config.fmu_dir()?, &config.sets)?;
    let fmus = Fmus::initialized(&system, &cx, 0.0)?;
    let plant = Plant::from_fmus(&fmus);
    // The same call as the controller FMU's `initialize`.
    let bec = Bec::new(fmus.bec.settings(), fmus.bec.y);
    Ok(Start { fmus, plant, bec })
}

/// The plant over [t, t + h] with the controller's commands held.
fn advance(plant: &mut Plant, cx: &StepContext, t: f64, h: f64, bec: &Bec) -> Result<(), Error> {
    match plant.advance(cx, t, h, bec.signals().into()) {
        Ok(StepOutcome::Completed) => Ok(()),
        Ok(StepOutcome::Terminated { at, reason }) => Err(Error::new(format!(
            "reference: the plant terminated at t = {at}: {reason}"
        ))),
        Err(e) => Err(Error::new(format!("reference: t = {t}: {e}"))),
    }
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
    // Rows as the master's trace has them: the outputs after the last
    // sample, and the load, at each sample instant (see crate::run).
    let mut rows = Rows::default();
    rows.push(0.0, &bec, plant.y_load());
    for k in 0..n as u64 {
        // Times by multiplication, as the master's and the controller's.
        let t = k as f64 * ts;
        bec.sample(plant.y_load());
        let t_next = (k + 1) as f64 * ts;
        // The braking timer fires between two samples, at its instant:
        // the plant runs to it with the commands before, then on.
        let mut from = t;
        if let Some(after) = bec.timer() {
            let at = t + after;
            if at > t {
                advance(&mut plant, &cx, t, at - t, &bec)?;
                from = at;
            }
            bec.fire_timer();
        }
        advance(&mut plant, &cx, from, t_next - from, &bec)?;
        rows.push(t_next, &bec, plant.y_load());
    }
    let p = extract(&rows.signals(), bec.settings().y_p);
    Ok(Run::new(
        p,
        &rows.time,
        &rows.phase,
        &rows.y_load,
        wall.elapsed().as_secs_f64(),
    ))
}
