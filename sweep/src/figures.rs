//! The sweep's figures as PNG files, in the style of the paper crate's
//! (plotters, DejaVu Sans registered by it):
//! - a histogram of each error figure (the positioning's final and gross
//!   error in mm; without the positioning, of every figure);
//! - per varied parameter, the done rate of each bin (the summary's bins)
//!   above the trials of each run against the parameter's value (without
//!   the positioning: the share of runs ending `done`, and the first
//!   figure).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use pneutronic::Error;
use pneutronic_paper::figures::{register_font, FONT, SIZE};

use crate::row::Status;
use crate::summary::Summary;
use crate::table::Table;

type DrawResult = Result<(), Box<dyn std::error::Error>>;

const BLUE: RGBColor = RGBColor(49, 130, 189);
const ORANGE: RGBColor = RGBColor(230, 85, 13);
const RED: RGBColor = RGBColor(200, 0, 0);

/// Bars of the histograms.
const HISTOGRAM_BARS: usize = 20;

fn failed(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::io(
        path,
        std::io::Error::other(format!("drawing the figure failed: {e}")),
    )
}

/// A file name from a column name (`positioning:final_error_m` ->
/// `positioning-final_error_m`).
fn file_stem(column: &str) -> String {
    column
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// The figures histogrammed, each with its axis label and the factor to
/// that axis's unit.
fn histogrammed(table: &Table) -> Vec<(String, String, f64)> {
    let positioning = ["positioning:final_error_m", "positioning:gross_error_m"];
    if positioning
        .iter()
        .all(|p| table.figures.iter().any(|f| f == p))
    {
        return vec![
            (
                positioning[0].into(),
                "final error |y_load - y_p| [mm]".into(),
                1e3,
            ),
            (
                positioning[1].into(),
                "gross (pneumatic) error |eps_p*| [mm]".into(),
                1e3,
            ),
        ];
    }
    table
        .figures
        .iter()
        .map(|f| (f.clone(), f.clone(), 1.0))
        .collect()
}

/// Draw every figure into `dir`; the paths written.
pub fn draw_all(table: &Table, summary: &Summary, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    register_font();
    let mut written = Vec::new();
    if table.rows.is_empty() {
        return Ok(written);
    }
    for (column, label, factor) in histogrammed(table) {
        let values: Vec<f64> = table
            .rows
            .iter()
            .filter_map(|r| r.figure(&column))
            .map(|v| v * factor)
            .collect();
        if values.is_empty() {
            continue;
        }
        let path = dir.join(format!("sweep-histogram-{}.png", file_stem(&column)));
        histogram(&values, &label, table.rows.len(), &path).map_err(|e| failed(&path, e))?;
        written.push(path);
    }
    for name in &table.parameters {
        let path = dir.join(format!("sweep-by-{}.png", file_stem(name)));
        by_parameter(table, summary, name, &path).map_err(|e| failed(&path, e))?;
        written.push(path);
    }
    Ok(written)
}

fn histogram(values: &[f64], label: &str, runs: usize, path: &Path) -> DrawResult {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let width = if hi > lo {
        (hi - lo) / HISTOGRAM_BARS as f64
    } else {
        lo.abs().max(1e-12)
    };
    let mut counts = [0usize; HISTOGRAM_BARS];
    for v in values {
        let k = (((v - lo) / width) as usize).min(HISTOGRAM_BARS - 1);
        counts[k] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1) as f64 * 1.1;
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(
        &format!("{label}: {} of {runs} runs have a value", values.len()),
        (FONT, 24),
    )?;
    let x1 = lo + width * HISTOGRAM_BARS as f64;
    let mut c = ChartBuilder::on(&root)
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(lo..x1, 0.0..top)?;
    c.configure_mesh()
        .x_desc(label)
        .y_desc("runs")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()?;
    c.draw_series(counts.iter().enumerate().map(|(k, &n)| {
        let x0 = lo + width * k as f64;
        Rectangle::new([(x0, 0.0), (x0 + width, n as f64)], BLUE.filled())
    }))?;
    root.present()?;
    Ok(())
}

fn by_parameter(table: &Table, summary: &Summary, name: &str, path: &Path) -> DrawResult {
    let bins = summary.by_parameter.get(name).cloned().unwrap_or_default();
    let positioning = table.figures.iter().any(|f| f == "positioning:trials");
    let (figure, figure_label) = if positioning {
        ("positioning:trials".to_string(), "trials".to_string())
    } else {
        let f = table.figures.first().cloned().unwrap_or_default();
        (f.clone(), f)
    };
    let points: Vec<(f64, f64, bool)> = table
        .rows
        .iter()
        .filter_map(|r| {
            let x = r.parameter(name)?;
            let y = r.figure(&figure)?;
            let done = if positioning {
                r.figure("positioning:done") == Some(1.0)
            } else {
                r.status == Status::Done
            };
            Some((x, y, done))
        })
        .collect();
    let xs: Vec<f64> = table
        .rows
        .iter()
        .filter_map(|r| r.parameter(name))
        .collect();
    let (mut x0, mut x1) = pneutronic_paper::figures::range(xs.iter().copied(), 0.03);
    if bins.len() == 1 {
        (x0, x1) = (bins[0].low - 1.0, bins[0].high + 1.0);
    }
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(&format!("Against {name}"), (FONT, 24))?;
    let (upper, lower) = root.split_vertically(SIZE.1 as i32 * 2 / 5);
    let rate_label = if positioning {
        "positioning done rate"
    } else {
        "share of runs done"
    };
    let mut c = ChartBuilder::on(&upper)
        .margin(20)
        .x_label_area_size(30)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, 0.0..1.05)?;
    c.configure_mesh()
        .y_desc(rate_label)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()?;
    c.draw_series(bins.iter().filter(|b| b.group.runs > 0).map(|b| {
        let rate = if positioning {
            b.group.done_rate.unwrap_or(0.0)
        } else {
            b.group.status.get("done").copied().unwrap_or(0) as f64 / b.group.runs as f64
        };
        let (l, h) = if b.low == b.high {
            let w = (x1 - x0) * 0.02;
            (b.low - w, b.high + w)
        } else {
            (b.low, b.high)
        };
        Rectangle::new([(l, 0.0), (h, rate)], BLUE.mix(0.6).filled())
    }))?;
    let (y0, y1) = pneutronic_paper::figures::range(points.iter().map(|p| p.1), 0.08);
    let mut c = ChartBuilder::on(&lower)
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    c.configure_mesh()
        .x_desc(name)
        .y_desc(&figure_label)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()?;
    c.draw_series(
        points
            .iter()
            .map(|&(x, y, done)| Circle::new((x, y), 5, if done { ORANGE } else { RED }.filled())),
    )?;
    root.present()?;
    Ok(())
}
