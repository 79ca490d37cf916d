//! A first guess of the braking start y_f from the AL coast (paper, eq. 31).
//!
//! In AL the pressure-centre valve pressurises both chambers; with equal
//! piston areas the pneumatic force vanishes and eq. 15 leaves
//!
//! ```text
//!     m_r · dv/dt = -c_η · v - F
//! ```
//!
//! (F a constant resistance: Coulomb friction, external load). Integrated
//! over distance (m v dv = -(c_η v + F) dy) from v_f to rest:
//!
//! ```text
//!     s(v_f) = m_r·v_f/c_η - (F·m_r/c_η²) · ln(1 + c_η·v_f/F)
//!     y_f    = y_p - s(v_f)
//! ```
//!
//! Eq. 31 as printed, y_f = y_p + m v²/F - m v/c - (F m/c²) ln(F/(c v)),
//! is not this: for the default slide (3 kg, 60 N·s/m, 20 N, 0.8 m/s) it puts
//! y_f 71 mm *past* the target, and it diverges as c_η -> 0 instead of
//! tending to the Coulomb stop m v²/(2F). The derived form above is used;
//! its limits are m v/c_η (F -> 0) and m v²/(2F) (c_η -> 0). The test below
//! checks it against a step-by-step integration of the equation of motion.
//!
//! The valve's release. The AL command does not make AL at once: the 5/3
//! valve's spool needs t_release (~28 ms in the valve FMU: the magnet's
//! flux decays, the spring returns the spool past its overlap) before the
//! supply edge of chamber 1 closes. Until then the slide drives on at
//! about v_f, `v_f·t_release` (22 mm at 0.8 m/s), which eq. 31 leaves out
//! and which made its first guess land ~20 mm long. The braking start is
//!
//! ```text
//!     y_f = y_p - v_f·t_release - s(v_f)
//! ```
//!
//! (the speed taken as constant over the release: the last of the
//! acceleration and the first of the deceleration roughly cancel).

/// Distance [m] the slide coasts from speed `v_f` [m/s] to rest under
/// viscous friction `c_eta` [N·s/m] and a constant resistance `f` [N],
/// mass `m` [kg]. Needs m > 0, v_f >= 0, c_eta >= 0, f >= 0, not both zero.
pub fn coast_distance(m: f64, c_eta: f64, f: f64, v_f: f64) -> f64 {
    if f == 0.0 {
        return m * v_f / c_eta;
    }
    if c_eta == 0.0 {
        return m * v_f * v_f / (2.0 * f);
    }
    let a = c_eta * v_f / f;
    if a < 1e-4 {
        // series of a - ln(1 + a): avoids the cancellation of two near-equal terms
        return f * m / (c_eta * c_eta) * (a * a / 2.0 - a * a * a / 3.0 + a.powi(4) / 4.0);
    }
    m * v_f / c_eta - f * m / (c_eta * c_eta) * a.ln_1p()
}

/// The braking start that makes the coast end at `y_p` [m], with the
/// valve's release time `t_release` [s] travelled at `v_f` before the coast.
pub fn braking_start(y_p: f64, m: f64, c_eta: f64, f: f64, v_f: f64, t_release: f64) -> f64 {
    y_p - v_f * t_release - coast_distance(m, c_eta, f, v_f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrate m dv/dt = -c v - F step by step (Heun, second order) until
    /// v = 0: the test oracle.
    fn integrate(m: f64, c: f64, f: f64, v0: f64) -> f64 {
        let dt = 1e-6;
        let accel = |v: f64| -(c * v + f) / m;
        let (mut v, mut y) = (v0, 0.0);
        loop {
            let a1 = accel(v);
            let a2 = accel(v + a1 * dt);
            let v_next = v + 0.5 * (a1 + a2) * dt;
            if v_next <= 0.0 {
                y += v * v / (2.0 * -a1); // last fraction of a step at constant deceleration
                return y;
            }
            y += 0.5 * (v + v_next) * dt;
            v = v_next;
        }
    }

    #[test]
    fn coast_distance_matches_integration_of_eq_15() {
        for (m, c, f, v) in [
            (3.0, 60.0, 20.0, 0.8),
            (1.0, 10.0, 50.0, 0.3),
            (10.0, 200.0, 5.0, 1.2),
        ] {
            let s = coast_distance(m, c, f, v);
            let num = integrate(m, c, f, v);
            assert!(
                (s - num).abs() < 1e-6 * num.max(1e-3),
                "m={m} c={c} F={f} v={v}: {s} vs {num}"
            );
        }
    }

    #[test]
    fn limits_are_pure_viscous_and_pure_coulomb() {
        assert!((coast_distance(3.0, 60.0, 0.0, 0.8) - 0.04).abs() < 1e-15);
        assert!((coast_distance(3.0, 0.0, 20.0, 0.8) - 3.0 * 0.64 / 40.0).abs() < 1e-15);
        // continuity towards the limits
        assert!((coast_distance(3.0, 60.0, 1e-9, 0.8) - 0.04).abs() < 1e-8);
        assert!((coast_distance(3.0, 1e-9, 20.0, 0.8) - 0.048).abs() < 1e-8);
    }

    #[test]
    fn eq_31_as_printed_puts_the_braking_start_past_the_target() {
        let (y_p, m, c, f, v): (f64, f64, f64, f64, f64) = (0.25, 3.0, 60.0, 20.0, 0.8);
        let printed = y_p + m * v * v / f - m * v / c - f * m / (c * c) * (f / (c * v)).ln();
        assert!(printed > y_p + 0.07, "printed eq. 31 gives {printed}");
        let derived = braking_start(y_p, m, c, f, v, 0.0);
        assert!(derived < y_p && derived > 0.2, "derived gives {derived}");
    }

    #[test]
    fn the_release_time_moves_the_braking_start_back_by_its_travel() {
        let (y_p, m, c, f, v) = (0.25, 3.0, 60.0, 20.0, 0.8);
        let without = braking_start(y_p, m, c, f, v, 0.0);
        let with = braking_start(y_p, m, c, f, v, 0.028);
        // 0.8 m/s for 28 ms: 22.4 mm earlier.
        assert!(
            (without - with - 0.0224).abs() < 1e-12,
            "{}",
            without - with
        );
        // The coast from y_f: release travel then eq. 15's coast, ending at y_p.
        assert!((with + v * 0.028 + integrate(m, c, f, v) - y_p).abs() < 1e-6);
    }
}
