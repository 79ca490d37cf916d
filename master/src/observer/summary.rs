//! The statistics of summary.json, gathered when the run ends.

use std::path::PathBuf;

use super::{Observer, Point, Values};
use crate::execution::End;
use crate::results::{InstanceSummary, Summary};
use crate::Error;

pub struct SummaryObserver {
    system: String,
    warnings: Vec<String>,
    results_csv: Option<PathBuf>,
    /// The FMU file of each instance, for the summary.
    sources: Vec<PathBuf>,
    pub summary: Summary,
}

impl SummaryObserver {
    pub fn new(
        system: &str,
        warnings: Vec<String>,
        results_csv: Option<PathBuf>,
        sources: Vec<PathBuf>,
    ) -> Self {
        Self {
            system: system.to_string(),
            warnings,
            results_csv,
            sources,
            summary: Summary::default(),
        }
    }
}

impl Observer for SummaryObserver {
    fn communication_point(&mut self, _p: Point, _values: &mut dyn Values) -> Result<(), Error> {
        Ok(())
    }

    fn finished(&mut self, end: &End) -> Result<(), Error> {
        let wall = end.wall_time.as_secs_f64();
        self.summary = Summary {
            system: self.system.clone(),
            status: match (&end.error, &end.terminated) {
                (None, None) => "ok",
                (None, Some(_)) => "terminated",
                (Some(Error::Interrupted { .. }), _) => "interrupted",
                (Some(_), _) => "error",
            }
            .into(),
            error: end.error.as_ref().map(|e| e.to_string()),
            algorithm: end.algorithm.clone(),
            start_time: end.start,
            stop_time: end.stop,
            step_size: end.step,
            time_reached: end.time_reached,
            steps: end.steps,
            wall_time_s: wall,
            real_time_factor: if wall > 0.0 {
                (end.time_reached - end.start) / wall
            } else {
                0.0
            },
            results_csv: self.results_csv.clone(),
            rows: 0,
            warnings: self.warnings.clone(),
            instances: end
                .instances
                .iter()
                .enumerate()
                .map(|(i, e)| InstanceSummary {
                    name: e.name.clone(),
                    fmu: self.sources.get(i).cloned().unwrap_or_default(),
                    step_multiple: e.step_multiple,
                    do_step_calls: e.do_step_calls,
                    do_step_time_s: e.do_step_time.as_secs_f64(),
                    cleanup: e.cleanup.clone(),
                    log_lines: e.log.len(),
                })
                .collect(),
            extra: Default::default(),
        };
        // "terminated by instance X at t = ...": why a run that is not an
        // error ended before its stop time.
        if let (None, Some(t)) = (&end.error, &end.terminated) {
            self.summary
                .extra
                .insert("terminated".into(), t.to_string().into());
        }
        Ok(())
    }
}
