//! Which communication points are result rows: the start, every
//! `output_every` steps, and the last step. Shared by results.csv and the
//! in-memory records, so that both hold the same rows with the same values.

use super::sampler::Sampler;
use super::{Point, RunStart, Values};
use crate::Error;

#[derive(Debug, Clone)]
pub struct RowSchedule {
    output_every: u64,
    steps: u64,
    multiples: Vec<u64>,
}

impl RowSchedule {
    pub fn new(output_every: u64) -> Self {
        Self {
            output_every: output_every.max(1),
            steps: 0,
            multiples: Vec::new(),
        }
    }

    pub fn started(&mut self, run: &RunStart<'_>) {
        self.steps = run.steps;
        self.multiples = run.multiples.to_vec();
    }

    /// Refresh `sampler` as point `p` requires and tell whether `p` is a
    /// row. Slow instances (step multiple > 1) are read at each of their
    /// step ends even between rows, so that a row holds their last value.
    pub fn sample(
        &self,
        sampler: &mut Sampler,
        p: Point,
        values: &mut dyn Values,
    ) -> Result<bool, Error> {
        let row = p.completed.is_multiple_of(self.output_every) || p.completed == self.steps;
        let multi_rate = self.multiples.iter().any(|&m| m > 1);
        if row || multi_rate {
            sampler.refresh(values, p.completed, &self.multiples, row)?;
        }
        Ok(row)
    }
}
