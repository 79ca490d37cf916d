//! Running a system from its description: the facade over the execution
//! that most callers want. [`Simulation::new`] checks everything (FMUs,
//! wiring, experiment); [`Simulation::run`] instantiates the FMUs, runs
//! the chosen algorithm with the results observers (results.csv, the
//! trace, summary.json) and any the caller adds, and ends every instance.

use std::collections::BTreeMap;
use std::path::PathBuf;

use fmi2::model_description::{Causality, VariableKind};

use crate::algorithm;
use crate::execution::{End, Execution, Termination};
use crate::experiment::Experiment;
use crate::graph::Graph;
use crate::import::{kind_of, Instance, InstanceOptions, LogLine};
use crate::input::{InputTable, Inputs};
use crate::observer::csv::CsvObserver;
use crate::observer::records::{Records, RecordsObserver};
use crate::observer::sampler::Sampler;
use crate::observer::summary::SummaryObserver;
use crate::observer::trace::TraceObserver;
use crate::observer::Observer;
use crate::order::gauss_seidel_order;
use crate::results::Summary;
use crate::simulator::either::FmuSimulator;
use crate::simulator::isolated::{Isolated, IsolationOptions};
use crate::system::SystemDescription;
use crate::wiring::{wire, VarRef, Wiring};
use crate::Error;

/// The built-in algorithms by name (`--algorithm`).
pub use crate::algorithm::Builtin as Algorithm;
pub use crate::observer::trace::Trace;

/// Everything a run can be told; `None` falls back to the system's
/// default experiment, then to the FMUs' DefaultExperiment.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
    pub output_interval: Option<f64>,
    /// Relative tolerance for every instance; `None`: each FMU's own
    /// DefaultExperiment tolerance (or none if it declares none).
    pub tolerance: Option<f64>,
    /// instance = tolerance, over [`Self::tolerance`] for that instance.
    pub instance_tolerances: BTreeMap<String, f64>,
    pub algorithm: Option<Algorithm>,
    /// Error control of `adaptive`: the accepted coupling error (relative
    /// to each coupled value's largest magnitude) and the smallest substep
    /// \[s\]; `None`: [`crate::algorithm::AdaptiveSettings::default`]. Given
    /// with another algorithm, the run is refused.
    pub coupling_tolerance: Option<f64>,
    pub min_substep: Option<f64>,
    /// `instance.variable` = value text.
    pub sets: Vec<(String, String)>,
    /// instance = step multiple.
    pub step_multiples: Vec<(String, u32)>,
    /// Variables to record (`instance.variable`); `None`: every output.
    pub record: Option<Vec<String>>,
    pub fmu_dir: Option<PathBuf>,
    /// Where results.csv and summary.json go; `None`: no files.
    pub output_dir: Option<PathBuf>,
    pub instance: InstanceOptions,
    /// Whether the caller wants a progress display. The library shows
    /// none itself: a binary adds its own observer
    /// ([`Simulation::observe`]) when this is set.
    pub progress: bool,
    /// Run each FMU instance in a worker process of its own, so that a
    /// crash or hang of an FMU is an error of the run, not of the master.
    pub isolate: Option<IsolationOptions>,
    /// A CSV table of input values over time ([`crate::input`]).
    pub input: Option<PathBuf>,
}

/// How a run ended. `error` is `None` when the stop time was reached.
#[derive(Debug)]
pub struct Outcome {
    pub summary: Summary,
    pub error: Option<Error>,
    /// Which instance ended the run before the stop time, and when (not
    /// an error).
    pub terminated: Option<Termination>,
    /// Every line each instantiated instance logged.
    pub logs: Vec<(String, Vec<LogLine>)>,
    /// The variables asked for with [`Simulation::trace`], at every
    /// communication point reached.
    pub trace: Trace,
    /// results.csv's rows in memory, if asked for with
    /// [`Simulation::keep_records`].
    pub records: Option<Records>,
}

