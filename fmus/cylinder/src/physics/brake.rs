//! The brake DF: spring-applied, air-released.
//!
//! The brake valve DPf pressurises the brake chamber (`brake_opening` 1 =
//! port pressurised). The chamber pressure, normalised to 0..1, follows
//! the opening as a first-order lag; the brake releases when it rises
//! above [`RELEASE_ABOVE`] (air force beats the springs) and engages when
//! it falls below [`ENGAGE_BELOW`]. The gap between the two is the
//! hysteresis of the real piston (seal friction), and it keeps the switch
//! indicator from sitting at zero when the opening rests at a threshold.
//!
//! The time constant is set from the response time t_r (time from a full
//! step of the opening to the switch): 0.45 is reached after
//! t = τ·ln(1/0.45) both ways, so τ = t_r / ln(1/0.45).
//!
//! Engaged, the brake holds the slide against any net force up to the
//! holding force (900 N, the Sitema KFPA 40-16 class); above it, or when
//! it engages on a moving slide, it slides with the kinetic brake force.
//!
//! Two refinements, both off by default (today's brake: the full force
//! the instant it engages):
//! - a force rise time t_rise: from pad contact (the pressure falls through
//!   [`ENGAGE_BELOW`]) the force grows linearly with the venting pressure,
//!   reaching full force t_rise after contact for a full vent
//!   (p_b = 0.45·e^(-t/τ): full at p_b = 0.45^(1 + t_rise/t_engage)). The
//!   springs press the pads with their force minus what the remaining air
//!   still pushes back: linear in p_b. No new state: the brake chamber is
//!   the lag.
//! - an engagement travel d_e: the slide moves d_e after engagement
//!   before the pads bite (clearance and compliance of the clamping jaws);
//!   until then the brake holds nothing. The bite is an event of the
//!   slide's position ([`Brake::bite_indicator`]).

use serde::{Deserialize, Serialize};

/// Normalised brake pressure above which the brake is released [1].
pub const RELEASE_ABOVE: f64 = 0.55;
/// Normalised brake pressure below which the brake is engaged [1].
pub const ENGAGE_BELOW: f64 = 0.45;

/// ln(1/[`ENGAGE_BELOW`]): the response time over the time constant.
/// A constant, not a logarithm in every right-hand side.
const LN_INV_ENGAGE_BELOW: f64 = 0.798_507_696_217_771_6;

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Brake {
    /// Static holding force [N].
    pub holding: f64,
    /// Kinetic force while the slide slides in the engaged brake [N] (<= holding).
    pub sliding: f64,
    /// Response time of engagement (opening 1 -> 0 until engaged) [s].
    pub t_engage: f64,
    /// Response time of release (opening 0 -> 1 until released) [s].
    pub t_release: f64,
    /// Force rise time t_rise from pad contact to full force [s] (0: a step).
    pub rise_time: f64,
    /// Slide travel d_e from engagement until the pads bite [m].
    pub engagement_travel: f64,
}

impl Brake {
    /// d(brake pressure)/dt [1/s] for the valve `opening` at pressure `p`
    /// (both normalised).
    pub fn pressure_rate(&self, opening: f64, p: f64) -> f64 {
        // Filling and venting have their own times; the rate is zero at
        // p = opening from either side, so the switch between the two is
        // continuous.
        let t = if opening > p {
            self.t_release
        } else {
            self.t_engage
        };
        (opening - p) * LN_INV_ENGAGE_BELOW / t
    }

    /// Event indicator of the brake's switch: crosses zero when the state
    /// `engaged` must change; never zero otherwise.
    pub fn switch_indicator(engaged: bool, p: f64) -> f64 {
        if engaged {
            p - RELEASE_ABOVE
        } else {
            ENGAGE_BELOW - p
        }
    }

    /// The state after an event or at the start, from the pressure.
    pub fn engaged_after(engaged: bool, p: f64) -> bool {
        if engaged {
            p < RELEASE_ABOVE
        } else {
            p <= ENGAGE_BELOW
        }
    }

    /// Engaged state of a brake that has rested at pressure `p`: the middle
    /// of the hysteresis decides.
    pub fn engaged_at_rest(p: f64) -> bool {
        p < 0.5 * (RELEASE_ABOVE + ENGAGE_BELOW)
    }

    /// The share of the full force [1] the pads press with at brake
    /// pressure `p`: 1 with no rise time, else linear in p from 0 at pad
    /// contact to 1 where the rise time ends.
    #[inline(always)]
    pub fn force_fraction(&self, p: f64) -> f64 {
        if self.rise_time <= 0.0 {
            return 1.0;
        }
        let full_below =
            ENGAGE_BELOW * (-self.rise_time * LN_INV_ENGAGE_BELOW / self.t_engage).exp();
        ((ENGAGE_BELOW - p) / (ENGAGE_BELOW - full_below)).clamp(0.0, 1.0)
    }

    /// Force it holds at rest [N], `bitten` once the engagement travel is
    /// used up, at brake pressure `p`.
    pub fn static_limit(&self, engaged: bool, bitten: bool, p: f64) -> f64 {
        if engaged && bitten {
            self.holding * self.force_fraction(p)
        } else {
            0.0
        }
    }

