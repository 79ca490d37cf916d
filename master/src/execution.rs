//! The execution: owns the simulators and the time, initializes them in
//! order, runs the coupling algorithm from step to step, tells the
//! observers, and ends every simulator cleanly whatever happens (any
//! error ends the run; the results so far are kept).
//!
//! Time is always `t0 + n·h` (never accumulated by addition), so the
//! communication points are the same in every run and in the FMPy master
//! of `tests/fmpy_master.py`.

use std::os::raw::c_int;
use std::time::{Duration, Instant};

use crate::algorithm::{Algorithm, Coupling, LoopSolver, StepStats, Topology};
use crate::clock::Calibration;
use crate::exchange::Exchange;
use crate::graph::{Graph, Node};
use crate::import::{LogLine, Phase};
use crate::input::Inputs;
use crate::observer::{Observer, Point, RunStart, SimulatorValues};
use crate::simulator::Simulator;
use crate::wiring::Typed;
use crate::Error;

/// How one instance ended.
#[derive(Debug, Clone)]
pub struct InstanceEnd {
    pub name: String,
    pub step_multiple: u32,
    pub do_step_calls: u64,
    pub do_step_time: Duration,
    /// "terminated and freed", "never instantiated", ...
    pub cleanup: String,
    pub log: Vec<LogLine>,
}

/// An instance asked to end the simulation (fmi2Discard with
/// fmi2Terminated = true): a normal end before the stop time.
#[derive(Debug, Clone, PartialEq)]
pub struct Termination {
    pub instance: String,
    /// Its fmi2LastSuccessfulTime: the time of the run's last row.
    pub time: f64,
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "terminated by instance {} at t = {}",
            self.instance,
            fmi2::model_description::format_real(self.time)
        )
    }
}

/// How a run ended. `error` is `None` when the stop time was reached or
/// an instance ended the run ([`End::terminated`]).
#[derive(Debug)]
pub struct End {
    pub error: Option<Error>,
    /// Set when an instance asked to end the run before the stop time.
    pub terminated: Option<Termination>,
    pub algorithm: String,
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    /// The last communication point every instance reached.
    pub time_reached: f64,
    /// Communication steps completed.
    pub steps: u64,
    pub wall_time: Duration,
    /// In declaration order.
    pub instances: Vec<InstanceEnd>,
}

pub struct Execution<S: Simulator> {
    graph: Graph,
    topology: Topology,
    start: f64,
    stop: f64,
    step: f64,
    steps: u64,
    exchange: Exchange,
    simulators: Vec<S>,
    stats: Vec<StepStats>,
    algorithm: Box<dyn Algorithm<S>>,
    /// Values from a table (`--input`), set before each step.
    inputs: Option<Inputs>,
    /// The rate of the ticks in `stats`, measured from `new` to the end.
    clock: Calibration,
}

/// `x` as a whole number, if it is one to 1e-9 relative.
pub fn close_to_integer(x: f64) -> Option<u64> {
    let r = x.round();
    ((x - r).abs() <= 1e-9 * r.max(1.0) && r >= 0.0).then_some(r as u64)
}

impl<S: Simulator> Execution<S> {
    /// A run of `graph` from `start` to `stop` in steps of `step`; the
    /// errors of an impossible experiment come from here.
    pub fn new(
        graph: Graph,
        start: f64,
        stop: f64,
        step: f64,
        algorithm: Box<dyn Algorithm<S>>,
    ) -> Result<Self, Error> {
        graph.check()?;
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
        for n in &graph.nodes {
            if steps % n.step_multiple as u64 != 0 {
                return Err(Error::system(format!(
                    "instance {}: step multiple {} does not divide the {steps} steps of the run",
                    n.name, n.step_multiple
                )));
            }
        }
        Ok(Self {
            topology: Topology::new(&graph),
            exchange: Exchange::new(&graph),
            stats: vec![StepStats::default(); graph.nodes.len()],
            simulators: Vec::with_capacity(graph.nodes.len()),
            graph,
            start,
            stop,
            step,
            steps,
            algorithm,
            inputs: None,
            clock: Calibration::start(),
        })
    }

    /// Drive unconnected inputs from a table: its values at the start
    /// time before initialization, then at `t` before each step from `t`.
    pub fn set_inputs(&mut self, inputs: Inputs) {
        self.inputs = Some(inputs);
    }

    pub fn set_algorithm(&mut self, algorithm: Box<dyn Algorithm<S>>) {
        self.algorithm = algorithm;
    }

    /// How algebraic loops are iterated (at initialization and at every
    /// communication point).
    pub fn set_loop_solver(&mut self, solver: LoopSolver) {
        self.topology.loop_solver = solver;
    }