/// A checked system, ready to run (nothing instantiated yet).
pub struct Simulation {
    pub wiring: Wiring,
    pub name: String,
    /// The built-in algorithm the options and the system chose (one set
    /// with [`Self::set_algorithm`] runs instead).
    pub algorithm: Algorithm,
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    pub steps: u64,
    pub output_every: u64,
    /// The user's tolerance for every instance (see [`Self::tolerances`]).
    pub tolerance: Option<f64>,
    /// What each instance's fmi2SetupExperiment gets, in declaration order.
    pub tolerances: Vec<Option<f64>>,
    pub order: Vec<usize>,
    pub warnings: Vec<String>,
    columns: Vec<String>,
    recorded: Sampler,
    /// The recorded variables, in column order.
    recorded_refs: Vec<VarRef>,
    trace_columns: Vec<String>,
    traced: Sampler,
    traced_refs: Vec<VarRef>,
    options: RunOptions,
    execution: Execution<FmuSimulator>,
    observers: Vec<Box<dyn Observer>>,
    keep_records: bool,
}

impl Simulation {
    /// Load and check everything; the errors of a wrong system come from
    /// here, before any FMU is instantiated.
    pub fn new(system: &SystemDescription, options: RunOptions) -> Result<Self, Error> {
        let mut wiring = wire(system, options.fmu_dir.as_deref(), &options.sets)?;
        for (name, m) in &options.step_multiples {
            let i = wiring.instance(name).ok_or_else(|| {
                Error::system(format!(
                    "--step-multiple {name}={m}: no instance called '{name}'"
                ))
            })?;
            if *m == 0 {
                return Err(Error::system(format!(
                    "--step-multiple {name}={m}: must be >= 1"
                )));
            }
            wiring.nodes[i].step_multiple = *m;
        }
        let (order, mut warnings) = gauss_seidel_order(&wiring);
        warnings.splice(0..0, wiring.warnings.iter().cloned());
        for n in &wiring.nodes {
            if n.fmu.co_simulation.needs_execution_tool {
                warnings.push(format!(
                    "instance {}: the FMU declares needsExecutionTool = true: it runs only where the \
                     tool it was exported from is installed",
                    n.name
                ));
            }
        }
        let x = Experiment::resolve(system, &wiring, &options)?;
        let graph = Graph::from_wiring(&wiring, order.clone(), &x.tolerances)?;
        let algorithm = build_algorithm(x.algorithm, x.step, &options)?;
        let mut execution = Execution::new(graph, x.start, x.stop, x.step, algorithm)?;
        if let Some(path) = &options.input {
            let inputs = Inputs::bind(InputTable::read(path)?, &wiring)?;
            // The table gives these inputs their values now.
            warnings.retain(|w| {
                !inputs
                    .signals
                    .iter()
                    .any(|s| w.starts_with(&format!("input {} is not connected", s.label)))
            });
            execution.set_inputs(inputs);
        }

        // Recorded variables.
        let record: Vec<VarRef> = match &options.record {
            Some(names) => names
                .iter()
                .map(|n| wiring.lookup(n, "recorded variable"))
                .collect::<Result<_, _>>()?,
            None => (0..wiring.nodes.len())
                .flat_map(|i| {
                    let vars = wiring.nodes[i].fmu.variables();
                    (0..vars.len())
                        .filter(move |&k| vars[k].causality == Causality::Output)
                        .map(move |index| VarRef { instance: i, index })
                })
                .collect(),
        };
        let mut recorded = Sampler::new(wiring.nodes.len());
        let mut columns = Vec::new();
        for r in &record {
            let v = wiring.var(*r);
            columns.push(wiring.name(*r));
            recorded.add(r.instance, kind_of(v), v.value_reference);
        }
        Ok(Self {
            name: system.name.clone(),
            traced: Sampler::new(wiring.nodes.len()),
            wiring,
            algorithm: x.algorithm,
            start: x.start,
            stop: x.stop,
            step: x.step,
            steps: execution.steps(),
            output_every: x.output_every,
            tolerance: options.tolerance,
            tolerances: x.tolerances,
            order,
            warnings,
            columns,
            recorded,
            recorded_refs: record,
            trace_columns: Vec::new(),
            traced_refs: Vec::new(),
            options,
            execution,
            observers: Vec::new(),
            keep_records: false,
        })
    }

