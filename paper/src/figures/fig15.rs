//! Fig. 15 of the paper: a) the pneumatic positioning over the whole run,
//! phases marked; b) the piezo correction.

use std::path::Path;

use plotters::prelude::*;

use super::{failed, legend, phase_color, range, DrawResult, FONT, SIZE};
use crate::positioning::{phase, segments, Positioning};
use crate::PaperSystem;
use pneutronic::Error;
use pneutronic::Trace;

fn col<'a>(trace: &'a Trace, name: &str, path: &Path) -> Result<&'a [f64], Error> {
    trace
        .column(name)
        .ok_or_else(|| failed(path, format!("{name} was not traced")))
}

/// Fig. 15 a: slide and load position [mm] against time, each phase a
/// shaded band, the target y_p, the retract position y_r and every y_f,k.
pub fn pneumatic(
    paper: &PaperSystem,
    trace: &Trace,
    p: &Positioning,
    path: &Path,
) -> Result<(), Error> {
    let t = &trace.time;
    let ph = col(trace, &paper.c("phase"), path)?;
    let load = col(trace, &paper.load, path)?;
    let slide = match &paper.slide {
        Some(s) => Some(col(trace, s, path)?),
        None => None,
    };
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let (t0, t1) = (t[0], *t.last().unwrap());
        let (_, y_hi) = range(load.iter().map(|y| y * 1e3).chain([paper.y_p * 1e3]), 0.08);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Fig. 15 a - pneumatic positioning: {} trials, gross error {:.3} mm",
                    p.trials,
                    p.gross_error_m.map_or(f64::NAN, |e| e * 1e3)
                ),
                (FONT, 26),
            )
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, 0.0..y_hi)?;
        chart
            .configure_mesh()
            .x_desc("time t [s]")
            .y_desc("position [mm]")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        // phase bands, labelled where wide enough to read
        let segs = segments(ph);
        for (k, s) in segs.iter().enumerate() {
            let a = t[s.first];
            let b = segs.get(k + 1).map_or(t1, |n| t[n.first]);
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, 0.0), (b, y_hi)],
                phase_color(s.phase).mix(0.15).filled(),
            )))?;
            if (b - a) / (t1 - t0) > 0.025 {
                chart.draw_series(std::iter::once(Text::new(
                    phase::name(s.phase),
                    (a + 0.004 * (t1 - t0), y_hi * 0.985),
                    (FONT, 14).into_font().color(&phase_color(s.phase)),
                )))?;
            }
        }
        let present: Vec<i64> = {
            let mut v: Vec<i64> = segs.iter().map(|s| s.phase).collect();
            v.sort();
            v.dedup();
            v
        };
        for q in present {
            let c = phase_color(q);
            chart
                .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
                .label(format!("phase {}", phase::name(q)))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 18, y + 6)], c.mix(0.35).filled())
                });
        }
        // horizontal references
        let hline = |y: f64| vec![(t0, y * 1e3), (t1, y * 1e3)];
        chart
            .draw_series(LineSeries::new(hline(paper.y_p), RED.stroke_width(2)))?
            .label(format!("target y_p = {:.1} mm", paper.y_p * 1e3))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
        if let Some(y_r) = paper.y_r {
            chart
                .draw_series(DashedLineSeries::new(
                    hline(y_r),
                    6,
                    6,
                    RGBColor(117, 107, 177).stroke_width(1),
                ))?
                .label(format!("retract y_r = {:.1} mm", y_r * 1e3))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], RGBColor(117, 107, 177))
                });
        }
        // every y_f,k: a dashed line, and a mark with its name where trial
        // k switched from AR to AL
        let orange = RGBColor(230, 85, 13);
        for (i, tr) in p.trials_detail.iter().enumerate() {
            let s = chart.draw_series(DashedLineSeries::new(
                hline(tr.y_f_m),
                10,
                5,
                orange.stroke_width(1),
            ))?;
            if i == 0 {
                s.label("braking start y_f,k")
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], orange));
            }
            let at = (tr.t_brake_s, tr.y_f_m * 1e3);
            chart.draw_series(std::iter::once(Circle::new(at, 5, orange.filled())))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("y_f,{} = {:.3} mm", tr.k, tr.y_f_m * 1e3),
                (at.0 + 0.01 * (t1 - t0), at.1 - 0.045 * y_hi),
                (FONT, 13).into_font().color(&orange),
            )))?;
        }
        if let Some(slide) = slide {
            chart
                .draw_series(LineSeries::new(
                    t.iter().zip(slide).map(|(&a, &y)| (a, y * 1e3)),
                    BLACK.stroke_width(1),
                ))?
                .label("slide y (cylinder)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
        }
        chart
            .draw_series(LineSeries::new(
                t.iter().zip(load).map(|(&a, &y)| (a, y * 1e3)),
                BLUE.stroke_width(2),
            ))?
            .label("load y_load (slide + piezo stage)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::LowerRight, 14)?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| failed(path, e))
}

/// Fig. 15 b: the piezo correction. Load position error y_load - y_p
/// [µm] (true, and as the transducer reports it, in counts), the ±eps_piezo
/// band, and the amplifier input u_a [V] on the right axis, from shortly
/// before the piezo phase to shortly after Done.
pub fn piezo(
    paper: &PaperSystem,
    trace: &Trace,
    p: &Positioning,
    path: &Path,
) -> Result<(), Error> {
    let t = &trace.time;
    let ph = col(trace, &paper.c("phase"), path)?;
    let load = col(trace, &paper.load, path)?;
    let y_q = col(trace, &paper.c("y_q"), path)?;
    let u_a = col(trace, &paper.c("u_a"), path)?;
    let t_end = *t.last().unwrap();
    // window: the accepted trial's measurement - 0.05 s .. Done + 0.2 s
    let start = p
        .trials_detail
        .iter()
        .find(|tr| tr.accepted)
        .map(|tr| tr.t_stop_s)
        .or_else(|| {
            t.iter()
                .zip(ph)
                .find(|(_, &q)| q.round() as i64 == phase::PIEZO)
                .map(|(&a, _)| a)
        });
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let Some(start) = start else {
            root.draw(&Text::new(
                "Fig. 15 b - no piezo phase in this run",
                (60, 60),
                (FONT, 28),
            ))?;
            root.present()?;
            return Ok(());
        };
        let done = p.time_to_done_s.map(|d| d + t[0]);
        let a = (start - 0.05).max(t[0]);
        let b = done.map_or(t_end, |d| (d + 0.2).min(t_end));
        let idx: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= a && t[i] <= b).collect();
        let e_true: Vec<(f64, f64)> = idx
            .iter()
            .map(|&i| (t[i], (load[i] - paper.y_p) * 1e6))
            .collect();
        let mut e_meas: Vec<(f64, f64)> = Vec::new();
        for w in idx.windows(2) {
            let v = (y_q[w[0]] - paper.y_p) * 1e6;
            e_meas.push((t[w[0]], v));
            e_meas.push((t[w[1]], v));
        }
        let band = paper.eps_piezo * 1e6;
        let (lo, hi) = range(
            e_true
                .iter()
                .map(|x| x.1)
                .chain(e_meas.iter().map(|x| x.1))
                .chain([band, -band]),
            0.1,
        );
        let (ulo, uhi) = range(idx.iter().map(|&i| u_a[i]), 0.15);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Fig. 15 b - piezo correction: final error {:.4} mm (transducer: {:.4} mm)",
                    p.final_error_m * 1e3,
                    p.final_error_measured_m * 1e3
                ),
                (FONT, 26),
            )
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .right_y_label_area_size(70)
            .build_cartesian_2d(a..b, lo..hi)?
            .set_secondary_coord(a..b, ulo..uhi);
        chart
            .configure_mesh()
            .x_desc("time t [s]")
            .y_desc("load position error y_load - y_p [µm]")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()?;
        chart
            .configure_secondary_axes()
            .y_desc("amplifier input u_a [V]")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()?;
        let green = RGBColor(49, 163, 84);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(a, -band), (b, band)],
                green.mix(0.15).filled(),
            )))?
            .label(format!("±eps_piezo = ±{:.0} µm", band))
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 18, y + 6)], green.mix(0.3).filled())
            });
        chart.draw_series(LineSeries::new(
            vec![(a, 0.0), (b, 0.0)],
            BLACK.stroke_width(1),
        ))?;
        if let Some(d) = done.filter(|d| *d <= b) {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(d, lo), (d, hi)],
                    8,
                    5,
                    RGBColor(0, 90, 50).stroke_width(2),
                ))?
                .label("Done")
                .legend(|(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + 18, y)],
                        RGBColor(0, 90, 50).stroke_width(2),
                    )
                });
        }
        let res = paper
            .resolution
            .map_or(String::new(), |r| format!(", 1 count = {:.0} µm", r * 1e6));
        chart
            .draw_series(LineSeries::new(
                e_meas,
                RGBColor(230, 85, 13).stroke_width(2),
            ))?
            .label(format!("transducer y_q - y_p{res}"))
            .legend(|(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 18, y)],
                    RGBColor(230, 85, 13).stroke_width(2),
                )
            });
        chart
            .draw_series(LineSeries::new(e_true, BLUE.stroke_width(2)))?
            .label("true y_load - y_p")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
        chart
            .draw_secondary_series(LineSeries::new(
                idx.iter().map(|&i| (t[i], u_a[i])),
                RGBColor(117, 107, 177).stroke_width(2),
            ))?
            .label("u_a (right axis)")
            .legend(|(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 18, y)],
                    RGBColor(117, 107, 177).stroke_width(2),
                )
            });
        legend(&mut chart, SeriesLabelPosition::UpperRight, 14)?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| failed(path, e))
}
