//! `sweep.json`: how many runs ended how, the done rate, the quantiles of
//! every figure, and the same against each varied parameter in bins.
//!
//! Quantiles are those of NumPy's default (`method="linear"`, Hyndman and
//! Fan's type 7): for `n` sorted values `x[0..n]` and a probability `p`,
//! `h = (n - 1) p`, and the quantile is `x[floor h] + (h - floor h) *
//! (x[floor h + 1] - x[floor h])`. A figure's quantiles are over the rows
//! that have a value of it (runs that ended `done`; a gross error only
//! where a trial was accepted).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use pneutronic::Error;

use crate::row::{Row, Status};

/// The probabilities reported.
pub const PROBABILITIES: [f64; 5] = [0.05, 0.25, 0.5, 0.75, 0.95];

/// The figure whose mean over all runs is the done rate.
pub const DONE_FIGURE: &str = "positioning:done";

/// Type-7 quantile of sorted, non-empty `x`.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    assert!(!sorted.is_empty(), "quantile of no values");
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The distribution of one figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantiles {
    /// How many rows have a value.
    pub n: usize,
    pub min: f64,
    /// At [`PROBABILITIES`]: q05, q25, median, q75, q95.
    pub q05: f64,
    pub q25: f64,
    pub median: f64,
    pub q75: f64,
    pub q95: f64,
    pub max: f64,
    pub mean: f64,
}

impl Quantiles {
    /// `None` for no values.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let mut x: Vec<f64> = values.into_iter().filter(|v| !v.is_nan()).collect();
        if x.is_empty() {
            return None;
        }
        x.sort_by(f64::total_cmp);
        let q = PROBABILITIES.map(|p| quantile(&x, p));
        Some(Self {
            n: x.len(),
            min: x[0],
            q05: q[0],
            q25: q[1],
            median: q[2],
            q75: q[3],
            q95: q[4],
            max: x[x.len() - 1],
            mean: x.iter().sum::<f64>() / x.len() as f64,
        })
    }
}

/// A group of rows: their count, statuses, done rate and figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    pub runs: usize,
    /// `done`, `failed`, `error`: how many rows have each status.
    pub status: BTreeMap<String, usize>,
    /// The share of all runs of the group that positioned (`positioning:
    /// done` = 1); `None` without the positioning figures.
    pub done_rate: Option<f64>,
    /// Quantiles of each figure with at least one value.
    pub figures: BTreeMap<String, Quantiles>,
}

impl Group {
    pub fn of(rows: &[&Row]) -> Self {
        let mut status: BTreeMap<String, usize> = Status::ALL
            .iter()
            .map(|s| (s.name().to_string(), 0))
            .collect();
        for r in rows {
            *status.entry(r.status.name().to_string()).or_default() += 1;
        }
        let names: Vec<&String> = rows
            .first()
            .map(|r| r.figures.iter().map(|(n, _)| n).collect())
            .unwrap_or_default();
        let done_rate = names.iter().any(|n| n.as_str() == DONE_FIGURE).then(|| {
            let done = rows
                .iter()
                .filter(|r| r.figure(DONE_FIGURE) == Some(1.0))
                .count();
            done as f64 / rows.len().max(1) as f64
        });
        let figures = names
            .iter()
            .filter_map(|n| {
                Quantiles::of(rows.iter().filter_map(|r| r.figure(n))).map(|q| ((*n).clone(), q))
            })
            .collect();
        Self {
            runs: rows.len(),
            status,
            done_rate,
            figures,
        }
    }
}

/// The rows of one bin of a parameter: `low <= value < high` (the last
/// bin includes its `high`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bin {
    pub low: f64,
    pub high: f64,
    #[serde(flatten)]
    pub group: Group,
}

/// Everything `sweep.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// How quantiles are computed (see the module documentation).
    pub quantile_definition: &'static str,
    #[serde(flatten)]
    pub all: Group,
    /// Per varied parameter: its range cut into equal-width bins.
    pub by_parameter: BTreeMap<String, Vec<Bin>>,
}

/// Bins per parameter in [`summarise`].
pub const BINS: usize = 4;

/// The summary of a sweep's rows.
pub fn summarise(rows: &[Row]) -> Summary {
    summarise_in(rows, BINS)
}

/// ... with `bins` bins per parameter (a parameter taking fewer distinct
/// values gets one bin per value).
pub fn summarise_in(rows: &[Row], bins: usize) -> Summary {
    let all: Vec<&Row> = rows.iter().collect();
    let names: Vec<String> = rows
        .first()
        .map(|r| r.parameters.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    let by_parameter = names
        .iter()
        .map(|n| (n.clone(), binned(&all, n, bins)))
        .collect();
    Summary {
        quantile_definition: "linear interpolation between order statistics (NumPy's default, \
                              Hyndman & Fan type 7) over the rows that have the figure",
        all: Group::of(&all),
        by_parameter,
    }
}

/// `rows` in bins of parameter `name`.
pub fn binned(rows: &[&Row], name: &str, bins: usize) -> Vec<Bin> {
    let values: Vec<f64> = rows.iter().filter_map(|r| r.parameter(name)).collect();
    let mut distinct = values.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.is_empty() {
        return Vec::new();
    }
    // Few distinct values (a grid axis): one bin per value.
    let edges: Vec<(f64, f64)> = if distinct.len() <= bins {
        distinct.iter().map(|&v| (v, v)).collect()
    } else {
        let (lo, hi) = (distinct[0], distinct[distinct.len() - 1]);
        (0..bins)
            .map(|k| {
                let edge = |k: usize| {
                    if k == bins {
                        hi
                    } else {
                        lo + (hi - lo) * k as f64 / bins as f64
                    }
                };
                (edge(k), edge(k + 1))
            })
            .collect()
    };
    let last = edges.len() - 1;
    edges
        .iter()
        .enumerate()
        .map(|(k, &(low, high))| {
            let inside: Vec<&Row> = rows
                .iter()
                .copied()
                .filter(|r| {
                    r.parameter(name).is_some_and(|v| {
                        if low == high {
                            v == low
                        } else {
                            v >= low && (v < high || (k == last && v <= high))
                        }
                    })
                })
                .collect();
            Bin {
                low,
                high,
                group: Group::of(&inside),
            }
        })
        .collect()
}

impl Summary {
    /// Write `path` (JSON).
    pub fn write(&self, path: &Path) -> Result<(), Error> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::system(format!("{}: {e}", path.display())))?;
        std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_numpy_linear() {
        // numpy.quantile([1, 2, 3, 4, 10], [0.05, 0.25, 0.5, 0.75, 0.95]):
        // h = 4p: 0.2 -> 1.2; 1 -> 2; 2 -> 3; 3 -> 4; 3.8 -> 4 + 0.8 * 6.
        let q = Quantiles::of([10.0, 3.0, 1.0, 4.0, 2.0]).unwrap();
        assert_eq!((q.min, q.max, q.n), (1.0, 10.0, 5));
        assert!((q.q05 - 1.2).abs() < 1e-12);
        assert_eq!((q.q25, q.median, q.q75), (2.0, 3.0, 4.0));
        assert!((q.q95 - 8.8).abs() < 1e-12);
        assert_eq!(q.mean, 4.0);
    }

    #[test]
    fn a_single_value_is_every_quantile() {
        let q = Quantiles::of([0.5]).unwrap();
        assert_eq!([q.min, q.q05, q.median, q.q95, q.max], [0.5; 5]);
        assert!(Quantiles::of([]).is_none());
    }
}
