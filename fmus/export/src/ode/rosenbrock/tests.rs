//! The Rosenbrock method against closed forms, and its persistence.

use std::cell::Cell;

use serde::{Deserialize, Serialize};

use super::*;
use crate::ode::test_ball::{Ball, G};
use crate::ode::{integrate, Integrator, Method};
use crate::Logger;

/// Both Rosenbrock-W schemes.
const METHODS: [Method; 2] = [Method::Rosenbrock23, Method::Rosenbrock34];

fn cx(logger: &Logger, rtol: f64) -> StepContext<'_> {
    StepContext::new(rtol, logger)
}

/// `x' = A x`, `A = P diag(-1e4, -1) P⁻¹` with `P = [[1, 1], [1, -1]]`:
/// a fast mode (1e4 /s) coupled to a slow one (1 /s).
#[derive(Clone, Serialize, Deserialize)]
struct Stiff {
    x: [f64; 2],
    ig: Integrator,
}

const FAST: f64 = -1e4;
const SLOW: f64 = -1.0;

impl OdeModel for Stiff {
    fn n_states(&self) -> usize {
        2
    }
    fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x);
    }
    fn set_states(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }
    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let (a, b) = (0.5 * (FAST + SLOW), 0.5 * (FAST - SLOW));
        dx[0] = a * x[0] + b * x[1];
        dx[1] = b * x[0] + a * x[1];
    }
    fn autonomous(&self) -> bool {
        true
    }
    fn integrator(&mut self) -> &mut Integrator {
        &mut self.ig
    }
}

/// Closed form of [`Stiff`]: the modes are `x0 ± x1`.
fn stiff_exact(x0: [f64; 2], t: f64) -> [f64; 2] {
    let fast = 0.5 * (x0[0] + x0[1]) * (FAST * t).exp();
    let slow = 0.5 * (x0[0] - x0[1]) * (SLOW * t).exp();
    [fast + slow, fast - slow]
}

#[test]
fn a_stiff_linear_system_matches_its_closed_form_in_few_steps() {
    let logger = Logger::silent();
    let x0 = [1.0, 0.2];
    for method in METHODS {
        let mut m = Stiff {
            x: x0,
            ig: Integrator::with_method(method),
        };
        for k in 0..1000 {
            assert_eq!(
                integrate(&mut m, &cx(&logger, 1e-8), k as f64 * 1e-3, 1e-3).unwrap(),
                StepOutcome::Completed
            );
        }
        let want = stiff_exact(x0, 1.0);
        for (got, want) in m.x.iter().zip(want) {
            assert!(
                (got - want).abs() < 1e-7 * want.abs(),
                "{method:?}: {got} vs {want}"
            );
        }
        // The fast mode alone would hold an explicit method to h < 2e-4,
        // 5000 steps; here the step is bounded by the communication step.
        assert!(m.ig.steps < 1500, "{} steps", m.ig.steps);
        // A linear system: the first Jacobian serves the whole run.
        assert_eq!(m.ig.jacobians, 1);
        // At most the first guess of a step size is rejected.
        assert!(m.ig.rejected <= 1, "{} rejected", m.ig.rejected);
    }
}

#[test]
fn it_is_l_stable_a_huge_step_kills_the_fast_mode() {
    // One step of 1 s on the fast mode: h·λ = -1e4; an A- but not
    // L-stable method (trapezoidal rule) would leave (1 + hλ/2)/(1 - hλ/2)
    // ≈ -1 of it.
    for scheme in [Scheme::W23, Scheme::W34] {
        let s = Setup {
            n: 2,
            ne: 0,
            rtol: 1e-6,
            atol: [1e-6; MAX_N],
            nominal: [1.0; MAX_N],
            autonomous: true,
            scheme,
        };
        let m = Stiff {
            x: [0.5, 0.5],
            ig: Integrator::default(),
        };
        let p = Point::at(&m, &s, 0.0, &m.x);
        let mut mem = RosenbrockMemory::default();
        mem.fit(2);
        jacobian(&m, &s, &p, mem.jac_mut());
        assert!(factor(&mut mem, 2, 1.0 * scheme.gamma()));
        let mut st = Stages::new();
        attempt(&m, &s, &mem, &p, 1.0, &mut st);
        // The slow mode is zero for this start, the fast one started at 0.5.
        assert!(
            st.x[0].abs() < 1e-3 && st.x[1].abs() < 1e-3,
            "{scheme:?}: {:?}",
            &st.x[..2]
        );
    }
}