    /// Keep these variables (`instance.variable`, any causality but
    /// String) in memory at every communication point; they come back in
    /// [`Outcome::trace`]. Independent of the recorded CSV columns.
    pub fn trace(&mut self, names: &[String]) -> Result<(), Error> {
        for n in names {
            if self.trace_columns.contains(n) {
                continue;
            }
            let r = self.wiring.lookup(n, "traced variable")?;
            let v = self.wiring.var(r);
            if kind_of(v) == VariableKind::String {
                return Err(Error::system(format!(
                    "traced variable {n}: String variables cannot be traced"
                )));
            }
            self.traced.add(r.instance, kind_of(v), v.value_reference);
            self.trace_columns.push(n.clone());
            self.traced_refs.push(r);
        }
        Ok(())
    }

    /// Keep the recorded variables in memory too: the rows results.csv
    /// gets (with or without an output folder) come back in
    /// [`Outcome::records`].
    pub fn keep_records(&mut self) {
        self.keep_records = true;
    }

    /// The recorded columns, `time` left out.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Add an observer (after the built-in ones): a progress display, a
    /// live plot, a stop condition (an error it returns ends the run).
    pub fn observe(&mut self, observer: Box<dyn Observer>) {
        self.observers.push(observer);
    }

    /// Run with another coupling algorithm than the built-in ones.
    pub fn set_algorithm(&mut self, algorithm: Box<dyn algorithm::Algorithm<FmuSimulator>>) {
        self.execution.set_algorithm(algorithm);
    }

    /// Run to the stop time (or the first error), write the results, end
    /// every instance. Never panics on an FMU failure: it is in
    /// [`Outcome::error`].
    pub fn run(mut self) -> Outcome {
        let results_csv = self
            .options
            .output_dir
            .as_ref()
            .map(|d| d.join("results.csv"));
        let sources = self
            .wiring
            .nodes
            .iter()
            .map(|n| n.fmu.path.clone())
            .collect();
        let mut summary = SummaryObserver::new(
            &self.name,
            self.warnings.clone(),
            results_csv.clone(),
            sources,
        );
        // When every point is a row and every traced variable is recorded,
        // results.csv's samples are the trace's: kept by the CSV observer,
        // the instances are asked once per point, not twice.
        let from_rows: Option<Vec<usize>> =
            (self.output_every == 1 && results_csv.is_some() && !self.traced_refs.is_empty())
                .then(|| {
                    self.traced_refs
                        .iter()
                        .map(|r| self.recorded_refs.iter().position(|x| x == r))
                        .collect()
                })
                .flatten();
        let mut trace = TraceObserver::new(
            std::mem::take(&mut self.trace_columns),
            std::mem::take(&mut self.traced),
        );
        let mut records = self.keep_records.then(|| {
            RecordsObserver::new(
                self.columns.clone(),
                self.recorded.clone(),
                self.output_every,
            )
        });
        let csv = match (&self.options.output_dir, &results_csv) {
            (Some(dir), Some(path)) => std::fs::create_dir_all(dir)
                .map_err(|e| Error::io(dir, e))
                .and_then(|_| {
                    CsvObserver::create(
                        path,
                        &self.columns,
                        std::mem::take(&mut self.recorded),
                        self.output_every,
                    )
                })
                .map(|mut csv| {
                    if let Some(variables) = from_rows {
                        csv.keep_trace(trace.take_columns(), variables);
                    }
                    Some(csv)
                }),
            _ => Ok(None),
        };
        let (end, mut csv) = match csv {
            Ok(mut csv) => {
                let mut observers: Vec<&mut dyn Observer> = vec![&mut trace];
                if let Some(c) = csv.as_mut() {
                    observers.push(c);
                }
                if let Some(r) = records.as_mut() {
                    observers.push(r);
                }
                observers.push(&mut summary);
                observers.extend(
                    self.observers
                        .iter_mut()
                        .map(|o| o.as_mut() as &mut dyn Observer),
                );
                let (wiring, options) = (&self.wiring, &self.options);
                let end = self.execution.run(
                    |i, node| simulator(wiring, i, &node.name, options),
                    &mut observers,
                );
                (end, csv)
            }
            Err(e) => {
                let end = self.execution.abandon(e);
                let _ = summary.finished(&end);
                (end, None)
            }
        };
        let End {
            mut error,
            terminated,
            instances,
            ..
        } = end;
        let mut summary = summary.summary;
        summary.rows = csv.as_mut().map_or(0, |c| c.rows());
        if let Some(dir) = &self.options.output_dir {
            if let Err(e) = summary.write(&dir.join("summary.json")) {
                summary.status = "error".into();
                summary.error.get_or_insert_with(|| e.to_string());
                error.get_or_insert(e);
            }
        }
        Outcome {
            summary,
            error,
            terminated,
            logs: instances
                .into_iter()
                .filter(|i| i.cleanup != "never instantiated")
                .map(|i| (i.name, i.log))
                .collect(),
            trace: csv
                .as_mut()
                .and_then(|c| c.take_trace())
                .unwrap_or(trace.trace),
            records: records.map(|r| r.records),
        }
    }

