//! The integrator against closed forms.

use super::test_ball::{Ball, G};
use super::*;
use crate::Logger;

/// dx/dt = -a (x - cos(w t)), optionally stiff (a large).
#[derive(Default)]
struct Relax {
    a: f64,
    w: f64,
    x: f64,
    ig: Integrator,
}

impl OdeModel for Relax {
    fn n_states(&self) -> usize {
        1
    }
    fn states(&self, x: &mut [f64]) {
        x[0] = self.x;
    }
    fn set_states(&mut self, x: &[f64]) {
        self.x = x[0];
    }
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -self.a * (x[0] - (self.w * t).cos());
    }
    fn integrator(&mut self) -> &mut Integrator {
        &mut self.ig
    }
}

/// Closed form of Relax from x(0) = 0.
fn relax_exact(a: f64, w: f64, t: f64) -> f64 {
    let d = a * a + w * w;
    a * (a * (w * t).cos() + w * (w * t).sin()) / d - a * a / d * (-a * t).exp()
}

fn cx(logger: &Logger, rtol: f64) -> StepContext<'_> {
    StepContext::new(rtol, logger)
}

#[test]
fn relaxation_matches_closed_form_across_many_steps() {
    let logger = Logger::silent();
    let mut m = Relax {
        a: 2.0,
        w: 3.0,
        ..Default::default()
    };
    let h = 0.01;
    for n in 0..200 {
        assert_eq!(
            integrate(&mut m, &cx(&logger, 1e-8), n as f64 * h, h).unwrap(),
            StepOutcome::Completed
        );
    }
    let exact = relax_exact(2.0, 3.0, 2.0);
    assert!((m.x - exact).abs() < 1e-6, "{} vs {exact}", m.x);
}

#[test]
fn a_stiff_system_takes_few_steps() {
    let logger = Logger::silent();
    let mut m = Relax {
        a: 1e5,
        w: 1.0,
        ..Default::default()
    };
    integrate(&mut m, &cx(&logger, 1e-6), 0.0, 1.0).unwrap();
    let exact = relax_exact(1e5, 1.0, 1.0);
    assert!((m.x - exact).abs() < 1e-5, "{} vs {exact}", m.x);
    // An explicit method would need about a * t / 2 = 50 000 steps for
    // stability; BDF needs a few hundred at most.
    assert!(m.ig.steps < 2000, "{} steps", m.ig.steps);
}

#[test]
fn bounces_are_located_as_events_inside_one_step() {
    let logger = Logger::silent();
    let h0: f64 = 1.0;
    let e = 0.5;
    let mut ball = Ball {
        e,
        x: [h0, 0.0],
        bounces: vec![],
        ig: Integrator::default(),
    };
    // One communication step covering all bounces.
    let out = integrate(&mut ball, &cx(&logger, 1e-10), 0.0, 5.0).unwrap();
    let t1 = (2.0 * h0 / G).sqrt();
    let v1 = G * t1;
    let t2 = t1 + 2.0 * e * v1 / G;
    let t3 = t2 + 2.0 * e * e * v1 / G;
    assert_eq!(ball.bounces.len(), 3);
    for (got, want) in ball.bounces.iter().zip([t1, t2, t3]) {
        assert!(
            (got - want).abs() < 1e-7,
            "bounce at {got}, expected {want}"
        );
    }
    match out {
        StepOutcome::Terminated { at, reason } => {
            assert!((at - t3).abs() < 1e-7);
            assert_eq!(reason, "third bounce");
        }
        other => panic!("expected Terminated, got {other:?}"),
    }
    assert_eq!(ball.ig.events, 3);
}

#[test]
fn events_are_found_whatever_the_communication_step() {
    let logger = Logger::silent();
    for h in [1e-3, 0.0123, 0.1] {
        let mut ball = Ball {
            e: 0.8,
            x: [1.0, 0.0],
            bounces: vec![],
            ig: Integrator::default(),
        };
        let mut t = 0.0;
        while t < 0.5 {
            integrate(&mut ball, &cx(&logger, 1e-10), t, h).unwrap();
            t += h;
        }
        let t1 = (2.0 / G).sqrt();
        assert_eq!(ball.bounces.len(), 1, "h = {h}");
        assert!(
            (ball.bounces[0] - t1).abs() < 1e-7,
            "h = {h}: {}",
            ball.bounces[0]
        );
    }
}