/// `x' = -x² + cos t`, nonlinear and time-dependent, for the order.
struct Riccati;

impl OdeModel for Riccati {
    fn n_states(&self) -> usize {
        1
    }
    fn states(&self, _x: &mut [f64]) {}
    fn set_states(&mut self, _x: &[f64]) {}
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -x[0] * x[0] + t.cos();
    }
    fn integrator(&mut self) -> &mut Integrator {
        unreachable!()
    }
}

/// Integrate Riccati over [0, 1] from x = 1 in `k` fixed steps, with the
/// Jacobian scaled by `jac_scale` (1: exact).
fn riccati_fixed(k: usize, jac_scale: f64, scheme: Scheme) -> f64 {
    let s = Setup {
        n: 1,
        ne: 0,
        rtol: 1.0,
        atol: [1.0; MAX_N],
        nominal: [1.0; MAX_N],
        autonomous: false,
        scheme,
    };
    let h = 1.0 / k as f64;
    let mut x = [1.0];
    let mut mem = RosenbrockMemory::default();
    mem.fit(1);
    for i in 0..k {
        let p = Point::at(&Riccati, &s, i as f64 * h, &x);
        mem.jac_mut()[0] = -2.0 * x[0] * jac_scale;
        assert!(factor(&mut mem, 1, h * scheme.gamma()));
        let mut st = Stages::new();
        attempt(&Riccati, &s, &mem, &p, h, &mut st);
        x[0] = st.x[0];
    }
    x[0]
}

#[test]
fn the_global_error_falls_with_the_order_even_with_a_wrong_jacobian() {
    // Halving the step divides the error by 2^order.
    for (scheme, order) in [(Scheme::W23, 2), (Scheme::W34, 3)] {
        let exact = riccati_fixed(20_000, 1.0, Scheme::W34);
        let want = 2f64.powi(order);
        for jac_scale in [1.0, 0.3] {
            let e: Vec<f64> = [25, 50, 100]
                .iter()
                .map(|&k| (riccati_fixed(k, jac_scale, scheme) - exact).abs())
                .collect();
            for w in e.windows(2) {
                let ratio = w[0] / w[1];
                assert!(
                    (0.9 * want..1.1 * want).contains(&ratio),
                    "{scheme:?}, J scaled by {jac_scale}: errors {e:?}, ratio {ratio}"
                );
            }
        }
    }
}

#[test]
fn the_error_estimate_is_third_order() {
    // The estimate of one step from the same point must fall by 2³ when
    // the step halves.
    for scheme in [Scheme::W23, Scheme::W34] {
        let s = Setup {
            n: 1,
            ne: 0,
            rtol: 0.0,
            atol: [1.0; MAX_N],
            nominal: [1.0; MAX_N],
            autonomous: false,
            scheme,
        };
        let p = Point::at(&Riccati, &s, 0.0, &[1.0]);
        let est = |h: f64| {
            let mut mem = RosenbrockMemory::default();
            mem.fit(1);
            mem.jac_mut()[0] = -2.0;
            assert!(factor(&mut mem, 1, h * scheme.gamma()));
            attempt(&Riccati, &s, &mem, &p, h, &mut Stages::new())
        };
        let ratio = est(0.02) / est(0.01);
        assert!((7.0..9.0).contains(&ratio), "{scheme:?}: ratio {ratio}");
    }
}

