//! Fig. 17 of the paper: the trial-by-trial refinement of the braking
//! start (eq. 32) and the stop position it gives.

use std::path::Path;

use plotters::prelude::*;

use super::{failed, legend, log_tick_label, range, DrawResult, FONT, SIZE};
use crate::positioning::Positioning;
use crate::PaperSystem;
use pneutronic::Error;

/// Top: y_f,k and the stop position y_k per trial k [mm], the target.
/// Bottom: |ε_k| [mm] per trial (log scale) against the band ε_p.
pub fn trials(paper: &PaperSystem, p: &Positioning, path: &Path) -> Result<(), Error> {
    let tr = &p.trials_detail;
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(
            "Fig. 17 - refining the load position trial by trial (eq. 32)",
            (FONT, 26),
        )?;
        let (top, bottom) = root.split_vertically(SIZE.1 as i32 * 58 / 100);
        if tr.is_empty() {
            top.draw(&Text::new(
                "no trial ended in this run",
                (60, 60),
                (FONT, 24),
            ))?;
            root.present()?;
            return Ok(());
        }
        let n = tr.len() as f64;
        let x = 0.5..n + 0.5;
        let (lo, hi) = range(
            tr.iter()
                .flat_map(|t| [t.y_f_m * 1e3, t.y_stop_m * 1e3])
                .chain([paper.y_p * 1e3]),
            0.12,
        );
        let mut c = ChartBuilder::on(&top)
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(x.clone(), lo..hi)?;
        c.configure_mesh()
            .x_desc("trial k")
            .y_desc("position [mm]")
            .x_labels(tr.len() + 1)
            .x_label_formatter(&trial_label)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()?;
        c.draw_series(LineSeries::new(
            vec![(x.start, paper.y_p * 1e3), (x.end, paper.y_p * 1e3)],
            RED.stroke_width(2),
        ))?
        .label(format!("target y_p = {:.1} mm", paper.y_p * 1e3))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
        let orange = RGBColor(230, 85, 13);
        let yf: Vec<(f64, f64)> = tr
            .iter()
            .enumerate()
            .map(|(i, t)| (i as f64 + 1.0, t.y_f_m * 1e3))
            .collect();
        let ys: Vec<(f64, f64)> = tr
            .iter()
            .enumerate()
            .map(|(i, t)| (i as f64 + 1.0, t.y_stop_m * 1e3))
            .collect();
        c.draw_series(LineSeries::new(yf.clone(), orange.stroke_width(2)))?
            .label("braking start y_f,k")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], orange.stroke_width(2))
            });
        c.draw_series(yf.iter().map(|&q| Circle::new(q, 6, orange.filled())))?;
        c.draw_series(LineSeries::new(ys.clone(), BLUE.stroke_width(2)))?
            .label("stop position y_k (transducer)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
        c.draw_series(ys.iter().map(|&q| TriangleMarker::new(q, 8, BLUE.filled())))?;
        for (i, t) in tr.iter().enumerate() {
            c.draw_series(std::iter::once(Text::new(
                format!("{:.3}", t.y_stop_m * 1e3),
                (i as f64 + 1.06, t.y_stop_m * 1e3 + 0.03 * (hi - lo)),
                (FONT, 14).into_font().color(&BLUE),
            )))?;
            c.draw_series(std::iter::once(Text::new(
                format!("{:.3}", t.y_f_m * 1e3),
                (i as f64 + 1.06, t.y_f_m * 1e3 - 0.02 * (hi - lo)),
                (FONT, 14).into_font().color(&orange),
            )))?;
        }
        legend(&mut c, SeriesLabelPosition::MiddleRight, 14)?;

        // |ε_k| on a log scale
        let errs: Vec<f64> = tr
            .iter()
            .map(|t| (t.error_m.abs() * 1e3).max(1e-4))
            .collect();
        let (elo, ehi) = range(
            errs.iter()
                .copied()
                .chain([paper.eps_p * 1e3])
                .chain(paper.piezo_range.map(|r| r * 1e3)),
            0.0,
        );
        let mut c = ChartBuilder::on(&bottom)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(x.clone(), (elo * 0.5..ehi * 2.0).log_scale())?;
        c.configure_mesh()
            .x_desc("trial k")
            .y_desc("|ε_k| = |y_p - y_k| [mm]")
            .x_labels(tr.len() + 1)
            .x_label_formatter(&trial_label)
            .y_labels(5)
            .y_label_formatter(&|v| log_tick_label(*v))
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()?;
        let purple = RGBColor(117, 107, 177);
        c.draw_series(DashedLineSeries::new(
            vec![(x.start, paper.eps_p * 1e3), (x.end, paper.eps_p * 1e3)],
            10,
            5,
            purple.stroke_width(2),
        ))?
        .label(format!("ε_p = {} mm", paper.eps_p * 1e3))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], purple.stroke_width(2)));
        if let Some(r) = paper.piezo_range {
            let green = RGBColor(49, 163, 84);
            c.draw_series(DashedLineSeries::new(
                vec![(x.start, r * 1e3), (x.end, r * 1e3)],
                4,
                4,
                green.stroke_width(2),
            ))?
            .label(format!(
                "piezo range {} mm (accept also needs |ε_k| below it)",
                r * 1e3
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], green.stroke_width(2))
            });
        }
        let pts: Vec<(f64, f64)> = errs
            .iter()
            .enumerate()
            .map(|(i, &e)| (i as f64 + 1.0, e))
            .collect();
        c.draw_series(LineSeries::new(pts.clone(), BLACK.stroke_width(1)))?;
        c.draw_series(tr.iter().zip(&pts).map(|(t, &q)| {
            let col = if t.accepted {
                RGBColor(49, 163, 84)
            } else {
                BLACK
            };
            Circle::new(q, 7, col.filled())
        }))?
        .label("|ε_k| (green: accepted)")
        .legend(|(x, y)| Circle::new((x + 9, y), 6, RGBColor(49, 163, 84).filled()));
        legend(&mut c, SeriesLabelPosition::UpperRight, 14)?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| failed(path, e))
}

/// Tick label of the trial axis: the whole trial numbers only.
fn trial_label(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 && *v >= 1.0 {
        format!("{}", v.round())
    } else {
        String::new()
    }
}
