//! Mass flow of air through one flow section: eqs. 10-12 of the paper, in
//! both directions, with a linear (laminar) branch near pressure ratio 1.
//!
//! ```text
//! qm = sign(p_a - p_b) · K·S/√T_a · max(p_a, p_b) · N(min/max)      (eqs. 10, 11)
//! ```
//!
//! `N` (eq. 12) is 1 while the flow is choked (ratio x <= b) and falls to 0
//! at x = 1. Two shapes are offered for the subsonic part:
//! - [`Shape::SaintVenant`], the paper's eq. 12: the isentropic nozzle
//!   `√(x^(2/χ) - x^((χ+1)/χ))`, divided by its value at `b` so that `N` is
//!   continuous at `b`. (The printed factor 2.6143 leaves a jump at b = 0.528:
//!   N(0.528+) = 0.68; the factor that closes it is 1/ψ(0.528) = 3.863.)
//! - [`Shape::Iso6358`], the ellipse of ISO 6358 `√(1 - ((x-b)/(1-b))²)`,
//!   valid for any b, e.g. the 0.2-0.37 measured on real 5/3 valves; with
//!   the subsonic index m of ISO 6358-1:2013, `(1 - ((x-b)/(1-b))²)^m`
//!   (m = 0.5 is the classical ellipse, the default).
//!
//! Catalogues give a component's sonic conductance C [m³/(s·Pa)] instead of
//! a section: ISO 6358's choked flow `qm = C·ρ_0·p_up·√(T_0/T_up)` is eq. 11's
//! `K·S·p_up/√T_up` for the section [`section_of_conductance`]
//! `S = C·ρ_0·√T_0/K` (ANR reference air, ISO 8778: ρ_0 = 1.185 kg/m³ at
//! T_0 = 293.15 K): S [mm²] = 5.02 × C [dm³/(s·bar)] for K = 0.04042.
//!
//! Both have an infinite slope at x = 1, which makes the chamber equations
//! infinitely stiff at equal pressures. Above `b_lam` (0.999) the curve is
//! replaced by the straight line through `(b_lam, N(b_lam))` and `(1, 0)`:
//! laminar flow, continuous in value at `b_lam` (ISO 6358-3 practice).

use serde::{Deserialize, Serialize};

/// The subsonic shape of the flow function N(x).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Shape {
    /// Paper eq. 12 (isentropic nozzle), normalised to be continuous at b.
    #[default]
    SaintVenant,
    /// ISO 6358 ellipse.
    Iso6358,
}

/// The orifice law with its constants. Build it with [`FlowLaw::new`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FlowLaw {
    shape: Shape,
    /// Critical pressure ratio b [1].
    b: f64,
    /// Start of the laminar branch b_lam [1].
    b_lam: f64,
    /// 1/χ, χ the adiabatic exponent [1].
    inv_chi: f64,
    /// K/√T_a [s/m]: eq. 11's constant over the root of the temperature.
    k_over_sqrt_t: f64,
    /// 1/ψ(b): normalises the Saint-Venant shape to 1 at b.
    inv_psi_b: f64,
    /// N(b_lam), the height of the laminar branch at its start.
    n_lam: f64,
    /// Subsonic index m of the ISO 6358 shape [1] (0.5: the ellipse).
    exponent: f64,
}

/// Density ρ_0 [kg/m³] of the ISO 8778 (ANR) reference air of ISO 6358.
pub const RHO_0: f64 = 1.185;
/// Temperature T_0 [K] of the ISO 8778 reference air.
pub const T_0: f64 = 293.15;

/// The section [m²] whose choked flow under eq. 11 (constant `k`
/// [√K·s/m]) equals that of the sonic conductance `c` [m³/(s·Pa)] of
/// ISO 6358: S = C·ρ_0·√T_0/K.
pub fn section_of_conductance(c: f64, k: f64) -> f64 {
    c * RHO_0 * T_0.sqrt() / k
}

/// The critical pressure ratio of an isentropic nozzle, (2/(χ+1))^(χ/(χ-1)):
/// 0.5283 for χ = 1.4. The Saint-Venant shape is monotone on [b, 1] only
/// for b at or above it.
pub fn critical_ratio(chi: f64) -> f64 {
    (2.0 / (chi + 1.0)).powf(chi / (chi - 1.0))
}