/// The lag of the test FMU: `y' = (k u - y)/τ`, event where `y` crosses
/// the threshold; counts its derivative evaluations.
#[derive(Clone, Serialize, Deserialize)]
struct Lag {
    u: f64,
    tau: f64,
    threshold: f64,
    y: f64,
    crossings: Vec<f64>,
    #[serde(skip)]
    rhs_calls: Cell<u64>,
    ig: Integrator,
}

impl Lag {
    fn new(y: f64, u: f64) -> Self {
        Self::with(Method::Rosenbrock23, y, u)
    }

    fn with(method: Method, y: f64, u: f64) -> Self {
        Lag {
            u,
            tau: 0.1,
            threshold: 0.5,
            y,
            crossings: vec![],
            rhs_calls: Cell::new(0),
            ig: Integrator::with_method(method),
        }
    }
}

impl OdeModel for Lag {
    fn n_states(&self) -> usize {
        1
    }
    fn n_events(&self) -> usize {
        1
    }
    fn states(&self, x: &mut [f64]) {
        x[0] = self.y;
    }
    fn set_states(&mut self, x: &[f64]) {
        self.y = x[0];
    }
    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        self.rhs_calls.set(self.rhs_calls.get() + 1);
        dx[0] = (self.u - x[0]) / self.tau;
    }
    fn event_indicators(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] - self.threshold;
    }
    fn on_event(
        &mut self,
        _cx: &StepContext,
        t: f64,
        _x: &mut [f64],
        _index: usize,
    ) -> EventAction {
        self.crossings.push(t);
        EventAction::Continue
    }
    fn autonomous(&self) -> bool {
        true
    }
    fn integrator(&mut self) -> &mut Integrator {
        &mut self.ig
    }
}

#[test]
fn a_threshold_crossing_is_located_to_1e_10_of_its_closed_form_time() {
    let logger = Logger::silent();
    for (h, method) in [1e-3, 0.05]
        .into_iter()
        .flat_map(|h| METHODS.map(|me| (h, me)))
    {
        let mut m = Lag::with(method, 0.0, 1.0);
        let mut t = 0.0;
        while t < 0.2 {
            integrate(&mut m, &cx(&logger, 1e-13), t, h).unwrap();
            t += h;
        }
        // y = 1 - exp(-t/τ) = 0.5 at t = τ ln 2.
        let want = 0.1 * 2f64.ln();
        assert_eq!(
            m.crossings.len(),
            1,
            "h = {h}, {method:?}: {:?}",
            m.crossings
        );
        assert!(
            (m.crossings[0] - want).abs() < 1e-10,
            "h = {h}, {method:?}: {} vs {want}",
            m.crossings[0]
        );
        // The lag contracts, so the global error is at most the sum of
        // the local errors, each below the tolerance (atol = 1e-13 here).
        let y_end = 1.0 - (-t / 0.1f64).exp();
        let bound = m.ig.steps as f64 * 1e-13;
        assert!(
            (m.y - y_end).abs() < bound,
            "h = {h}, {method:?}: {} vs {y_end}, bound {bound}",
            m.y
        );
    }
}

#[test]
fn bounces_inside_one_step_are_events_and_the_third_terminates() {
    let logger = Logger::silent();
    let e = 0.5;
    for method in METHODS {
        let mut ball = Ball {
            e,
            x: [1.0, 0.0],
            bounces: vec![],
            ig: Integrator::with_method(method),
        };
        let out = integrate(&mut ball, &cx(&logger, 1e-10), 0.0, 5.0).unwrap();
        let t1 = (2.0 / G).sqrt();
        let v1 = G * t1;
        let t2 = t1 + 2.0 * e * v1 / G;
        let t3 = t2 + 2.0 * e * e * v1 / G;
        assert_eq!(ball.bounces.len(), 3);
        // A quadratic path: the second-order method is exact up to rounding.
        for (got, want) in ball.bounces.iter().zip([t1, t2, t3]) {
            assert!(
                (got - want).abs() < 1e-12,
                "bounce at {got}, expected {want}"
            );
        }
        assert_eq!(
            out,
            StepOutcome::Terminated {
                at: ball.bounces[2],
                reason: "third bounce".into()
            }
        );
        assert_eq!(ball.ig.events, 3);
    }
}

