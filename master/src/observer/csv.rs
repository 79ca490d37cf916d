//! results.csv: a row at the start, then every `output_every` steps and at
//! the last step, of the recorded variables (held between the step ends
//! of slow instances). When every point is a row it can keep the trace
//! too, from the same samples ([`CsvObserver::keep_trace`]).

use std::path::Path;

use super::rows::RowSchedule;
use super::sampler::{Sample, Sampler};
use super::trace::Trace;
use super::{Observer, Point, RunStart, Values};
use crate::execution::End;
use crate::results::CsvWriter;
use crate::Error;

pub struct CsvObserver {
    writer: CsvWriter,
    sampler: Sampler,
    schedule: RowSchedule,
    /// The trace and, for each of its columns, the sampler's variable.
    trace: Option<(Trace, Vec<usize>)>,
}

impl CsvObserver {
    /// Creates the file and writes the header (`time`, then `columns`,
    /// which name the sampler's variables in order).
    pub fn create(
        path: &Path,
        columns: &[String],
        sampler: Sampler,
        output_every: u64,
    ) -> Result<Self, Error> {
        Ok(Self {
            writer: CsvWriter::create(path, columns)?,
            sampler,
            schedule: RowSchedule::new(output_every),
            trace: None,
        })
    }

    /// Keep `trace` (empty, its columns named) at every row, column c the
    /// sampler's variable `variables[c]`: what a [`super::trace::TraceObserver`]
    /// of the same variables keeps when every point is a row
    /// (`output_every` 1), without asking the instances a second time.
    pub fn keep_trace(&mut self, trace: Trace, variables: Vec<usize>) {
        let mut trace = trace;
        trace.values = vec![Vec::new(); variables.len()];
        self.trace = Some((trace, variables));
    }

    /// The trace kept with [`Self::keep_trace`].
    pub fn take_trace(&mut self) -> Option<Trace> {
        self.trace.take().map(|(t, _)| t)
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.writer.rows
    }
}

impl Observer for CsvObserver {
    fn started(&mut self, run: &RunStart<'_>) -> Result<(), Error> {
        self.schedule.started(run);
        // The header is on disk before the first FMU call.
        self.writer.flush()
    }

    fn communication_point(&mut self, p: Point, values: &mut dyn Values) -> Result<(), Error> {
        if !self.schedule.sample(&mut self.sampler, p, values)? {
            return Ok(());
        }
        if let Some((trace, variables)) = &mut self.trace {
            trace.time.push(p.time);
            for (column, &k) in trace.values.iter_mut().zip(variables.iter()) {
                column.push(self.sampler.get(k).as_f64().unwrap_or(f64::NAN));
            }
        }
        let w = &mut self.writer;
        w.start_row(p.time);
        for sample in self.sampler.samples() {
            match sample {
                Sample::Real(x) => w.real(x),
                Sample::Integer(i) => w.integer(i),
                Sample::Boolean(b) => w.integer(b as i32),
                Sample::Text(s) => w.text(s),
            }
        }
        w.end_row()?;
        // The start row is on disk before the first doStep too: an FMU
        // that hangs or crashes in it leaves the header and t = 0.
        if p.completed == 0 {
            w.flush()?;
        }
        Ok(())
    }

    fn finished(&mut self, _end: &End) -> Result<(), Error> {
        self.writer.flush()
    }
}