impl FlowLaw {
    /// `k` is eq. 11's K [√K·s/m] (0.04042 for air), `t_a` the air
    /// temperature [K] (the paper assumes the same T_a along the whole path).
    pub fn new(shape: Shape, k: f64, b: f64, b_lam: f64, chi: f64, t_a: f64) -> Self {
        let mut law = Self {
            shape,
            b,
            b_lam,
            inv_chi: 1.0 / chi,
            k_over_sqrt_t: k / t_a.sqrt(),
            inv_psi_b: 1.0,
            n_lam: 1.0,
            exponent: 0.5,
        };
        law.inv_psi_b = 1.0 / law.psi(b);
        law.n_lam = law.subsonic(b_lam);
        law
    }

    /// The same law with the ISO 6358 subsonic index `m` (used by
    /// [`Shape::Iso6358`] only; 0.5 is the ellipse).
    pub fn with_exponent(mut self, m: f64) -> Self {
        self.exponent = m;
        self.n_lam = self.subsonic(self.b_lam);
        self
    }

    /// ISO 6358's (1 - r²)^m and its derivative in 1 - r² (both 0 past r = 1).
    fn iso_power(&self, one_minus_r2: f64) -> (f64, f64) {
        if one_minus_r2 <= 0.0 {
            return (0.0, 0.0);
        }
        if self.exponent == 0.5 {
            let n = one_minus_r2.sqrt();
            (n, 0.5 / n)
        } else {
            let n = one_minus_r2.powf(self.exponent);
            (n, self.exponent * n / one_minus_r2)
        }
    }

    /// Isentropic nozzle function ψ(x) = √(x^(2/χ) - x^((χ+1)/χ)),
    /// computed as √(y·(y - x)) with y = x^(1/χ): one power instead of
    /// two (it is most of the cost of a cylinder's right-hand side).
    fn psi(&self, x: f64) -> f64 {
        let y = (x.ln() * self.inv_chi).exp();
        (y * (y - x)).max(0.0).sqrt()
    }

    /// ψ(x) and ψ'(x) (`ψ² = y² - x·y`, `y' = y/(χ·x)`), with the same
    /// one power as [`FlowLaw::psi`].
    fn psi_with_slope(&self, x: f64) -> (f64, f64) {
        let y = (x.ln() * self.inv_chi).exp();
        let psi = (y * (y - x)).max(0.0).sqrt();
        if psi == 0.0 {
            return (0.0, 0.0);
        }
        let dy = y * self.inv_chi / x;
        (psi, (dy * (2.0 * y - x) - y) / (2.0 * psi))
    }

    /// N(x) and N'(x) on the subsonic curve (see [`FlowLaw::subsonic`]).
    fn subsonic_with_slope(&self, x: f64) -> (f64, f64) {
        match self.shape {
            Shape::SaintVenant => {
                let (psi, dpsi) = self.psi_with_slope(x);
                let n = psi * self.inv_psi_b;
                if n >= 1.0 {
                    (1.0, 0.0)
                } else {
                    (n, dpsi * self.inv_psi_b)
                }
            }
            Shape::Iso6358 => {
                let r = (x - self.b) / (1.0 - self.b);
                // d/dx (1 - r²)^m = m·(1 - r²)^(m-1)·(-2r)/(1 - b)
                let (n, dn_d) = self.iso_power(1.0 - r * r);
                (n, -2.0 * r * dn_d / (1.0 - self.b))
            }
        }
    }

    /// N(x) and its slope N'(x) (one-sided at the corners b and b_lam).
    pub fn n_with_slope(&self, x: f64) -> (f64, f64) {
        if x <= self.b {
            (1.0, 0.0)
        } else if x <= self.b_lam {
            self.subsonic_with_slope(x)
        } else {
            let n = self.n_lam * (1.0 - x) / (1.0 - self.b_lam);
            (n, -self.n_lam / (1.0 - self.b_lam))
        }
    }

