//! Observers: what watches a run without taking part in it. The
//! execution calls each at the start, at every communication point and at
//! the end; an observer reads the variables it wants through [`Values`].
//!
//! Built in: [`csv::CsvObserver`] (results.csv), [`trace::TraceObserver`]
//! (variables kept in memory), [`summary::SummaryObserver`] (what
//! summary.json holds), [`records::RecordsObserver`] (results.csv's rows
//! in memory). A progress display is an observer of the binary:
//! the library prints nothing.

pub mod csv;
pub mod records;
pub mod rows;
pub mod sampler;
pub mod summary;
pub mod trace;

use std::os::raw::c_int;

use crate::execution::End;
use crate::simulator::Simulator;
use crate::Error;

/// Read access to the variables of every instance, by value reference.
pub trait Values {
    fn get_real(&mut self, instance: usize, vrs: &[u32], out: &mut [f64]) -> Result<(), Error>;
    fn get_integer(&mut self, instance: usize, vrs: &[u32], out: &mut [i32]) -> Result<(), Error>;
    fn get_boolean(&mut self, instance: usize, vrs: &[u32], out: &mut [c_int])
        -> Result<(), Error>;
    fn get_string(&mut self, instance: usize, vrs: &[u32]) -> Result<Vec<String>, Error>;
}

/// [`Values`] over the execution's simulators. Asking for no variables
/// asks the simulator nothing (for an FMU in a worker process that would
/// be a round trip through its pipe).
pub(crate) struct SimulatorValues<'a, S>(pub &'a mut [S]);

impl<S: Simulator> Values for SimulatorValues<'_, S> {
    fn get_real(&mut self, i: usize, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        if vrs.is_empty() && out.is_empty() {
            return Ok(());
        }
        self.0[i].get_real(vrs, out)
    }
    fn get_integer(&mut self, i: usize, vrs: &[u32], out: &mut [i32]) -> Result<(), Error> {
        if vrs.is_empty() && out.is_empty() {
            return Ok(());
        }
        self.0[i].get_integer(vrs, out)
    }
    fn get_boolean(&mut self, i: usize, vrs: &[u32], out: &mut [c_int]) -> Result<(), Error> {
        if vrs.is_empty() && out.is_empty() {
            return Ok(());
        }
        self.0[i].get_boolean(vrs, out)
    }
    fn get_string(&mut self, i: usize, vrs: &[u32]) -> Result<Vec<String>, Error> {
        if vrs.is_empty() {
            return Ok(Vec::new());
        }
        self.0[i].get_string(vrs)
    }
}

/// The run about to start.
#[derive(Debug, Clone)]
pub struct RunStart<'a> {
    pub start: f64,
    pub stop: f64,
    /// The base communication step.
    pub step: f64,
    /// Communication steps to the stop time.
    pub steps: u64,
    /// Instance names, in declaration order.
    pub names: Vec<&'a str>,
    /// Step multiple of each instance: a value of instance i is new only
    /// at points where `completed % multiples[i] == 0`.
    pub multiples: &'a [u64],
    pub algorithm: &'a str,
}

/// A communication point reached: `completed` steps, at `time`. The
/// run's final point has `completed` equal to the run's steps: the stop
/// time, or the time an instance reached when it asked to end the run
/// (then `time` may lie between two communication points).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub completed: u64,
    pub time: f64,
}

pub trait Observer {
    /// Before anything is instantiated.
    fn started(&mut self, _run: &RunStart<'_>) -> Result<(), Error> {
        Ok(())
    }

    /// After initialization (`completed` = 0, the start time) and after
    /// every communication step. An error ends the run like an FMU's.
    fn communication_point(&mut self, point: Point, values: &mut dyn Values) -> Result<(), Error>;

    /// Once, however the run ended, after every simulator was ended.
    fn finished(&mut self, _end: &End) -> Result<(), Error> {
        Ok(())
    }
}
