//! Fig. 11 of the paper: the electromagnet's step response, coil voltage,
//! coil current and the opening flow section against time. A bench run of
//! the system's valve FMU on its own (same parameters as the instance the
//! controller's u1 drives), a 24 V step on that coil.

use std::path::Path;

use plotters::prelude::*;

use super::{failed, legend, DrawResult, FONT, SIZE};
use crate::standalone::{drive, Bench};
use crate::Unit;
use pneutronic::Error;

/// Coil voltage of the step [V] (Table 1).
pub const U_ON: f64 = 24.0;
/// The step comes at [s] ...
pub const T_ON: f64 = 2e-3;
/// ... the bench ends at [s].
pub const T_END: f64 = 40e-3;
/// Bench step [s]: fine against the ms switching times.
pub const STEP: f64 = 5e-5;

/// The valve's four flow sections, by output name and as the figure
/// names them.
pub const SECTIONS: [(&str, &str); 4] = [
    ("section_supply_1", "supply -> 1"),
    ("section_1_exhaust", "1 -> exhaust"),
    ("section_supply_2", "supply -> 2"),
    ("section_2_exhaust", "2 -> exhaust"),
];

/// The bench run: outputs `i1` [A], `z` [m], then the four sections [m²].
pub fn step(unit: &Unit) -> Result<Bench, Error> {
    let mut outputs = vec!["i1", "z"];
    outputs.extend(SECTIONS.iter().map(|s| s.0));
    drive(
        unit,
        |t| if t >= T_ON - 1e-12 { U_ON } else { 0.0 },
        &outputs,
        T_END,
        STEP,
    )
}

/// The section the step opens: the one that grows most (a pressure-centre
/// 5/3 valve has supply -> 1 open already at rest; coil 1 opens
/// 2 -> exhaust). Index into [`SECTIONS`].
pub fn opening_section(b: &Bench) -> usize {
    (0..SECTIONS.len())
        .max_by(|&p, &q| {
            let rise = |k: usize| {
                let s = &b.outputs[2 + k];
                s.last().unwrap_or(&0.0) - s.first().unwrap_or(&0.0)
            };
            rise(p).total_cmp(&rise(q))
        })
        .unwrap_or(0)
}

/// First time [s] a signal reaches `fraction` of its final value.
pub fn time_to(time: &[f64], x: &[f64], fraction: f64) -> Option<f64> {
    let last = *x.last()?;
    time.iter()
        .zip(x)
        .find(|(_, &v)| v >= fraction * last)
        .map(|(&t, _)| t)
}

pub fn step_response(unit: &Unit, path: &Path) -> Result<(), Error> {
    let b = step(unit)?;
    let t_ms: Vec<f64> = b.time.iter().map(|t| t * 1e3).collect();
    let k_open = opening_section(&b);
    let (i, z, s) = (&b.outputs[0], &b.outputs[1], &b.outputs[2 + k_open]);
    let t_open = time_to(&b.time, s, 0.05).map(|t| (t - T_ON) * 1e3);
    let t_full = time_to(&b.time, s, 0.95).map(|t| (t - T_ON) * 1e3);
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(
            &format!(
                "Fig. 11 - electromagnet step response: flow starts {:.1} ms, full opening {:.1} ms after the step",
                t_open.unwrap_or(f64::NAN),
                t_full.unwrap_or(f64::NAN)
            ),
            (FONT, 22),
        )?;
        let panels = root.split_evenly((3, 1));
        let x = 0.0..T_END * 1e3;
        let grey = RGBColor(120, 120, 120);
        let marks: Vec<f64> = [t_open, t_full]
            .into_iter()
            .flatten()
            .map(|m| m + T_ON * 1e3)
            .collect();
        let top: [(&str, &[f64], RGBColor); 2] = [
            ("coil voltage u_c [V]", &b.input, BLACK),
            ("coil current i [A]", i, RED),
        ];
        for (panel, (name, ys, col)) in panels.iter().zip(top) {
            let hi = ys.iter().copied().fold(0.0, f64::max) * 1.12 + 1e-12;
            let mut c = ChartBuilder::on(panel)
                .margin(10)
                .x_label_area_size(20)
                .y_label_area_size(80)
                .right_y_label_area_size(70)
                .build_cartesian_2d(x.clone(), -0.04 * hi..hi)?
                .set_secondary_coord(x.clone(), -0.04 * hi..hi);
            c.configure_mesh()
                .y_desc(name)
                .label_style((FONT, 15))
                .axis_desc_style((FONT, 15))
                .y_labels(5)
                .draw()?;
            c.draw_series(LineSeries::new(
                t_ms.iter().copied().zip(ys.iter().copied()),
                col.stroke_width(2),
            ))?;
            for &tm in &marks {
                c.draw_series(DashedLineSeries::new(
                    vec![(tm, -0.04 * hi), (tm, hi)],
                    6,
                    4,
                    grey.stroke_width(1),
                ))?;
            }
        }
        // the opening section, and the spool on the right axis
        let sec: Vec<f64> = s.iter().map(|v| v * 1e6).collect();
        let hi = sec.iter().copied().fold(0.0, f64::max) * 1.12 + 1e-12;
        let z_max = z.iter().copied().fold(0.0, f64::max) * 1e3 * 1.12 + 1e-12;
        let mut c = ChartBuilder::on(&panels[2])
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .right_y_label_area_size(70)
            .build_cartesian_2d(x.clone(), -0.04 * hi..hi)?
            .set_secondary_coord(x.clone(), -0.04 * z_max..z_max);
        c.configure_mesh()
            .x_desc("time t [ms]")
            .y_desc("opening flow section [mm²]")
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 15))
            .y_labels(5)
            .draw()?;
        c.configure_secondary_axes()
            .y_desc("spool z [mm]")
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 15))
            .y_labels(5)
            .draw()?;
        c.draw_series(LineSeries::new(
            t_ms.iter().copied().zip(sec.iter().copied()),
            BLUE.stroke_width(2),
        ))?
        .label(format!(
            "flow section {} ({})",
            SECTIONS[k_open].1, SECTIONS[k_open].0
        ))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
        let green = RGBColor(49, 163, 84);
        c.draw_secondary_series(DashedLineSeries::new(
            t_ms.iter().copied().zip(z.iter().map(|v| v * 1e3)),
            6,
            3,
            green.stroke_width(2),
        ))?
        .label("spool (armature) displacement z, right axis")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], green.stroke_width(2)));
        for (mark, label, dx, h) in [
            (t_open, "flow starts", -4.6, 0.8),
            (t_full, "fully open", 0.3, 0.35),
        ] {
            if let Some(m) = mark {
                let tm = m + T_ON * 1e3;
                c.draw_series(DashedLineSeries::new(
                    vec![(tm, -0.04 * hi), (tm, hi)],
                    6,
                    4,
                    grey.stroke_width(1),
                ))?;
                c.draw_series(std::iter::once(Text::new(
                    label,
                    (tm + dx, hi * h),
                    (FONT, 14),
                )))?;
            }
        }
        legend(&mut c, SeriesLabelPosition::LowerRight, 14)?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| failed(path, e))
}
