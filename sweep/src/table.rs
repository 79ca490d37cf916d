//! The sweep's table: one row per run, `sweep.csv` and `sweep.parquet`.
//!
//! Columns: `index`, `status`, `reason`, `time_reached`, one per varied
//! parameter (`instance.variable`), one per figure (names with a ':',
//! `positioning:trials`, `final:mpl.y`). A missing value is an empty CSV
//! field and a parquet null. Reals are written in the shortest text that
//! reads back to the same bits, so a table read back equals the one
//! written bit for bit.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use pneutronic::Error;

use crate::row::{Row, Status};
use crate::spec::{real_text, Spec};

/// The columns every table starts with.
pub const FIXED_COLUMNS: [&str; 4] = ["index", "status", "reason", "time_reached"];

/// Rows with their column names.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub parameters: Vec<String>,
    pub figures: Vec<String>,
    /// Sorted by index (see [`Table::sort`]).
    pub rows: Vec<Row>,
}

impl Table {
    /// An empty table with the spec's columns.
    pub fn new(spec: &Spec) -> Self {
        Self {
            parameters: spec.parameter_names(),
            figures: spec.figure_names(),
            rows: Vec::new(),
        }
    }

    pub fn with_rows(spec: &Spec, mut rows: Vec<Row>) -> Self {
        rows.sort_by_key(|r| r.index);
        Self {
            rows,
            ..Self::new(spec)
        }
    }

    /// Every column name, in order.
    pub fn columns(&self) -> Vec<String> {
        FIXED_COLUMNS
            .iter()
            .map(|s| s.to_string())
            .chain(self.parameters.iter().cloned())
            .chain(self.figures.iter().cloned())
            .collect()
    }

    pub fn sort(&mut self) {
        self.rows.sort_by_key(|r| r.index);
    }

    /// Equal bit for bit: same columns, same rows (see [`Row::same_bits`]).
    pub fn same_bits(&self, other: &Table) -> bool {
        self.parameters == other.parameters
            && self.figures == other.figures
            && self.rows.len() == other.rows.len()
            && self
                .rows
                .iter()
                .zip(&other.rows)
                .all(|(a, b)| a.same_bits(b))
    }

    /// Write `path` (CSV) anew.
    pub fn write_csv(&self, path: &Path) -> Result<(), Error> {
        let mut w = CsvRows::create(path, self)?;
        for r in &self.rows {
            w.append(r)?;
        }
        w.flush()
    }

    /// Read a table written by [`Self::write_csv`] or [`CsvRows`]; a last
    /// row cut short (a sweep killed mid-write: no line end after it) is
    /// left out.
    pub fn read_csv(path: &Path) -> Result<Table, Error> {
        let bad = |what: String| Error::system(format!("{}: {what}", path.display()));
        let text = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        // A file not ending on a line end was cut during its last row
        // (written whole with its line end, or not at all, by CsvRows).
        let cut = !text.is_empty() && !text.ends_with(b"\n");
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .from_reader(text.as_slice());
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| bad(e.to_string()))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut table = from_header(&header).map_err(bad)?;
        let width = header.len();
        let records: Vec<csv::StringRecord> = reader
            .records()
            .collect::<Result<_, _>>()
            .map_err(|e| bad(e.to_string()))?;
        let whole = records.len() - usize::from(cut && !records.is_empty());
        for (line, record) in records[..whole].iter().enumerate() {
            if record.len() != width {
                return Err(bad(format!(
                    "row {} has {} fields, the header {width}",
                    line + 1,
                    record.len()
                )));
            }
            let row = parse_row(&table, &header, record)
                .map_err(|e| bad(format!("row {}: {e}", line + 1)))?;
            table.rows.push(row);
        }
        table.sort();
        Ok(table)
    }
}

/// The parameter and figure columns of a header (figures hold a ':').
pub(crate) fn from_header(header: &[String]) -> Result<Table, String> {
    if header.len() < FIXED_COLUMNS.len() || header[..FIXED_COLUMNS.len()] != FIXED_COLUMNS {
        return Err(format!(
            "not a sweep table: its columns must start with {}",
            FIXED_COLUMNS.join(",")
        ));
    }
    let rest = &header[FIXED_COLUMNS.len()..];
    let (figures, parameters): (Vec<String>, Vec<String>) =
        rest.iter().cloned().partition(|c| c.contains(':'));
    Ok(Table {
        parameters,
        figures,
        rows: Vec::new(),
    })
}