    /// [`FlowLaw::mass_flow`] with its partial derivatives: `(q, ∂q/∂p_a,
    /// ∂q/∂p_b)`. For `p_a > p_b`, `q = c·p_a·N(p_b/p_a)` (c = K·s/√T), so
    /// `∂q/∂p_b = c·N'(x)` and `∂q/∂p_a = c·(N(x) - x·N'(x))`; the other
    /// direction by symmetry.
    pub fn mass_flow_with_slopes(&self, s: f64, p_a: f64, p_b: f64) -> (f64, f64, f64) {
        if s <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let (hi, lo, sign) = if p_a >= p_b {
            (p_a, p_b, 1.0)
        } else {
            (p_b, p_a, -1.0)
        };
        let x = lo / hi;
        let (n, dn) = self.n_with_slope(x);
        // The flow exactly as mass_flow computes it.
        let q = if p_a == p_b {
            0.0
        } else {
            sign * self.k_over_sqrt_t * s * hi * n
        };
        let c = sign * self.k_over_sqrt_t * s;
        let (d_hi, d_lo) = (c * (n - x * dn), c * dn);
        if p_a >= p_b {
            (q, d_hi, d_lo)
        } else {
            (q, d_lo, d_hi)
        }
    }

    /// The subsonic curve, 1 at x = b.
    fn subsonic(&self, x: f64) -> f64 {
        match self.shape {
            // min: for b a little below the critical ratio (0.528 < 0.5283)
            // ψ rises by 2e-7 before it falls; capping keeps N monotone.
            Shape::SaintVenant => (self.psi(x) * self.inv_psi_b).min(1.0),
            Shape::Iso6358 => {
                let r = (x - self.b) / (1.0 - self.b);
                self.iso_power(1.0 - r * r).0
            }
        }
    }

    /// Flow function N(x) for the pressure ratio 0 <= x <= 1 (eq. 12).
    pub fn n(&self, x: f64) -> f64 {
        if x <= self.b {
            1.0
        } else if x <= self.b_lam {
            self.subsonic(x)
        } else {
            // Laminar branch: linear in the pressure difference, so the
            // flow's derivative stays finite at equal pressures.
            self.n_lam * (1.0 - x) / (1.0 - self.b_lam)
        }
    }

    /// Mass flow [kg/s] through the section `s` [m²] from the side at
    /// `p_a` to the side at `p_b` [Pa]; negative when it goes from b to a.
    pub fn mass_flow(&self, s: f64, p_a: f64, p_b: f64) -> f64 {
        if s <= 0.0 || p_a == p_b {
            return 0.0;
        }
        let (hi, lo, sign) = if p_a > p_b {
            (p_a, p_b, 1.0)
        } else {
            (p_b, p_a, -1.0)
        };
        sign * self.k_over_sqrt_t * s * hi * self.n(lo / hi)
    }

    /// Choked mass flow [kg/s] of section `s` fed at `p_up`: the most a
    /// section can pass (N = 1).
    pub fn choked_flow(&self, s: f64, p_up: f64) -> f64 {
        self.k_over_sqrt_t * s * p_up
    }

    pub fn b(&self) -> f64 {
        self.b
    }

