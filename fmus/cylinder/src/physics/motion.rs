//! Motion of the slide (piston + slide + load): eq. 15 plus dry friction,
//! the brake, sticking and the end stops.
//!
//! ```text
//! m_r·dv/dt = (P1 - P2)·S_P - F_r - c_η·v - F_dry        (eq. 15 + F_dry)
//! ```
//!
//! `F_drive = (P1 - P2)·S_P - F_r` is the net applied force (F_r is the
//! paper's resistant force: positive opposes +y). `F_dry` is the dry
//! friction plus the engaged brake; it makes the motion hybrid:
//! - [`Motion::Sliding`]: moving in a known direction, F_dry opposes it,
//!   until the velocity crosses zero (an event);
//! - [`Motion::Stuck`]: at rest, y and v frozen, while |F_drive| stays
//!   within the static limit (an event when it leaves it), possibly
//!   against an end stop, which holds any force pushing into it;
//! - [`Motion::Free`]: no dry force at all (friction off, brake released):
//!   eq. 15 as printed, v may pass zero freely.
//!
//! End stops at y = 0 and y = c are hard and plastic (assumption: the
//! slide stops dead, no cushioning, no rebound).

use serde::{Deserialize, Serialize};

/// Which end stop the slide rests against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Contact {
    #[default]
    None,
    /// y = 0
    Lower,
    /// y = c
    Upper,
}

/// The discrete mode of the slide.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Motion {
    Free,
    Stuck(Contact),
    /// Moving in direction +1 or -1.
    Sliding(i8),
}

impl Default for Motion {
    fn default() -> Self {
        Motion::Stuck(Contact::Lower)
    }
}

impl Motion {
    /// Code for the `motion_mode` variable: 0 free, 1 stuck, 2 at the lower
    /// stop, 3 at the upper stop, 4 sliding +, 5 sliding -.
    pub fn code(self) -> i32 {
        match self {
            Motion::Free => 0,
            Motion::Stuck(Contact::None) => 1,
            Motion::Stuck(Contact::Lower) => 2,
            Motion::Stuck(Contact::Upper) => 3,
            Motion::Sliding(d) if d > 0 => 4,
            Motion::Sliding(_) => 5,
        }
    }
}

/// A breakaway must beat the static limit by this much [N]. It keeps the
/// breakaway indicators off zero when there is no static limit and no
/// force (friction off, slide at rest, equal pressures): an indicator that
/// sits at zero would be an event at every step.
pub const BREAKAWAY_MARGIN: f64 = 1e-6;

/// Mechanics of the slide.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Slide {
    /// Moving mass m_r [kg].
    pub mass: f64,
    /// Viscous coefficient c_η [N·s/m].
    pub c_eta: f64,
    /// Stroke c [m].
    pub stroke: f64,
}

/// Net applied force [N]: pressure force minus the resistant force F_r.
pub fn drive_force(p1: f64, p2: f64, area: f64, f_r: f64) -> f64 {
    (p1 - p2) * area - f_r
}

impl Slide {
    /// dv/dt [m/s²] in `motion`, at velocity `v`, with the net applied force
    /// `drive` and the magnitude of the dry force while sliding `dry`.
    pub fn acceleration(&self, motion: Motion, v: f64, drive: f64, dry: f64) -> f64 {
        match motion {
            Motion::Stuck(_) => 0.0,
            Motion::Free => (drive - self.c_eta * v) / self.mass,
            Motion::Sliding(d) => (drive - self.c_eta * v - f64::from(d) * dry) / self.mass,
        }
    }

    /// The mode of a slide at rest at `y` under the net force `drive`, with
    /// `static_limit` the dry force it can hold: stuck (against a stop if
    /// there), or breaking away in the direction of the force.
    pub fn at_rest(&self, y: f64, drive: f64, static_limit: f64) -> Motion {
        let contact = if y <= 0.0 {
            Contact::Lower
        } else if y >= self.stroke {
            Contact::Upper
        } else {
            Contact::None
        };
        let threshold = static_limit + BREAKAWAY_MARGIN;
        // ">=": a breakaway located exactly on the threshold must break
        // away, or the indicator would restart at zero and the crossing be
        // lost.
        let dir = if drive >= threshold && contact != Contact::Upper {
            1
        } else if -drive >= threshold && contact != Contact::Lower {
            -1
        } else {
            return Motion::Stuck(contact);
        };
        if static_limit > 0.0 {
            Motion::Sliding(dir)
        } else {
            Motion::Free
        }
    }

    /// The mode of a slide moving at `v` (or at rest if v = 0).
    pub fn moving(&self, y: f64, v: f64, drive: f64, static_limit: f64) -> Motion {
        if v == 0.0 {
            self.at_rest(y, drive, static_limit)
        } else if static_limit > 0.0 {
            Motion::Sliding(if v > 0.0 { 1 } else { -1 })
        } else {
            Motion::Free
        }
    }

    /// Indicators [breakaway +, breakaway -, velocity reversal, lower stop,
    /// upper stop]: each crosses zero when the mode must change and is
    /// negative (or a constant -1 when it does not apply) while it holds.
    pub fn indicators(
        &self,
        motion: Motion,
        y: f64,
        v: f64,
        drive: f64,
        static_limit: f64,
    ) -> [f64; 5] {
        let threshold = static_limit + BREAKAWAY_MARGIN;
        let off = -1.0;
        match motion {
            Motion::Stuck(contact) => [
                if contact == Contact::Upper {
                    off
                } else {
                    drive - threshold
                },
                if contact == Contact::Lower {
                    off
                } else {
                    -drive - threshold
                },
                off,
                off,
                off,
            ],
            Motion::Sliding(d) => [off, off, -f64::from(d) * v, -y, y - self.stroke],
            Motion::Free => [off, off, off, -y, y - self.stroke],
        }
    }
}

