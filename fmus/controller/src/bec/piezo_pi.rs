//! The fine positioning loop: a sampled PI on the amplifier input u_a
//! (paper, section 4: "PI for piezoelectric one"; Table 1: u_a = 5 ± Δu_a).
//!
//! ```text
//!     e_k  = y_p - y_q,k                       (quantised load position)
//!     I_k  = I_k-1 + K_i·T_s·e_k               (unless it winds up, see below)
//!     u_a  = clamp(u_0 + K_p·e_k + I_k, u_min, u_max)
//! ```
//!
//! e > 0 raises u_a: the stage extends with u_a and the load position is
//! y_load = slide + x(u_a).
//!
//! Anti-windup by conditional integration: the integral is not advanced
//! when that would push an output already at a limit further into it, and it
//! is kept within [u_min - u_0, u_max - u_0], so that leaving a saturation
//! takes no unwinding time.
//!
//! Gain choice (defaults): the plant seen by the loop is the static stage
//! gain G ≈ 700 µm / 10 V = 70 µm/V behind the amplifier (slew-limited) and
//! the leaf-spring stage, a lightly damped resonator (piezo FMU defaults:
//! 81.6 Hz, ζ ≈ 0.05, so a resonant gain Q ≈ 10), and one sample of delay.
//! The loop must therefore stay well below 1 at the resonance, not only at
//! DC:
//! - K_p = 500 V/m: K_p·G·Q = 0.35 at the resonance. (A first choice of
//!   5000 V/m, tuned on a static plant, made the whole system limit-cycle
//!   at the stage resonance, u_a swinging rail to rail.) One count of
//!   error (25 µm) moves the stage by under a micrometre proportionally:
//!   no proportional limit cycle on the quantiser.
//! - K_i = 2e5 V/(m·s): crossover ω_c ≈ K_i·G = 14 rad/s (2.2 Hz), a
//!   factor 36 below the resonance (512 rad/s), where the integral path's
//!   gain is ω_c/ω_r·Q ≈ 0.27. The closed loop (static plant) has the time
//!   constant (1 + K_p·G)/(K_i·G) ≈ 74 ms; a 0.35 mm error (the piezo's
//!   half range) is inside one count after ~2.6 time constants (~0.2 s).
//!   The integral stops when the quantised error is zero, so the loop
//!   rests with |true error| <= half a count.

use serde::{Deserialize, Serialize};

/// Gains and limits of the PI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PiGains {
    /// Proportional gain [V/m].
    pub kp: f64,
    /// Integral gain [V/(m·s)].
    pub ki: f64,
    /// Sample period [s].
    pub ts: f64,
    /// Nominal (starting) amplifier input [V].
    pub u0: f64,
    pub u_min: f64,
    pub u_max: f64,
}

impl PiGains {
    /// The FMU's start values (loop design: the FMU parameters' docs).
    pub const DEFAULT: Self = Self {
        kp: 500.0,
        ki: 2e5,
        ts: 1e-3,
        u0: 5.0,
        u_min: 0.0,
        u_max: 10.0,
    };
}

impl Default for PiGains {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// PI memory.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PiezoPi {
    /// Integral part [V], relative to u_0.
    pub integral: f64,
    /// The last sample wanted more than a limit gives (output clamped, or
    /// integration held back by the anti-windup).
    pub limited: bool,
}

impl PiezoPi {
    /// One sample: the new amplifier input for the error `e` [m].
    pub fn step(&mut self, g: &PiGains, e: f64) -> f64 {
        let p = g.kp * e;
        let di = g.ki * g.ts * e;
        let trial = g.u0 + p + self.integral + di;
        let winds_up = (trial > g.u_max && di > 0.0) || (trial < g.u_min && di < 0.0);
        if !winds_up {
            self.integral += di;
        }
        self.integral = self.integral.clamp(g.u_min - g.u0, g.u_max - g.u0);
        let demand = g.u0 + p + self.integral;
        self.limited = winds_up || demand > g.u_max || demand < g.u_min;
        demand.clamp(g.u_min, g.u_max)
    }