fn parse_real(column: &str, text: &str) -> Result<f64, String> {
    text.parse::<f64>()
        .map_err(|_| format!("{column} = '{text}' is not a number"))
}

fn parse_row(table: &Table, header: &[String], record: &csv::StringRecord) -> Result<Row, String> {
    let field = |i: usize| record.get(i).unwrap_or("");
    let index = field(0)
        .parse::<u64>()
        .map_err(|_| format!("index = '{}' is not a whole number", field(0)))?;
    let status =
        Status::parse(field(1)).ok_or_else(|| format!("status = '{}' is unknown", field(1)))?;
    let optional = |i: usize, column: &str| -> Result<Option<f64>, String> {
        match field(i) {
            "" => Ok(None),
            t => parse_real(column, t).map(Some),
        }
    };
    let n = FIXED_COLUMNS.len();
    let mut row = Row {
        index,
        status,
        reason: Some(field(2).to_string()).filter(|s| !s.is_empty()),
        time_reached: optional(3, "time_reached")?,
        parameters: Vec::new(),
        figures: Vec::new(),
    };
    // Parameters and figures may be mixed in a file written elsewhere:
    // each column is what its name says.
    for (at, name) in header.iter().enumerate().skip(n) {
        if table.parameters.contains(name) {
            row.parameters
                .push((name.clone(), parse_real(name, field(at))?));
        } else {
            row.figures.push((name.clone(), optional(at, name)?));
        }
    }
    Ok(row)
}

/// `sweep.csv` written a row at a time and flushed after each, so that
/// an interrupted sweep keeps every row it finished.
pub struct CsvRows {
    out: BufWriter<File>,
    path: std::path::PathBuf,
    columns: usize,
}

impl CsvRows {
    /// A new file with the table's header.
    pub fn create(path: &Path, table: &Table) -> Result<Self, Error> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let mut w = Self {
            out: BufWriter::new(file),
            path: path.to_path_buf(),
            columns: table.columns().len(),
        };
        let header = table
            .columns()
            .iter()
            .map(|c| quoted(c))
            .collect::<Vec<_>>()
            .join(",");
        w.line(&header)?;
        Ok(w)
    }

    /// Append to an existing file whose header is the table's (checked by
    /// the caller with [`Table::read_csv`]); a last line cut short is
    /// ended first, so that it stays a line of its own (and is skipped
    /// on reading).
    pub fn append_to(path: &Path, table: &Table) -> Result<Self, Error> {
        let text = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        let mut w = Self {
            out: BufWriter::new(file),
            path: path.to_path_buf(),
            columns: table.columns().len(),
        };
        if text.last().is_some_and(|&b| b != b'\n') {
            w.line("")?;
        }
        Ok(w)
    }

    pub fn append(&mut self, row: &Row) -> Result<(), Error> {
        let mut fields: Vec<String> = Vec::with_capacity(self.columns);
        fields.push(row.index.to_string());
        fields.push(row.status.name().to_string());
        fields.push(row.reason.as_deref().map(quoted).unwrap_or_default());
        fields.push(row.time_reached.map(real_text).unwrap_or_default());
        fields.extend(row.parameters.iter().map(|(_, v)| real_text(*v)));
        fields.extend(
            row.figures
                .iter()
                .map(|(_, v)| v.map(real_text).unwrap_or_default()),
        );
        self.line(&fields.join(","))
    }

    fn line(&mut self, text: &str) -> Result<(), Error> {
        writeln!(self.out, "{text}")
            .and_then(|_| self.out.flush())
            .map_err(|e| Error::io(&self.path, e))
    }

    pub fn flush(&mut self) -> Result<(), Error> {
        self.out.flush().map_err(|e| Error::io(&self.path, e))
    }
}

/// A CSV field: quoted when it holds a separator, a quote or a line end
/// (an FMU's message may hold any of them).
fn quoted(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}
