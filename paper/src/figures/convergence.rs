//! The convergence of the coupling algorithms: the co-simulation's gap to
//! the monolithic reference against the communication step, log-log, one
//! line per algorithm (from the study in `reference.json`). A line of
//! slope 1 is a first-order coupling error, of slope 2 a second-order one.

use std::path::Path;

use plotters::prelude::*;

use super::{failed, legend, log_tick_label, register_font, DrawResult, FONT, SIZE};
use pneutronic::Error;

/// One point: algorithm, communication step [s], gap [m].
pub type Point = (String, f64, f64);

/// One colour per algorithm of the study (seven), none repeated.
const COLOURS: [RGBColor; 7] = [
    RGBColor(49, 130, 189),
    RGBColor(230, 85, 13),
    RGBColor(49, 163, 84),
    RGBColor(117, 107, 177),
    RGBColor(200, 0, 0),
    RGBColor(90, 90, 90),
    RGBColor(23, 190, 207),
];

/// Draw `points` (gaps that are not > 0 cannot be shown on a log axis and
/// are left out) into `path`, titled with `what` the gap is.
pub fn draw(points: &[Point], what: &str, path: &Path) -> Result<(), Error> {
    register_font();
    let shown: Vec<&Point> = points.iter().filter(|p| p.1 > 0.0 && p.2 > 0.0).collect();
    let mut algorithms: Vec<&str> = Vec::new();
    for p in &shown {
        if !algorithms.contains(&p.0.as_str()) {
            algorithms.push(&p.0);
        }
    }
    let bounds = |f: fn(&&Point) -> f64, scale: f64| {
        let lo = shown.iter().map(f).fold(f64::INFINITY, f64::min) * scale;
        let hi = shown.iter().map(f).fold(0.0, f64::max) * scale;
        if lo.is_finite() && hi > 0.0 {
            (lo / 1.5, hi * 1.5)
        } else {
            (0.1, 10.0)
        }
    };
    let (x0, x1) = bounds(|p| p.1, 1e3);
    let (y0, y1) = bounds(|p| p.2, 1e6);
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(
            &format!("Coupling error against the communication step ({what})"),
            (FONT, 24),
        )?;
        let mut c = ChartBuilder::on(&root)
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        c.configure_mesh()
            .x_labels(12)
            // The steps are named below, not by the axis.
            .x_label_formatter(&|_| String::new())
            .y_label_formatter(&|y| log_tick_label(*y))
            .x_desc("communication step h [ms]")
            .y_desc("gap to the monolithic reference [µm]")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()?;
        // A log axis labels only powers of ten: name each step studied.
        let mut steps: Vec<f64> = shown.iter().map(|p| p.1 * 1e3).collect();
        steps.sort_by(f64::total_cmp);
        steps.dedup();
        c.draw_series(
            steps
                .iter()
                .map(|&h| Text::new(format!("{h} ms"), (h, y0 * 1.08), (FONT, 16))),
        )?;
        for (k, a) in algorithms.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            let mut line: Vec<(f64, f64)> = shown
                .iter()
                .filter(|p| p.0 == *a)
                .map(|p| (p.1 * 1e3, p.2 * 1e6))
                .collect();
            line.sort_by(|p, q| p.0.total_cmp(&q.0));
            c.draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))?
                .label(*a)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
            // Markers shrink from the first line to the last, so that
            // lines that coincide (same run) still show every colour.
            let size = 9 - (k as i32).min(6);
            c.draw_series(line.iter().map(|&q| Circle::new(q, size, colour.filled())))?;
        }
        legend(&mut c, SeriesLabelPosition::UpperLeft, 16)?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| failed(path, e))
}
