//! The high-voltage amplifier (PI E-472 class): control voltage u (0..10 V)
//! to stack voltage V (0..1000 V).
//!
//! Three limits, in the order a real linear HV amplifier shows them:
//! - gain and output rails: the set point is `gain·u` clipped to
//!   `[v_min, v_max]` (the output stage cannot leave its supply rails);
//! - small-signal bandwidth: a first-order lag of corner `f_bw` towards
//!   that set point (A: one dominant pole);
//! - current limit: the stack is a capacitor `C_s`, so an output current
//!   limited to `I_max` is a slew-rate limit `|dV/dt| <= I_max / C_s`
//!   (large-signal bandwidth `f_max = I_max / (π·V_pp·C_s)`).
//!
//! Why the slew limit uses the catalogue (free) capacitance only and not
//! the motional current of eq. 17 (`n·dx/dt`): the amplifier then drives V
//! monotonically towards its set point within each communication step (the
//! input is held), which keeps the Prandtl-Ishlinskii memory exact (see
//! `hysteresis::prandtl_ishlinskii`). The motional current is a few mA at
//! the stage's quasi-static speeds (A, named in the report).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Amplifier {
    /// Voltage gain [V/V].
    pub gain: f64,
    /// Output rails [V].
    pub v_min: f64,
    pub v_max: f64,
    /// Time constant of the small-signal pole, 1/(2π f_bw) [s].
    pub tau: f64,
    /// Slew-rate limit I_max / C_s [V/s].
    pub slew: f64,
}

impl Amplifier {
    pub fn new(gain: f64, v_min: f64, v_max: f64, bandwidth_hz: f64, i_max: f64, c_s: f64) -> Self {
        Self {
            gain,
            v_min,
            v_max,
            tau: 1.0 / (2.0 * std::f64::consts::PI * bandwidth_hz),
            slew: i_max / c_s,
        }
    }

    /// The output the amplifier settles to for control voltage `u` [V].
    pub fn set_point(&self, u: f64) -> f64 {
        (self.gain * u).clamp(self.v_min, self.v_max)
    }

    /// dV/dt at output voltage `v` for control voltage `u`. Its sign is
    /// the sign of `set_point(u) - v`: V moves monotonically towards the
    /// set point while u is held.
    pub fn rate(&self, v: f64, u: f64) -> f64 {
        ((self.set_point(u) - v) / self.tau).clamp(-self.slew, self.slew)
    }

    /// ∂(dV/dt)/∂V: -1/τ on the small-signal lag, 0 at the slew limit.
    pub fn rate_slope(&self, v: f64, u: f64) -> f64 {
        if ((self.set_point(u) - v) / self.tau).abs() < self.slew {
            -1.0 / self.tau
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e472() -> Amplifier {
        Amplifier::new(100.0, 0.0, 1000.0, 2000.0, 0.02, 0.3e-6)
    }

    #[test]
    fn gain_and_rails() {
        let a = e472();
        assert_eq!(a.set_point(5.0), 500.0);
        assert_eq!(a.set_point(10.0), 1000.0);
        assert_eq!(a.set_point(10.5), 1000.0);
        assert_eq!(a.set_point(-1.0), 0.0);
    }

    #[test]
    fn small_signal_is_first_order_with_the_bandwidth_pole() {
        let a = e472();
        // 1 V below the set point: far from the slew limit, rate = error/tau.
        let r = a.rate(499.0, 5.0);
        assert!((r - 1.0 * 2.0 * std::f64::consts::PI * 2000.0).abs() < 1e-9);
    }

    #[test]
    fn large_signal_is_slew_limited_by_the_current_limit() {
        let a = e472();
        assert!((a.rate(0.0, 10.0) - 0.02 / 0.3e-6).abs() < 1e-6);
        assert!((a.rate(1000.0, 0.0) + 0.02 / 0.3e-6).abs() < 1e-6);
    }
}
