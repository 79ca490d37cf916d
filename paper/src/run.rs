//! A run the way `pneutronic run` does it, for every front end (the
//! command line, the Python package): the system (default: the embedded
//! positioning system with the paper-experiment scenario), the master's
//! run, and for a system that opts in the paper layer's positioning
//! summary (and, with an output folder, its figures and report).

use std::path::{Path, PathBuf};

use pneutronic::{Error, Outcome, RunOptions, Simulation, SystemDescription};

use crate::{finish, PaperSystem, Positioning, RunInfo, Scenario, Written};

/// Where the embedded system looks for its FMUs unless told.
pub const DEFAULT_FMU_DIR: &str = "dist";

/// What to run.
#[derive(Debug, Clone, Default)]
pub struct RunRequest {
    /// An `.ssd`, `.ssp` or `.fmu`; `None`: the embedded positioning system.
    pub system: Option<PathBuf>,
    /// The parameter set bound at system level; `None` with the embedded
    /// system: paper-experiment.
    pub scenario: Option<Scenario>,
    /// Its `fmu_dir` is also where the embedded system's FMUs are found;
    /// its `output_dir` receives results.csv, summary.json and, for a
    /// paper system, the figures and report.md.
    pub options: RunOptions,
}

/// A checked run: add observers to `sim` before [`Self::run`].
pub struct PreparedRun {
    pub sim: Simulation,
    /// The paper's roles, for a system that opts in.
    pub paper: Option<PaperSystem>,
    pub info: RunInfo,
    output_dir: Option<PathBuf>,
}

/// How the run ended, and the paper layer's result, if it applies.
pub struct FinishedRun {
    pub outcome: Outcome,
    /// `None` for a system that does not opt in, or a run that stopped
    /// before its first communication point (the outcome's error says why).
    pub paper: Option<Result<(Positioning, Written), Error>>,
}

impl RunRequest {
    /// Load the system, apply the scenario, check everything.
    pub fn prepare(self) -> Result<PreparedRun, Error> {
        let fmu_dir = self
            .options
            .fmu_dir
            .clone()
            .unwrap_or_else(|| PathBuf::from(DEFAULT_FMU_DIR));
        let mut system = match &self.system {
            Some(path) => SystemDescription::open(path)?,
            None => SystemDescription::positioning(&fmu_dir)?,
        };
        let scenario = self
            .scenario
            .or(self.system.is_none().then_some(Scenario::PaperExperiment));
        if let Some(s) = scenario {
            s.apply(&mut system)?;
        }
        let sets = self.options.sets.clone();
        let output_dir = self.options.output_dir.clone();
        let mut sim = Simulation::new(&system, self.options)?;
        let paper = PaperSystem::from_system(&sim, &system, &sets)?;
        if let Some(p) = &paper {
            sim.trace(&p.trace_columns())?;
        }
        let info = RunInfo {
            scenario,
            system: self
                .system
                .as_ref()
                .map_or("systems/positioning.ssd (embedded)".into(), |s| {
                    s.display().to_string()
                }),
        };
        Ok(PreparedRun {
            sim,
            paper,
            info,
            output_dir,
        })
    }
}

impl PreparedRun {
    /// Run to the end; the paper layer adds `positioning` to the summary.
    pub fn run(self) -> FinishedRun {
        let mut outcome = self.sim.run();
        // A run that stopped before its first communication point has
        // nothing to show; the master's error says why.
        let reached_start = !outcome.trace.time.is_empty();
        let paper = self.paper.as_ref().filter(|_| reached_start).map(|p| {
            finish(
                p,
                &mut outcome,
                self.output_dir.as_deref().map(Path::new),
                &self.info,
            )
        });
        FinishedRun { outcome, paper }
    }
}