/// Stopping distance [m] of a slide of mass `m` at speed `v_f` under a
/// constant resisting force `f` and viscous c_η: eq. 15 with P1 = P2,
/// `m·v·dv/dy = -(c_η·v + F)` integrated from v_f to 0:
///
/// ```text
/// y_p - y_f = m·v_f/c_η - F·m/c_η² · ln(1 + c_η·v_f/F)
/// ```
///
/// This is what the paper's eq. 31 means to give; as printed,
/// `y_f = y_p + m v_f²/F - m v_f/c_η - F m/c_η² ln(F/(c_η v_f))`, it is
/// not a solution of eq. 15 (for m = 3 kg, v_f = 0.8 m/s, c_η = 60 N·s/m,
/// F = 20 N it puts y_f 71 mm beyond y_p). See [`eq31_as_printed`].
pub fn stopping_distance(m: f64, c_eta: f64, f: f64, v_f: f64) -> f64 {
    if f == 0.0 {
        return m * v_f / c_eta;
    }
    if c_eta == 0.0 {
        return m * v_f * v_f / (2.0 * f);
    }
    m * v_f / c_eta - f * m / (c_eta * c_eta) * (c_eta * v_f / f).ln_1p()
}

/// y_p - y_f from eq. 31 exactly as printed (for comparison only).
pub fn eq31_as_printed(m: f64, c_eta: f64, f: f64, v_f: f64) -> f64 {
    -(m * v_f * v_f / f - m * v_f / c_eta - f * m / (c_eta * c_eta) * (f / (c_eta * v_f)).ln())
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: Slide = Slide {
        mass: 3.0,
        c_eta: 60.0,
        stroke: 0.5,
    };

    #[test]
    fn rest_holds_within_the_static_limit() {
        assert_eq!(S.at_rest(0.2, 29.9, 30.0), Motion::Stuck(Contact::None));
        assert_eq!(S.at_rest(0.2, -29.9, 30.0), Motion::Stuck(Contact::None));
        assert_eq!(S.at_rest(0.2, 30.1, 30.0), Motion::Sliding(1));
        assert_eq!(S.at_rest(0.2, -30.1, 30.0), Motion::Sliding(-1));
        assert_eq!(S.at_rest(0.2, 0.1, 0.0), Motion::Free);
        assert_eq!(S.at_rest(0.2, 0.0, 0.0), Motion::Stuck(Contact::None));
    }

    #[test]
    fn end_stops_hold_any_force_into_them() {
        assert_eq!(S.at_rest(0.0, -1e6, 30.0), Motion::Stuck(Contact::Lower));
        assert_eq!(S.at_rest(0.5, 1e6, 30.0), Motion::Stuck(Contact::Upper));
        assert_eq!(S.at_rest(0.0, 31.0, 30.0), Motion::Sliding(1));
        assert_eq!(S.at_rest(0.5, -31.0, 0.0), Motion::Free);
    }

    #[test]
    fn indicators_are_negative_while_the_mode_holds() {
        for (m, y, v, f) in [
            (Motion::Stuck(Contact::None), 0.2, 0.0, 10.0),
            (Motion::Stuck(Contact::Lower), 0.0, 0.0, -100.0),
            (Motion::Sliding(1), 0.2, 0.3, 0.0),
            (Motion::Sliding(-1), 0.2, -0.3, 0.0),
        ] {
            for g in S.indicators(m, y, v, f, 30.0) {
                assert!(g < 0.0, "{m:?}: indicator {g}");
            }
        }
        // No static limit, no force, at rest; free at rest: still not zero.
        for (m, v) in [
            (Motion::Stuck(Contact::None), 0.0),
            (Motion::Free, 0.0),
            (Motion::Free, 0.1),
        ] {
            for g in S.indicators(m, 0.2, v, 0.0, 0.0) {
                assert!(g < 0.0, "{m:?}: indicator {g}");
            }
        }
    }

    #[test]
    fn sliding_friction_opposes_the_direction() {
        assert!(S.acceleration(Motion::Sliding(1), 0.1, 0.0, 20.0) < 0.0);
        assert!(S.acceleration(Motion::Sliding(-1), -0.1, 0.0, 20.0) > 0.0);
        assert_eq!(
            S.acceleration(Motion::Stuck(Contact::None), 0.0, 500.0, 20.0),
            0.0
        );
    }

    #[test]
    fn stopping_distance_limits_and_the_misprint() {
        // F -> 0: pure viscous m v / c; c -> 0: m v² / 2F.
        let d0 = stopping_distance(3.0, 60.0, 1e-9, 0.8);
        assert!((d0 - 0.04).abs() < 1e-9);
        let d1 = stopping_distance(3.0, 1e-6, 20.0, 0.8);
        assert!((d1 - 3.0 * 0.64 / 40.0).abs() < 1e-6);
        let d = stopping_distance(3.0, 60.0, 20.0, 0.8);
        assert!(d > 0.0 && d < 0.04);
        // The printed eq. 31 gives a negative distance here.
        assert!(eq31_as_printed(3.0, 60.0, 20.0, 0.8) < -0.07);
    }
}
