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

use fmu_export::{FmuModel, Model, ModelError, StepContext, StepOutcome};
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
    #[variable(vr = 0, causality = input, start = 0.0, unit = "1")]
    pub u: f64,
    /// Gain
    #[variable(vr = 1, causality = parameter, variability = tunable, start = 1.0, unit = "1")]
    pub k: f64,
    /// Offset added to k·u
    #[variable(vr = 2, causality = parameter, variability = tunable, start = 0.0, unit = "1")]
    pub offset: f64,
    /// k·u + offset, with u as held over the last step
    #[variable(vr = 3, causality = output, depends_on = [])]
    pub y: f64,
}

impl Model for Gain {
    fn initialize(&mut self, _cx: &StepContext, _t0: f64) -> Result<(), ModelError> {
        self.y = self.k * self.u + self.offset;
        Ok(())
    }

    fn do_step(&mut self, _cx: &StepContext, _t: f64, _h: f64) -> Result<StepOutcome, ModelError> {
        self.y = self.k * self.u + self.offset;
        Ok(StepOutcome::Completed)
    }
}
