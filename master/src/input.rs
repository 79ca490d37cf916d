//! Input signals from a table (`--input FILE`): a CSV whose first column
//! is the time and whose other columns name inputs (or tunable
//! parameters), as FMPy's `simulate_fmu(input=...)` and fmusim take it.
//!
//! The value given to an instance at communication point `t` is the
//! table's value at `t`, held over the step (no input derivatives are
//! set), sampled as FMPy samples it with `after_event`:
//! - continuous Real variables: linear between the two rows around `t`;
//! - everything else (discrete or tunable Reals, Integers, Booleans,
//!   Enumerations): the last row at or before `t`;
//! - before the first row and after the last: the first and last values;
//! - two rows with the same time are a jump: from that time on, the
//!   second value.
//!
//! FMPy also adds communication points at such jumps when the FMU can
//! change its step; the master keeps its fixed step, so a jump between
//! two communication points reaches the FMU at the next one.

use std::os::raw::c_int;
use std::path::{Path, PathBuf};

use fmi2::model_description::{Causality, Variability, VariableKind};

use crate::graph::{Port, ValueKind};
use crate::import::kind_of;
use crate::simulator::Simulator;
use crate::wiring::Wiring;
use crate::Error;

/// The table: a time column and named value columns, read whole.
#[derive(Debug, Clone, PartialEq)]
pub struct InputTable {
    pub path: PathBuf,
    /// The header's names after the time column.
    pub names: Vec<String>,
    pub time: Vec<f64>,
    /// `columns[k][row]`, for `names[k]`.
    pub columns: Vec<Vec<f64>>,
}

/// How a column is sampled between its rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    Linear,
    Hold,
}

/// As Python's `math.isclose` with its defaults, which FMPy uses to tell
/// "at a row" from "between rows".
fn is_close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

impl InputTable {
    pub fn read(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, path)
    }

    /// The CSV text of `path`: a header, then one row of numbers per line
    /// (`true`/`false` for Booleans); blank lines and lines starting with
    /// `#` are skipped.
    pub fn parse(text: &str, path: &Path) -> Result<Self, Error> {
        let at = |line: usize, what: String| {
            Error::system(format!(
                "input file {}, line {line}: {what}",
                path.display()
            ))
        };
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let Some((header_line, header)) = lines.next() else {
            return Err(Error::system(format!(
                "input file {}: empty (expected a header: time,variable,...)",
                path.display()
            )));
        };
        let names: Vec<String> = header
            .split(',')
            .map(|n| n.trim().trim_matches('"').to_string())
            .collect();
        if names.len() < 2 {
            return Err(at(
                header_line,
                format!("header '{header}' names no variable after the time column"),
            ));
        }
        for (k, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(at(header_line, format!("column {} has no name", k + 1)));
            }
            if names[..k].contains(n) {
                return Err(at(header_line, format!("column '{n}' appears twice")));
            }
        }
        let mut time = Vec::new();
        let mut columns = vec![Vec::new(); names.len() - 1];
        for (line, row) in lines {
            let cells: Vec<&str> = row.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(at(
                    line,
                    format!(
                        "{} value(s), but the header has {} columns",
                        cells.len(),
                        names.len()
                    ),
                ));
            }
            let mut values = cells.iter().zip(&names).map(|(cell, name)| {
                number(cell)
                    .ok_or_else(|| at(line, format!("column '{name}': '{cell}' is not a number")))
            });
            let t = values.next().expect("two columns or more")?;
            if !t.is_finite() {
                return Err(at(line, format!("time {t} is not finite")));
            }
            if let Some(&last) = time.last() {
                if t < last {
                    return Err(at(
                        line,
                        format!("time {t} is before the previous row's {last}: rows must be in time order"),
                    ));
                }
            }
            time.push(t);
            for (column, v) in columns.iter_mut().zip(values) {
                column.push(v?);
            }
        }
        if time.is_empty() {
            return Err(at(header_line, "a header but no rows".into()));
        }
        Ok(Self {
            path: path.to_path_buf(),
            names: names[1..].to_vec(),
            time,
            columns,
        })
    }

    /// Column `k` at time `t`.
    pub fn sample(&self, k: usize, t: f64, how: Interpolation) -> f64 {
        let (time, values) = (&self.time, &self.columns[k]);
        let n = time.len();
        if n == 1 {
            return values[0];
        }
        // The first row at or after t.
        let i0 = time.partition_point(|&r| r < t);
        if i0 == 0 {
            return values[0];
        }
        if i0 == n {
            return values[n - 1];
        }
        match how {
            Interpolation::Hold => {
                let mut i = i0 - 1;
                while i + 1 < n && (time[i + 1] < t || is_close(t, time[i + 1])) {
                    i += 1;
                }
                values[i]
            }
            Interpolation::Linear => {
                if is_close(t, time[i0]) && i0 + 1 < n && is_close(time[i0], time[i0 + 1]) {
                    // At a jump: the value after it.
                    let mut i = i0;
                    while i + 1 < n && is_close(time[i], time[i + 1]) {
                        i += 1;
                    }
                    return values[i];
                }
                let (t0, t1) = (time[i0 - 1], time[i0]);
                let w0 = (t1 - t) / (t1 - t0);
                w0 * values[i0 - 1] + (1.0 - w0) * values[i0]
            }
        }
    }
}

