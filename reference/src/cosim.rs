//! The same experiment as a co-simulation: the paper system
//! (`systems/positioning.ssd`, embedded in the master) run by the
//! `pneutronic` library from the packaged FMUs, Gauss-Seidel at a fixed
//! communication step h, its controller outputs read back from the
//! recorded CSV into the same [`Run`] as the reference's.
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

use pneutronic::{RunOptions, Simulation, SystemDescription};

use crate::trials::{Observation, Run, TrialLog};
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

/// The variables the comparison reads.
const RECORD: [&str; 6] = [
    "bec.phase",
    "bec.trial",
    "bec.y_f",
    "bec.epsilon",
    "bec.y_q",
    "sep.y_load",
];

/// The recorded rows: time and the [`RECORD`] columns.
#[derive(Debug, Clone, Default)]
pub struct Rows {
    pub time: Vec<f64>,
    pub observations: Vec<Observation>,
    pub y_load: Vec<f64>,
}

fn read_rows(csv: &Path) -> Result<Rows, Error> {
    let text =
        std::fs::read_to_string(csv).map_err(|e| Error::new(format!("{}: {e}", csv.display())))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| Error::new(format!("{}: no column {name}", csv.display())))
    };
    let [t, phase, trial, y_f, eps, y_q, y_load] = [
        col("time")?,
        col(RECORD[0])?,
        col(RECORD[1])?,
        col(RECORD[2])?,
        col(RECORD[3])?,
        col(RECORD[4])?,
        col(RECORD[5])?,
    ];
    let mut rows = Rows::default();
    for (n, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| -> Result<f64, Error> {
            f.get(i).and_then(|s| s.parse().ok()).ok_or_else(|| {
                Error::new(format!(
                    "{}: row {}: column {i} is not a number",
                    csv.display(),
                    n + 1
                ))
            })
        };
        rows.time.push(num(t)?);
        rows.observations.push(Observation {
            phase: num(phase)? as i32,
            trial: num(trial)? as u32,
            y_f: num(y_f)?,
            epsilon: num(eps)?,
            y_q: num(y_q)?,
        });
        rows.y_load.push(num(y_load)?);
    }
    Ok(rows)
}

/// A co-simulation run and the rows it recorded.
#[derive(Debug, Clone)]
pub struct Cosim {
    pub step_s: f64,
    pub run: Run,
    pub rows: Rows,
}

/// Run the paper system at communication step `step` [s] to `stop_time`,
/// with `sets` as the master's `--set`; the CSV goes to `work_dir`.
pub fn run(
    fmu_dir: &Path,
    step: f64,
    stop_time: f64,
    sets: &[(String, String)],
    work_dir: &Path,
) -> Result<Cosim, Error> {
    let wall = Instant::now();
    let system = SystemDescription::positioning(fmu_dir).map_err(|e| Error::new(e.to_string()))?;
    let options = RunOptions {
        step_size: Some(step),
        stop_time: Some(stop_time),
        sets: sets.to_vec(),
        record: Some(RECORD.map(String::from).to_vec()),
        fmu_dir: Some(fmu_dir.to_path_buf()),
        output_dir: Some(work_dir.to_path_buf()),
        progress: false,
        ..Default::default()
    };
    let outcome = Simulation::new(&system, options)
        .map_err(|e| Error::new(e.to_string()))?
        .run();
    if let Some(e) = outcome.error {
        return Err(Error::new(format!("co-simulation at h = {step} s: {e}")));
    }
    let rows = read_rows(&work_dir.join("results.csv"))?;
    let n = rows.time.len();
    if n < 2 {
        return Err(Error::new(format!(
            "co-simulation at h = {step} s recorded {n} rows"
        )));
    }
    // Row i is the communication point t_i. The controller's sample in the
    // step [t_{i-1}, t_i) used y_load(t_{i-1}), and its outputs after the
    // sample are those of row i.
    let mut log = TrialLog::default();
    for i in 1..n {
        let (before, after) = (&rows.observations[i - 1], &rows.observations[i]);
        log.observe(rows.time[i - 1], rows.y_load[i - 1], before, after);
    }
    let last = rows.observations[n - 1];
    let run = Run {
        final_m: rows.y_load[n - 1],
        final_phase: last.phase,
        done: last.phase == controller::bec::Phase::Done.code(),
        trials: last.trial,
        time_to_done_s: log.time_to_done,
        trials_detail: log.trials,
        wall_time_s: wall.elapsed().as_secs_f64(),
        trace: rows
            .time
            .iter()
            .copied()
            .zip(rows.y_load.iter().copied())
            .collect(),
    };
    Ok(Cosim {
        step_s: step,
        run,
        rows,
    })
}
