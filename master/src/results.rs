//! Results of a run: the CSV of recorded variables (FMPy's layout: `time`
//! first, then `instance.variable` columns) and `summary.json`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::Error;

/// Rows are flushed at least this often, so that a run that dies keeps
/// (almost) every row; an error flushes at once.
const FLUSH_EVERY: Duration = Duration::from_millis(250);

pub struct CsvWriter {
    path: PathBuf,
    out: BufWriter<File>,
    last_flush: Instant,
    line: String,
    pub rows: u64,
}

/// Reals in the shortest text that reads back to the same bits (zmij:
/// plain decimals for moderate magnitudes, an exponent for very small or
/// large ones; `NaN`, `inf`, `-inf` as Rust writes them).
pub fn format_real(x: f64, out: &mut String) {
    if x.is_finite() {
        out.push_str(zmij::Buffer::new().format_finite(x));
    } else {
        use std::fmt::Write as _;
        let _ = write!(out, "{x}");
    }
}

impl CsvWriter {
    pub fn create(path: &Path, columns: &[String]) -> Result<Self, Error> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let mut w = Self {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
            last_flush: Instant::now(),
            line: String::new(),
            rows: 0,
        };
        let mut header = String::from("time");
        for c in columns {
            header.push(',');
            // Quote names that would break the CSV.
            if c.contains([',', '"', '\n']) {
                header += &format!("\"{}\"", c.replace('"', "\"\""));
            } else {
                header += c;
            }
        }
        header.push('\n');
        w.out
            .write_all(header.as_bytes())
            .map_err(|e| Error::io(path, e))?;
        Ok(w)
    }

    /// Start a row at `time`; add values with [`Self::real`] etc., end it
    /// with [`Self::end_row`].
    pub fn start_row(&mut self, time: f64) {
        self.line.clear();
        format_real(time, &mut self.line);
    }

    pub fn real(&mut self, x: f64) {
        self.line.push(',');
        format_real(x, &mut self.line);
    }

    pub fn integer(&mut self, i: i32) {
        use std::fmt::Write as _;
        let _ = write!(self.line, ",{i}");
    }

    pub fn text(&mut self, s: &str) {
        self.line.push(',');
        self.line += &format!("\"{}\"", s.replace('"', "\"\""));
    }

    pub fn end_row(&mut self) -> Result<(), Error> {
        self.line.push('\n');
        self.out
            .write_all(self.line.as_bytes())
            .map_err(|e| Error::io(&self.path, e))?;
        self.rows += 1;
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    pub fn flush(&mut self) -> Result<(), Error> {
        self.last_flush = Instant::now();
        self.out.flush().map_err(|e| Error::io(&self.path, e))
    }
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Summary {
    pub system: String,
    /// "ok", "error", or "interrupted" (SIGINT/SIGTERM, stopped cleanly).
    pub status: String,
    pub error: Option<String>,
    pub algorithm: String,
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    /// The last communication point every instance reached.
    pub time_reached: f64,
    /// Communication steps completed.
    pub steps: u64,
    pub wall_time_s: f64,
    /// Simulated time over wall time.
    pub real_time_factor: f64,
    pub results_csv: Option<PathBuf>,
    pub rows: u64,
    pub warnings: Vec<String>,
    pub instances: Vec<InstanceSummary>,
    /// Further sections added by what runs on top of the master (e.g. the
    /// paper layer's `positioning`), written at the top level.
    #[serde(flatten)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

#[derive(Debug, Clone, Serialize, Default)]
pub struct InstanceSummary {
    pub name: String,
    pub fmu: PathBuf,
    pub step_multiple: u32,
    pub do_step_calls: u64,
    /// Wall time spent inside fmi2DoStep.
    pub do_step_time_s: f64,
    /// What the master did at the end: "terminated and freed", "freed", ...
    pub cleanup: String,
    /// Lines this instance logged (all of them are in the CLI output).
    pub log_lines: usize,
}

impl Summary {
    pub fn write(&self, path: &Path) -> Result<(), Error> {
        let json = serde_json::to_string_pretty(self)
            .map_err(|e| Error::io(path, std::io::Error::other(e)))?;
        std::fs::write(path, json + "\n").map_err(|e| Error::io(path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_read_back_to_the_same_bits() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            1e-9,
            6.02e23,
            -2.5e-300,
            f64::MAX,
            123456.789,
        ] {
            let mut s = String::new();
            format_real(x, &mut s);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(s.len() < 26, "{s} is longer than needed");
        }
    }
}
