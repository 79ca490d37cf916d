//! One solenoid: magnetic circuit, electric circuit, pull force.
//!
//! The state is the magnetic flux φ through the pole face (area `A`); the
//! coil current is algebraic, from the magnetic circuit (eq. 2):
//!
//! ```text
//! N·i = H_core(φ/A)·l_c + φ/(μ0·A)·gap                       (eq. 2)
//! N·(1 + α)·dφ/dt + R·i = u                                  (eq. 3)
//! F = φ²/(2·μ0·A)                                            (eq. 1, first term)
//! ```
//!
//! `H_core(B)` is the linearised magnetisation curve of Fig. 8: slope
//! μ0·μ_r up to the saturation flux density B_s, then the saturation zone.
//! Fig. 8 draws that zone flat (φ = φ_s); a strictly flat zone would make
//! the current jump to u/R the instant the core saturates (zero incremental
//! inductance), so the zone is given the residual slope μ0·μ_r,sat instead
//! (assumption A-EM1: μ_r,sat = 1, i.e. saturated iron is as permeable as
//! air, the physical limit). With that slope the flux, hence the force,
//! practically stops growing once saturated (see the tests).
//!
//! In the linear zone and at a fixed gap these equations are the paper's
//! eq. 19 with the coefficients q, p, r of eqs. 20-22, whose step response
//! (eqs. 23-26) and early spool motion (eqs. 27-30) are given here as closed
//! forms for the tests and for the design note in the crate docs.

use serde::{Deserialize, Serialize};

/// Vacuum permeability [H/m] (the classical exact value 4π·1e-7; the
/// 2019 SI value differs by 1e-10 relative, irrelevant here).
pub const MU_0: f64 = 4.0e-7 * std::f64::consts::PI;

/// Coil and magnetic circuit data of one solenoid (both solenoids of the
/// 5/3 valve are identical: assumption A-EM2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Electromagnet {
    /// Coil resistance R [Ohm].
    pub resistance: f64,
    /// Number of turns N [1].
    pub turns: f64,
    /// Pole face area A [m2] (the flux path and the force act on it).
    pub pole_area: f64,
    /// Air gap d with the spool centred / at rest (z = 0) [m].
    pub air_gap: f64,
    /// Magnetic core length l_c [m].
    pub core_length: f64,
    /// Relative permeability of the core below saturation μ_r [1].
    pub mu_r: f64,
    /// Relative permeability of the core in the saturation zone [1].
    pub mu_r_sat: f64,
    /// Saturation flux density B_s, referred to the pole area A [T].
    pub b_sat: f64,
    /// Eddy-current coefficient α of eq. 3 [1].
    pub eddy: f64,
}

impl Electromagnet {
    /// Saturation flux φ_s = B_s·A [Wb] (Fig. 8).
    pub fn saturation_flux(&self) -> f64 {
        self.b_sat * self.pole_area
    }

    /// Field strength in the core for the flux density `b` (odd function):
    /// the two-segment linearisation of Fig. 8, inverted (H as a function
    /// of B, which is what eq. 2 needs when φ is the state).
    pub fn core_field(&self, b: f64) -> f64 {
        let b_abs = b.abs();
        let h = if b_abs <= self.b_sat {
            b_abs / (MU_0 * self.mu_r)
        } else {
            self.b_sat / (MU_0 * self.mu_r) + (b_abs - self.b_sat) / (MU_0 * self.mu_r_sat)
        };
        h.copysign(b)
    }

    /// Coil current [A] for flux `phi` [Wb] and air gap `gap` [m] (eq. 2,
    /// with the saturating core).
    pub fn current(&self, phi: f64, gap: f64) -> f64 {
        let b = phi / self.pole_area;
        (self.core_field(b) * self.core_length + b / MU_0 * gap) / self.turns
    }

    /// dφ/dt [Wb/s] from the electric circuit (eq. 3) at voltage `u` [V].
    pub fn flux_rate(&self, u: f64, phi: f64, gap: f64) -> f64 {
        (u - self.resistance * self.current(phi, gap)) / (self.turns * (1.0 + self.eddy))
    }

