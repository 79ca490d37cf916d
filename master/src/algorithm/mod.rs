//! Coupling algorithms: how the simulators of a system advance together
//! from one communication point to the next, and when values travel
//! along the connections.
//!
//! An algorithm is one type implementing [`Algorithm`]; it sees the
//! system through a [`Coupling`]: move values along the connections
//! ([`Coupling::write_inputs`], [`Coupling::read_outputs`]), step a
//! simulator ([`Coupling::do_step`], timed and counted), read or change
//! the connected values between steps ([`Coupling::pools_mut`]), and
//! reach each simulator for anything else its trait offers (save and
//! restore state to repeat a step). The execution owns the simulators,
//! the time and the error handling; an algorithm owns only its step.
//!
//! Built in: see [`Builtin`].

pub mod adaptive;
pub mod early_end;
pub mod gauss_seidel;
pub mod gauss_seidel_interpolating;
pub mod interpolation;
pub mod jacobi;
pub mod jacobi_extrapolating;
pub mod jacobi_feedthrough;
pub mod jacobi_interpolating;
pub mod sample_grid;

use crate::clock::Tick;
use crate::exchange::{Exchange, Pools};
use crate::graph::{Graph, Port, ValueKind};
use crate::simulator::Simulator;
use crate::Error;

pub use adaptive::{Adaptive, AdaptiveSettings};
pub use gauss_seidel::GaussSeidel;
pub use gauss_seidel_interpolating::GaussSeidelInterpolating;
pub use jacobi::Jacobi;
pub use jacobi_extrapolating::JacobiExtrapolating;
pub use jacobi_feedthrough::JacobiFeedthrough;
pub use jacobi_interpolating::JacobiInterpolating;
pub use sample_grid::SampleGrid;

/// A coupling algorithm for simulators of type `S` (write it generic in
/// `S` to run on FMU instances and in-process simulators alike).
pub trait Algorithm<S: Simulator> {
    /// As in summary.json (`gauss-seidel`).
    fn name(&self) -> &str;

    /// Once, after initialization and before the first step: check that
    /// the simulators can do what the algorithm needs.
    fn setup(&mut self, _system: &mut Coupling<'_, S>) -> Result<(), Error> {
        Ok(())
    }

    /// Communication step `n`, from `t` to `t + h` (`h` the base step; an
    /// instance of step multiple m steps by m·h where [`Coupling::starts`]
    /// says so). When it returns, every output the results may read at
    /// `t + h` must be up to date in the simulators.
    fn step(&mut self, system: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error>;
}

/// doStep calls of one instance and the wall time inside them, in ticks
/// of the master's clock (`clock.rs`, turned into time when the run ends).
#[derive(Debug, Default, Clone, Copy)]
pub struct StepStats {
    pub calls: u64,
    pub ticks: u64,
}

/// How an algebraic loop is solved at a communication point: passes of
/// fixed-point iteration through the instances with direct feedthrough
/// until no connected Real changes by more than `tolerance` (relative to
/// max(1, |value|)) from one pass to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSolver {
    pub tolerance: f64,
    pub max_passes: usize,
}

impl Default for LoopSolver {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_passes: 200,
        }
    }
}

/// What an execution knows of its graph once, for every step.
#[derive(Debug, Clone, Default)]
pub struct Topology {
    pub(crate) multiples: Vec<u64>,
    /// Instance i has a connected input that feeds through.
    pub(crate) feeds_through: Vec<bool>,
    /// The connections of a direct-feedthrough cycle, if there is one.
    pub(crate) algebraic_loop: Option<Vec<usize>>,
    /// The instances a feedthrough pass visits, in its order.
    pub(crate) pass_order: Vec<usize>,
    pub(crate) loop_solver: LoopSolver,
}

impl Topology {
    pub fn new(graph: &Graph) -> Self {
        let mut feeds_through = vec![false; graph.nodes.len()];
        for c in graph.connections.iter().filter(|c| c.feeds_through) {
            feeds_through[c.to.instance] = true;
        }
        Self {
            multiples: graph.nodes.iter().map(|n| n.step_multiple as u64).collect(),
            feeds_through,
            algebraic_loop: graph.algebraic_loop(),
            pass_order: crate::order::feedthrough_pass_order(graph),
            loop_solver: LoopSolver::default(),
        }
    }
}

/// The system as an algorithm sees it during one call.
pub struct Coupling<'a, S> {
    pub(crate) graph: &'a Graph,
    pub(crate) topology: &'a Topology,
    pub(crate) exchange: &'a mut Exchange,
    pub(crate) simulators: &'a mut [S],
    pub(crate) stats: &'a mut [StepStats],
}