    pub fn b_lam(&self) -> f64 {
        self.b_lam
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: f64 = 0.04042;

    fn law(shape: Shape, b: f64) -> FlowLaw {
        FlowLaw::new(shape, K, b, 0.999, 1.4, 293.0)
    }

    /// Continuity at x0: the change of f across x0 (from x0 - δ to x0 + δ)
    /// is no larger than the change over the neighbouring interval of the
    /// same width on either side, i.e. what the slope explains: a jump
    /// would stand out by orders of magnitude.
    fn assert_continuous(f: impl Fn(f64) -> f64, x0: f64, delta: f64, what: &str) {
        let across = (f(x0 + delta) - f(x0 - delta)).abs();
        let before = (f(x0 - delta) - f(x0 - 3.0 * delta)).abs();
        let after = (f(x0 + 3.0 * delta) - f(x0 + delta)).abs();
        let scale = f(x0).abs().max(f64::MIN_POSITIVE);
        assert!(
            across <= 1.01 * before.max(after) + 1e-13 * scale,
            "{what}: change {across:e} across {x0}, {before:e} before, {after:e} after"
        );
    }

    #[test]
    fn flow_function_is_continuous_at_b_and_at_b_lam() {
        for (shape, b) in [
            (Shape::SaintVenant, 0.528),
            (Shape::Iso6358, 0.528),
            (Shape::Iso6358, 0.3),
        ] {
            let l = law(shape, b);
            // The choked and subsonic formulas agree at b itself (the
            // joint at b_lam: the next test)...
            assert!(
                (l.subsonic(b) - 1.0).abs() < 1e-12,
                "{shape:?}: N(b) from the subsonic side = {}",
                l.subsonic(b)
            );
            // ...and N has no jump at either joint (a step of 2e-9 in x moves N by
            // no more than the slope allows).
            for delta in [1e-4, 1e-7, 1e-10] {
                assert_continuous(|x| l.n(x), b, delta, &format!("{shape:?} N at b = {b}"));
                assert_continuous(|x| l.n(x), 0.999, delta, &format!("{shape:?} N at b_lam"));
            }
            assert_eq!(l.n(1.0), 0.0);
        }
    }

    /// The subsonic N written out from eq. 12 (normalised at b) and from
    /// the ISO 6358 ellipse, with `powf`: independent of the law's own
    /// ln/exp evaluation and of its stored n_lam.
    fn subsonic_by_formula(shape: Shape, b: f64, chi: f64, x: f64) -> f64 {
        match shape {
            Shape::SaintVenant => {
                let psi = |x: f64| (x.powf(2.0 / chi) - x.powf((chi + 1.0) / chi)).sqrt();
                (psi(x) / psi(b)).min(1.0)
            }
            Shape::Iso6358 => (1.0 - ((x - b) / (1.0 - b)).powi(2)).sqrt(),
        }
    }

    #[test]
    fn the_laminar_branch_meets_the_subsonic_curve_at_b_lam_from_both_sides() {
        let b_lam = 0.999;
        for (shape, b) in [
            (Shape::SaintVenant, 0.528),
            (Shape::Iso6358, 0.528),
            (Shape::Iso6358, 0.3),
        ] {
            let l = law(shape, b);
            let expected = subsonic_by_formula(shape, b, 1.4, b_lam);
            // From the left, N at b_lam is still the subsonic curve.
            let left = l.n(b_lam);
            // From the right: the laminar line through two points beyond
            // b_lam, extrapolated back to b_lam.
            let (x1, x2) = (b_lam + 1e-5, b_lam + 2e-5);
            let right = 2.0 * l.n(x1) - l.n(x2);
            for (side, value) in [("left", left), ("right", right)] {
                assert!(
                    (value - expected).abs() <= 1e-9 * expected,
                    "{shape:?}, b = {b}: N(b_lam) from the {side} = {value}, the formula gives {expected}"
                );
            }
            // The line ends at N(1) = 0: its slope is N(b_lam)/(1 - b_lam).
            let slope = (l.n(x1) - l.n(x2)) / (x2 - x1);
            assert!(
                (slope - expected / (1.0 - b_lam)).abs() <= 1e-6 * slope,
                "{shape:?}: slope {slope}"
            );
        }
    }

    #[test]
    fn mass_flow_is_continuous_in_the_downstream_pressure() {
        // The same joints seen as the chamber pressure moves (what the
        // solver sees): at p_b = b·p_a and p_b = b_lam·p_a.
        let l = law(Shape::SaintVenant, 0.528);
        let (s, pa) = (12.6e-6, 7e5);
        for x0 in [0.528, 0.999] {
            for delta in [100.0, 1.0, 1e-4] {
                assert_continuous(
                    |pb| l.mass_flow(s, pa, pb),
                    x0 * pa,
                    delta,
                    &format!("qm at p_b = {x0} p_a"),
                );
            }
        }
    }

    #[test]
    fn unnormalised_paper_factor_would_jump_at_b() {
        // Why eq. 12 is normalised here: with the printed 2.6143 the flow
        // drops by a third when the ratio passes b.
        let l = law(Shape::SaintVenant, 0.528);
        let printed = 2.6143 * l.psi(0.528 + 1e-9);
        assert!((printed - 0.677).abs() < 1e-3, "{printed}");
        assert!((l.inv_psi_b - 3.863).abs() < 1e-3, "{}", l.inv_psi_b);
    }

    #[test]
    fn choked_flow_matches_eq_11() {
        let l = law(Shape::SaintVenant, 0.528);
        let (s, pa) = (2e-6, 6e5);
        let q = l.mass_flow(s, pa, 1.013e5);
        let expected = K * s * pa / 293f64.sqrt();
        assert!((q - expected).abs() < 1e-15, "{q} vs {expected}");
        assert_eq!(l.choked_flow(s, pa), expected);
    }

    #[test]
    fn flow_is_antisymmetric_zero_at_equal_pressures_and_monotone() {
        for shape in [Shape::SaintVenant, Shape::Iso6358] {
            let l = law(shape, 0.528);
            let s = 5e-6;
            assert_eq!(l.mass_flow(s, 4e5, 4e5), 0.0);
            assert_eq!(l.mass_flow(0.0, 7e5, 1e5), 0.0);
            let mut last = f64::INFINITY;
            for i in 0..=2000 {
                let pb = 1e5 + 6e5 * i as f64 / 2000.0;
                let q = l.mass_flow(s, 7e5, pb);
                assert_eq!(q, -l.mass_flow(s, pb, 7e5));
                assert!(
                    q <= last + 1e-18,
                    "{shape:?}: flow rises with the downstream pressure at {pb}"
                );
                last = q;
            }
        }
    }

    #[test]
    fn laminar_branch_is_linear_in_the_pressure_difference() {
        let l = law(Shape::SaintVenant, 0.528);
        let (s, pa) = (12.6e-6, 5e5);
        let q1 = l.mass_flow(s, pa, pa - 10.0);
        let q2 = l.mass_flow(s, pa, pa - 20.0);
        assert!((q2 / q1 - 2.0).abs() < 1e-9, "{}", q2 / q1);
    }

    /// The slopes of the orifice law against central differences. The
    /// difference's own error is relative, about (δ/(p·(1 - x)))² with
    /// δ = 1 Pa: at most (1e-5/2e-3)² = 2.5e-5 for the ratios x <= 0.998
    /// here, where N curves most, hence the bound 1e-4 (rounding adds
    /// ~1e-16·q/δ, far below; the corners b and b_lam are avoided).
    #[test]
    fn mass_flow_slopes_match_central_differences() {
        for shape in [Shape::SaintVenant, Shape::Iso6358] {
            let l = law(shape, 0.528);
            let s = 2e-6;
            for (pa, pb) in [
                (4e5, 3e5),
                (2e5, 1.5e5),
                (1e5, 3e5),
                (1.0e5, 1.002e5),
                (1.0005e5, 1e5),
                (7e5, 5e5),
            ] {
                let (q, dqa, dqb) = l.mass_flow_with_slopes(s, pa, pb);
                assert_eq!(q, l.mass_flow(s, pa, pb));
                let d = 1.0;
                let fa = (l.mass_flow(s, pa + d, pb) - l.mass_flow(s, pa - d, pb)) / (2.0 * d);
                let fb = (l.mass_flow(s, pa, pb + d) - l.mass_flow(s, pa, pb - d)) / (2.0 * d);
                assert!(
                    (dqa - fa).abs() <= 1e-4 * fa.abs(),
                    "{shape:?} {pa} {pb}: dq/dpa {dqa} vs {fa}"
                );
                assert!(
                    (dqb - fb).abs() <= 1e-4 * fb.abs(),
                    "{shape:?} {pa} {pb}: dq/dpb {dqb} vs {fb}"
                );
            }
        }
    }

    /// ISO 6358-1 written out for a catalogue component: qm = C·ρ_0·p_1·
    /// √(T_0/T_1) in the choked range, times (1 - ((x-b)/(1-b))²)^m above b.
    fn iso_closed_form(c: f64, b: f64, m: f64, p_1: f64, p_2: f64, t_1: f64) -> f64 {
        let x = p_2 / p_1;
        let choked = c * RHO_0 * p_1 * (T_0 / t_1).sqrt();
        if x <= b {
            choked
        } else {
            choked * (1.0 - ((x - b) / (1.0 - b)).powi(2)).powf(m)
        }
    }

    #[test]
    fn iso_6358_matches_its_closed_form_at_b_and_in_the_choked_and_subsonic_ranges() {
        // A catalogue valve: C = 2.5 dm³/(s·bar), b = 0.3, fed at 6 bar.
        let c = 2.5e-8;
        let s = section_of_conductance(c, K);
        let p_1 = 6e5;
        let mut worst: f64 = 0.0;
        for (b, m) in [(0.3, 0.5), (0.2, 0.5), (0.35, 0.62)] {
            let l = FlowLaw::new(Shape::Iso6358, K, b, 0.999, 1.4, 293.0).with_exponent(m);
            // the choked range, b itself, and the subsonic range to b_lam
            for x in [
                0.0,
                0.05,
                0.1,
                0.5 * b,
                b,
                b + 1e-6,
                0.4,
                0.6,
                0.8,
                0.95,
                0.999,
            ] {
                let exact = iso_closed_form(c, b, m, p_1, x * p_1, 293.0);
                let q = l.mass_flow(s, p_1, x * p_1);
                let e = (q / exact - 1.0).abs();
                worst = worst.max(e);
                assert!(e < 1e-12, "b = {b}, m = {m}, x = {x}: {q} vs {exact}");
            }
        }
        println!("ISO 6358 against its closed form: worst relative error {worst:e}");
    }

    #[test]
    fn iso_6358_with_an_index_is_continuous_at_b_and_monotone() {
        for m in [0.4, 0.5, 0.62, 0.8] {
            let l = FlowLaw::new(Shape::Iso6358, K, 0.3, 0.999, 1.4, 293.0).with_exponent(m);
            for delta in [1e-4, 1e-7, 1e-10] {
                assert_continuous(|x| l.n(x), 0.3, delta, &format!("m = {m}: N at b"));
                assert_continuous(|x| l.n(x), 0.999, delta, &format!("m = {m}: N at b_lam"));
            }
            let mut last = f64::INFINITY;
            for i in 0..=4000 {
                let x = i as f64 / 4000.0;
                let n = l.n(x);
                assert!(n <= last, "m = {m}: N rises at x = {x}");
                last = n;
            }
            assert_eq!(l.n(1.0), 0.0);
            // slopes against central differences inside the subsonic range
            for x in [0.35, 0.5, 0.7, 0.9, 0.99] {
                let (_, dn) = l.n_with_slope(x);
                let d = 1e-6;
                let fd = (l.n(x + d) - l.n(x - d)) / (2.0 * d);
                assert!(
                    (dn - fd).abs() <= 1e-5 * fd.abs(),
                    "m = {m}, x = {x}: {dn} vs {fd}"
                );
            }
        }
    }

    #[test]
    fn the_paper_valve_section_is_a_catalogue_conductance_of_2_5_dm3_per_s_bar() {
        // The section with the same choked flow as C: S = C·ρ_0·√T_0/K, so
        // the paper's 4 mm edge (π·(4 mm)²/4 = 12.57 mm²) is C = 2.50e-8
        // m³/(s·Pa) = 2.50 dm³/(s·bar); the docs' rule S [mm²] = 5.02·C
        // [dm³/(s·bar)].
        let s_n = std::f64::consts::PI * 4e-3 * 4e-3 / 4.0;
        let c = s_n * K / (RHO_0 * T_0.sqrt());
        assert!((c - 2.503e-8).abs() < 1e-11, "{c}");
        assert!((section_of_conductance(c, K) / s_n - 1.0).abs() < 1e-15);
        let per_unit = section_of_conductance(1e-8, K) / 1e-6;
        assert!(
            (per_unit - 5.02).abs() < 0.005,
            "{per_unit} mm² per dm³/(s·bar)"
        );
    }

    #[test]
    fn critical_ratio_of_air() {
        assert!((critical_ratio(1.4) - 0.5283).abs() < 1e-4);
    }
}
