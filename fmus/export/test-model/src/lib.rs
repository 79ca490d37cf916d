//! The export layer's test FMU: a first-order lag `dy/dt = (k·u - y)/tau`
//! with a state event where `y` crosses `threshold`, and two parameters
//! that make it fail on purpose (`panic_at`, `discard_at`), so that the
//! layer's handling of panics and of a model that cannot go on is proven
//! from outside, through FMPy. It ships only to the tests, not to `dist/`.

use fmu_export::ode::{self, EventAction, Integrator, Method, OdeModel};
use fmu_export::{FmuModel, Model, ModelError, StepContext, StepOutcome};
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
    #[variable(vr = 0, causality = input, start = 0.0, unit = "1")]
    pub u: f64,
    /// Static gain
    #[variable(vr = 1, causality = parameter, variability = tunable, start = 1.0, unit = "1")]
    pub k: f64,
    /// Time constant
    #[variable(vr = 2, causality = parameter, variability = fixed, start = 0.1, unit = "s", min = 1e-9)]
    pub tau: f64,
    /// Initial output
    #[variable(vr = 3, causality = parameter, variability = fixed, start = 0.0, unit = "1")]
    pub y0: f64,
    /// Level whose crossing by y is a state event
    #[variable(vr = 4, causality = parameter, variability = tunable, start = 0.5, unit = "1")]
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
        dx[0] = (self.k * self.u - x[0]) / self.tau;
    }

    fn event_indicators(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] - self.threshold;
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
    /// must call `integrator.set_inputs_vary(true)` while an input ramps.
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