    /// Force while sliding [N].
    pub fn sliding_force(&self, engaged: bool, bitten: bool, p: f64) -> f64 {
        if engaged && bitten {
            self.sliding * self.force_fraction(p)
        } else {
            0.0
        }
    }

    /// Event indicator of the bite: crosses zero when the slide has moved
    /// the engagement travel from `anchor` (its position at engagement);
    /// positive and constant when there is nothing to bite.
    pub fn bite_indicator(&self, engaged: bool, bitten: bool, anchor: f64, y: f64) -> f64 {
        if engaged && !bitten {
            self.engagement_travel - (y - anchor).abs()
        } else {
            1.0
        }
    }

    /// Whether an engaging brake bites at once (no engagement travel).
    pub fn bites_at_once(&self) -> bool {
        self.engagement_travel <= 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_constant_is_the_log_of_the_engage_threshold() {
        let exact = (1.0 / ENGAGE_BELOW).ln();
        assert!((LN_INV_ENGAGE_BELOW - exact).abs() <= f64::EPSILON * exact);
    }

    const B: Brake = Brake {
        holding: 900.0,
        sliding: 900.0,
        t_engage: 0.02,
        t_release: 0.03,
        rise_time: 0.0,
        engagement_travel: 0.0,
    };

    /// Time until the switch after a full step of the opening, explicit Euler.
    fn switch_time(engaged: bool, p0: f64, opening: f64) -> f64 {
        let (mut p, mut t, dt) = (p0, 0.0, 1e-7);
        while Brake::switch_indicator(engaged, p) < 0.0 {
            p += dt * B.pressure_rate(opening, p);
            t += dt;
        }
        t
    }

    #[test]
    fn response_times_are_the_parameters() {
        assert!((switch_time(false, 1.0, 0.0) - 0.02).abs() < 1e-5);
        assert!((switch_time(true, 0.0, 1.0) - 0.03).abs() < 1e-5);
    }

    #[test]
    fn switching_has_hysteresis() {
        assert!(Brake::engaged_after(true, 0.5));
        assert!(!Brake::engaged_after(false, 0.5));
        assert!(!Brake::engaged_after(true, RELEASE_ABOVE));
        assert!(Brake::engaged_after(false, ENGAGE_BELOW));
        // the indicator of the state after a switch is not zero
        assert!(Brake::switch_indicator(false, RELEASE_ABOVE) != 0.0);
        assert!(Brake::switch_indicator(true, ENGAGE_BELOW) != 0.0);
    }

    #[test]
    fn with_no_rise_time_the_force_steps_to_full() {
        assert_eq!(B.static_limit(true, true, ENGAGE_BELOW), 900.0);
        assert_eq!(B.sliding_force(true, true, 0.3), 900.0);
        assert_eq!(B.static_limit(false, true, 0.0), 0.0);
        assert_eq!(B.static_limit(true, false, 0.0), 0.0);
    }

    #[test]
    fn the_force_reaches_full_the_rise_time_after_pad_contact() {
        // Vent from full (opening 1 -> 0), integrate the brake chamber and
        // time the force from contact (engaged) to 99.99 % and 100 %.
        let b = Brake {
            rise_time: 0.008,
            ..B
        };
        let (mut p, mut t, dt) = (1.0, 0.0, 1e-7);
        let mut contact = None;
        let mut full = None;
        let mut last = 0.0;
        while full.is_none() {
            p += dt * b.pressure_rate(0.0, p);
            t += dt;
            let engaged = p <= ENGAGE_BELOW;
            if engaged && contact.is_none() {
                contact = Some(t);
            }
            let f = b.static_limit(engaged, true, p);
            assert!(f >= last, "the force rises monotonically");
            last = f;
            if f >= 900.0 {
                full = Some(t);
            }
        }
        let rise = full.unwrap() - contact.unwrap();
        assert!((rise - 0.008).abs() < 1e-6, "rise time {rise}");
        // halfway in pressure is a little before halfway in time (the
        // exponential vent is fastest first)
        let half = ENGAGE_BELOW - 0.5 * (ENGAGE_BELOW - ENGAGE_BELOW * 0.45f64.powf(0.4));
        assert!((b.force_fraction(half) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_bite_indicator_crosses_after_the_engagement_travel() {
        let b = Brake {
            engagement_travel: 0.5e-3,
            ..B
        };
        assert!(!b.bites_at_once() && B.bites_at_once());
        assert!(b.bite_indicator(true, false, 0.2, 0.2) > 0.0);
        assert!(b.bite_indicator(true, false, 0.2, 0.2004) > 0.0);
        assert!(b.bite_indicator(true, false, 0.2, 0.2006) < 0.0);
        assert!(b.bite_indicator(true, false, 0.2, 0.1994) < 0.0);
        // nothing to bite: released, or already bitten
        assert_eq!(b.bite_indicator(false, false, 0.2, 0.3), 1.0);
        assert_eq!(b.bite_indicator(true, true, 0.2, 0.3), 1.0);
    }

    #[test]
    fn rate_is_continuous_where_filling_turns_to_venting() {
        assert_eq!(B.pressure_rate(0.7, 0.7), 0.0);
        assert!(B.pressure_rate(0.7, 0.7 - 1e-12).abs() < 1e-9);
        assert!(B.pressure_rate(0.7, 0.7 + 1e-12).abs() < 1e-9);
    }
}
