//! Variables kept in memory at every communication point (whatever the
//! output interval and the recorded columns), for what is computed from a
//! run after it: summaries, figures.

use super::sampler::Sampler;
use super::{Observer, Point, RunStart, Values};
use crate::Error;

/// Integers and Booleans as f64.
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

pub struct TraceObserver {
    sampler: Sampler,
    multiples: Vec<u64>,
    pub trace: Trace,
}

impl TraceObserver {
    /// `columns` name the sampler's variables in order (none of them a
    /// String).
    pub fn new(columns: Vec<String>, sampler: Sampler) -> Self {
        let values = vec![Vec::new(); columns.len()];
        Self {
            sampler,
            multiples: Vec::new(),
            trace: Trace {
                columns,
                time: Vec::new(),
                values,
            },
        }
    }
}

impl TraceObserver {
    /// Hand the trace's columns to another observer that keeps them (see
    /// [`super::csv::CsvObserver::keep_trace`]): this one then keeps
    /// nothing and asks nothing.
    pub fn take_columns(&mut self) -> Trace {
        self.sampler = Sampler::default();
        std::mem::take(&mut self.trace)
    }
}

impl Observer for TraceObserver {
    fn started(&mut self, run: &RunStart<'_>) -> Result<(), Error> {
        self.multiples = run.multiples.to_vec();
        Ok(())
    }

    fn communication_point(&mut self, p: Point, values: &mut dyn Values) -> Result<(), Error> {
        if self.sampler.is_empty() {
            return Ok(());
        }
        self.sampler
            .refresh(values, p.completed, &self.multiples, true)?;
        self.trace.time.push(p.time);
        for (k, column) in self.trace.values.iter_mut().enumerate() {
            column.push(self.sampler.get(k).as_f64().unwrap_or(f64::NAN));
        }
        Ok(())
    }
}