    pub fn algorithm_name(&self) -> &str {
        self.algorithm.name()
    }

    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// Communication steps to the stop time.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The simulators created so far (in declaration order).
    pub fn simulators_mut(&mut self) -> &mut [S] {
        &mut self.simulators
    }

    fn coupling(&mut self) -> Coupling<'_, S> {
        Coupling {
            graph: &self.graph,
            topology: &self.topology,
            exchange: &mut self.exchange,
            simulators: &mut self.simulators,
            stats: &mut self.stats,
        }
    }

    /// Create every simulator (`make(i, node)`), initialize them all,
    /// let the algorithm check them: ready for [`Self::step`].
    pub fn prepare(
        &mut self,
        mut make: impl FnMut(usize, &Node) -> Result<S, Error>,
    ) -> Result<(), Error> {
        for (i, node) in self
            .graph
            .nodes
            .iter()
            .enumerate()
            .skip(self.simulators.len())
        {
            let s = make(i, node)?;
            self.simulators.push(s);
        }
        self.initialize()?;
        let mut algorithm =
            std::mem::replace(&mut self.algorithm, Box::new(crate::algorithm::GaussSeidel));
        let r = algorithm.setup(&mut self.coupling());
        self.algorithm = algorithm;
        r
    }

    fn initialize(&mut self) -> Result<(), Error> {
        for (sim, node) in self.simulators.iter_mut().zip(&self.graph.nodes) {
            sim.setup_experiment(node.tolerance, self.start, Some(self.stop))?;
        }
        // Parameters and start values, before initialization mode (FMI
        // 2.0: variables with initial exact/approx are set in Instantiated).
        for s in &self.graph.starts {
            let vr = [s.port.vr];
            let sim = &mut self.simulators[s.port.instance];
            let result = match &s.value {
                Typed::Real(x) => sim.set_real(&vr, &[*x]),
                Typed::Integer(i) => sim.set_integer(&vr, &[*i]),
                Typed::Boolean(b) => sim.set_boolean(&vr, &[*b as c_int]),
                Typed::String(t) => sim.set_string(&vr, std::slice::from_ref(t)),
            };
            result.map_err(|e| {
                e.with_detail(format!(
                    "setting {} = {} before initialization",
                    s.label, s.value
                ))
            })?;
        }
        if let Some(inputs) = &self.inputs {
            inputs.apply(self.start, &mut self.simulators, |_| true)?;
        }
        for sim in &mut self.simulators {
            sim.enter_initialization_mode()?;
        }
        // Outputs as the simulators compute them from their start values,
        // then propagated through the connections in order until no value
        // changes (a system without cycles settles in one pass).
        // An algebraic loop settles only to the loop solver's tolerance,
        // and may need its passes.
        let solver = self.topology.loop_solver;
        let in_loop = self.topology.algebraic_loop.is_some();
        let order = self.graph.order.clone();
        let mut c = self.coupling();
        for &i in &order {
            c.read_outputs(i)?;
        }
        let passes = c.len() + 2 + if in_loop { solver.max_passes } else { 0 };
        let mut settled = false;
        for _ in 0..passes {
            let before = c.pools().clone();
            for &i in &order {
                c.write_inputs(i)?;
                c.read_outputs(i)?;
            }
            let change = before
                .real
                .iter()
                .zip(&c.pools().real)
                .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
                .fold(0.0, f64::max);
            if c.pools().same_bits(&before) || (in_loop && change <= solver.tolerance) {
                settled = true;
                break;
            }
        }
        if !settled {
            let what = match &self.topology.algebraic_loop {
                Some(cycle) => format!(" (algebraic loop {})", self.graph.describe(cycle)),
                None => String::new(),
            };
            return Err(Error::system(format!(
                "initialization: the connected outputs still change after {passes} passes through the connections{what}"
            )));
        }
        for sim in &mut self.simulators {
            sim.exit_initialization_mode(self.start)?;
        }
        let mut c = self.coupling();
        for &i in &order {
            c.read_outputs(i)?;
        }
        Ok(())
    }

    /// Communication step `n`: from `t0 + n·h` to `t0 + (n+1)·h`.
    #[inline]
    pub fn step(&mut self, n: u64) -> Result<(), Error> {
        let t = self.start + n as f64 * self.step;
        let h = self.step;
        if let Some(inputs) = &self.inputs {
            // Only an instance that starts a step now: one in the middle
            // of a longer step (step multiple > 1) is not at t.
            let multiples = &self.topology.multiples;
            inputs.apply(t, &mut self.simulators, |i| n.is_multiple_of(multiples[i]))?;
        }
        let mut c = Coupling {
            graph: &self.graph,
            topology: &self.topology,
            exchange: &mut self.exchange,
            simulators: &mut self.simulators,
            stats: &mut self.stats,
        };
        self.algorithm.step(&mut c, n, t, h)
    }

    /// Communication steps `first .. first + count`, observed by no one.
    pub fn advance(&mut self, first: u64, count: u64) -> Result<(), Error> {
        for n in first..first + count {
            self.step(n)?;
        }
        Ok(())
    }

    /// Run to the stop time or the first error (of a simulator, the
    /// algorithm or an observer), then end every simulator. Never panics
    /// on a simulator's failure: it is in [`End::error`].
    pub fn run(
        mut self,
        make: impl FnMut(usize, &Node) -> Result<S, Error>,
        observers: &mut [&mut dyn Observer],
    ) -> End {
        let wall = Instant::now();
        let mut reached = self.start;
        let mut completed = 0;
        let mut terminated = None;
        let result = (|| -> Result<(), Error> {
            let names: Vec<&str> = self.graph.nodes.iter().map(|n| n.name.as_str()).collect();
            let info = RunStart {
                start: self.start,
                stop: self.stop,
                step: self.step,
                steps: self.steps,
                names,
                multiples: &self.topology.multiples,
                algorithm: self.algorithm.name(),
            };
            for o in observers.iter_mut() {
                o.started(&info)?;
            }
            self.prepare(make)?;
            let point = Point {
                completed: 0,
                time: self.start,
            };
            for o in observers.iter_mut() {
                o.communication_point(point, &mut SimulatorValues(&mut self.simulators))?;
            }
            for n in 0..self.steps {
                if let Err(e) = self.step(n) {
                    let Error::Terminated { instance, time } = e else {
                        return Err(e);
                    };
                    // The last row: the values as the instances hold them
                    // when one asked to end (that one at its last
                    // successful time), as fmusim records them. It is the
                    // run's final point, so observers read every instance.
                    if time > reached {
                        reached = time;
                        let point = Point {
                            completed: self.steps,
                            time,
                        };
                        for o in observers.iter_mut() {
                            o.communication_point(
                                point,
                                &mut SimulatorValues(&mut self.simulators),
                            )?;
                        }
                    }
                    terminated = Some(Termination { instance, time });
                    return Ok(());
                }
                completed = n + 1;
                reached = self.start + completed as f64 * self.step;
                let point = Point {
                    completed,
                    time: reached,
                };
                for o in observers.iter_mut() {
                    o.communication_point(point, &mut SimulatorValues(&mut self.simulators))?;
                }
            }
            Ok(())
        })();
        let mut end = self.end(result.err(), reached, completed);
        end.terminated = terminated;
        end.wall_time = wall.elapsed();
        for o in observers.iter_mut() {
            if let Err(e) = o.finished(&end) {
                end.error.get_or_insert(e);
            }
        }
        end
    }

    /// The end of a run that cannot start (its results file cannot be
    /// created, say): nothing was instantiated.
    pub fn abandon(mut self, error: Error) -> End {
        let start = self.start;
        self.end(Some(error), start, 0)
    }

    /// End every simulator: terminate those in step mode, free all (their
    /// `Drop`), in reverse order of creation.
    fn end(&mut self, mut error: Option<Error>, reached: f64, completed: u64) -> End {
        let mut instances: Vec<InstanceEnd> = self
            .graph
            .nodes
            .iter()
            .zip(&self.stats)
            .map(|(n, s)| InstanceEnd {
                name: n.name.clone(),
                step_multiple: n.step_multiple,
                do_step_calls: s.calls,
                do_step_time: self.clock.duration(s.ticks),
                cleanup: "never instantiated".into(),
                log: Vec::new(),
            })
            .collect();
        let simulators = std::mem::take(&mut self.simulators);
        for (i, mut sim) in simulators.into_iter().enumerate().rev() {
            let mut cleanup = sim.cleanup_plan().to_string();
            if sim.phase() == Phase::StepMode {
                if let Err(e) = sim.terminate() {
                    cleanup = format!("fmi2Terminate failed, then {}", sim.cleanup_plan());
                    error.get_or_insert(e);
                }
            }
            instances[i].cleanup = cleanup;
            instances[i].log = sim.log_lines();
            drop(sim);
        }
        End {
            error,
            terminated: None,
            algorithm: self.algorithm.name().to_string(),
            start: self.start,
            stop: self.stop,
            step: self.step,
            time_reached: reached,
            steps: completed,
            wall_time: Duration::ZERO,
            instances,
        }
    }
}
