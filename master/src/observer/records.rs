//! The recorded variables kept in memory, typed: row for row what
//! results.csv holds (the same rows, the same held values), for a caller
//! that wants the results without going through a file.

use super::rows::RowSchedule;
use super::sampler::{Sample, Sampler};
use super::{Observer, Point, RunStart, Values};
use crate::Error;

/// The values of one recorded variable, one per row.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    Real(Vec<f64>),
    /// Integers and Enumerations.
    Integer(Vec<i32>),
    Boolean(Vec<bool>),
    Text(Vec<String>),
}

impl Column {
    fn push(&mut self, sample: Sample<'_>) {
        match (self, sample) {
            (Column::Real(v), Sample::Real(x)) => v.push(x),
            (Column::Integer(v), Sample::Integer(i)) => v.push(i),
            (Column::Boolean(v), Sample::Boolean(b)) => v.push(b),
            (Column::Text(v), Sample::Text(s)) => v.push(s.to_string()),
            // A sampler column keeps its kind for the whole run.
            (column, sample) => unreachable!("{sample:?} sampled for a {column:?} column"),
        }
    }

    fn empty_like(sample: Sample<'_>) -> Self {
        match sample {
            Sample::Real(_) => Column::Real(Vec::new()),
            Sample::Integer(_) => Column::Integer(Vec::new()),
            Sample::Boolean(_) => Column::Boolean(Vec::new()),
            Sample::Text(_) => Column::Text(Vec::new()),
        }
    }
}

/// `time` and the recorded columns (`instance.variable`), as long as `time`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Records {
    pub time: Vec<f64>,
    pub columns: Vec<String>,
    pub values: Vec<Column>,
}

pub struct RecordsObserver {
    sampler: Sampler,
    schedule: RowSchedule,
    pub records: Records,
}

impl RecordsObserver {
    /// `columns` name the sampler's variables in order.
    pub fn new(columns: Vec<String>, sampler: Sampler, output_every: u64) -> Self {
        // A fresh sampler already holds a value of each column's kind.
        let values = (0..sampler.len())
            .map(|k| Column::empty_like(sampler.get(k)))
            .collect();
        Self {
            sampler,
            schedule: RowSchedule::new(output_every),
            records: Records {
                time: Vec::new(),
                columns,
                values,
            },
        }
    }
}

impl Observer for RecordsObserver {
    fn started(&mut self, run: &RunStart<'_>) -> Result<(), Error> {
        self.schedule.started(run);
        Ok(())
    }

    fn communication_point(&mut self, p: Point, values: &mut dyn Values) -> Result<(), Error> {
        if !self.schedule.sample(&mut self.sampler, p, values)? {
            return Ok(());
        }
        self.records.time.push(p.time);
        for (k, column) in self.records.values.iter_mut().enumerate() {
            column.push(self.sampler.get(k));
        }
        Ok(())
    }
}
