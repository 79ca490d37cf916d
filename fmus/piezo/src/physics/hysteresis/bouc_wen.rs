//! Bouc-Wen hysteresis of the stack (the form used for piezo actuators):
//!
//! ```text
//! y = d·V - h,      dh/dt = α·d·dV/dt - β·|dV/dt|·h - γ·dV/dt·|h|
//! ```
//!
//! h [m] is the hysteretic part of the displacement, d [m/V] the
//! piezoelectric gain, α [1], β and γ [1/V] the loop shape (n = 1). With
//! β >= |γ| and β + γ > 0 the loop is clockwise in (V, y) - the falling
//! branch lies above the rising one, as in Fig. 18 - and bounded,
//! |h| < α·d/(β+γ).
//!
//! The law is rate-independent: along a monotone sweep dh/dV depends on h
//! only, and written with q = s·h (s = sign of dV) and the distance u
//! swept, dq/du = α·d - β·q - γ·|q| whatever the direction. That has a
//! closed-form solution (an exponential on each side of q = 0), used here
//! for the calibration and in the tests; the FMU integrates the rate form
//! with the other states.
//!
//! Reference state (assumption, named): a real stack has been cycled over
//! its range before use (poling, run-in), so at 0 V it sits at the bottom
//! of the full-range major loop, not at h = 0. We start it there and
//! measure the displacement from that point, so the full-range loop closes
//! at 0 V (as a unipolar piezo loop does) and 0 V gives y = 0. A virgin
//! start (h = 0) would leave ~9 % of the stroke as a remanence after the
//! first cycle.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoucWen {
    /// Piezoelectric gain d [m/V].
    pub d: f64,
    pub alpha: f64,
    /// β and γ of the loop shape [1/V].
    pub beta: f64,
    pub gamma: f64,
    /// h at the bottom of the full-range major loop (0 V): the reference.
    pub h_ref: f64,
}

impl BoucWen {
    /// A Bouc-Wen stack whose full-range major loop, from `0` to
    /// `v_nominal`, rises from 0 to `stroke`: solves for d (h scales with d,
    /// so the loop for d = 1 gives it directly).
    pub fn calibrated(alpha: f64, beta: f64, gamma: f64, stroke: f64, v_nominal: f64) -> Self {
        let unit = Self {
            d: 1.0,
            alpha,
            beta,
            gamma,
            h_ref: 0.0,
        };
        let h_top = unit.major_loop_top(v_nominal);
        // Rising branch of the major loop: from h = -h_top to +h_top.
        let d = stroke / (v_nominal - 2.0 * h_top);
        let h_ref = -h_top * d;
        Self {
            d,
            alpha,
            beta,
            gamma,
            h_ref,
        }
    }

    /// Displacement y [m] at voltage `v` [V] and hysteretic state `h` [m],
    /// measured from the reference state at 0 V.
    pub fn output(&self, v: f64, h: f64) -> f64 {
        self.d * v - (h - self.h_ref)
    }

    /// dh/dt for dV/dt = `v_dot`.
    pub fn rate(&self, h: f64, v_dot: f64) -> f64 {
        self.alpha * self.d * v_dot - self.beta * v_dot.abs() * h - self.gamma * v_dot * h.abs()
    }

    /// (∂rate/∂h, ∂rate/∂(dV/dt)) of [`Self::rate`].
    pub fn rate_partials(&self, h: f64, v_dot: f64) -> (f64, f64) {
        (
            -self.beta * v_dot.abs() - self.gamma * v_dot * h.signum(),
            self.alpha * self.d - self.beta * v_dot.signum() * h - self.gamma * h.abs(),
        )
    }

    /// h after a monotone sweep of `dv` volts (either sign) from state `h`:
    /// the exact solution of the rate law.
    pub fn sweep(&self, h: f64, dv: f64) -> f64 {
        if dv == 0.0 {
            return h;
        }
        let s = dv.signum();
        let a = self.alpha * self.d;
        let mut q = s * h;
        let mut u = dv.abs();
        if q < 0.0 {
            // Against the sweep: dq/du = a - (β-γ)·q, q rises to 0 after u0.
            let b = self.beta - self.gamma;
            let u0 = if b > 0.0 {
                (-q * b / a).ln_1p() / b
            } else {
                -q / a
            };
            if u <= u0 {
                let q_end = if b > 0.0 {
                    a / b + (q - a / b) * (-b * u).exp()
                } else {
                    q + a * u
                };
                return s * q_end.min(0.0);
            }
            q = 0.0;
            u -= u0;
        }
        // With the sweep: dq/du = a - (β+γ)·q, q -> a/(β+γ).
        let b = self.beta + self.gamma;
        s * (a / b + (q - a / b) * (-b * u).exp())
    }

