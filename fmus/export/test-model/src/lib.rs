//! The export layer's test FMU: a first-order lag `dy/dt = (k·u - y)/tau`
//! with a state event where `y` crosses `threshold`, and two parameters
//! that make it fail on purpose (`panic_at`, `discard_at`), so that the
//! layer's handling of panics and of a model that cannot go on is proven
//! from outside, through FMPy. It ships only to the tests, not to `dist/`.

use fmu_export::ode::{self, EventAction, Integrator, Method, OdeModel};
use fmu_export::{
    ContinuousState, FmuModel, InitialDependencies, InputRamps, Model, ModelError, ModelExchange,
    StepContext, StepOutcome,
};
use serde::{Deserialize, Serialize};

/// First-order lag with a threshold event (pneutronic export-layer test model).
#[derive(FmuModel, Debug, Clone, Serialize, Deserialize)]
#[fmu(
    model_identifier = "lag",
    model_name = "Lag",
    stop_time = 1.0,
    step_size = 1e-3,
    tolerance = 1e-8
)]
pub struct Lag {
    /// Input signal
    #[variable(vr = 0, causality = input, start = 0.0, unit = "1", min = -1.0e100, max = 1.0e100)]
    pub u: f64,
    /// Static gain
    #[variable(vr = 1, causality = parameter, variability = tunable, start = 1.0, unit = "1", min = -1.0e100, max = 1.0e100)]
    pub k: f64,
    /// Time constant
    #[variable(vr = 2, causality = parameter, variability = fixed, start = 0.1, unit = "s", min = 1e-9, max = 1.0e9)]
    pub tau: f64,
    /// Initial output
    #[variable(vr = 3, causality = parameter, variability = fixed, start = 0.0, unit = "1", min = -1.0e100, max = 1.0e100)]
    pub y0: f64,
    /// Level whose crossing by y is a state event
    #[variable(vr = 4, causality = parameter, variability = tunable, start = 0.5, unit = "1", min = -1.0e100, max = 1.0e100)]
    pub threshold: f64,
    /// Panic (on purpose) in the first step that reaches this time; negative: never
    #[variable(vr = 5, causality = parameter, variability = tunable, start = -1.0, unit = "s")]
    pub panic_at: f64,
    /// The model cannot go on past this time (fmi2Discard); negative: never
    #[variable(vr = 6, causality = parameter, variability = tunable, start = -1.0, unit = "s")]
    pub discard_at: f64,
    /// Output of the lag
    #[variable(vr = 7, causality = output, depends_on = [])]
    pub y: f64,
    /// Number of threshold crossings so far
    #[variable(vr = 8, causality = output, depends_on = [])]
    pub crossings: i32,
    /// y is above the threshold
    #[variable(vr = 9, causality = output, depends_on = [])]
    pub above: bool,

    integrator: Integrator,
    /// `u` over the step, when the host gave its derivatives.
    ramps: InputRamps,
}

/// Value references of `u` and `y`, and of `der(y)`, which model
/// exchange adds after the model's own.
const U: u32 = 0;
const Y: u32 = 7;
const DER_Y: u32 = 10;

impl Lag {
    /// The input the right-hand side sees at `t`.
    fn u_at(&self, t: f64) -> f64 {
        self.ramps.at(U, self.u, t)
    }
}

