//! Two flow sections in series with no volume between them: the valve's
//! exhaust section and the meter-out throttle behind it.
//!
//! Both pass the same mass flow, so the pressure between them, p_m, solves
//!
//! ```text
//! qm(s_1, p_1 -> p_m) = qm(s_2, p_m -> p_2)
//! ```
//!
//! The left side falls and the right side rises with p_m, so there is
//! exactly one root between p_1 and p_2; it is found per evaluation by
//! Newton's method on the squared flows with the law's analytic slope,
//! kept inside the bracket (bisection where a step would leave it), to a
//! few ulps.
//!
//! Why not an effective section (`1/S² = 1/S_1² + 1/S_2²`, or the
//! `1/S³` rule of catalogues): they are fits. For the default pair (2 mm²
//! throttle behind the 12.6 mm² edge) they are within 0.7 % of the exact
//! solution, but for comparable sections, which occur every time the spool
//! opens or closes (the edge passes through 2 mm²) or with the throttle
//! opened up, they are off by 5 % (1/S³) to 12 % (1/S²); see the test
//! `lumped_rules_vs_exact`. The exact solution costs 1-5 evaluations of
//! the orifice law and its slope per right-hand side and is smooth to
//! rounding, which the solver's finite-difference Jacobian needs.

use super::orifice::FlowLaw;

/// The flow through a series pair and the pressure between the sections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesFlow {
    /// Mass flow [kg/s] from the `p_1` side to the `p_2` side.
    pub mass_flow: f64,
    /// Pressure between the two sections [Pa].
    pub p_mid: f64,
}

/// Evaluations after which the root search stops even if not converged
/// (never reached in the tests: convergence takes 1-5).
const MAX_ITERATIONS: usize = 100;

/// Relative size of a Newton step taken as converged: a few ulps.
const ROUNDING: f64 = 4.0 * f64::EPSILON;

/// Flow through section `s_1` (on the side at `p_1`) then section `s_2`
/// (on the side at `p_2`), each with its own law (a valve edge and a
/// throttle of different critical ratios b); the same law twice for
/// eq. 12.
pub fn series_flow(
    law_1: &FlowLaw,
    law_2: &FlowLaw,
    s_1: f64,
    s_2: f64,
    p_1: f64,
    p_2: f64,
) -> SeriesFlow {
    if s_1 <= 0.0 || s_2 <= 0.0 || p_1 == p_2 {
        // A closed section stops the flow; the middle takes the pressure of
        // the side it is still open to (irrelevant for the flow).
        let p_mid = if s_1 <= 0.0 { p_2 } else { p_1 };
        return SeriesFlow {
            mass_flow: 0.0,
            p_mid,
        };
    }
    let (p_mid, _) = mid_pressure(law_1, law_2, s_1, s_2, p_1, p_2);
    // Report the flow of the section whose ratio is further from 1: the
    // less steep one, least sensitive to the last ulp of p_mid.
    let ratio = |x: f64, y: f64| x.min(y) / x.max(y);
    let mass_flow = if ratio(p_1, p_mid) < ratio(p_mid, p_2) {
        law_1.mass_flow(s_1, p_1, p_mid)
    } else {
        law_2.mass_flow(s_2, p_mid, p_2)
    };
    SeriesFlow { mass_flow, p_mid }
}

