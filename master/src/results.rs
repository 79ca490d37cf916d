//! Results of a run: the CSV of recorded variables (FMPy's layout: `time`
//! first, then `instance.variable` columns) and `summary.json`.

mod cells;
mod flush_timer;

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::Error;
pub use cells::format_real;
use cells::Row;
use flush_timer::FlushTimer;

/// Bytes gathered before they go to the file in one write: a few hundred
/// rows of the paper system, so that the system calls do not count.
const BUFFER: usize = 256 * 1024;

/// results.csv, row by row. Rows reach the file at least every 250 ms
/// (`flush_timer`) and at every [`Self::flush`]: a run that dies keeps
/// (almost) every row; an error flushes at once.
pub struct CsvWriter {
    path: PathBuf,
    file: File,
    /// Whole rows not yet written to `file`.
    buffer: Vec<u8>,
    /// The row being made.
    row: Row,
    column: usize,
    timer: FlushTimer,
    pub rows: u64,
}

impl CsvWriter {
    pub fn create(path: &Path, columns: &[String]) -> Result<Self, Error> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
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
        let mut buffer = Vec::with_capacity(BUFFER);
        buffer.extend_from_slice(header.as_bytes());
        Ok(Self {
            path: path.to_path_buf(),
            file,
            buffer,
            row: Row::new(columns.len() + 1),
            column: 0,
            timer: FlushTimer::start(),
            rows: 0,
        })
    }

    /// Start a row at `time`; add values with [`Self::real`] etc., end it
    /// with [`Self::end_row`].
    pub fn start_row(&mut self, time: f64) {
        self.row.clear();
        self.column = 0;
        self.row.real(0, time);
    }

    #[inline]
    pub fn real(&mut self, x: f64) {
        self.column += 1;
        self.row.real(self.column, x);
    }

    #[inline]
    pub fn integer(&mut self, i: i32) {
        self.column += 1;
        self.row.integer(self.column, i);
    }

    pub fn text(&mut self, s: &str) {
        self.column += 1;
        self.row
            .raw(format!(",\"{}\"", s.replace('"', "\"\"")).as_bytes());
    }

    pub fn end_row(&mut self) -> Result<(), Error> {
        self.row.raw(b"\n");
        self.buffer.extend_from_slice(self.row.as_bytes());
        self.row.clear();
        self.rows += 1;
        if self.buffer.len() >= BUFFER - BUFFER / 8 || self.timer.due() {
            self.flush()?;
        }
        Ok(())
    }

    /// Write the whole rows so far to the file.
    pub fn flush(&mut self) -> Result<(), Error> {
        self.timer.flushed();
        if !self.buffer.is_empty() {
            self.file
                .write_all(&self.buffer)
                .map_err(|e| Error::io(&self.path, e))?;
        }
        self.buffer.clear();
        Ok(())
    }
}

/// Rows not yet written go to the file when the writer goes, as they did
/// from a `BufWriter` (an error then has no one left to tell).
impl Drop for CsvWriter {
    fn drop(&mut self) {
        let _ = self.flush();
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

    /// The special values, each held for two rows and then changed, in
    /// two columns that change at different rows.
    fn rows_of_special_values() -> Vec<[f64; 3]> {
        let values = [
            0.0,
            -0.0,
            5e-324,
            -2.2250738585072014e-308,
            1e-9,
            0.1,
            1.0 / 3.0,
            123456.789,
            6.02e23,
            1e300,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        (0..2 * values.len())
            .map(|k| {
                [
                    k as f64 * 1e-4,
                    values[k / 2],
                    values[k.div_ceil(2) % values.len()],
                ]
            })
            .collect()
    }

    #[test]
    fn results_csv_reads_back_to_the_same_bits() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        let rows = rows_of_special_values();
        let mut w = CsvWriter::create(&path, &["a.x".into(), "b.y".into(), "c.n".into()]).unwrap();
        for (k, r) in rows.iter().enumerate() {
            w.start_row(r[0]);
            w.real(r[1]);
            w.real(r[2]);
            w.integer(k as i32 / 3 - 4);
            w.end_row().unwrap();
        }
        w.flush().unwrap();
        assert_eq!(w.rows, rows.len() as u64);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("time,a.x,b.y,c.n"));
        for (k, (line, r)) in lines.by_ref().zip(&rows).enumerate() {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), 4, "{line}");
            for (field, x) in fields.iter().zip(r) {
                let read: f64 = field.parse().unwrap();
                assert_eq!(read.to_bits(), x.to_bits(), "row {k}: {field} for {x:e}");
            }
            assert_eq!(fields[3], (k as i32 / 3 - 4).to_string(), "row {k}");
        }
        assert_eq!(text.lines().count(), rows.len() + 1);
    }

    #[test]
    fn rows_are_on_disk_after_a_flush_and_after_the_writer_goes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        let mut w = CsvWriter::create(&path, &["x".into()]).unwrap();
        w.flush().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "time,x\n");
        w.start_row(0.0);
        w.real(1.5);
        w.end_row().unwrap();
        // A row being made is not written by a flush.
        w.start_row(0.5);
        w.real(2.5);
        w.flush().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "time,x\n0.0,1.5\n");
        w.end_row().unwrap();
        drop(w);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "time,x\n0.0,1.5\n0.5,2.5\n"
        );
    }
}