impl Model for Lag {
    // Negated on purpose: a NaN time constant must fail the test too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn validate(&self) -> Result<(), ModelError> {
        if !(self.tau > 0.0) {
            return Err(ModelError::parameter(
                "tau",
                self.tau,
                "the time constant must be > 0",
            ));
        }
        Ok(())
    }

    fn initialize(&mut self, _cx: &StepContext, _t0: f64) -> Result<(), ModelError> {
        self.y = self.y0;
        self.above = self.y > self.threshold;
        self.crossings = 0;
        // The persistent ROS34PW2, as the shipped models use it.
        self.integrator = Integrator::with_method(Method::Rosenbrock34);
        Ok(())
    }

    fn do_step(&mut self, cx: &StepContext, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        if self.panic_at >= 0.0 && t + h >= self.panic_at {
            panic!("deliberate panic: panic_at = {} reached", self.panic_at);
        }
        // u is set between steps, so it steps: restart there.
        self.integrator.reset_on_jump([self.u]);
        // Interpolated inputs make the right-hand side depend on t.
        self.integrator.set_inputs_vary(!self.ramps.is_constant());
        if self.discard_at >= 0.0 && t + h > self.discard_at {
            // Integrate up to the point of no return, then give up.
            if self.discard_at > t {
                ode::integrate(self, cx, t, self.discard_at - t)?;
            }
            return Ok(StepOutcome::Terminated {
                at: self.discard_at.max(t),
                reason: format!("discard_at = {} reached", self.discard_at),
            });
        }
        ode::integrate(self, cx, t, h)
    }

    fn input_ramps(&mut self) -> Option<&mut InputRamps> {
        Some(&mut self.ramps)
    }

    /// Order 2 because the lag's second derivative is as exact as its
    /// first: y'' = (k u' - y') / tau.
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

    /// At the communication point, with u as held now (and its slope, if
    /// the host already gave it for the coming step).
    /// The state is the output y itself.
    const CONTINUOUS_STATES: &'static [ContinuousState] = &[ContinuousState {
        state: Y,
        added: None,
        derivative: ContinuousState::derivative("der(y)", DER_Y, "dy/dt", Some("1/s")),
        depends_on: Some(&[Y, U]),
    }];

    /// y starts at y0; above compares it with the threshold; the
    /// derivative is (k u - y0) / tau there; the count starts at zero.
    fn initial_dependencies(vr: u32) -> Option<InitialDependencies> {
        Some(InitialDependencies::Only(match vr {
            Y => &[3],
            8 => &[],
            9 => &[3, 4],
            DER_Y => &[U, 1, 2, 3],
            _ => return None,
        }))
    }

    fn model_exchange(&mut self) -> Option<&mut dyn ModelExchange> {
        Some(self)
    }

    fn output_derivative(&self, vr: u32, order: u32) -> Option<f64> {
        if vr != Y {
            return None;
        }
        let dy = (self.k * self.u - self.y) / self.tau;
        match order {
            1 => Some(dy),
            2 => Some((self.k * self.ramps.given(U, 1) - dy) / self.tau),
            _ => None,
        }
    }
}

/// y is the state and the other outputs change only at events: nothing
/// to do between them, and no discrete update but the state event's.
impl ModelExchange for Lag {
    fn continuous(&mut self) -> &mut dyn OdeModel {
        self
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

    // By the rate 1/tau, not divided by tau: the reciprocal does not
    // depend on the state, so it is off the serial chain of a step's
    // stages, where a division is three times as long as a multiplication.
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = (self.k * self.u_at(t) - x[0]) * (1.0 / self.tau);
    }