impl<'a, S: Simulator> Coupling<'a, S> {
    pub fn graph(&self) -> &'a Graph {
        self.graph
    }

    /// Number of instances.
    pub fn len(&self) -> usize {
        self.simulators.len()
    }

    pub fn is_empty(&self) -> bool {
        self.simulators.is_empty()
    }

    /// The Gauss-Seidel order (every instance once).
    pub fn order(&self) -> &'a [usize] {
        &self.graph.order
    }

    /// Step multiple of instance `i`.
    #[inline]
    pub fn multiple(&self, i: usize) -> u64 {
        self.topology.multiples[i]
    }

    /// Multi-rate: instance `i` (step multiple m) starts a step of m·h at
    /// communication step `n` when `n % m == 0`...
    #[inline]
    pub fn starts(&self, i: usize, n: u64) -> bool {
        n.is_multiple_of(self.topology.multiples[i])
    }

    /// ... and that step ends at the communication point after step `n`
    /// when `(n + 1) % m == 0`: only then are its outputs visible to the
    /// others (held from its previous step end in between).
    #[inline]
    pub fn ends(&self, i: usize, n: u64) -> bool {
        (n + 1).is_multiple_of(self.topology.multiples[i])
    }

    /// Set the connected inputs of instance `i` from the newest outputs.
    #[inline]
    pub fn write_inputs(&mut self, i: usize) -> Result<(), Error> {
        self.exchange.write_inputs(i, &mut self.simulators[i])
    }

    /// Read the connected outputs of instance `i`.
    #[inline]
    pub fn read_outputs(&mut self, i: usize) -> Result<(), Error> {
        self.exchange.read_outputs(i, &mut self.simulators[i])
    }

    /// Step instance `i` from `t` by `h`, counted and timed for the
    /// summary.
    #[inline]
    pub fn do_step(&mut self, i: usize, t: f64, h: f64) -> Result<(), Error> {
        let from = Tick::now();
        let r = self.simulators[i].do_step(t, h);
        let s = &mut self.stats[i];
        s.ticks += Tick::now().since(from);
        s.calls += 1;
        r
    }

    /// Where connected output `port` of `kind` is in the pools (to read
    /// or replace the value a connection carries, e.g. extrapolated).
    pub fn slot(&self, port: Port, kind: ValueKind) -> Option<usize> {
        self.exchange.slot(port, kind)
    }

    /// The newest connected outputs.
    pub fn pools(&self) -> &Pools {
        &self.exchange.pools
    }

    /// To restore or adjust connected values (e.g. after a rollback, or
    /// with extrapolated values) before [`Self::write_inputs`].
    pub fn pools_mut(&mut self) -> &mut Pools {
        &mut self.exchange.pools
    }

    /// Does instance `i` have a connected input that reaches its outputs
    /// directly?
    #[inline]
    pub fn feeds_through(&self, i: usize) -> bool {
        self.topology.feeds_through[i]
    }

    /// The connections of the system's algebraic loop, if it has one.
    pub fn algebraic_loop(&self) -> Option<&'a [usize]> {
        self.topology.algebraic_loop.as_deref()
    }

    /// Pass direct feedthrough at the communication point after step `n`
    /// (every instance has stepped): in dependency order, set the inputs
    /// of each instance whose inputs feed through and whose step ends
    /// here, and read its outputs again, so that they answer the inputs of
    /// this point and not those of the previous one. With an algebraic
    /// loop, repeated to the loop solver's tolerance (see
    /// [`Self::solve_loop`]).
    pub fn pass_feedthrough(&mut self, n: u64, t: f64) -> Result<(), Error> {
        self.feedthrough_pass(n)?;
        if self.topology.algebraic_loop.is_some() {
            self.solve_loop(n, t)?;
        }
        Ok(())
    }

    fn feedthrough_pass(&mut self, n: u64) -> Result<(), Error> {
        let topology = self.topology;
        for &i in &topology.pass_order {
            if self.ends(i, n) {
                self.write_inputs(i)?;
                self.read_outputs(i)?;
            }
        }
        Ok(())
    }

    /// Iterate the feedthrough passes at time `t` (after step `n`) until
    /// the connected Reals settle to the loop solver's tolerance; an error
    /// naming the loop when they do not within its passes or become
    /// non-finite. A system without a loop returns at once.
    #[inline]
    pub fn solve_loop(&mut self, n: u64, t: f64) -> Result<(), Error> {
        // Inline up to here: every step of every algorithm asks, and
        // almost no system has a loop.
        if self.topology.algebraic_loop.is_none() {
            return Ok(());
        }
        self.iterate_loop(n, t)
    }

    fn iterate_loop(&mut self, n: u64, t: f64) -> Result<(), Error> {
        let Some(cycle) = self.algebraic_loop() else {
            return Ok(());
        };
        let LoopSolver {
            tolerance,
            max_passes,
        } = self.topology.loop_solver;
        let mut change = f64::INFINITY;
        for _ in 0..max_passes {
            let before = self.exchange.pools.real.clone();
            self.feedthrough_pass(n)?;
            let after = &self.exchange.pools.real;
            if after.iter().any(|x| !x.is_finite()) {
                change = f64::NAN;
                break;
            }
            change = before
                .iter()
                .zip(after)
                .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
                .fold(0.0, f64::max);
            if change <= tolerance {
                return Ok(());
            }
        }
        Err(Error::system(format!(
            "algebraic loop {} did not converge at t = {t}: after {max_passes} fixed-point passes \
             the connected values still change by {change:e} (relative; tolerance {tolerance:e})",
            self.graph.describe(cycle)
        )))
    }

    /// Instance `i`, for everything else (state, capabilities, values
    /// that are not connected).
    pub fn simulator(&mut self, i: usize) -> &mut S {
        &mut self.simulators[i]
    }
}