    /// True when the last sample asked for more than the limits give: the
    /// stage cannot go further. (Not "u at a limit": conditional
    /// integration stops the integral where the output touches the limit,
    /// which may leave u a hair inside it.)
    pub fn saturated(&self) -> bool {
        self.limited
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 70e-6; // m/V
    const RES: f64 = 0.025e-3;

    /// Close the loop on a stage x = G·(u - 5 V) behind a first-order lag of
    /// `tau`, quantised sensor, one sample of delay; returns the error
    /// history [m] (true, not quantised) for an initial error `e0`.
    fn close_loop(e0: f64, tau: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
        let g = PiGains::default();
        let mut pi = PiezoPi::default();
        let (y_p, slide) = (0.25, 0.25 - e0);
        let mut x = 0.0;
        let (mut errs, mut us) = (Vec::new(), Vec::new());
        for _ in 0..n {
            let y = slide + x;
            let y_q = (y / RES).round() * RES;
            let u = pi.step(&g, y_p - y_q);
            // plant over one sample with u held (exact for the lag)
            let target = G * (u - g.u0);
            x = target + (x - target) * (-g.ts / tau).exp();
            errs.push(y_p - (slide + x));
            us.push(u);
        }
        (errs, us)
    }

    #[test]
    fn corrects_the_piezo_half_range_within_a_count_and_stays() {
        for e0 in [0.3e-3, -0.3e-3, 0.1e-3, -0.04e-3] {
            for tau in [0.2e-3, 1e-3, 3e-3] {
                let (errs, _) = close_loop(e0, tau, 400);
                let first_inside = errs
                    .iter()
                    .position(|e| e.abs() <= RES)
                    .expect("never inside one count");
                assert!(
                    first_inside < 200,
                    "e0 = {e0}, tau = {tau}: inside one count only after {first_inside} samples"
                );
                let worst_after = errs[first_inside + 50..]
                    .iter()
                    .fold(0.0f64, |m, e| m.max(e.abs()));
                assert!(
                    worst_after <= RES,
                    "e0 = {e0}, tau = {tau}: left the band: {worst_after}"
                );
                assert!(
                    errs.last().unwrap().abs() <= RES / 2.0 + 1e-12,
                    "rests within half a count"
                );
            }
        }
    }

    #[test]
    fn no_overshoot_beyond_one_count() {
        let (errs, _) = close_loop(0.3e-3, 1e-3, 400);
        let overshoot = errs.iter().fold(0.0f64, |m, e| m.max(-e));
        assert!(overshoot <= RES, "overshoot {overshoot}");
    }

    #[test]
    fn output_stays_within_limits_and_does_not_wind_up() {
        let g = PiGains::default();
        let mut pi = PiezoPi::default();
        // A large error the stage cannot correct: u goes to 10 V and stays.
        for _ in 0..10_000 {
            let u = pi.step(&g, 2e-3);
            assert!((g.u_min..=g.u_max).contains(&u));
            assert!((g.u_min..=g.u_max).contains(&u));
        }
        assert!(pi.saturated(), "asking for more than 10 V is saturation");
        assert!(pi.integral <= g.u_max - g.u0);
        // The sign flips: the output leaves the limit at the very next sample.
        let u = pi.step(&g, -1e-4);
        assert!(u < g.u_max, "wound up: {u}");
    }

    #[test]
    fn starts_from_nominal_and_zero_error_keeps_it() {
        let g = PiGains::default();
        let mut pi = PiezoPi::default();
        assert_eq!(pi.step(&g, 0.0), 5.0);
        let u = pi.step(&g, 1e-4);
        assert!(u > 5.0, "positive error must raise u_a");
        assert!(!pi.saturated());
    }
}