/// The root p_m of the flow balance between p_1 and p_2 (both sections
/// open, p_1 != p_2), and the number of evaluations of the two laws it
/// took.
///
/// Safeguarded Newton on the balance of the squared flows, `g(p_m) =
/// q_1·|q_1| - q_2·|q_2|`: the same root, as q·|q| is monotone in q, but
/// a residual Newton handles far better. An edge near a pressure ratio of
/// 1 passes `q ∝ √Δp`, a curve whose slope grows without bound at the far
/// end of the bracket: Newton on `q_1 - q_2` overshoots out of the
/// bracket and bisects (6.6 evaluations per call over the driven
/// cylinder); `q²` is close to linear in Δp there (exactly so for
/// incompressible orifices, which the first guess solves). The bracket
/// (lo where g has the sign of p_1 - p_2) shrinks with every evaluation;
/// a Newton step that leaves it (a corner of the law, a flat slope)
/// bisects instead.
fn mid_pressure(
    law_1: &FlowLaw,
    law_2: &FlowLaw,
    s_1: f64,
    s_2: f64,
    p_1: f64,
    p_2: f64,
) -> (f64, usize) {
    let g = |pm: f64| {
        let (q_1, _, dq_1) = law_1.mass_flow_with_slopes(s_1, p_1, pm);
        let (q_2, dq_2, _) = law_2.mass_flow_with_slopes(s_2, pm, p_2);
        let (a_1, a_2) = (q_1.abs(), q_2.abs());
        (q_1 * a_1 - q_2 * a_2, 2.0 * (a_1 * dq_1 - a_2 * dq_2))
    };
    // The first guess: the pressure divides as between incompressible
    // orifices (Δp ∝ (q/S)²: p_m - p_2 : p_1 - p_m = S_1² : S_2²).
    let sign_lo = (p_1 - p_2).signum();
    let (mut lo, mut hi) = (p_2, p_1);
    let mut pm = p_2 + (p_1 - p_2) * (s_1 * s_1 / (s_1 * s_1 + s_2 * s_2));
    // The size of the last Newton step, infinite after a bisection.
    let mut last_step = f64::INFINITY;
    let mut evaluations = 0;
    while evaluations < MAX_ITERATIONS {
        let (f, df) = g(pm);
        evaluations += 1;
        if f == 0.0 {
            break;
        }
        if f.signum() == sign_lo {
            lo = pm;
        } else {
            hi = pm;
        }
        let newton = pm - f / df;
        let step = (newton - pm).abs();
        // Converged to rounding: the Newton step is a few ulps (tested
        // before the bracket, which such a step may touch).
        if step <= ROUNDING * pm.abs() {
            pm = newton;
            break;
        }
        let inside = (newton - lo) * (newton - hi) < 0.0;
        if !inside {
            pm = 0.5 * (lo + hi);
            last_step = f64::INFINITY;
        } else {
            // Converging quadratically (the step shrank tenfold or more
            // since the last Newton step), the next step would be about
            // step·(step/last_step)²: if that is within rounding, this
            // step lands there and the evaluation that would confirm it
            // (a quarter of the cost) is saved.
            let shrink = step / last_step;
            pm = newton;
            if last_step.is_finite()
                && shrink <= 0.1
                && step * shrink * shrink <= ROUNDING * newton.abs()
            {
                break;
            }
            last_step = step;
        }
        if (hi - lo).abs() <= ROUNDING * lo.abs().max(hi.abs()) {
            break;
        }
    }
    (pm, evaluations)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::orifice::Shape;

    fn law() -> FlowLaw {
        FlowLaw::new(Shape::SaintVenant, 0.04042, 0.528, 0.999, 1.4, 293.0)
    }

    const P0: f64 = 1.013e5;

    #[test]
    fn both_sections_pass_the_same_flow() {
        let l = law();
        for (s1, s2) in [
            (12.6e-6, 2e-6),
            (2e-6, 12.6e-6),
            (5e-6, 5e-6),
            (50e-6, 2e-6),
            (0.3e-6, 2e-6),
        ] {
            for p1 in [1.02e5, 1.1e5, 2e5, 4e5, 7e5, 1.2e6] {
                let r = series_flow(&l, &l, s1, s2, p1, P0);
                let q1 = l.mass_flow(s1, p1, r.p_mid);
                let q2 = l.mass_flow(s2, r.p_mid, P0);
                assert!(
                    r.p_mid > P0 && r.p_mid < p1,
                    "p_mid {} outside ({P0}, {p1})",
                    r.p_mid
                );
                assert!(
                    (q1 - q2).abs() <= 1e-9 * q1.abs(),
                    "s = {s1}, {s2}, p1 = {p1}: {q1} vs {q2}"
                );
                assert!((r.mass_flow - q1).abs() <= 1e-9 * q1.abs());
            }
        }
    }

    /// The root by bisection alone on the plain balance `q_1 - q_2`, to
    /// the last representable pressure: slow, but nothing in it can
    /// stop early.
    fn bisected(l1: &FlowLaw, l2: &FlowLaw, s1: f64, s2: f64, p1: f64, p2: f64) -> f64 {
        let (mut lo, mut hi) = (p2, p1);
        for _ in 0..2000 {
            let mid = 0.5 * (lo + hi);
            if mid == lo || mid == hi {
                break;
            }
            let f = l1.mass_flow(s1, p1, mid) - l2.mass_flow(s2, mid, p2);
            if f.signum() == (p1 - p2).signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn newton_on_squared_flows_finds_the_bisected_root_in_few_evaluations() {
        let edge = law();
        let iso = FlowLaw::new(Shape::Iso6358, 0.04042, 0.3, 0.999, 1.4, 293.0);
        let mut calls = 0;
        let mut evaluations = 0;
        let mut most = 0;
        for (l1, l2) in [(&edge, &edge), (&edge, &iso)] {
            for (s1, s2) in [
                (12.6e-6, 2e-6),
                (2e-6, 12.6e-6),
                (5e-6, 5e-6),
                (0.3e-6, 2e-6),
            ] {
                for p1 in [1.02e5, 1.1e5, 2e5, 4e5, 7e5] {
                    for (a, b) in [(p1, P0), (P0, p1)] {
                        let (pm, n) = mid_pressure(l1, l2, s1, s2, a, b);
                        let want = bisected(l1, l2, s1, s2, a, b);
                        assert!(
                            (pm - want).abs() <= 1e-12 * want,
                            "s = {s1:e}, {s2:e}, {a} -> {b}: {pm} vs bisected {want}"
                        );
                        calls += 1;
                        evaluations += n;
                        most = most.max(n);
                    }
                }
            }
        }
        let mean = evaluations as f64 / calls as f64;
        assert!(
            mean <= 4.0 && most <= 6,
            "{mean} evaluations per call, at most {most}"
        );
    }

    #[test]
    fn sections_with_laws_of_their_own_pass_the_same_flow() {
        // An ISO 6358 throttle (b = 0.3) behind an eq. 12 edge (b = 0.528),
        // and the other way round.
        let edge = law();
        let iso = FlowLaw::new(Shape::Iso6358, 0.04042, 0.3, 0.999, 1.4, 293.0);
        for (l1, l2) in [(&edge, &iso), (&iso, &edge), (&iso, &iso)] {
            for (s1, s2) in [(12.6e-6, 2e-6), (3e-6, 2.5e-6)] {
                for p1 in [1.1e5, 3e5, 7e5] {
                    let r = series_flow(l1, l2, s1, s2, p1, P0);
                    let q1 = l1.mass_flow(s1, p1, r.p_mid);
                    let q2 = l2.mass_flow(s2, r.p_mid, P0);
                    assert!(r.p_mid > P0 && r.p_mid < p1);
                    assert!((q1 - q2).abs() <= 1e-9 * q1.abs(), "{q1} vs {q2}");
                }
            }
        }
        // A lower b on the throttle means less flow at the same pressures
        // (the ellipse starts below 1 at x = 0.3 instead of 0.528).
        let a = series_flow(&edge, &edge, 3e-6, 2.5e-6, 2e5, P0).mass_flow;
        let b = series_flow(&edge, &iso, 3e-6, 2.5e-6, 2e5, P0).mass_flow;
        assert!(b < a, "{b} vs {a}");
    }

    #[test]
    fn a_choked_throttle_behind_a_wide_valve_sets_the_flow() {
        // 2 mm² throttle behind 12.6 mm²: the throttle chokes, the valve
        // edge sees a ratio near 1; the flow is within a per cent of the
        // throttle's choked flow at the chamber pressure.
        let l = law();
        let p1 = 5e5;
        let r = series_flow(&l, &l, 12.6e-6, 2e-6, p1, P0);
        let choked = l.choked_flow(2e-6, r.p_mid);
        assert!(
            (r.mass_flow - choked).abs() < 1e-12 * choked,
            "the throttle is choked: {} vs {choked}",
            r.mass_flow
        );
        assert!(r.p_mid / p1 > 0.99, "valve edge ratio {}", r.p_mid / p1);
        let alone = l.choked_flow(2e-6, p1);
        assert!(r.mass_flow < alone && r.mass_flow > 0.99 * alone);
    }

    #[test]
    fn a_huge_second_section_leaves_the_first_alone() {
        let l = law();
        for p1 in [1.2e5, 3e5, 7e5] {
            let r = series_flow(&l, &l, 5e-6, 1.0, p1, P0);
            let single = l.mass_flow(5e-6, p1, P0);
            assert!(
                (r.mass_flow - single).abs() < 1e-6 * single,
                "p1 = {p1}: {} vs {single}",
                r.mass_flow
            );
        }
    }

    #[test]
    fn reversing_the_chain_reverses_the_flow() {
        let l = law();
        let a = series_flow(&l, &l, 12.6e-6, 2e-6, 6e5, P0);
        let b = series_flow(&l, &l, 2e-6, 12.6e-6, P0, 6e5);
        assert!((a.mass_flow + b.mass_flow).abs() < 1e-12 * a.mass_flow);
        assert!((a.p_mid - b.p_mid).abs() < 1e-6);
    }

    #[test]
    fn a_closed_section_stops_the_flow() {
        let l = law();
        assert_eq!(series_flow(&l, &l, 0.0, 2e-6, 7e5, P0).mass_flow, 0.0);
        assert_eq!(series_flow(&l, &l, 12.6e-6, 0.0, 7e5, P0).mass_flow, 0.0);
        assert_eq!(series_flow(&l, &l, 12.6e-6, 2e-6, P0, P0).mass_flow, 0.0);
    }

    #[test]
    fn series_flow_is_smooth_enough_for_finite_differences() {
        // The solver differentiates the right-hand side numerically with
        // relative steps ~1e-7: the result must be smooth at that scale.
        let l = law();
        let p1 = 4e5;
        let h = 0.04;
        let q = |p: f64| series_flow(&l, &l, 12.6e-6, 2e-6, p, P0).mass_flow;
        let d1 = (q(p1 + h) - q(p1)) / h;
        let d2 = (q(p1) - q(p1 - h)) / h;
        assert!((d1 - d2).abs() < 1e-4 * d1.abs(), "{d1} vs {d2}");
    }
}

#[cfg(test)]
mod effective_section {
    use super::*;
    use crate::physics::orifice::Shape;

    /// How far the usual lumped rules are from the exact series solution
    /// (the reason this module solves for p_mid): close for a small
    /// throttle behind a wide edge, several per cent off for comparable
    /// sections.
    #[test]
    fn lumped_rules_vs_exact() {
        let l = FlowLaw::new(Shape::SaintVenant, 0.04042, 0.528, 0.999, 1.4, 293.0);
        let mut worst: [f64; 2] = [0.0; 2];
        let mut worst_default: [f64; 2] = [0.0; 2];
        for (s1, s2) in [(12.6e-6, 2e-6), (5e-6, 5e-6), (3e-6, 2e-6)] {
            for p1 in [1.5e5, 2e5, 3e5, 5e5, 7e5] {
                let exact = series_flow(&l, &l, s1, s2, p1, 1.013e5).mass_flow;
                let quad = 1.0 / (1.0 / (s1 * s1) + 1.0 / (s2 * s2)).sqrt();
                let cube = 1.0 / (1.0 / (s1 * s1 * s1) + 1.0 / (s2 * s2 * s2)).cbrt();
                let e = [quad, cube].map(|s| l.mass_flow(s, p1, 1.013e5) / exact - 1.0);
                println!(
                    "S = {s1:e}, {s2:e}, p1 = {p1}: 1/S^2 rule {:+.4}, 1/S^3 rule {:+.4}",
                    e[0], e[1]
                );
                worst = [worst[0].max(e[0].abs()), worst[1].max(e[1].abs())];
                if s1 == 12.6e-6 {
                    worst_default = [
                        worst_default[0].max(e[0].abs()),
                        worst_default[1].max(e[1].abs()),
                    ];
                }
            }
        }
        println!("worst: {worst:?}, default pair: {worst_default:?}");
        assert!(worst_default[0] < 0.01 && worst_default[1] < 0.01);
        assert!(worst[0] > 0.1 && worst[1] > 0.04);
    }
}