    /// h at the top of the periodic (major) loop between 0 and `span` volts;
    /// the bottom is its negative (the loop is point-symmetric in h).
    pub fn major_loop_top(&self, span: f64) -> f64 {
        // Fixed point of q -> sweep(-q, span): a contraction, converges in
        // a few cycles for the usual loop shapes.
        let mut h = 0.0;
        for _ in 0..10_000 {
            let next = self.sweep(-h, span);
            if (next - h).abs() <= 1e-15 * next.abs().max(f64::MIN_POSITIVE) {
                return next;
            }
            h = next;
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// parameters.md: α = 0.35, β = γ = 0.002 1/V; stroke 700 µm at 1000 V.
    fn stack() -> BoucWen {
        BoucWen::calibrated(0.35, 0.002, 0.002, 700e-6, 1000.0)
    }

    /// Independent check of `sweep`: midpoint integration of the rate law.
    fn integrate(bw: &BoucWen, mut h: f64, dv: f64) -> f64 {
        let n = 200_000;
        let step = dv / n as f64;
        for _ in 0..n {
            let mid = h + 0.5 * bw.rate(h, step);
            h += bw.rate(mid, step);
        }
        h
    }

    #[test]
    fn exact_sweep_matches_the_integrated_rate_law() {
        for (alpha, beta, gamma) in [
            (0.35, 0.002, 0.002),
            (0.3, 0.003, 0.001),
            (0.4, 0.002, -0.001),
        ] {
            let bw = BoucWen::calibrated(alpha, beta, gamma, 700e-6, 1000.0);
            for (h0, dv) in [
                (0.0, 1000.0),
                (bw.h_ref, 1000.0),
                (-bw.h_ref, -1000.0),
                (-bw.h_ref, -300.0),
                (bw.h_ref, 50.0),
            ] {
                let exact = bw.sweep(h0, dv);
                let numeric = integrate(&bw, h0, dv);
                assert!(
                    (exact - numeric).abs() < 1e-12,
                    "α {alpha} β {beta} γ {gamma}, h0 {h0}, dv {dv}: {exact} vs {numeric}"
                );
            }
        }
    }

    #[test]
    fn major_loop_is_periodic_and_calibrated_to_the_stroke() {
        let bw = stack();
        let top = bw.sweep(bw.h_ref, 1000.0);
        assert!(
            (top + bw.h_ref).abs() < 1e-15,
            "top {top} bottom {}",
            bw.h_ref
        );
        assert!((bw.sweep(top, -1000.0) - bw.h_ref).abs() < 1e-15);
        assert!((bw.output(1000.0, top) - 700e-6).abs() < 1e-15);
        assert!(bw.output(0.0, bw.h_ref).abs() < 1e-18);
    }

    /// The widest gap of the major loop for β = γ, derived by hand (d = 1:
    /// every length scales with d, so the ratio does not depend on it).
    ///
    /// With β = γ the rate law along a sweep of u volts is dq/du = α while
    /// q < 0 (against the sweep) and dq/du = α - 2β·q once q >= 0. The
    /// rising branch of the loop over [0, S] starts at h = -H, so
    /// h(u) = -H + α·u up to u0 = H/α, then (α/2β)·(1 - e^(-2β(u - u0))),
    /// and the loop closes when h(S) = H (a fixed point, iterated here).
    /// The falling branch is the rising one turned about the loop's centre,
    /// h_fall(v) = -h(S - v), so the gap is h(v) + h(S - v): concave in v,
    /// widest at v = S/2, where it is 2·h(S/2). The travel is S - 2H.
    fn widest_gap_over_travel_for_equal_beta_and_gamma(alpha: f64, beta: f64, span: f64) -> f64 {
        let k = 2.0 * beta;
        let mut top = 0.0;
        for _ in 0..1000 {
            top = alpha / k * (1.0 - (-k * (span - top / alpha)).exp());
        }
        let u0 = top / alpha;
        let h = |u: f64| {
            if u <= u0 {
                -top + alpha * u
            } else {
                alpha / k * (1.0 - (-k * (u - u0)).exp())
            }
        };
        2.0 * h(span / 2.0) / (span - 2.0 * top)
    }

    #[test]
    fn loop_width_is_the_closed_form_one() {
        // The model's loop, traced with `sweep` and read through `output`,
        // sampled every volt: its widest gap between the falling and the
        // rising branch, relative to the travel, against the derivation.
        for (alpha, beta) in [(0.35, 0.002), (0.2, 0.001), (0.5, 0.004)] {
            let bw = BoucWen::calibrated(alpha, beta, beta, 700e-6, 1000.0);
            let n = 1000;
            let mut widest: f64 = 0.0;
            for i in 0..=n {
                let v = 1000.0 * i as f64 / n as f64;
                let rising = bw.output(v, bw.sweep(bw.h_ref, v));
                let falling = bw.output(v, bw.sweep(-bw.h_ref, v - 1000.0));
                // Clockwise: the falling branch is never below the rising one.
                assert!(falling >= rising - 1e-18, "falling below rising at {v} V");
                widest = widest.max(falling - rising);
            }
            let rel = widest / 700e-6;
            let expected = widest_gap_over_travel_for_equal_beta_and_gamma(alpha, beta, 1000.0);
            assert!(
                (rel - expected).abs() <= 1e-9 * expected,
                "α {alpha}, β = γ = {beta}: widest gap {rel}, derived {expected}"
            );
        }
    }
}