    /// Pull force on the armature [N] (Maxwell's pull, eq. 1 first term).
    pub fn force(&self, phi: f64) -> f64 {
        phi * phi / (2.0 * MU_0 * self.pole_area)
    }

    /// Flux [Wb] at which the pull equals `force` [N]: φ0 = sqrt(2 μ0 A F0)
    /// (section 3, case a).
    pub fn flux_for_force(&self, force: f64) -> f64 {
        (2.0 * MU_0 * self.pole_area * force.max(0.0)).sqrt()
    }

    /// Effective magnetic length l_c/μ_r + d at z = 0 [m] (eqs. 20, 25).
    fn linear_length(&self) -> f64 {
        self.core_length / self.mu_r + self.air_gap
    }

    /// q of eq. 20 [1/s]: the inverse electric time constant at z = 0,
    /// R / (L0·(1+α)) with L0 = μ0·A·N² / (l_c/μ_r + d).
    pub fn q(&self) -> f64 {
        self.r() * self.linear_length()
    }

    /// p of eq. 21 [1/(turn)]: dφ/dt per volt.
    pub fn p(&self) -> f64 {
        1.0 / (self.turns * (1.0 + self.eddy))
    }

    /// r of eq. 22 [1/(m·s)]: how closing the gap speeds the flux build-up.
    pub fn r(&self) -> f64 {
        self.resistance / (MU_0 * self.pole_area * self.turns * self.turns * (1.0 + self.eddy))
    }

    /// Flux of the step response at z = 0 (eq. 23) [Wb], linear zone.
    pub fn step_flux(&self, u: f64, t: f64) -> f64 {
        self.p() * u / self.q() * (1.0 - (-self.q() * t).exp())
    }

    /// Current of the step response at z = 0 (eq. 24 with p1 of eq. 25,
    /// which as printed lacks the factor u: p1 = p·u·(l_c/μ_r + d)/(μ0·A·N),
    /// so that p1/q = u/R) [A], linear zone.
    pub fn step_current(&self, u: f64, t: f64) -> f64 {
        let p1 = self.p() * u * self.linear_length() / (MU_0 * self.pole_area * self.turns);
        p1 / self.q() * (1.0 - (-self.q() * t).exp())
    }

    /// Switching delay t_1 of eq. 26 [s]: the step response's flux reaches
    /// `phi0`. As printed the argument of ln is p·u/(p - q·φ0); from eq. 23
    /// it is p·u/(p·u - q·φ0). `None` if the flux never gets there.
    pub fn switching_delay(&self, u: f64, phi0: f64) -> Option<f64> {
        let pu = self.p() * u;
        let margin = pu - self.q() * phi0;
        (margin > 0.0).then(|| (pu / margin).ln() / self.q())
    }

    /// β1, β2 of eq. 29: flux φ ≈ φ0 + β1·t + β2·t² after t_1 (eq. 30).
    pub fn flux_series(&self, u: f64, phi0: f64) -> (f64, f64) {
        let beta1 = self.p() * u - self.q() * phi0;
        (beta1, -self.q() / 2.0 * beta1)
    }