#[test]
fn the_jacobian_persists_until_a_reset() {
    let logger = Logger::silent();
    let mut m = Lag::new(0.8, 1.0);
    for k in 0..100 {
        integrate(&mut m, &cx(&logger, 1e-8), k as f64 * 1e-3, 1e-3).unwrap();
    }
    assert_eq!(m.ig.jacobians, 1);
    // The size it proposes when far from the communication point.
    let (h_before, _) = m.ig.rosenbrock.steady.next.next(1.0).unwrap();
    assert!(
        h_before >= 1e-3,
        "the step should have grown to the communication step: {h_before}"
    );
    // The input steps: the model says so.
    m.u = 2.0;
    m.ig.reset();
    assert_eq!(m.ig.rosenbrock.steady.next.next(1.0), None);
    let calls = m.rhs_calls.get();
    integrate(&mut m, &cx(&logger, 1e-8), 0.1, 1e-3).unwrap();
    assert_eq!(m.ig.jacobians, 2);
    // A fresh start: the initial-step probe ran, and took small steps.
    assert!(
        m.rhs_calls.get() - calls > 6,
        "{} calls",
        m.rhs_calls.get() - calls
    );
}

#[test]
fn a_method_for_small_systems_refuses_a_large_one_by_name() {
    struct Big(Integrator);
    impl OdeModel for Big {
        fn n_states(&self) -> usize {
            17
        }
        fn states(&self, x: &mut [f64]) {
            x.fill(0.0);
        }
        fn set_states(&mut self, _x: &[f64]) {}
        fn derivatives(&self, _t: f64, _x: &[f64], dx: &mut [f64]) {
            dx.fill(0.0);
        }
        fn integrator(&mut self) -> &mut Integrator {
            &mut self.0
        }
    }
    let logger = Logger::silent();
    let err = integrate(
        &mut Big(Integrator::with_method(Method::Rosenbrock23)),
        &cx(&logger, 1e-6),
        0.0,
        1e-3,
    )
    .unwrap_err();
    assert!(
        err.0.contains("at most 16 states") && err.0.contains("17"),
        "{err}"
    );
}

#[test]
fn a_state_at_rest_stays_bit_exactly_and_costs_only_the_check() {
    let logger = Logger::silent();
    let mut m = Lag::new(0.3, 0.3);
    for k in 0..1000 {
        integrate(&mut m, &cx(&logger, 1e-8), k as f64 * 1e-3, 1e-3).unwrap();
    }
    assert_eq!(m.y.to_bits(), 0.3f64.to_bits());
    // One derivative per step: the check.
    assert_eq!(m.rhs_calls.get(), 1000);
    assert_eq!(m.ig.quiet_steps, 1000);
    assert_eq!(m.ig.steps, 0);
}

#[test]
fn a_state_near_rest_is_still_integrated() {
    let logger = Logger::silent();
    // 1e-6 away from rest: h·|y'| = 1e-8, above the quiet bound 1e-3·1e-8.
    let (y0, u) = (0.3 - 1e-6, 0.3);
    let mut m = Lag::new(y0, u);
    for k in 0..1000 {
        integrate(&mut m, &cx(&logger, 1e-8), k as f64 * 1e-3, 1e-3).unwrap();
    }
    let want = u - 1e-6 * (-1.0f64 / 0.1).exp();
    // It comes to rest where h·|y'| = 1e-3 of the tolerance w = atol +
    // rtol·|y|, i.e. |u - y| = 1e-3·w·τ/h = 0.1·w: within the tolerance.
    let w = 1e-8 * (1.0 + u);
    assert!((m.y - want).abs() < 0.15 * w, "{} vs {want}", m.y);
    assert!(m.ig.steps >= 100, "{} steps", m.ig.steps);
}

