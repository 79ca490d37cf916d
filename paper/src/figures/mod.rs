//! The paper's figures as PNG files (plotters, bitmap backend, text with
//! DejaVu Sans from the `dejavu` crate: no system library or font).
//!
//! - [`fig15`]: Fig. 15 a (pneumatic positioning, phases marked) and b
//!   (the piezo correction), from the run's trace;
//! - [`fig17`]: Fig. 17, the trial-by-trial refinement, from the trials;
//! - [`fig18`]: Fig. 18, the piezo characteristic, from a bench run of
//!   the piezo FMU under a slow 0 -> 10 -> 0 V triangle;
//! - [`fig11`]: Fig. 11, the electromagnet's step response, from a bench
//!   run of the valve FMU;
//! - [`convergence`]: the coupling algorithms' gap to the monolithic
//!   reference against the communication step, from `reference.json`.

pub mod convergence;
pub mod fig11;
pub mod fig15;
pub mod fig17;
pub mod fig18;

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::style::{FontStyle, RGBColor};

use crate::positioning::{phase, Positioning};
use crate::PaperSystem;
use pneutronic::Error;
use pneutronic::Trace;

/// The family every text of the figures uses.
pub const FONT: &str = "sans-serif";

/// Figure size in pixels.
pub const SIZE: (u32, u32) = (1200, 800);

/// Register DejaVu Sans as [`FONT`] (once per process).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font from the crate: a failure
        // here is a broken build, and text would only be missing.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// A plotting failure as the master's error, naming the file.
pub(crate) fn failed(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::io(
        path,
        std::io::Error::other(format!("drawing the figure failed: {e}")),
    )
}

/// A tick label of a log axis (ticks at 1..9 times a power of ten): whole
/// numbers from 1 up, else as many decimals as the power of ten needs
/// (0.3, 0.01), neither "0" nor "0.30000000000000004".
pub(crate) fn log_tick_label(v: f64) -> String {
    if v >= 1.0 {
        format!("{v:.0}")
    } else {
        let decimals = (-v.log10()).ceil().max(1.0) as usize;
        format!("{v:.decimals$}")
    }
}

pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// The legend every figure draws: framed, on a light background.
pub(crate) fn legend<'a, DB, CT>(
    chart: &mut plotters::chart::ChartContext<'a, DB, CT>,
    position: plotters::chart::SeriesLabelPosition,
    font_size: u32,
) -> DrawResult
where
    DB: plotters::prelude::DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: plotters::coord::CoordTranslate,
{
    use plotters::style::{Color, BLACK, WHITE};
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, font_size))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Colour of each controller phase (shaded bands).
pub fn phase_color(p: i64) -> RGBColor {
    match p {
        phase::AR => RGBColor(230, 85, 13),
        phase::AL => RGBColor(49, 130, 189),
        phase::S => RGBColor(120, 120, 120),
        phase::RR => RGBColor(117, 107, 177),
        phase::PIEZO => RGBColor(49, 163, 84),
        phase::DONE => RGBColor(0, 90, 50),
        phase::FAILED => RGBColor(200, 0, 0),
        _ => RGBColor(200, 200, 200),
    }
}

/// Min and max of some values, widened by `pad` of the span (and never
/// empty).
pub fn range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = (hi - lo).max(1e-12 * hi.abs().max(1.0));
    (lo - pad * span, hi + pad * span)
}

/// Draw every figure into `dir`; the paths written, in the report's order.
pub fn draw_all(
    paper: &PaperSystem,
    trace: &Trace,
    p: &Positioning,
    dir: &Path,
) -> Result<Vec<PathBuf>, Error> {
    // A time axis needs two points: a run that failed at its start has
    // none or one (the initial values), and nothing to draw.
    if trace.time.len() < 2 {
        return Err(Error::system(format!(
            "figures: the run reached {} communication point(s), a time axis needs two",
            trace.time.len()
        )));
    }
    register_font();
    let mut out = Vec::new();
    let a = dir.join("fig15a_pneumatic.png");
    fig15::pneumatic(paper, trace, p, &a)?;
    out.push(a);
    let b = dir.join("fig15b_piezo.png");
    fig15::piezo(paper, trace, p, &b)?;
    out.push(b);
    let c = dir.join("fig17_trials.png");
    fig17::trials(paper, p, &c)?;
    out.push(c);
    if let Some(unit) = &paper.piezo {
        let d = dir.join("fig18_piezo.png");
        fig18::characteristic(unit, &d)?;
        out.push(d);
    }
    if let Some(unit) = &paper.valve {
        let e = dir.join("fig11_valve.png");
        fig11::step_response(unit, &e)?;
        out.push(e);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::log_tick_label;

    #[test]
    fn gaps_below_a_micrometre_keep_their_digits() {
        assert_eq!(log_tick_label(1000.0), "1000");
        assert_eq!(log_tick_label(1.0), "1");
        assert_eq!(log_tick_label(0.1), "0.1");
        assert_eq!(log_tick_label(0.01), "0.01");
        assert_eq!(log_tick_label(0.001), "0.001");
    }

    #[test]
    fn error_ticks_read_as_the_decimals_they_are() {
        assert_eq!(log_tick_label(3.0 * 0.1), "0.3");
        assert_eq!(log_tick_label(6.0 * 0.1), "0.6");
        assert_eq!(log_tick_label(2.0), "2");
        assert_eq!(log_tick_label(100.0), "100");
        assert_eq!(log_tick_label(0.05), "0.05");
    }
}
