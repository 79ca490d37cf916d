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
//! The two built in: [`gauss_seidel::GaussSeidel`] and [`jacobi::Jacobi`].

pub mod gauss_seidel;
pub mod jacobi;

use std::time::{Duration, Instant};

use crate::exchange::{Exchange, Pools};
use crate::graph::{Graph, Port, ValueKind};
use crate::simulator::Simulator;
use crate::Error;

pub use gauss_seidel::GaussSeidel;
pub use jacobi::Jacobi;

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

/// doStep calls of one instance and the wall time inside them.
#[derive(Debug, Default, Clone, Copy)]
pub struct StepStats {
    pub calls: u64,
    pub time: Duration,
}

/// The system as an algorithm sees it during one call.
pub struct Coupling<'a, S> {
    pub(crate) graph: &'a Graph,
    pub(crate) multiples: &'a [u64],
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
        self.multiples[i]
    }

    /// Multi-rate: instance `i` (step multiple m) starts a step of m·h at
    /// communication step `n` when `n % m == 0`...
    #[inline]
    pub fn starts(&self, i: usize, n: u64) -> bool {
        n.is_multiple_of(self.multiples[i])
    }

    /// ... and that step ends at the communication point after step `n`
    /// when `(n + 1) % m == 0`: only then are its outputs visible to the
    /// others (held from its previous step end in between).
    #[inline]
    pub fn ends(&self, i: usize, n: u64) -> bool {
        (n + 1).is_multiple_of(self.multiples[i])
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
        let clock = Instant::now();
        let r = self.simulators[i].do_step(t, h);
        let s = &mut self.stats[i];
        s.time += clock.elapsed();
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
    /// point.
    Jacobi,
}

impl Builtin {
    /// Every built-in algorithm, for listings and `--algorithm`'s choices.
    pub const ALL: [Builtin; 2] = [Builtin::GaussSeidel, Builtin::Jacobi];

    pub fn name(self) -> &'static str {
        match self {
            Builtin::GaussSeidel => "gauss-seidel",
            Builtin::Jacobi => "jacobi",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "gauss-seidel" | "gauss_seidel" | "gaussseidel" => Some(Self::GaussSeidel),
            "jacobi" => Some(Self::Jacobi),
            _ => None,
        }
    }

    /// The algorithm itself.
    pub fn build<S: Simulator>(self) -> Box<dyn Algorithm<S>> {
        match self {
            Builtin::GaussSeidel => Box::new(GaussSeidel),
            Builtin::Jacobi => Box::new(Jacobi),
        }
    }
}
