//! Fig. 18 of the paper: the piezo stage's characteristic, displacement
//! against the amplifier's control voltage, rising and falling. A bench
//! run of the system's piezo FMU on its own (same parameters; the base
//! at rest), driven by a slow 0 -> 10 -> 0 V triangle: slow against the
//! stage's eigenfrequency, so the loop is the static hysteresis.

use std::path::Path;

use plotters::prelude::*;

use super::{failed, legend, range, DrawResult, FONT, SIZE};
use crate::standalone::{drive, triangle};
use crate::Unit;
use pneutronic::Error;

/// Peak control voltage [V] (the amplifier's 0-10 V input range).
pub const U_PEAK: f64 = 10.0;
/// One triangle, up and down [s].
pub const PERIOD: f64 = 4.0;
/// Bench step [s].
pub const STEP: f64 = 1e-3;

/// (control voltage [V], displacement [m]) points of one branch.
pub type Branch = Vec<(f64, f64)>;

/// The bench run: the rising and the falling branch.
pub fn loop_branches(unit: &Unit) -> Result<(Branch, Branch), Error> {
    let bench = drive(unit, triangle(U_PEAK, PERIOD), &["x"], PERIOD, STEP)?;
    let (mut up, mut down) = (Vec::new(), Vec::new());
    for (i, (&t, &u)) in bench.time.iter().zip(&bench.input).enumerate() {
        let point = (u, bench.outputs[0][i]);
        if t <= PERIOD / 2.0 {
            up.push(point);
        } else {
            down.push(point);
        }
    }
    Ok((up, down))
}

/// Largest gap [m] between the falling and the rising branch at equal
/// voltage (linear interpolation on the rising branch).
pub fn loop_width(up: &[(f64, f64)], down: &[(f64, f64)]) -> f64 {
    let at = |u: f64| {
        let k = up.partition_point(|p| p.0 < u).clamp(1, up.len() - 1);
        let (a, b) = (up[k - 1], up[k]);
        if b.0 == a.0 {
            a.1
        } else {
            a.1 + (b.1 - a.1) * (u - a.0) / (b.0 - a.0)
        }
    };
    down.iter()
        .map(|&(u, x)| (x - at(u)).abs())
        .fold(0.0, f64::max)
}

pub fn characteristic(unit: &Unit, path: &Path) -> Result<(), Error> {
    let (up, down) = loop_branches(unit)?;
    let width = loop_width(&up, &down);
    let x_max = up.iter().chain(&down).map(|p| p.1).fold(0.0, f64::max);
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let (lo, hi) = range(up.iter().chain(&down).map(|p| p.1 * 1e6), 0.05);
        let mut c = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Fig. 18 - piezo stage characteristic: {:.0} µm at {U_PEAK} V, loop width {:.0} µm ({:.1} %)",
                    x_max * 1e6,
                    width * 1e6,
                    100.0 * width / x_max
                ),
                (FONT, 24),
            )
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(-0.2..U_PEAK + 0.2, lo.min(0.0)..hi)?;
        c.configure_mesh()
            .x_desc("control voltage u (amplifier input) [V]")
            .y_desc("stage displacement x [µm]")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()?;
        let orange = RGBColor(230, 85, 13);
        c.draw_series(LineSeries::new(
            up.iter().map(|p| (p.0, p.1 * 1e6)),
            RED.stroke_width(3),
        ))?
        .label("voltage rising 0 -> 10 V")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(3)));
        c.draw_series(LineSeries::new(
            down.iter().map(|p| (p.0, p.1 * 1e6)),
            BLUE.stroke_width(3),
        ))?
        .label("voltage falling 10 -> 0 V")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(3)));
        // arrows of the direction, as text marks at mid-range
        for (pts, mark, col) in [(&up, "->", RED), (&down, "<-", BLUE)] {
            if let Some(p) = pts
                .iter()
                .min_by(|a, b| (a.0 - 5.0).abs().total_cmp(&(b.0 - 5.0).abs()))
            {
                c.draw_series(std::iter::once(Text::new(
                    mark,
                    (p.0, p.1 * 1e6),
                    (FONT, 22).into_font().color(&col),
                )))?;
            }
        }
        let _ = orange;
        legend(&mut c, SeriesLabelPosition::UpperLeft, 16)?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| failed(path, e))
}