    fn event_indicators(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] - self.threshold;
    }

    fn jacobian(&self, _t: f64, _x: &[f64], jac: &mut [f64]) -> bool {
        jac[0] = -1.0 / self.tau;
        true
    }

    fn on_event(&mut self, cx: &StepContext, t: f64, x: &mut [f64], _index: usize) -> EventAction {
        self.crossings += 1;
        self.above = x[0] > self.threshold || (x[0] == self.threshold && !self.above);
        cx.log_event(|| {
            format!(
                "y crossed threshold {} at t = {t} (crossing {})",
                self.threshold, self.crossings
            )
        });
        EventAction::Continue
    }

    /// Time enters the derivatives and indicators only through the inputs:
    /// autonomous while they are held over the step. Input interpolation
    /// calls `integrator.set_inputs_vary` from its input ramps in do_step.
    fn autonomous(&self) -> bool {
        !self.integrator.inputs_vary()
    }

    fn integrator(&mut self) -> &mut Integrator {
        &mut self.integrator
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_export::{Instance, Logger, ModelVariables};

    fn vr(name: &str) -> u32 {
        Lag::spec_by_name(name).unwrap().value_reference
    }

    fn started() -> Instance<Lag> {
        let d = fmu_export::describe::<Lag>().unwrap();
        let guid: &'static str = Box::leak(d.guid.into_boxed_str());
        let mut i = Instance::<Lag>::new(guid, Logger::silent(), None);
        use fmu_export::fmi2::c_api::fmi2Status::OK;
        assert_eq!(i.setup_experiment(None, 0.0, None), OK);
        assert_eq!(i.enter_initialization_mode(), OK);
        assert_eq!(i.exit_initialization_mode(), OK);
        i
    }

    #[test]
    fn step_response_matches_closed_form() {
        let mut i = started();
        i.set_real(&[vr("u")], &[1.0]);
        let h = 1e-2;
        for n in 0..100 {
            assert_eq!(
                i.do_step(n as f64 * h, h),
                fmu_export::fmi2::c_api::fmi2Status::OK
            );
            let t = (n + 1) as f64 * h;
            let exact = 1.0 - (-t / 0.1f64).exp();
            assert!(
                (i.model().y - exact).abs() < 1e-6,
                "t = {t}: {} vs {exact}",
                i.model().y
            );
        }
    }

    use fmu_export::fmi2::c_api::fmi2Status::{Error, OK};

    /// Drive u = a + b t + c t^2 / 2 through its value and derivatives at
    /// every communication point; the lag's answer has a closed form:
    /// y = k (al + be t + ga t^2) + (y0 - k al) e^(-t/tau) with ga = c/2,
    /// be = b - tau c, al = a - tau be.
    fn polynomial_input(orders: &[i32], (a, b, c): (f64, f64, f64), h: f64) -> f64 {
        let mut i = started();
        let (k, tau) = (1.0, 0.1);
        let (ga, be) = (c / 2.0, b - tau * c);
        let al = a - tau * be;
        let y0 = i.model().y;
        let mut worst: f64 = 0.0;
        for n in 0..(0.5 / h).round() as usize {
            let t = n as f64 * h;
            assert_eq!(i.set_real(&[vr("u")], &[a + b * t + c * t * t / 2.0]), OK);
            let ders = [b + c * t, c];
            for &o in orders {
                let d = ders[o as usize - 1];
                assert_eq!(i.set_real_input_derivatives(&[vr("u")], &[o], &[d]), OK);
            }
            assert_eq!(i.do_step(t, h), OK);
            let t = t + h;
            let exact = k * (al + be * t + ga * t * t) + (y0 - k * al) * (-t / tau).exp();
            worst = worst.max((i.model().y - exact).abs());
        }
        worst
    }

    #[test]
    fn ramp_given_by_its_derivative_gives_the_closed_form() {
        let ramp = (0.2, 3.0, 0.0);
        let e = polynomial_input(&[1], ramp, 0.05);
        assert!(e < 1e-6, "ramp with u': error {e}");
        // Held inputs (what the host got before) are first-order wrong.
        let held = polynomial_input(&[], ramp, 0.05);
        assert!(held > 1e-3, "zero-order hold error {held}");
    }

    #[test]
    fn second_order_derivative_gives_the_closed_form_of_a_parabola() {
        let parabola = (0.0, 1.0, -8.0);
        let e2 = polynomial_input(&[1, 2], parabola, 0.05);
        assert!(e2 < 1e-6, "with u' and u'': error {e2}");
        // Order 1 alone leaves a second-order error: order 2 is worth it.
        let e1 = polynomial_input(&[1], parabola, 0.05);
        assert!(e1 > 100.0 * e2.max(1e-9), "order 1 {e1}, order 2 {e2}");
    }

    #[test]
    fn derivatives_hold_for_one_step_and_a_new_value_clears_them() {
        let mut i = started();
        assert_eq!(i.set_real_input_derivatives(&[vr("u")], &[1], &[10.0]), OK);
        assert_eq!(i.do_step(0.0, 0.1), OK);
        let after_ramp = i.model().y;
        // Next step: u held at 0 again, so y decays from where it was.
        assert_eq!(i.do_step(0.1, 0.1), OK);
        let exact = after_ramp * (-1.0f64).exp();
        assert!(
            (i.model().y - exact).abs() < 1e-7,
            "{} vs {exact}",
            i.model().y
        );
        // A value set after the derivative replaces the polynomial.
        assert_eq!(i.set_real_input_derivatives(&[vr("u")], &[1], &[10.0]), OK);
        assert_eq!(i.set_real(&[vr("u")], &[0.0]), OK);
        let before = i.model().y;
        assert_eq!(i.do_step(0.2, 0.1), OK);
        let exact = before * (-1.0f64).exp();
        assert!((i.model().y - exact).abs() < 1e-7);
    }

    #[test]
    fn output_derivatives_match_finite_differences_of_the_output() {
        let mut i = started();
        assert_eq!(i.set_real(&[vr("u")], &[1.0]), OK);
        assert_eq!(i.do_step(0.0, 0.05), OK);
        assert_eq!(i.set_real_input_derivatives(&[vr("u")], &[1], &[4.0]), OK);
        let mut d = [0.0; 2];
        assert_eq!(
            i.get_real_output_derivatives(&[vr("y"), vr("y")], &[1, 2], &mut d),
            OK
        );
        // Central differences of y over +-dt around t = 0.05, with the
        // same input polynomial on both sides (u = 1 + 4 (t - 0.05)).
        let dt = 1e-4;
        let y = |t_end: f64| {
            let mut j = started();
            assert_eq!(j.set_real(&[vr("u")], &[1.0]), OK);
            assert_eq!(j.do_step(0.0, 0.05 - dt), OK);
            // u at 0.05 - dt, continued by its slope over 2 dt steps.
            assert_eq!(j.set_real(&[vr("u")], &[1.0 - 4.0 * dt]), OK);
            assert_eq!(j.set_real_input_derivatives(&[vr("u")], &[1], &[4.0]), OK);
            if t_end > 0.05 - dt {
                assert_eq!(j.do_step(0.05 - dt, t_end - (0.05 - dt)), OK);
            }
            j.model().y
        };
        let (ym, y0, yp) = (y(0.05 - dt), y(0.05), y(0.05 + dt));
        let fd1 = (yp - ym) / (2.0 * dt);
        let fd2 = (yp - 2.0 * y0 + ym) / (dt * dt);
        assert!((d[0] - fd1).abs() < 1e-4 * d[0].abs(), "{} vs {fd1}", d[0]);
        assert!((d[1] - fd2).abs() < 1e-2 * d[1].abs(), "{} vs {fd2}", d[1]);
    }

    #[test]
    fn bad_derivative_calls_are_errors_that_change_nothing() {
        let mut i = started();
        let u = vr("u");
        assert_eq!(i.set_real_input_derivatives(&[99], &[1], &[1.0]), Error);
        assert_eq!(i.set_real_input_derivatives(&[u], &[0], &[1.0]), Error);
        assert_eq!(i.set_real_input_derivatives(&[u], &[3], &[1.0]), Error);
        assert_eq!(i.set_real_input_derivatives(&[u], &[1], &[f64::NAN]), Error);
        // Not an input; an input of another type.
        assert_eq!(
            i.set_real_input_derivatives(&[vr("k")], &[1], &[1.0]),
            Error
        );
        assert_eq!(
            i.set_real_input_derivatives(&[vr("crossings")], &[1], &[1.0]),
            Error
        );
        // A good triple before a bad one is not kept either.
        assert_eq!(
            i.set_real_input_derivatives(&[u, u], &[1, 5], &[1.0, 1.0]),
            Error
        );
        assert_eq!(i.do_step(0.0, 0.1), OK);
        assert_eq!(i.model().y, 0.0, "no derivative was recorded");
        let mut d = [0.0];
        assert_eq!(i.get_real_output_derivatives(&[99], &[1], &mut d), Error);
        assert_eq!(
            i.get_real_output_derivatives(&[vr("u")], &[1], &mut d),
            Error
        );
        assert_eq!(
            i.get_real_output_derivatives(&[vr("y")], &[3], &mut d),
            Error
        );
        assert_eq!(
            i.get_real_output_derivatives(&[vr("y")], &[0], &mut d),
            Error
        );
        // Terminated: derivatives can still be read, not set.
        assert_eq!(i.terminate(), OK);
        assert_eq!(i.get_real_output_derivatives(&[vr("y")], &[1], &mut d), OK);
        assert_eq!(i.set_real_input_derivatives(&[u], &[1], &[1.0]), Error);
    }

    #[test]
    fn the_description_declares_what_the_code_does() {
        let d = fmu_export::describe::<Lag>().unwrap();
        let cs = d.description.co_simulation.unwrap();
        assert!(cs.can_interpolate_inputs);
        assert_eq!(cs.max_output_derivative_order, 2);
        assert!(
            d.xml.contains(r#"canInterpolateInputs="true""#),
            "{}",
            d.xml
        );
        assert!(d.xml.contains(r#"maxOutputDerivativeOrder="2""#));
    }

    #[test]
    fn threshold_crossing_is_located() {
        let mut i = started();
        i.set_real(&[vr("u")], &[1.0]);
        // One big step over the crossing at t = 0.1 ln 2: the event is
        // located inside it, not missed.
        assert_eq!(i.do_step(0.0, 0.5), fmu_export::fmi2::c_api::fmi2Status::OK);
        assert_eq!(i.model().crossings, 1);
        assert!(i.model().above);
        i.set_real(&[vr("u")], &[0.0]);
        assert_eq!(i.do_step(0.5, 0.5), fmu_export::fmi2::c_api::fmi2Status::OK);
        assert_eq!(i.model().crossings, 2);
        assert!(!i.model().above);
    }
}
