//! The text of each results.csv column's last value, reused while the
//! value holds still: many columns (a de-energised coil, a closed
//! section, the phase) keep their bits for thousands of rows, and copying
//! their bytes costs a compare and a copy where formatting a real costs
//! tens of nanoseconds.

use std::fmt::Write as _;

/// zmij's longest real (`-2.2250738585072014e-308`); `NaN`, `inf`,
/// `-inf` and every i32 are shorter.
const LONGEST: usize = 24;

/// What a cell holds, bit for bit (so that 0.0 and -0.0, or two NaNs of
/// different payloads, are different values).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Value {
    Empty,
    Real(u64),
    Integer(i32),
}

#[derive(Debug, Clone, Copy)]
struct Cell {
    value: Value,
    len: u8,
    text: [u8; LONGEST],
}

impl Cell {
    const EMPTY: Cell = Cell {
        value: Value::Empty,
        len: 0,
        text: [0; LONGEST],
    };

    /// Append the text to `out`: all of `text` (a copy of fixed length,
    /// which compiles to a few moves instead of a call to memcpy), then
    /// cut back to the text's length.
    #[inline]
    fn append_to(&self, out: &mut Vec<u8>) {
        let end = out.len() + self.len as usize;
        out.extend_from_slice(&self.text);
        out.truncate(end);
    }

    fn keep(&mut self, value: Value, text: &str) {
        self.value = value;
        self.len = text.len() as u8;
        self.text[..text.len()].copy_from_slice(text.as_bytes());
    }
}

/// One cached cell per column, in column order.
#[derive(Debug, Default)]
pub struct Cells {
    cells: Vec<Cell>,
}

impl Cells {
    /// For `columns` columns (more are added as they are first written).
    pub fn new(columns: usize) -> Self {
        Self {
            cells: vec![Cell::EMPTY; columns],
        }
    }

    #[inline]
    fn cell(&mut self, column: usize) -> &mut Cell {
        if column >= self.cells.len() {
            self.grow(column);
        }
        &mut self.cells[column]
    }

    #[cold]
    fn grow(&mut self, column: usize) {
        self.cells.resize(column + 1, Cell::EMPTY);
    }

    /// Append real `x` of `column` to `out` as [`format_real`] writes it.
    #[inline]
    pub fn real(&mut self, column: usize, x: f64, out: &mut Vec<u8>) {
        let value = Value::Real(x.to_bits());
        let cell = self.cell(column);
        if cell.value != value {
            format_into(cell, x);
        }
        cell.append_to(out);
    }

    /// Append integer `i` of `column` to `out` in decimal.
    #[inline]
    pub fn integer(&mut self, column: usize, i: i32, out: &mut Vec<u8>) {
        let value = Value::Integer(i);
        let cell = self.cell(column);
        if cell.value != value {
            let mut s = String::with_capacity(LONGEST);
            let _ = write!(s, "{i}");
            cell.keep(value, &s);
        }
        cell.append_to(out);
    }
}

/// Out of line, so that the path of a value that held still stays short.
#[inline(never)]
fn format_into(cell: &mut Cell, x: f64) {
    let value = Value::Real(x.to_bits());
    if x.is_finite() {
        cell.keep(value, zmij::Buffer::new().format_finite(x));
    } else {
        let mut s = String::new();
        format_real(x, &mut s);
        cell.keep(value, &s);
    }
}

/// Reals in the shortest text that reads back to the same bits (zmij:
/// plain decimals for moderate magnitudes, an exponent for very small or
/// large ones; `NaN`, `inf`, `-inf` as Rust writes them).
pub fn format_real(x: f64, out: &mut String) {
    if x.is_finite() {
        out.push_str(zmij::Buffer::new().format_finite(x));
    } else {
        let _ = write!(out, "{x}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn written(cells: &mut Cells, column: usize, x: f64) -> String {
        let mut out = Vec::new();
        cells.real(column, x, &mut out);
        String::from_utf8(out).unwrap()
    }

    fn formatted(x: f64) -> String {
        let mut s = String::new();
        format_real(x, &mut s);
        s
    }

    #[test]
    fn a_cell_writes_what_format_real_writes_whatever_it_held_before() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1,
            -1.0 / 3.0,
            5e-324,
            -2.2250738585072014e-308,
            1e300,
            f64::MAX,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut cells = Cells::default();
        // Every value after every other in one column, each twice (the
        // second time from the cache).
        for &a in &values {
            for &b in &values {
                for x in [a, a, b, b] {
                    assert_eq!(written(&mut cells, 3, x), formatted(x), "{a} then {b}");
                }
            }
        }
    }

    #[test]
    fn zero_and_negative_zero_are_different_values() {
        let mut cells = Cells::default();
        assert_eq!(written(&mut cells, 0, 0.0), "0.0");
        assert_eq!(written(&mut cells, 0, -0.0), "-0.0");
        assert_eq!(written(&mut cells, 0, 0.0), "0.0");
    }

    #[test]
    fn a_real_and_an_integer_of_the_same_bits_do_not_share_text() {
        let mut cells = Cells::default();
        let mut out = Vec::new();
        cells.integer(0, 0, &mut out);
        cells.real(0, 0.0, &mut out);
        cells.integer(0, -7, &mut out);
        cells.integer(0, i32::MIN, &mut out);
        assert_eq!(String::from_utf8(out).unwrap(), "00.0-7-2147483648");
    }

    #[test]
    fn columns_keep_their_own_text() {
        let mut cells = Cells::default();
        assert_eq!(written(&mut cells, 0, 1.5), "1.5");
        assert_eq!(written(&mut cells, 1, 2.5), "2.5");
        assert_eq!(written(&mut cells, 0, 1.5), "1.5");
    }
}
