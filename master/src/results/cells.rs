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

    fn keep(&mut self, value: Value, text: &str) {
        self.value = value;
        self.len = text.len() as u8;
        self.text[..text.len()].copy_from_slice(text.as_bytes());
    }
}

/// The row being written: its text in a buffer of fixed length (a cell is
/// copied as a whole `LONGEST` bytes at its place, with one bounds check
/// and no capacity logic), and the cached cell of each column.
#[derive(Debug, Default)]
pub struct Row {
    cells: Vec<Cell>,
    text: Vec<u8>,
    len: usize,
}

impl Row {
    /// For `columns` columns (more are added as they are first written).
    pub fn new(columns: usize) -> Self {
        Self {
            cells: vec![Cell::EMPTY; columns],
            text: vec![0; columns * (LONGEST + 1) + 1],
            len: 0,
        }
    }

    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The row so far.
    pub fn as_bytes(&self) -> &[u8] {
        &self.text[..self.len]
    }

    /// Room for `n` more bytes.
    #[inline]
    fn room(&mut self, n: usize) {
        if self.len + n > self.text.len() {
            self.grow(self.len + n);
        }
    }

    #[cold]
    fn grow(&mut self, len: usize) {
        self.text.resize(len.max(2 * self.text.len()), 0);
    }

    /// Append `bytes` as they are.
    pub fn raw(&mut self, bytes: &[u8]) {
        self.room(bytes.len());
        self.text[self.len..self.len + bytes.len()].copy_from_slice(bytes);
        self.len += bytes.len();
    }

    #[inline]
    fn cell(&mut self, column: usize) -> &mut Cell {
        if column >= self.cells.len() {
            self.grow_cells(column);
        }
        &mut self.cells[column]
    }

    #[cold]
    fn grow_cells(&mut self, column: usize) {
        self.cells.resize(column + 1, Cell::EMPTY);
    }

    /// Append the text of `column`'s cell, after a comma unless it is the
    /// first column: one window of `LONGEST + 1` bytes, one bounds check.
    /// The comma is always stored at the window's start and the text after
    /// it or over it, so that no branch decides where the text goes.
    #[inline(always)]
    fn put(&mut self, column: usize) {
        self.room(LONGEST + 1);
        let cell = &self.cells[column];
        let comma = usize::from(column > 0);
        let window = &mut self.text[self.len..self.len + LONGEST + 1];
        window[0] = b',';
        window[comma..comma + LONGEST].copy_from_slice(&cell.text);
        self.len += comma + cell.len as usize;
    }

    /// Append real `x` as column `column`, as [`format_real`] writes it.
    #[inline]
    pub fn real(&mut self, column: usize, x: f64) {
        let value = Value::Real(x.to_bits());
        let cell = self.cell(column);
        if cell.value != value {
            format_into(cell, x);
        }
        self.put(column);
    }

    /// Append integer `i` as column `column`, in decimal.
    #[inline]
    pub fn integer(&mut self, column: usize, i: i32) {
        let value = Value::Integer(i);
        let cell = self.cell(column);
        if cell.value != value {
            let mut s = String::with_capacity(LONGEST);
            let _ = write!(s, "{i}");
            cell.keep(value, &s);
        }
        self.put(column);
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

    fn written(row: &mut Row, column: usize, x: f64) -> String {
        row.clear();
        row.real(column, x);
        String::from_utf8(row.as_bytes().to_vec()).unwrap()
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
        let mut row = Row::new(1);
        // Every value after every other in one column, each twice (the
        // second time from the cache).
        for &a in &values {
            for &b in &values {
                for x in [a, a, b, b] {
                    assert_eq!(written(&mut row, 0, x), formatted(x), "{a} then {b}");
                }
            }
        }
    }

    #[test]
    fn zero_and_negative_zero_are_different_values() {
        let mut row = Row::new(1);
        assert_eq!(written(&mut row, 0, 0.0), "0.0");
        assert_eq!(written(&mut row, 0, -0.0), "-0.0");
        assert_eq!(written(&mut row, 0, 0.0), "0.0");
    }

    #[test]
    fn a_real_and_an_integer_of_the_same_bits_do_not_share_text() {
        let mut row = Row::new(1);
        row.integer(0, 0);
        row.real(0, 0.0);
        row.integer(0, -7);
        row.integer(0, i32::MIN);
        assert_eq!(row.as_bytes(), b"00.0-7-2147483648");
    }

    #[test]
    fn columns_keep_their_own_text_after_a_comma() {
        let mut row = Row::new(2);
        for _ in 0..2 {
            row.clear();
            row.real(0, 1.5);
            row.real(1, -2.5e-300);
            row.integer(2, 42);
            assert_eq!(row.as_bytes(), b"1.5,-2.5e-300,42");
        }
    }

    #[test]
    fn a_row_longer_than_its_columns_foresaw_grows() {
        let mut row = Row::new(1);
        let text = "x".repeat(1000);
        row.real(0, -f64::MAX);
        row.raw(text.as_bytes());
        for k in 1..50 {
            row.real(k, -2.2250738585072014e-308);
        }
        let expected = format!(
            "{}{text}{}",
            formatted(-f64::MAX),
            ",-2.2250738585072014e-308".repeat(49)
        );
        assert_eq!(row.as_bytes(), expected.as_bytes());
    }
}