/// One column of the table, bound to the variable it names.
#[derive(Debug, Clone, PartialEq)]
pub struct InputSignal {
    pub port: Port,
    pub kind: ValueKind,
    pub how: Interpolation,
    /// Index in [`InputTable::names`].
    pub column: usize,
    /// `instance.variable`.
    pub label: String,
}

/// A table bound to the variables of a system.
#[derive(Debug, Clone, PartialEq)]
pub struct Inputs {
    pub table: InputTable,
    pub signals: Vec<InputSignal>,
}

impl Inputs {
    /// Bind every column of `table` to the variable it names:
    /// `instance.variable`, or, in a system of one instance, the bare
    /// variable name (as FMPy's and fmusim's files have them). Each must
    /// be an unconnected input or a tunable parameter, not a String, and
    /// an Integer or Boolean column must hold whole numbers (0 or 1).
    pub fn bind(table: InputTable, wiring: &Wiring) -> Result<Self, Error> {
        let file = table.path.display().to_string();
        let mut signals = Vec::with_capacity(table.names.len());
        for (column, name) in table.names.iter().enumerate() {
            let context = format!("input file {file}, column '{name}'");
            let single = match wiring.nodes.as_slice() {
                [only] => only
                    .fmu
                    .variable(name)
                    .map(|(index, _)| crate::wiring::VarRef { instance: 0, index }),
                _ => None,
            };
            let r = match single {
                Some(r) => r,
                None => wiring.lookup(name, &context)?,
            };
            let v = wiring.var(r);
            let label = wiring.name(r);
            let tunable =
                v.causality == Causality::Parameter && v.variability == Variability::Tunable;
            if v.causality != Causality::Input && !tunable {
                return Err(Error::system(format!(
                    "{context}: {label} is neither an input nor a tunable parameter"
                )));
            }
            if wiring.links.iter().any(|l| l.to == r) {
                return Err(Error::system(format!(
                    "{context}: {label} is connected; a connected input takes its value from the connection"
                )));
            }
            let values = &table.columns[column];
            let kind = match kind_of(v) {
                VariableKind::Real => ValueKind::Real,
                VariableKind::Integer | VariableKind::Enumeration => {
                    whole(
                        values,
                        i32::MIN as f64,
                        i32::MAX as f64,
                        &context,
                        "an Integer",
                    )?;
                    ValueKind::Integer
                }
                VariableKind::Boolean => {
                    whole(
                        values,
                        0.0,
                        1.0,
                        &context,
                        "a Boolean (0, 1, false or true)",
                    )?;
                    ValueKind::Boolean
                }
                VariableKind::String => {
                    return Err(Error::system(format!(
                        "{context}: {label} is a String; input files carry numbers only"
                    )))
                }
            };
            let how = if kind == ValueKind::Real && v.variability == Variability::Continuous {
                Interpolation::Linear
            } else {
                Interpolation::Hold
            };
            signals.push(InputSignal {
                port: Port {
                    instance: r.instance,
                    vr: v.value_reference,
                },
                kind,
                how,
                column,
                label,
            });
        }
        Ok(Self { table, signals })
    }

    /// Set the table's values at `t` on the instances `due` says (those
    /// that start a step at `t`, or all before initialization).
    pub fn apply<S: Simulator>(
        &self,
        t: f64,
        simulators: &mut [S],
        due: impl Fn(usize) -> bool,
    ) -> Result<(), Error> {
        for s in self.signals.iter().filter(|s| due(s.port.instance)) {
            let x = self.table.sample(s.column, t, s.how);
            let sim = &mut simulators[s.port.instance];
            let vr = [s.port.vr];
            let result = match s.kind {
                ValueKind::Real => sim.set_real(&vr, &[x]),
                ValueKind::Integer => sim.set_integer(&vr, &[x as i32]),
                ValueKind::Boolean => sim.set_boolean(&vr, &[(x != 0.0) as c_int]),
            };
            result.map_err(|e| {
                e.with_detail(format!(
                    "setting {} = {x} from the input file at t = {}",
                    s.label,
                    fmi2::model_description::format_real(t)
                ))
            })?;
        }
        Ok(())
    }
}

