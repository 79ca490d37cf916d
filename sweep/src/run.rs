//! Running the sweep: one run per index through the master's
//! [`Simulation`], on a local rayon pool of `jobs` threads.
//!
//! A run never takes the sweep down: an error while setting it up, an FMU
//! failing, even a panic in the master is a [`Row`] with its reason.

use std::ops::ControlFlow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use pneutronic::import::InstanceOptions;
use pneutronic::{Error, RunOptions, Simulation, Trace};
use pneutronic_paper::PaperSystem;

use crate::row::{Row, Status};
use crate::spec::{real_text, Spec};

/// The options of run `index`: the spec's run settings and its fixed and
/// sampled values; no files written, nothing printed.
pub fn run_options(spec: &Spec, values: &[(String, f64)]) -> RunOptions {
    let mut sets = spec.sets.clone();
    sets.extend(values.iter().map(|(n, v)| (n.clone(), real_text(*v))));
    RunOptions {
        start_time: spec.run.start_time,
        stop_time: spec.run.stop_time,
        step_size: spec.run.step,
        tolerance: spec.run.tolerance,
        algorithm: spec.run.algorithm,
        sets,
        // Nothing goes to results.csv (no output folder); the figures come
        // from the trace.
        record: Some(Vec::new()),
        fmu_dir: Some(spec.fmu_dir.clone()),
        output_dir: None,
        instance: InstanceOptions::default(),
        ..RunOptions::default()
    }
}

/// Run `index` of the sweep. Never panics: whatever happens is the row's
/// status and reason.
pub fn run_one(spec: &Spec, index: u64) -> Row {
    let values = spec.sample(index);
    let figures = || -> Vec<(String, Option<f64>)> {
        spec.figure_names().into_iter().map(|n| (n, None)).collect()
    };
    let failed = |status: Status, reason: String, time_reached: Option<f64>| Row {
        index,
        status,
        reason: Some(reason),
        time_reached,
        parameters: values.clone(),
        figures: figures(),
    };
    match catch_unwind(AssertUnwindSafe(|| simulate(spec, &values))) {
        Ok(Ok(ran)) => match ran.error {
            Some(e) => failed(Status::Failed, e.to_string(), Some(ran.time_reached)),
            None => Row {
                index,
                status: Status::Done,
                reason: ran.terminated,
                time_reached: Some(ran.time_reached),
                parameters: values.clone(),
                figures: ran.figures,
            },
        },
        Ok(Err(e)) => failed(Status::Error, e.to_string(), None),
        Err(panic) => failed(
            Status::Error,
            format!("the master panicked: {}", panic_text(&*panic)),
            None,
        ),
    }
}

fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".into()
    }
}

/// What one simulation gave.
struct Ran {
    error: Option<Error>,
    terminated: Option<String>,
    time_reached: f64,
    figures: Vec<(String, Option<f64>)>,
}

/// Set up and run one simulation; `Err` only when it could not be set up.
fn simulate(spec: &Spec, values: &[(String, f64)]) -> Result<Ran, Error> {
    let options = run_options(spec, values);
    let sets = options.sets.clone();
    let mut sim = Simulation::new(&spec.system, options)?;
    let paper = if spec.figures.positioning {
        let p = PaperSystem::from_system(&sim, &spec.system, &sets)?.ok_or_else(|| {
            Error::system("figures.positioning: the system does not opt into the paper layer")
        })?;
        sim.trace(&p.trace_columns())?;
        Some(p)
    } else {
        None
    };
    sim.trace(&spec.figures.traced())?;
    let outcome = sim.run();
    let time_reached = outcome.summary.time_reached;
    let figures = match &outcome.error {
        Some(_) => Vec::new(),
        None => figures(spec, paper.as_ref(), &outcome.trace)?,
    };
    Ok(Ran {
        error: outcome.error,
        terminated: outcome.terminated.map(|t| t.to_string()),
        time_reached,
        figures,
    })
}

/// The figures of a finished run, in the spec's order.
fn figures(
    spec: &Spec,
    paper: Option<&PaperSystem>,
    trace: &Trace,
) -> Result<Vec<(String, Option<f64>)>, Error> {
    let mut values: Vec<Option<f64>> = Vec::new();
    if let Some(p) = paper {
        let pos = p.positioning(trace)?;
        let flag = |b: bool| Some(if b { 1.0 } else { 0.0 });
        values.extend([
            flag(pos.done),
            flag(pos.failed),
            Some(pos.trials as f64),
            pos.gross_error_m,
            Some(pos.final_error_m),
            Some(pos.final_error_measured_m),
            pos.time_to_done_s,
        ]);
    }
    let column = |name: &str| {
        trace
            .column(name)
            .ok_or_else(|| Error::system(format!("figure of {name}: it was not traced")))
    };
    for name in &spec.figures.final_values {
        values.push(column(name)?.last().copied());
    }
    for name in &spec.figures.maxima {
        values.push(column(name)?.iter().copied().reduce(f64::max));
    }
    for name in &spec.figures.minima {
        values.push(column(name)?.iter().copied().reduce(f64::min));
    }
    Ok(spec.figure_names().into_iter().zip(values).collect())
}

/// Run `indices` on `jobs` threads (0: one per core), calling `on_row`
/// with each row as it completes (from the worker threads, in completion
/// order); once it returns `Break`, runs not yet started are left out.
/// The rows come back sorted by index, each computed exactly as by
/// [`run_one`], so the table does not depend on `jobs` or on how the
/// indices are split between calls.
pub fn run_indices<F>(
    spec: &Spec,
    indices: &[u64],
    jobs: usize,
    on_row: F,
) -> Result<Vec<Row>, Error>
where
    F: Fn(&Row) -> ControlFlow<()> + Sync,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("sweep-{i}"))
        .build()
        .map_err(|e| Error::system(format!("sweep: cannot start {jobs} threads: {e}")))?;
    let stop = AtomicBool::new(false);
    let mut rows: Vec<Row> = pool.install(|| {
        indices
            .par_iter()
            // One index per task: runs differ a lot in length, so that an
            // idle thread can always take the next one.
            .with_max_len(1)
            .filter_map(|&index| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let row = run_one(spec, index);
                if on_row(&row).is_break() {
                    stop.store(true, Ordering::Relaxed);
                }
                Some(row)
            })
            .collect()
    });
    rows.sort_by_key(|r| r.index);
    Ok(rows)
}

/// The indices of `0..spec.samples` that `done` has no row for (what
/// `--resume` still has to run), in order.
pub fn missing_indices(spec: &Spec, done: &[Row]) -> Vec<u64> {
    let have: std::collections::HashSet<u64> = done.iter().map(|r| r.index).collect();
    (0..spec.samples).filter(|i| !have.contains(i)).collect()
}
