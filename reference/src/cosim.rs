//! The same experiment as a co-simulation: the paper system
//! (`systems/positioning.ssd`, embedded in the master) run by the
//! `pneutronic` library from the packaged FMUs, with a coupling algorithm
//! at a fixed communication step h, judged from the master's in-memory trace by the
//! paper crate's extraction, as the reference is ([`crate::run`]).
//!
//! At h < T_s the controller FMU is stepped every communication step
//! (step multiple 1) and its own sample clock takes a sample only in the
//! steps that contain a sample instant (every other step at h = T_s/2),
//! each with the load position y_load(t_k) the master set before the
//! step. A step multiple of 2 would be wrong here: the master shows a slow
//! instance's outputs only where its step ends, which would delay every
//! command by h.

use std::path::{Path, PathBuf};
use std::time::Instant;

use pneutronic::{Algorithm, RunOptions, Simulation, Trace};
use pneutronic_paper::PaperSystem;

use crate::reference::Config;
use crate::run::Run;
use crate::Error;

/// The FMUs the co-simulation needs.
pub const FMUS: [&str; 4] = ["controller", "valve", "cylinder", "piezo"];

/// The folder with all four FMUs: the first of `PNEUTRONIC_FMU_DIRS`
/// (colon-separated) that has them, else the workspace's `dist/`.
pub fn fmu_dir() -> Result<PathBuf, Error> {
    let dirs: Vec<PathBuf> = match std::env::var("PNEUTRONIC_FMU_DIRS") {
        Ok(v) if !v.trim().is_empty() => v
            .split(':')
            .filter(|s| !s.is_empty())
            .map(PathBuf::from)
            .collect(),
        _ => vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("../dist")],
    };
    dirs.iter()
        .find(|d| FMUS.iter().all(|f| d.join(format!("{f}.fmu")).is_file()))
        .cloned()
        .ok_or_else(|| {
            Error::new(format!(
                "the FMUs {} were not all found in {dirs:?}: run cargo xtask dist",
                FMUS.map(|f| format!("{f}.fmu")).join(", ")
            ))
        })
}

/// A co-simulation run and the master's trace of it.
#[derive(Debug, Clone)]
pub struct Cosim {
    pub step_s: f64,
    pub algorithm: Algorithm,
    /// fmi2DoStep calls of all instances together.
    pub do_steps: u64,
    pub run: Run,
    /// The paper layer's columns (`bec.phase`, ..., `sep.y_load`) at
    /// every communication point.
    pub trace: Trace,
}

/// Run the system of `config` (its scenario, its `--set`s) with plain
/// Gauss-Seidel, the fixed-step baseline whose first-order convergence the
/// comparison shows (the system's own algorithm is `adaptive`: see the
/// convergence study), at communication step `step` [s] to its stop time.
/// Nothing is written to disk.
pub fn run(config: &Config, step: f64) -> Result<Cosim, Error> {
    run_with(config, step, Algorithm::GaussSeidel)
}

/// The algorithm the system names (positioning.ssd: adaptive), else
/// Gauss-Seidel.
pub fn system_algorithm(config: &Config) -> Result<Algorithm, Error> {
    Ok(config
        .system()?
        .experiment
        .algorithm
        .as_deref()
        .and_then(Algorithm::parse)
        .unwrap_or(Algorithm::GaussSeidel))
}

/// As [`run`], with `algorithm`.
pub fn run_with(config: &Config, step: f64, algorithm: Algorithm) -> Result<Cosim, Error> {
    run_tuned(config, step, algorithm, |_| {})
}

/// As [`run_with`], with the master's options adjusted by `tune` (e.g. the
/// adaptive algorithm's coupling tolerance) after the defaults are set.
pub fn run_tuned(
    config: &Config,
    step: f64,
    algorithm: Algorithm,
    tune: impl FnOnce(&mut RunOptions),
) -> Result<Cosim, Error> {
    let wall = Instant::now();
    let err = |e: pneutronic::Error| Error::new(e.to_string());
    let system = config.system()?;
    let sets = &config.sets;
    let mut options = RunOptions {
        step_size: Some(step),
        stop_time: Some(config.stop_time),
        sets: sets.clone(),
        fmu_dir: Some(config.fmu_dir()?),
        progress: false,
        algorithm: Some(algorithm),
        ..Default::default()
    };
    tune(&mut options);
    let mut sim = Simulation::new(&system, options).map_err(err)?;
    let paper = PaperSystem::from_system(&sim, &system, sets)
        .map_err(err)?
        .ok_or_else(|| Error::new("positioning.ssd has no org.pneutronic.paper annotation"))?;
    sim.trace(&paper.trace_columns()).map_err(err)?;
    let outcome = sim.run();
    if let Some(e) = outcome.error {
        return Err(Error::new(format!(
            "co-simulation ({}) at h = {step} s: {e}",
            algorithm.name()
        )));
    }
    let do_steps = outcome
        .summary
        .instances
        .iter()
        .map(|i| i.do_step_calls)
        .sum();
    let trace = outcome.trace;
    let n = trace.time.len();
    if n < 2 {
        return Err(Error::new(format!(
            "co-simulation at h = {step} s reached {n} communication points"
        )));
    }
    let p = paper.positioning(&trace).map_err(err)?;
    let column = |name: &str| {
        trace
            .column(name)
            .ok_or_else(|| Error::new(format!("co-simulation: {name} was not traced")))
    };
    let run = Run::new(
        p,
        &trace.time,
        column(&paper.c("phase"))?,
        column(&paper.load)?,
        wall.elapsed().as_secs_f64(),
    );
    Ok(Cosim {
        step_s: step,
        algorithm,
        do_steps,
        run,
        trace,
    })
}