/// The algorithms built in, by name (`--algorithm`, the `.ssd`
/// annotation). Re-exported as [`crate::Algorithm`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Builtin {
    /// Instances step one after the other in dependency order, each with
    /// the newest outputs of those before it.
    #[default]
    GaussSeidel,
    /// All instances step from the outputs of the previous communication
    /// point (as ecos and libcosim do).
    Jacobi,
    /// Jacobi, then direct feedthrough passed within the communication
    /// point in dependency order (as OMSimulator does).
    JacobiFeedthrough,
    /// Gauss-Seidel, continuous inputs interpolated over the step where
    /// the receiver can interpolate; the instance stepped first may end a
    /// step early at an event, and the others then step to it.
    GaussSeidelInterpolating,
    /// Jacobi with feedthrough, continuous inputs extrapolated over the
    /// step (output derivatives, else past points).
    JacobiExtrapolating,
    /// Jacobi in two passes per step: a predictor (jacobi-extrapolating)
    /// gives every input's value at the step's end, then the instances
    /// that interpolate are set back and step again along the chord.
    JacobiInterpolating,
    /// Gauss-Seidel with interpolation in substeps of each communication
    /// step, sized by the coupling error, rejected steps rolled back.
    Adaptive,
}

impl Builtin {
    /// Every built-in algorithm, for listings and `--algorithm`'s choices.
    pub const ALL: [Builtin; 7] = [
        Builtin::GaussSeidel,
        Builtin::Jacobi,
        Builtin::JacobiFeedthrough,
        Builtin::GaussSeidelInterpolating,
        Builtin::JacobiExtrapolating,
        Builtin::JacobiInterpolating,
        Builtin::Adaptive,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Builtin::GaussSeidel => "gauss-seidel",
            Builtin::Jacobi => "jacobi",
            Builtin::JacobiFeedthrough => "jacobi-feedthrough",
            Builtin::GaussSeidelInterpolating => "gauss-seidel-interpolating",
            Builtin::JacobiExtrapolating => "jacobi-extrapolating",
            Builtin::JacobiInterpolating => "jacobi-interpolating",
            Builtin::Adaptive => "adaptive",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "gauss-seidel" | "gauss_seidel" | "gaussseidel" => Some(Self::GaussSeidel),
            "jacobi" => Some(Self::Jacobi),
            "jacobi-feedthrough" => Some(Self::JacobiFeedthrough),
            "gauss-seidel-interpolating" => Some(Self::GaussSeidelInterpolating),
            "jacobi-extrapolating" => Some(Self::JacobiExtrapolating),
            "jacobi-interpolating" => Some(Self::JacobiInterpolating),
            "adaptive" => Some(Self::Adaptive),
            _ => None,
        }
    }

    /// The algorithm itself.
    pub fn build<S: Simulator>(self) -> Box<dyn Algorithm<S>> {
        match self {
            Builtin::GaussSeidel => Box::new(GaussSeidel),
            Builtin::Jacobi => Box::new(Jacobi),
            Builtin::JacobiFeedthrough => Box::new(JacobiFeedthrough),
            Builtin::GaussSeidelInterpolating => Box::<GaussSeidelInterpolating>::default(),
            Builtin::JacobiExtrapolating => Box::<JacobiExtrapolating>::default(),
            Builtin::JacobiInterpolating => Box::<JacobiInterpolating>::default(),
            Builtin::Adaptive => Box::<Adaptive>::default(),
        }
    }
}