    /// α3 of eq. 29 [m/s³]: spool travel z ≈ α3·(t - t_1)³ (eq. 30) for a
    /// spool of mass `mass`. Eq. 29 as printed reads α3 = φ0·β1/3; from
    /// eq. 27 (z'' = n·φ² - f0 - ω²z, n = 1/(2 μ0 A m_r)) the leading term
    /// is z'' ≈ 2·n·φ0·β1·t, so α3 = n·φ0·β1/3: the factor n is restored.
    pub fn alpha3(&self, u: f64, phi0: f64, mass: f64) -> f64 {
        let n = 1.0 / (2.0 * MU_0 * self.pole_area * mass);
        let (beta1, _) = self.flux_series(u, phi0);
        n * phi0 * beta1 / 3.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::valve::ValveParams;

    fn magnet() -> Electromagnet {
        ValveParams::default().magnet
    }

    /// Steady flux at constant u and gap: solve R·i(φ) = u (i is monotonic
    /// in φ) by bisection.
    fn steady_flux(m: &Electromagnet, u: f64, gap: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, 1.0e-2);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if m.resistance * m.current(mid, gap) > u {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn linear_zone_is_eq_2() {
        let m = magnet();
        let phi = 0.5 * m.saturation_flux();
        let gap = 1.0e-3;
        let eq2 = phi / (MU_0 * m.pole_area) * (m.core_length / m.mu_r + gap) / m.turns;
        assert!((m.current(phi, gap) - eq2).abs() <= 1e-12 * eq2);
        assert_eq!(m.current(-phi, gap), -m.current(phi, gap));
    }

    #[test]
    fn magnetisation_curve_is_continuous_at_saturation() {
        let m = magnet();
        let below = m.core_field(m.b_sat * (1.0 - 1e-12));
        let above = m.core_field(m.b_sat * (1.0 + 1e-12));
        assert!((above - below).abs() < 1e-6 * below, "{below} vs {above}");
    }

    #[test]
    fn eq_19_coefficients_reproduce_eq_3_in_the_linear_zone() {
        // dφ/dt = p·u - q·φ + r·φ·z (eq. 19) with gap = d - z.
        let m = magnet();
        let (u, phi, z) = (24.0, 0.3 * m.saturation_flux(), 0.4e-3);
        let eq19 = m.p() * u - m.q() * phi + m.r() * phi * z;
        let ode = m.flux_rate(u, phi, m.air_gap - z);
        assert!((ode - eq19).abs() < 1e-9 * eq19.abs(), "{ode} vs {eq19}");
    }

    #[test]
    fn steady_current_of_eq_24_is_u_over_r() {
        let m = magnet();
        let i_inf = m.step_current(24.0, 10.0);
        assert!((i_inf - 24.0 / m.resistance).abs() < 1e-12);
    }

    #[test]
    fn saturation_stops_the_force_growth_statically() {
        // Spool at the end stop (smallest gap): doubling the voltage doubles
        // the current; a linear circuit would give 4x the pull (+300 %), the
        // saturated one gives a small fraction of that growth.
        let m = magnet();
        let gap = m.air_gap - ValveParams::default().spool.stroke;
        let f24 = m.force(steady_flux(&m, 24.0, gap));
        let f48 = m.force(steady_flux(&m, 48.0, gap));
        assert!(steady_flux(&m, 24.0, gap) > m.saturation_flux());
        println!("saturated: F(48 V)/F(24 V) = {}", f48 / f24);
        assert!(
            f48 / f24 - 1.0 < 0.05 * 3.0,
            "saturated: F(48 V)/F(24 V) = {}",
            f48 / f24
        );
        // Same check below saturation (a quarter of the voltage at z = 0):
        // the force goes with u².
        let f3 = m.force(steady_flux(&m, 3.0, m.air_gap));
        let f6 = m.force(steady_flux(&m, 6.0, m.air_gap));
        assert!((f6 / f3 - 4.0).abs() < 1e-6, "linear: {}", f6 / f3);
    }

    #[test]
    fn incremental_pull_per_ampere_turn_collapses_in_saturation() {
        let m = magnet();
        let gap = 1.0e-3;
        let slope = |phi: f64| {
            let dphi = 1e-6 * m.saturation_flux();
            let df = m.force(phi + dphi) - m.force(phi - dphi);
            let dni = m.turns * (m.current(phi + dphi, gap) - m.current(phi - dphi, gap));
            df / dni
        };
        let below = slope(0.95 * m.saturation_flux());
        let above = slope(1.05 * m.saturation_flux());
        assert!(
            above < below / 20.0,
            "dF/d(Ni): {below} below, {above} above saturation"
        );
    }
}