/// Every value of a column is a whole number in `min ..= max`.
fn whole(values: &[f64], min: f64, max: f64, context: &str, what: &str) -> Result<(), Error> {
    match values
        .iter()
        .find(|&&x| x.fract() != 0.0 || !(min..=max).contains(&x))
    {
        Some(x) => Err(Error::system(format!("{context}: {x} is not {what} value"))),
        None => Ok(()),
    }
}

/// A cell as a number; `true` and `false` as 1 and 0.
fn number(cell: &str) -> Option<f64> {
    match cell.trim_matches('"') {
        c if c.eq_ignore_ascii_case("true") => Some(1.0),
        c if c.eq_ignore_ascii_case("false") => Some(0.0),
        c => c.parse().ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> InputTable {
        InputTable::parse(text, Path::new("in.csv")).unwrap()
    }

    fn error(text: &str) -> String {
        InputTable::parse(text, Path::new("in.csv"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn linear_between_rows_and_held_outside_them() {
        // FMPy's own example: columns (0, 0, 3, 3) and (-1, 0, 1, 2) at
        // t = 0, 1, 2, 3.
        let t = table("time,a,b\n0,0,-1\n1,0,0\n2,3,1\n3,3,2\n");
        let lin = Interpolation::Linear;
        assert_eq!(
            (t.sample(0, -1.0, lin), t.sample(1, -1.0, lin)),
            (0.0, -1.0)
        );
        assert_eq!((t.sample(0, 1.0, lin), t.sample(1, 1.0, lin)), (0.0, 0.0));
        assert_eq!((t.sample(0, 1.5, lin), t.sample(1, 1.5, lin)), (1.5, 0.5));
        assert_eq!((t.sample(0, 4.0, lin), t.sample(1, 4.0, lin)), (3.0, 2.0));
    }

    #[test]
    fn a_held_column_keeps_the_last_row_at_or_before_the_time() {
        let t = table("time,n\n0,1\n1,2\n2,5\n");
        let hold = Interpolation::Hold;
        assert_eq!(t.sample(0, 0.999, hold), 1.0);
        assert_eq!(t.sample(0, 1.0, hold), 2.0);
        assert_eq!(t.sample(0, 1.5, hold), 2.0);
        assert_eq!(t.sample(0, 7.0, hold), 5.0);
        assert_eq!(t.sample(0, -1.0, hold), 1.0);
    }

    #[test]
    fn two_rows_at_one_time_are_a_jump_taken_at_that_time() {
        let t = table("time,u,b\n0,0,false\n0.5,0,false\n0.5,1,true\n1,1,true\n");
        for how in [Interpolation::Linear, Interpolation::Hold] {
            assert_eq!(t.sample(0, 0.25, how), 0.0, "{how:?}");
            assert_eq!(t.sample(0, 0.5, how), 1.0, "{how:?}");
            assert_eq!(t.sample(1, 0.5, how), 1.0, "{how:?}");
            assert_eq!(t.sample(1, 0.4999, how), 0.0, "{how:?}");
        }
    }

    #[test]
    fn a_single_row_is_a_constant() {
        let t = table("time,u\n0.3,7\n");
        assert_eq!(t.sample(0, 0.0, Interpolation::Linear), 7.0);
        assert_eq!(t.sample(0, 9.0, Interpolation::Linear), 7.0);
    }

    #[test]
    fn quoted_names_comments_and_blank_lines_are_read() {
        let t = table("# from a tool\n\"time\",\"u\"\n\n0,1\n# a note\n1,2\n");
        assert_eq!(t.names, ["u"]);
        assert_eq!(t.time, [0.0, 1.0]);
        assert_eq!(t.columns, [vec![1.0, 2.0]]);
    }

    #[test]
    fn malformed_tables_are_refused_naming_line_and_column() {
        assert!(error("").contains("empty"), "{}", error(""));
        assert!(error("time\n0\n").contains("names no variable"));
        assert!(error("time,u\n").contains("a header but no rows"));
        let e = error("time,u\n0,1\n1,x\n");
        assert!(e.contains("line 3: column 'u': 'x' is not a number"), "{e}");
        let e = error("time,u\n0,1\n1\n");
        assert!(
            e.contains("line 3: 1 value(s), but the header has 2 columns"),
            "{e}"
        );
        let e = error("time,u\n1,1\n0,2\n");
        assert!(
            e.contains("line 3: time 0 is before the previous row's 1"),
            "{e}"
        );
        assert!(error("time,u,u\n0,1,2\n").contains("column 'u' appears twice"));
        assert!(error("time,u\nnan,1\n").contains("is not finite"));
    }
}