#[test]
fn finite_difference_jacobian_of_a_linear_system_is_exact_enough() {
    let m = Relax {
        a: 7.0,
        w: 0.0,
        ..Default::default()
    };
    let mut jv = [0.0];
    jacobian_times(&m, 0.0, &[0.3], &[2.0], &[1.0], &mut jv);
    assert!((jv[0] + 14.0).abs() < 1e-6, "{}", jv[0]);
    jacobian_times(&m, 0.0, &[0.3], &[0.0], &[1.0], &mut jv);
    assert_eq!(jv[0], 0.0);
}

/// dx0 = x1 - x0 with x1 ~ 1e6 and x0 ~ 1e-3: a perturbation scaled to the
/// whole vector would swamp x0.
struct Scales;

impl OdeModel for Scales {
    fn n_states(&self) -> usize {
        2
    }
    fn states(&self, _x: &mut [f64]) {}
    fn set_states(&mut self, _x: &[f64]) {}
    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = (x[0] * 1e3).sin();
        dx[1] = 0.0;
    }
    fn integrator(&mut self) -> &mut Integrator {
        unreachable!()
    }
}

#[test]
fn difference_quotients_respect_each_component_scale() {
    let x = [1e-3, 1e6];
    let nominal = [1e-3, 1e5];
    let mut jv = [0.0; 2];
    // Column 0 of the Jacobian: d(sin(1e3 x0))/dx0 = 1e3 cos(1).
    jacobian_times(&Scales, 0.0, &x, &[1.0, 0.0], &nominal, &mut jv);
    let exact = 1e3 * 1.0f64.cos();
    assert!((jv[0] - exact).abs() < 1e-4 * exact, "{} vs {exact}", jv[0]);
}

#[test]
fn a_watched_input_restarts_the_integrator_only_when_it_jumps() {
    let logger = Logger::silent();
    let mut m = Relax {
        a: 50.0,
        w: 1.0,
        ig: Integrator::with_method(Method::Rosenbrock34),
        ..Default::default()
    };
    let h = 1e-3;
    let step = |m: &mut Relax, n: u32, u: f64| {
        let jumped = m.ig.reset_on_jump([u, 0.5]);
        integrate(m, &cx(&logger, 1e-8), f64::from(n) * h, h).unwrap();
        (jumped, m.ig.jacobians)
    };
    // The first step differs from the zeros a fresh integrator remembers.
    let (jumped, j0) = step(&mut m, 0, 1.0);
    assert!(jumped);
    assert_eq!(j0, 1, "a fresh integrator evaluates one Jacobian");
    // Held inputs: the Jacobian of the first step is reused.
    for n in 1..20 {
        assert_eq!(step(&mut m, n, 1.0), (false, j0));
    }
    // A jump: the next step starts afresh with a new Jacobian.
    assert_eq!(step(&mut m, 20, 2.0), (true, j0 + 1));
    assert_eq!(step(&mut m, 21, 2.0), (false, j0 + 1));
}

/// Two identical decays x_i' = -x_i from 1 with an event each where
/// x_i = 1/2 (t = ln 2): the two indicators cross zero at the same
/// instant, as two valves driven by one command release together.
#[derive(Default)]
struct Twins {
    x: [f64; 2],
    fired: [Option<f64>; 2],
    ig: Integrator,
}

impl OdeModel for Twins {
    fn n_states(&self) -> usize {
        2
    }
    fn n_events(&self) -> usize {
        2
    }
    fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x);
    }
    fn set_states(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }
    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -x[0];
        dx[1] = -x[1];
    }
    fn event_indicators(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        for i in 0..2 {
            // Once fired, the indicator stays positive (the mode changed).
            g[i] = if self.fired[i].is_some() {
                1.0
            } else {
                x[i] - 0.5
            };
        }
    }
    fn on_event(&mut self, _cx: &StepContext, t: f64, _x: &mut [f64], index: usize) -> EventAction {
        self.fired[index] = Some(t);
        EventAction::Continue
    }
    fn integrator(&mut self) -> &mut Integrator {
        &mut self.ig
    }
}

#[test]
fn indicators_that_cross_at_the_same_instant_are_all_handled_there() {
    let logger = Logger::silent();
    for method in [Method::DiffsolBdfRestart, Method::Rosenbrock34] {
        let mut m = Twins {
            x: [1.0; 2],
            ig: Integrator::with_method(method),
            ..Default::default()
        };
        integrate(&mut m, &cx(&logger, 1e-8), 0.0, 1.0).unwrap();
        for (i, fired) in m.fired.iter().enumerate() {
            let t = fired.unwrap_or_else(|| panic!("{method:?}: event {i} never handled"));
            assert!((t - 2f64.ln()).abs() < 1e-6, "{method:?}: event {i} at {t}");
        }
    }
}
