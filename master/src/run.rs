//! Running a system: instantiation, initialization, the fixed-step
//! algorithms (Gauss-Seidel, Jacobi, with per-instance step multiples),
//! recording, and a clean end whatever happens.
//!
//! Time is always `t0 + n·h` (never accumulated by addition), so the
//! communication points are the same in every run and in the FMPy master
//! of `tests/fmpy_master.py`.

use std::io::IsTerminal;
use std::os::raw::c_int;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use fmi2::model_description::{Causality, VariableKind};

use crate::import::{kind_of, Instance, InstanceOptions, LogLine, Phase};
use crate::order::{check_algebraic_loops, gauss_seidel_order};
use crate::results::{CsvWriter, InstanceSummary, Summary};
use crate::system::SystemDescription;
use crate::wiring::{wire, Typed, VarRef, Wiring};
use crate::Error;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Algorithm {
    /// Instances step one after the other in dependency order, each with
    /// the newest outputs of those before it.
    #[default]
    GaussSeidel,
    /// All instances step from the outputs of the previous communication
    /// point.
    Jacobi,
}

impl Algorithm {
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::GaussSeidel => "gauss-seidel",
            Algorithm::Jacobi => "jacobi",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "gauss-seidel" | "gauss_seidel" | "gaussseidel" => Some(Self::GaussSeidel),
            "jacobi" => Some(Self::Jacobi),
            _ => None,
        }
    }
}

/// Everything a run can be told; `None` falls back to the system's
/// default experiment, then to the FMUs' DefaultExperiment.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
    pub output_interval: Option<f64>,
    pub tolerance: Option<f64>,
    pub algorithm: Option<Algorithm>,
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
    /// Progress bar when stderr is a terminal and the run takes > 1 s.
    pub progress: bool,
}

/// How a run ended. `error` is `None` when the stop time was reached.
#[derive(Debug)]
pub struct Outcome {
    pub summary: Summary,
    pub error: Option<Error>,
    /// Every line each instance logged.
    pub logs: Vec<(String, Vec<LogLine>)>,
    /// The variables asked for with [`Simulation::trace`], at every
    /// communication point reached.
    pub trace: Trace,
}

/// Variables kept in memory at every communication point (whatever the
/// output interval and the recorded columns), for what is computed from a
/// run after it: summaries, figures. Integers and Booleans as f64.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// `instance.variable`.
    pub columns: Vec<String>,
    pub time: Vec<f64>,
    /// One vector per column, as long as `time`.
    pub values: Vec<Vec<f64>>,
}

impl Trace {
    /// The values of column `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .position(|c| c == name)
            .map(|k| self.values[k].as_slice())
    }
}

/// Inputs and outputs one instance exchanges at each step.
#[derive(Debug, Default)]
struct Exchange {
    in_real_vr: Vec<u32>,
    in_real_src: Vec<usize>,
    in_real: Vec<f64>,
    in_int_vr: Vec<u32>,
    in_int_src: Vec<usize>,
    in_int: Vec<i32>,
    in_bool_vr: Vec<u32>,
    in_bool_src: Vec<usize>,
    in_bool: Vec<c_int>,
    out_real_vr: Vec<u32>,
    out_real_at: usize,
    out_int_vr: Vec<u32>,
    out_int_at: usize,
    out_bool_vr: Vec<u32>,
    out_bool_at: usize,
    multiple: u64,
}

/// The newest value of every connected output, each instance's in one
/// contiguous slice (read straight into by fmi2GetReal).
#[derive(Debug, Default, Clone, PartialEq)]
struct Pools {
    real: Vec<f64>,
    int: Vec<i32>,
    boolean: Vec<c_int>,
}

impl Pools {
    fn same_bits(&self, other: &Pools) -> bool {
        self.real
            .iter()
            .zip(&other.real)
            .all(|(a, b)| a.to_bits() == b.to_bits())
            && self.int == other.int
            && self.boolean == other.boolean
    }
}