#[test]
fn rest_next_to_an_event_level_is_not_skipped() {
    let logger = Logger::silent();
    // At rest exactly on the threshold: the indicator is zero.
    let mut m = Lag::new(0.5, 0.5);
    integrate(&mut m, &cx(&logger, 1e-8), 0.0, 1e-3).unwrap();
    assert_eq!(m.ig.quiet_steps, 0);
}

#[test]
fn restore_then_continue_is_bit_identical_to_continuing() {
    let logger = Logger::silent();
    let drive = |m: &mut Lag, from: usize, to: usize| {
        for k in from..to {
            // A smooth input with steps at 0.15 s (announced) and a
            // crossing of the threshold each way.
            let t = k as f64 * 1e-3;
            let u = if t < 0.15 { 1.0 } else { 0.2 } + 0.05 * (20.0 * t).sin();
            if k == 150 {
                m.ig.reset();
            }
            m.u = u;
            integrate(m, &cx(&logger, 1e-8), t, 1e-3).unwrap();
        }
    };
    for method in METHODS {
        let mut straight = Lag::with(method, 0.0, 1.0);
        drive(&mut straight, 0, 120);
        let snapshot = postcard::to_stdvec(&straight).unwrap();
        drive(&mut straight, 120, 400);

        let mut restored: Lag = postcard::from_bytes(&snapshot).unwrap();
        drive(&mut restored, 120, 400);
        assert_eq!(restored.y.to_bits(), straight.y.to_bits());
        assert_eq!(restored.crossings.len(), 2);
        assert_eq!(
            restored
                .crossings
                .iter()
                .map(|t| t.to_bits())
                .collect::<Vec<_>>(),
            straight
                .crossings
                .iter()
                .map(|t| t.to_bits())
                .collect::<Vec<_>>()
        );
        assert_eq!(restored.ig, straight.ig);
    }
}

/// The lag with its Jacobian given.
#[derive(Clone)]
struct LagJ(Lag);

impl OdeModel for LagJ {
    fn n_states(&self) -> usize {
        1
    }
    fn states(&self, x: &mut [f64]) {
        self.0.states(x)
    }
    fn set_states(&mut self, x: &[f64]) {
        self.0.set_states(x)
    }
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.0.derivatives(t, x, dx)
    }
    fn jacobian(&self, _t: f64, _x: &[f64], jac: &mut [f64]) -> bool {
        jac[0] = -1.0 / self.0.tau;
        true
    }
    fn autonomous(&self) -> bool {
        true
    }
    fn integrator(&mut self) -> &mut Integrator {
        &mut self.0.ig
    }
}

#[test]
fn an_analytic_jacobian_replaces_the_difference_quotients() {
    let logger = Logger::silent();
    let mut fd = Lag::new(0.0, 1.0);
    let mut an = LagJ(Lag::new(0.0, 1.0));
    integrate(&mut fd, &cx(&logger, 1e-8), 0.0, 1e-3).unwrap();
    integrate(&mut an, &cx(&logger, 1e-8), 0.0, 1e-3).unwrap();
    // The difference quotient costs one derivative per state.
    assert_eq!(fd.rhs_calls.get(), an.0.rhs_calls.get() + 1);
    let want = 1.0 - (-1e-3f64 / 0.1).exp();
    // Within the absolute tolerance rtol·nominal = 1e-8.
    assert!((an.0.y - want).abs() < 1e-8, "{} vs {want}", an.0.y);
    assert!((an.0.y - fd.y).abs() < 1e-12);
}

#[test]
fn a_tolerance_that_is_not_positive_is_refused() {
    let logger = Logger::silent();
    for rtol in [0.0, -1e-6, f64::NAN] {
        let err = integrate(&mut Lag::new(0.0, 1.0), &cx(&logger, rtol), 0.0, 1e-3).unwrap_err();
        assert!(err.0.contains("relative tolerance > 0"), "{err}");
    }
}
