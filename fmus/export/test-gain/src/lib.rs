//! The master's test FMU `gain`: `y = k·u + offset`, sampled at the
//! communication points. Its doStep does almost nothing, so a chain of
//! gains measures the master's own cost per doStep (the benchmark), and
//! its output is known in closed form (the tests).
//!
//! Why no direct feedthrough: `y` at `t + h` is `k·u` with the `u` held
//! over the step (a sample-and-hold), declared as such
//! (`dependencies=""`). That makes a chain of gains a chain of unit
//! delays under Jacobi and a pass-through under Gauss-Seidel, so the two
//! algorithms give visibly different results in the master's tests.
//!
//! Given input derivatives, the sample is that of the polynomial at
//! `t + h`, and the output's derivatives are the polynomial's there times
//! k: what the signal did at the sample instant.

use fmu_export::{
    FmuModel, InitialDependencies, InputRamps, Model, ModelError, StepContext, StepOutcome,
};
use serde::{Deserialize, Serialize};

/// Sample-and-hold gain (pneutronic master test model).
#[derive(FmuModel, Debug, Clone, Serialize, Deserialize)]
#[fmu(
    model_identifier = "gain",
    model_name = "Gain",
    stop_time = 1.0,
    step_size = 1e-3
)]
pub struct Gain {
    /// Input signal
    #[variable(vr = 0, causality = input, start = 0.0, unit = "1", min = -1.0e100, max = 1.0e100)]
    pub u: f64,
    /// Gain
    #[variable(vr = 1, causality = parameter, variability = tunable, start = 1.0, unit = "1", min = -1.0e100, max = 1.0e100)]
    pub k: f64,
    /// Offset added to k·u
    #[variable(vr = 2, causality = parameter, variability = tunable, start = 0.0, unit = "1", min = -1.0e100, max = 1.0e100)]
    pub offset: f64,
    /// k·u + offset, with u as held over the last step
    #[variable(vr = 3, causality = output, depends_on = [])]
    pub y: f64,

    /// `u` over the step, when the host gave its derivatives.
    ramps: InputRamps,
    /// dy/dt and d2y/dt2 at the last sample.
    dy: [f64; 2],
}

/// Value references of `u` and `y`.
const U: u32 = 0;
const Y: u32 = 3;

impl Model for Gain {
    fn initialize(&mut self, _cx: &StepContext, _t0: f64) -> Result<(), ModelError> {
        self.y = self.k * self.u + self.offset;
        self.dy = [0.0; 2];
        Ok(())
    }

    fn do_step(&mut self, _cx: &StepContext, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        let r = &self.ramps;
        self.y = self.k * r.at(U, self.u, t + h) + self.offset;
        self.dy = [1, 2].map(|order| self.k * r.derivative_at(U, order, t + h));
        Ok(StepOutcome::Completed)
    }

    fn input_ramps(&mut self) -> Option<&mut InputRamps> {
        Some(&mut self.ramps)
    }

    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

    /// y = k u + offset from the start.
    fn initial_dependencies(vr: u32) -> Option<InitialDependencies> {
        (vr == Y).then_some(InitialDependencies::Only(&[0, 1, 2]))
    }

    fn output_derivative(&self, vr: u32, order: u32) -> Option<f64> {
        (vr == Y && (1..=2).contains(&order)).then(|| self.dy[order as usize - 1])
    }
}