/// Recorded variables of one instance, by type.
#[derive(Debug, Default)]
struct Recorded {
    real_vr: Vec<u32>,
    real: Vec<f64>,
    int_vr: Vec<u32>,
    int: Vec<i32>,
    bool_vr: Vec<u32>,
    boolean: Vec<c_int>,
    string_vr: Vec<u32>,
    string: Vec<String>,
}

impl Recorded {
    /// Add variable `vr` of `instance` to the values fetched at each
    /// communication point; returns where its value will be found.
    fn add(&mut self, instance: usize, kind: VariableKind, vr: u32) -> Column {
        match kind {
            VariableKind::Real => {
                self.real_vr.push(vr);
                self.real.push(0.0);
                Column::Real(instance, self.real.len() - 1)
            }
            VariableKind::Integer | VariableKind::Enumeration => {
                self.int_vr.push(vr);
                self.int.push(0);
                Column::Int(instance, self.int.len() - 1)
            }
            VariableKind::Boolean => {
                self.bool_vr.push(vr);
                self.boolean.push(0);
                Column::Bool(instance, self.boolean.len() - 1)
            }
            VariableKind::String => {
                self.string_vr.push(vr);
                self.string.push(String::new());
                Column::Str(instance, self.string.len() - 1)
            }
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum Column {
    Real(usize, usize),
    Int(usize, usize),
    Bool(usize, usize),
    Str(usize, usize),
}

#[derive(Debug, Default, Clone, Copy)]
struct Stats {
    calls: u64,
    time: Duration,
}

/// A checked system, ready to run (nothing instantiated yet).
pub struct Simulation {
    pub wiring: Wiring,
    pub name: String,
    pub algorithm: Algorithm,
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    pub steps: u64,
    pub output_every: u64,
    pub tolerance: Option<f64>,
    pub order: Vec<usize>,
    pub warnings: Vec<String>,
    columns: Vec<String>,
    column_plan: Vec<Column>,
    options: RunOptions,
    exchange: Vec<Exchange>,
    pools: Pools,
    recorded: Vec<Recorded>,
    stats: Vec<Stats>,
    instances: Vec<Instance>,
    /// What [`Self::trace`] asked for: per instance, and the column plan.
    traced: Vec<Recorded>,
    trace_plan: Vec<Column>,
    trace: Trace,
}

fn close_to_integer(x: f64) -> Option<u64> {
    let r = x.round();
    ((x - r).abs() <= 1e-9 * r.max(1.0) && r >= 0.0).then_some(r as u64)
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
        check_algebraic_loops(&wiring)?;
        let (order, mut warnings) = gauss_seidel_order(&wiring);
        warnings.splice(0..0, wiring.warnings.iter().cloned());

        // The experiment: command line, then the system, then the FMUs.
        let e = &system.experiment;
        let fmu_default = |f: fn(&fmi2::model_description::DefaultExperiment) -> Option<f64>| {
            wiring
                .nodes
                .iter()
                .filter_map(|n| n.fmu.description.default_experiment.as_ref().and_then(f))
                .reduce(f64::min)
        };
        let start = options.start_time.or(e.start_time).unwrap_or(0.0);
        let stop = options
            .stop_time
            .or(e.stop_time)
            .or_else(|| fmu_default(|d| d.stop_time))
            .unwrap_or(start + 1.0);
        let step = options
            .step_size
            .or(e.step_size)
            .or_else(|| fmu_default(|d| d.step_size))
            .unwrap_or(1e-3);
        let tolerance = options.tolerance.or_else(|| fmu_default(|d| d.tolerance));
        let algorithm = match options.algorithm {
            Some(a) => a,
            None => match &e.algorithm {
                Some(a) => Algorithm::parse(a).ok_or_else(|| {
                    Error::system(format!(
                        "system {}: unknown algorithm '{a}' (gauss-seidel or jacobi)",
                        system.name
                    ))
                })?,
                None => Algorithm::GaussSeidel,
            },
        };
        if !(step > 0.0 && step.is_finite()) {
            return Err(Error::system(format!("step size {step}: must be > 0")));
        }
        // Written so that a NaN stop time is refused too.
        if stop
            .partial_cmp(&start)
            .is_none_or(|o| o == std::cmp::Ordering::Less)
        {
            return Err(Error::system(format!(
                "stop time {stop} is before the start time {start}"
            )));
        }
        let steps = close_to_integer((stop - start) / step).ok_or_else(|| {
            Error::system(format!(
                "stop time {stop} is not start time {start} + a whole number of steps of {step}: \
                 the master uses a fixed communication step"
            ))
        })?;
        let interval = options
            .output_interval
            .or(e.output_interval)
            .unwrap_or(step);
        let output_every = close_to_integer(interval / step)
            .filter(|&k| k >= 1)
            .ok_or_else(|| {
                Error::system(format!(
                    "output interval {interval} is not a whole multiple of the step {step}"
                ))
            })?;
        for n in &wiring.nodes {
            if steps % n.step_multiple as u64 != 0 {
                return Err(Error::system(format!(
                    "instance {}: step multiple {} does not divide the {steps} steps of the run",
                    n.name, n.step_multiple
                )));
            }
        }

        // Exchange buffers.
        let mut exchange: Vec<Exchange> = wiring
            .nodes
            .iter()
            .map(|n| Exchange {
                multiple: n.step_multiple as u64,
                ..Default::default()
            })
            .collect();
        let mut pools = Pools::default();
        // slot of each connected output in its pool
        let mut slot_of: std::collections::HashMap<VarRef, usize> =
            std::collections::HashMap::new();
        for (i, x) in exchange.iter_mut().enumerate() {
            x.out_real_at = pools.real.len();
            x.out_int_at = pools.int.len();
            x.out_bool_at = pools.boolean.len();
            for l in wiring.links.iter().filter(|l| l.from.instance == i) {
                if slot_of.contains_key(&l.from) {
                    continue;
                }
                let vr = wiring.var(l.from).value_reference;
                let slot = match l.kind {
                    VariableKind::Real => {
                        x.out_real_vr.push(vr);
                        pools.real.push(0.0);
                        pools.real.len() - 1
                    }
                    VariableKind::Integer | VariableKind::Enumeration => {
                        x.out_int_vr.push(vr);
                        pools.int.push(0);
                        pools.int.len() - 1
                    }
                    VariableKind::Boolean => {
                        x.out_bool_vr.push(vr);
                        pools.boolean.push(0);
                        pools.boolean.len() - 1
                    }
                    VariableKind::String => unreachable!("refused in wiring"),
                };
                slot_of.insert(l.from, slot);
            }
        }
        for l in &wiring.links {
            let x = &mut exchange[l.to.instance];
            let vr = wiring.var(l.to).value_reference;
            let src = slot_of[&l.from];
            match l.kind {
                VariableKind::Real => {
                    x.in_real_vr.push(vr);
                    x.in_real_src.push(src);
                    x.in_real.push(0.0);
                }
                VariableKind::Integer | VariableKind::Enumeration => {
                    x.in_int_vr.push(vr);
                    x.in_int_src.push(src);
                    x.in_int.push(0);
                }
                VariableKind::Boolean => {
                    x.in_bool_vr.push(vr);
                    x.in_bool_src.push(src);
                    x.in_bool.push(0);
                }
                VariableKind::String => unreachable!(),
            }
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
        let mut recorded: Vec<Recorded> =
            wiring.nodes.iter().map(|_| Recorded::default()).collect();
        let mut column_plan = Vec::new();
        let mut columns = Vec::new();
        for r in &record {
            let v = wiring.var(*r);
            let rec = &mut recorded[r.instance];
            columns.push(wiring.name(*r));
            column_plan.push(rec.add(r.instance, kind_of(v), v.value_reference));
        }
        let stats = vec![Stats::default(); wiring.nodes.len()];
        Ok(Self {
            name: system.name.clone(),
            wiring,
            algorithm,
            start,
            stop,
            step,
            steps,
            output_every,
            tolerance,
            order,
            warnings,
            columns,
            column_plan,
            options,
            exchange,
            pools,
            recorded,
            stats,
            instances: Vec::new(),
            traced: Vec::new(),
            trace_plan: Vec::new(),
            trace: Trace::default(),
        })
    }

    /// Keep these variables (`instance.variable`, any causality but
    /// String) in memory at every communication point; they come back in
    /// [`Outcome::trace`]. Independent of the recorded CSV columns.
    pub fn trace(&mut self, names: &[String]) -> Result<(), Error> {
        if self.traced.is_empty() {
            self.traced = self
                .wiring
                .nodes
                .iter()
                .map(|_| Recorded::default())
                .collect();
        }
        for n in names {
            if self.trace.columns.contains(n) {
                continue;
            }
            let r = self.wiring.lookup(n, "traced variable")?;
            let v = self.wiring.var(r);
            let rec = &mut self.traced[r.instance];
            if kind_of(v) == VariableKind::String {
                return Err(Error::system(format!(
                    "traced variable {n}: String variables cannot be traced"
                )));
            }
            self.trace_plan
                .push(rec.add(r.instance, kind_of(v), v.value_reference));
            self.trace.columns.push(n.clone());
            self.trace.values.push(Vec::new());
        }
        Ok(())
    }

    /// Append the traced values at communication point `completed` (an
    /// instance of step multiple m is read where its steps end, held in
    /// between, like the CSV).
    fn capture_trace(&mut self, completed: u64, time: f64) -> Result<(), Error> {
        if self.trace_plan.is_empty() {
            return Ok(());
        }
        for (i, r) in self.traced.iter_mut().enumerate() {
            if !completed.is_multiple_of(self.exchange[i].multiple) {
                continue;
            }
            let inst = &mut self.instances[i];
            inst.get_real(&r.real_vr, &mut r.real)?;
            inst.get_integer(&r.int_vr, &mut r.int)?;
            inst.get_boolean(&r.bool_vr, &mut r.boolean)?;
        }
        self.trace.time.push(time);
        for (k, c) in self.trace_plan.iter().enumerate() {
            let x = match *c {
                Column::Real(i, j) => self.traced[i].real[j],
                Column::Int(i, j) => self.traced[i].int[j] as f64,
                Column::Bool(i, j) => self.traced[i].boolean[j] as f64,
                Column::Str(..) => unreachable!("refused in trace()"),
            };
            self.trace.values[k].push(x);
        }
        Ok(())
    }

    /// The recorded columns, `time` left out.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Run to the stop time (or the first error), write the results, end
    /// every instance. Never panics on an FMU failure: it is in
    /// [`Outcome::error`].
    pub fn run(mut self) -> Outcome {
        let wall = Instant::now();
        for w in &self.warnings {
            eprintln!("warning: {w}");
        }
        let mut csv = None;
        let mut reached = self.start;
        let mut completed = 0;
        let result = (|| -> Result<(), Error> {
            if let Some(dir) = &self.options.output_dir {
                std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
                csv = Some(CsvWriter::create(&dir.join("results.csv"), &self.columns)?);
            }
            self.instantiate()?;
            self.initialize()?;
            self.capture_trace(0, self.start)?;
            if let Some(c) = csv.as_mut() {
                self.read_recorded(0)?;
                self.write_row(c, self.start)?;
            }
            // Slow instances' recorded values must be read at their own
            // step ends, whether or not a row is written then.
            let multi_rate = self.exchange.iter().any(|x| x.multiple > 1);
            let mut progress = Progress::new(self.options.progress, self.steps);
            for n in 0..self.steps {
                self.step(n)?;
                completed = n + 1;
                reached = self.start + completed as f64 * self.step;
                self.capture_trace(completed, reached)?;
                if let Some(c) = csv.as_mut() {
                    let row = completed % self.output_every == 0 || completed == self.steps;
                    if row || multi_rate {
                        self.read_recorded_at(completed, row)?;
                    }
                    if row {
                        self.write_row(c, reached)?;
                    }
                }
                progress.tick(completed);
            }
            progress.finish();
            Ok(())
        })();
        let mut error = result.err();
        if let Some(c) = csv.as_mut() {
            if let Err(e) = c.flush() {
                error.get_or_insert(e);
            }
        }
        let mut instances_summary = Vec::new();
        let mut logs = Vec::new();
        // End every instance: terminate those that may be terminated, free
        // all (Instance's Drop), in reverse order of creation.
        let instances = std::mem::take(&mut self.instances);
        for mut inst in instances.into_iter().rev() {
            let mut cleanup = inst.cleanup_plan().to_string();
            if inst.phase() == Phase::StepMode {
                if let Err(e) = inst.terminate() {
                    cleanup = format!("fmi2Terminate failed, then {}", inst.cleanup_plan());
                    error.get_or_insert(e);
                }
            }
            logs.push((inst.name().to_string(), inst.log().lines()));
            let i = self
                .wiring
                .instance(inst.name())
                .expect("instance of this wiring");
            instances_summary.push((i, cleanup, inst.log().lines().len()));
            drop(inst);
        }
        logs.reverse();
        let wall_time = wall.elapsed().as_secs_f64();
        let summary = Summary {
            system: self.name.clone(),
            status: if error.is_none() { "ok" } else { "error" }.into(),
            error: error.as_ref().map(|e| e.to_string()),
            algorithm: self.algorithm.name().into(),
            start_time: self.start,
            stop_time: self.stop,
            step_size: self.step,
            time_reached: reached,
            steps: completed,
            wall_time_s: wall_time,
            real_time_factor: if wall_time > 0.0 {
                (reached - self.start) / wall_time
            } else {
                0.0
            },
            results_csv: self
                .options
                .output_dir
                .as_ref()
                .map(|d| d.join("results.csv")),
            rows: csv.as_ref().map_or(0, |c| c.rows),
            warnings: self.warnings.clone(),
            instances: self
                .wiring
                .nodes
                .iter()
                .enumerate()
                .map(|(i, n)| {
                    let (cleanup, log_lines) = instances_summary
                        .iter()
                        .find(|(k, _, _)| *k == i)
                        .map(|(_, c, l)| (c.clone(), *l))
                        .unwrap_or(("never instantiated".into(), 0));
                    InstanceSummary {
                        name: n.name.clone(),
                        fmu: n.fmu.path.clone(),
                        step_multiple: n.step_multiple,
                        do_step_calls: self.stats[i].calls,
                        do_step_time_s: self.stats[i].time.as_secs_f64(),
                        cleanup,
                        log_lines,
                    }
                })
                .collect(),
            extra: Default::default(),
        };
        if let Some(dir) = &self.options.output_dir {
            if let Err(e) = summary.write(&dir.join("summary.json")) {
                error.get_or_insert(e);
            }
        }
        Outcome {
            summary,
            error,
            logs,
            trace: std::mem::take(&mut self.trace),
        }
    }

    /// Instantiate and initialize without running (for tools and the
    /// benchmark, which then call [`Self::advance`]).
    pub fn prepare(&mut self) -> Result<(), Error> {
        self.instantiate()?;
        self.initialize()
    }

    /// Communication steps `first .. first + count` (no recording).
    pub fn advance(&mut self, first: u64, count: u64) -> Result<(), Error> {
        for n in first..first + count {
            self.step(n)?;
        }
        Ok(())
    }

    /// The instances, once prepared (in declaration order).
    pub fn instances_mut(&mut self) -> &mut [Instance] {
        &mut self.instances
    }

    fn instantiate(&mut self) -> Result<(), Error> {
        for n in &self.wiring.nodes {
            let inst = Instance::new(n.fmu.clone(), &n.name, &self.options.instance)?;
            self.instances.push(inst);
        }
        Ok(())
    }

    fn initialize(&mut self) -> Result<(), Error> {
        for inst in &mut self.instances {
            inst.setup_experiment(self.tolerance, self.start, Some(self.stop))?;
        }
        // Parameters and start values, before initialization mode (FMI
        // 2.0: variables with initial exact/approx are set in Instantiated).
        for s in &self.wiring.settings {
            let vr = [self.wiring.var(s.var).value_reference];
            let inst = &mut self.instances[s.var.instance];
            let result = match &s.value {
                Typed::Real(x) => inst.set_real(&vr, &[*x]),
                Typed::Integer(i) => inst.set_integer(&vr, &[*i]),
                Typed::Boolean(b) => inst.set_boolean(&vr, &[*b as c_int]),
                Typed::String(t) => inst.set_string(&vr, std::slice::from_ref(t)),
            };
            result.map_err(|e| {
                e.with_detail(format!(
                    "setting {} = {} before initialization",
                    self.wiring.name(s.var),
                    s.value
                ))
            })?;
        }
        for inst in &mut self.instances {
            inst.enter_initialization_mode()?;
        }
        // Outputs as the FMUs compute them from their start values, then
        // propagate through the connections in dependency order until no
        // value changes (a system without cycles settles in one pass).
        for &i in &self.order.clone() {
            self.read_outputs(i)?;
        }
        let passes = self.instances.len() + 2;
        let mut settled = false;
        for _ in 0..passes {
            let before = self.pools.clone();
            for &i in &self.order.clone() {
                self.write_inputs(i)?;
                self.read_outputs(i)?;
            }
            if self.pools.same_bits(&before) {
                settled = true;
                break;
            }
        }
        if !settled {
            return Err(Error::system(format!(
                "initialization: the connected outputs still change after {passes} passes through the connections"
            )));
        }
        for inst in &mut self.instances {
            inst.exit_initialization_mode(self.start)?;
        }
        for &i in &self.order.clone() {
            self.read_outputs(i)?;
        }
        Ok(())
    }

    /// Set the connected inputs of instance `i` from the pools.
    #[inline]
    fn write_inputs(&mut self, i: usize) -> Result<(), Error> {
        let x = &mut self.exchange[i];
        let p = &self.pools;
        for (v, &s) in x.in_real.iter_mut().zip(&x.in_real_src) {
            *v = p.real[s];
        }
        for (v, &s) in x.in_int.iter_mut().zip(&x.in_int_src) {
            *v = p.int[s];
        }
        for (v, &s) in x.in_bool.iter_mut().zip(&x.in_bool_src) {
            *v = p.boolean[s];
        }
        let inst = &mut self.instances[i];
        inst.set_real(&x.in_real_vr, &x.in_real)?;
        inst.set_integer(&x.in_int_vr, &x.in_int)?;
        inst.set_boolean(&x.in_bool_vr, &x.in_bool)
    }

    /// Read the connected outputs of instance `i` into the pools.
    #[inline]
    fn read_outputs(&mut self, i: usize) -> Result<(), Error> {
        let x = &self.exchange[i];
        let inst = &mut self.instances[i];
        let p = &mut self.pools;
        inst.get_real(
            &x.out_real_vr,
            &mut p.real[x.out_real_at..x.out_real_at + x.out_real_vr.len()],
        )?;
        inst.get_integer(
            &x.out_int_vr,
            &mut p.int[x.out_int_at..x.out_int_at + x.out_int_vr.len()],
        )?;
        inst.get_boolean(
            &x.out_bool_vr,
            &mut p.boolean[x.out_bool_at..x.out_bool_at + x.out_bool_vr.len()],
        )
    }

    #[inline]
    fn do_step(&mut self, i: usize, t: f64) -> Result<(), Error> {
        let h = self.exchange[i].multiple as f64 * self.step;
        let clock = Instant::now();
        let r = self.instances[i].do_step(t, h);
        let s = &mut self.stats[i];
        s.time += clock.elapsed();
        s.calls += 1;
        r
    }

    /// Communication step `n`: from `t0 + n·h` to `t0 + (n+1)·h`.
    ///
    /// Multi-rate: an instance with step multiple `m` steps when
    /// `n % m == 0`, by `m·h`, and its outputs become visible (to the
    /// connections and the results) only at the communication point where
    /// that step ends, when `(n + 1) % m == 0`; in between, the others see
    /// its outputs held from its previous step end. With `m = 1` both
    /// happen in the same step.
    fn step(&mut self, n: u64) -> Result<(), Error> {
        let t = self.start + n as f64 * self.step;
        let starts = |x: &Exchange| n.is_multiple_of(x.multiple);
        let ends = |x: &Exchange| (n + 1).is_multiple_of(x.multiple);
        match self.algorithm {
            Algorithm::GaussSeidel => {
                for k in 0..self.order.len() {
                    let i = self.order[k];
                    if starts(&self.exchange[i]) {
                        self.write_inputs(i)?;
                        self.do_step(i, t)?;
                    }
                    if ends(&self.exchange[i]) {
                        self.read_outputs(i)?;
                    }
                }
            }
            Algorithm::Jacobi => {
                for i in 0..self.instances.len() {
                    if starts(&self.exchange[i]) {
                        self.write_inputs(i)?;
                    }
                }
                for i in 0..self.instances.len() {
                    if starts(&self.exchange[i]) {
                        self.do_step(i, t)?;
                    }
                }
                for i in 0..self.instances.len() {
                    if ends(&self.exchange[i]) {
                        self.read_outputs(i)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn read_recorded(&mut self, completed: u64) -> Result<(), Error> {
        self.read_recorded_at(completed, true)
    }

    /// Refresh the recorded values of the instances whose step ends at
    /// communication point `completed` (all of them at the start); with
    /// `row` false, only those of slow instances (m > 1), which must be
    /// caught at their step end.
    fn read_recorded_at(&mut self, completed: u64, row: bool) -> Result<(), Error> {
        for (i, r) in self.recorded.iter_mut().enumerate() {
            let m = self.exchange[i].multiple;
            if !completed.is_multiple_of(m) || (!row && m == 1) {
                continue;
            }
            let inst = &mut self.instances[i];
            inst.get_real(&r.real_vr, &mut r.real)?;
            inst.get_integer(&r.int_vr, &mut r.int)?;
            inst.get_boolean(&r.bool_vr, &mut r.boolean)?;
            if !r.string_vr.is_empty() {
                r.string = inst.get_string(&r.string_vr)?;
            }
        }
        Ok(())
    }

    /// One row from the recorded values (see [`Self::read_recorded`]).
    fn write_row(&mut self, csv: &mut CsvWriter, time: f64) -> Result<(), Error> {
        csv.start_row(time);
        for c in &self.column_plan {
            match *c {
                Column::Real(i, k) => csv.real(self.recorded[i].real[k]),
                Column::Int(i, k) => csv.integer(self.recorded[i].int[k]),
                Column::Bool(i, k) => csv.integer(self.recorded[i].boolean[k]),
                Column::Str(i, k) => csv.text(&self.recorded[i].string[k]),
            }
        }
        csv.end_row()
    }
}

/// A progress bar that appears only on a terminal, after a second.
struct Progress {
    enabled: bool,
    started: Instant,
    total: u64,
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    fn new(wanted: bool, total: u64) -> Self {
        Self {
            enabled: wanted && std::io::stderr().is_terminal(),
            started: Instant::now(),
            total,
            bar: None,
        }
    }

    #[inline]
    fn tick(&mut self, done: u64) {
        if !self.enabled || !done.is_multiple_of(1024) {
            return;
        }
        match &self.bar {
            Some(bar) => bar.set_position(done),
            None if self.started.elapsed() > Duration::from_secs(1) => {
                let bar = indicatif::ProgressBar::new(self.total);
                bar.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{elapsed_precise} [{bar:40}] {pos}/{len} steps, eta {eta}",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                bar.set_position(done);
                self.bar = Some(bar);
            }
            None => {}
        }
    }

    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}