    /// Instantiate and initialize without running (for tools and the
    /// benchmark, which then call [`Self::advance`]).
    pub fn prepare(&mut self) -> Result<(), Error> {
        let (wiring, options) = (&self.wiring, &self.options);
        self.execution
            .prepare(|i, node| simulator(wiring, i, &node.name, options))
    }

    /// Communication steps `first .. first + count` (no recording).
    pub fn advance(&mut self, first: u64, count: u64) -> Result<(), Error> {
        self.execution.advance(first, count)
    }

    /// The instances, once prepared (in declaration order).
    pub fn instances_mut(&mut self) -> &mut [FmuSimulator] {
        self.execution.simulators_mut()
    }
}

/// Instance `i` of the wiring: loaded here, or in a worker process.
fn simulator(
    wiring: &Wiring,
    i: usize,
    name: &str,
    options: &RunOptions,
) -> Result<FmuSimulator, Error> {
    let fmu = &wiring.nodes[i].fmu;
    match &options.isolate {
        None => Instance::new(fmu.clone(), name, &options.instance).map(FmuSimulator::InProcess),
        Some(isolation) => Isolated::spawn(fmu, name, options.instance.debug_logging, isolation)
            .map(FmuSimulator::Isolated),
    }
}

/// The algorithm `chosen`, with the adaptive error control of `options`
/// (refused with any other algorithm: it would silently do nothing).
fn build_algorithm(
    chosen: Algorithm,
    step: f64,
    options: &RunOptions,
) -> Result<Box<dyn algorithm::Algorithm<FmuSimulator>>, Error> {
    if options.coupling_tolerance.is_none() && options.min_substep.is_none() {
        return Ok(chosen.build());
    }
    if chosen != Algorithm::Adaptive {
        return Err(Error::system(format!(
            "--coupling-tolerance and --min-substep set the error control of the algorithm \
             adaptive; the run uses {}",
            chosen.name()
        )));
    }
    let mut settings = algorithm::AdaptiveSettings::default();
    if let Some(tol) = options.coupling_tolerance {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(Error::system(format!(
                "--coupling-tolerance {tol}: must be a finite number > 0"
            )));
        }
        settings.tolerance = tol;
    }
    if let Some(min) = options.min_substep {
        if !(min.is_finite() && min > 0.0 && min <= step) {
            return Err(Error::system(format!(
                "--min-substep {min} s: must be > 0 and at most the communication step {step} s"
            )));
        }
        settings.min_fraction = min / step;
    }
    Ok(Box::new(algorithm::Adaptive::new(settings)))
}
