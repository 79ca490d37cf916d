//! What a run's instances are: FMUs loaded into the master's process (the
//! default, the fastest), or each behind a worker process (`--isolate`).
//! One enum rather than `Box<dyn Simulator>`: the in-process path keeps
//! static dispatch behind a branch the processor predicts.

use std::os::raw::c_int;

use super::isolated::Isolated;
use super::{Capabilities, SavedState, Simulator};
use crate::import::{Instance, LogLine, Phase};
use crate::Error;

pub enum FmuSimulator {
    InProcess(Instance),
    Isolated(Isolated),
}

impl FmuSimulator {
    /// The in-process instance, if this is one (for tools that call the
    /// FMU's functions directly, like the benchmark).
    pub fn instance_mut(&mut self) -> Option<&mut Instance> {
        match self {
            FmuSimulator::InProcess(i) => Some(i),
            FmuSimulator::Isolated(_) => None,
        }
    }
}

/// Forward a call to whichever simulator this is.
macro_rules! either {
    ($self:expr, $s:ident => $call:expr) => {
        match $self {
            FmuSimulator::InProcess($s) => $call,
            FmuSimulator::Isolated($s) => $call,
        }
    };
}

impl Simulator for FmuSimulator {
    fn name(&self) -> &str {
        either!(self, s => s.name())
    }
    fn capabilities(&self) -> Capabilities {
        either!(self, s => s.capabilities())
    }
    fn phase(&self) -> Phase {
        either!(self, s => Simulator::phase(s))
    }
    fn setup_experiment(
        &mut self,
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Error> {
        either!(self, s => Simulator::setup_experiment(s, tol, start, stop))
    }
    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        either!(self, s => Simulator::enter_initialization_mode(s))
    }
    fn exit_initialization_mode(&mut self, start: f64) -> Result<(), Error> {
        either!(self, s => Simulator::exit_initialization_mode(s, start))
    }
    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        either!(self, s => Simulator::set_real(s, vrs, values))
    }
    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error> {
        either!(self, s => Simulator::get_real(s, vrs, values))
    }
    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        either!(self, s => Simulator::set_integer(s, vrs, values))
    }
    #[inline]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Error> {
        either!(self, s => Simulator::get_integer(s, vrs, values))
    }
    #[inline]
    fn set_boolean(&mut self, vrs: &[u32], values: &[c_int]) -> Result<(), Error> {
        either!(self, s => Simulator::set_boolean(s, vrs, values))
    }
    #[inline]
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [c_int]) -> Result<(), Error> {
        either!(self, s => Simulator::get_boolean(s, vrs, values))
    }
    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        either!(self, s => Simulator::set_string(s, vrs, values))
    }
    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error> {
        either!(self, s => Simulator::get_string(s, vrs))
    }
    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        either!(self, s => Simulator::do_step(s, t, h))
    }
    fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Error> {
        either!(self, s => Simulator::set_real_input_derivatives(s, vrs, orders, values))
    }
    fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), Error> {
        either!(self, s => Simulator::get_real_output_derivatives(s, vrs, orders, values))
    }
    fn get_state(&mut self) -> Result<SavedState, Error> {
        either!(self, s => Simulator::get_state(s))
    }
    fn set_state(&mut self, state: &SavedState) -> Result<(), Error> {
        either!(self, s => Simulator::set_state(s, state))
    }
    fn free_state(&mut self, state: SavedState) -> Result<(), Error> {
        either!(self, s => Simulator::free_state(s, state))
    }
    fn terminate(&mut self) -> Result<(), Error> {
        either!(self, s => Simulator::terminate(s))
    }
    fn cleanup_plan(&self) -> &'static str {
        either!(self, s => Simulator::cleanup_plan(s))
    }
    fn log_lines(&self) -> Vec<LogLine> {
        either!(self, s => Simulator::log_lines(s))
    }
}
