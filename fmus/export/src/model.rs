//! What a model implements: its behaviour over a communication step.

use serde::{de::DeserializeOwned, Serialize};
use std::cell::Cell;

use crate::input_ramps::InputRamps;
use crate::logger::Logger;
use crate::model_exchange::{ContinuousState, ModelExchange};
use crate::variables::ModelVariables;

/// A failure of the model that the host should hear about: the call
/// returns `fmi2Error` and the message goes to the logger.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError(pub String);

impl ModelError {
    pub fn new(message: impl Into<String>) -> Self {
        Self(message.into())
    }

    /// An error about a parameter, naming it and the value.
    pub fn parameter(name: &str, value: impl std::fmt::Display, why: &str) -> Self {
        Self(format!("parameter {name} = {value}: {why}"))
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// How a step ended.
#[derive(Debug, Clone, PartialEq)]
pub enum StepOutcome {
    /// Reached `t + h`.
    Completed,
    /// The model cannot go on past `at` (`t <= at < t + h`): the step
    /// returns `fmi2Discard`, `fmi2Terminated` becomes true and
    /// `fmi2LastSuccessfulTime` is `at`.
    Terminated { at: f64, reason: String },
}

/// What the export layer hands to the model during a step.
pub struct StepContext<'a> {
    /// Relative tolerance for error-controlled integration: the one of
    /// `fmi2SetupExperiment` if defined, else the DefaultExperiment's, else
    /// 1e-6.
    pub tolerance: f64,
    pub(crate) logger: &'a Logger,
    /// The host passed `noSetFMUStatePriorToCurrentPoint = fmi2False` and
    /// took the FMU state at the step's start.
    host_may_roll_back: bool,
    /// Set by [`Self::end_step_early`].
    ended_early: Cell<Option<(f64, String)>>,
}

impl<'a> StepContext<'a> {
    pub fn new(tolerance: f64, logger: &'a Logger) -> Self {
        Self {
            tolerance,
            logger,
            host_may_roll_back: false,
            ended_early: Cell::new(None),
        }
    }

    /// The context of a step whose host may set an earlier FMU state
    /// (`noSetFMUStatePriorToCurrentPoint = fmi2False`).
    pub fn with_rollback(mut self, host_may_roll_back: bool) -> Self {
        self.host_may_roll_back = host_may_roll_back;
        self
    }

    /// Can the host set the state this step started from and step again?
    /// (It said `noSetFMUStatePriorToCurrentPoint = fmi2False` and took the
    /// FMU state at the step's start: what redoing a step needs, FMI 2.0
    /// section 4.2.3.) Only then is [`Self::end_step_early`] of use to it.
    pub fn host_may_roll_back(&self) -> bool {
        self.host_may_roll_back
    }

    /// The model stopped at `at` (`t < at < t + h`, its state is that of
    /// `at`) for an event inside the step that the host should resolve
    /// (FMI 2.0, section 4.2.3): the step, which the model then ends with
    /// [`StepOutcome::Completed`], returns `fmi2Discard` with
    /// `fmi2Terminated` false and `fmi2LastSuccessfulTime` = `at`; the
    /// host sets the state it recorded at `t` back and steps to `at`.
    /// A context, not a [`StepOutcome`], so that the models that never do
    /// this need not know of it.
    pub fn end_step_early(&self, at: f64, reason: String) {
        self.ended_early.set(Some((at, reason)));
    }

    /// What [`Self::end_step_early`] recorded.
    pub(crate) fn take_ended_early(&self) -> Option<(f64, String)> {
        self.ended_early.take()
    }

    /// Log a line in category `logEvents`; the closure runs only when the
    /// host asked for that category, so a quiet run formats nothing.
    pub fn log_event(&self, message: impl FnOnce() -> String) {
        self.logger.event(message);
    }

    /// Log a warning (always delivered).
    pub fn warn(&self, message: &str) {
        self.logger.warning(message);
    }
}

/// A model: its variables (derived), a snapshot-able value (serde), and its
/// behaviour. Continuous models implement [`crate::ode::OdeModel`] too and
/// call [`crate::ode::integrate`] from `do_step`.
pub trait Model: ModelVariables + Clone + Serialize + DeserializeOwned + Send + 'static {
    /// Check the parameters; the message names the one at fault. Called
    /// when initialization ends and whenever a tunable parameter changes
    /// (a refused change is rolled back).
    fn validate(&self) -> Result<(), ModelError> {
        Ok(())
    }

    /// Check what a restored FMU state holds beyond the variables (states,
    /// derived laws, memories) against the parameters, for a state that
    /// was deserialized from bytes a host handed over: called after
    /// [`Self::validate`] accepted it, only for a state taken after
    /// initialization. A model whose internal fields have sizes or
    /// derivations that its code relies on refuses a state that breaks
    /// them here, instead of panicking at the next step.
    fn check_restored(&self) -> Result<(), ModelError> {
        Ok(())
    }

    /// Derive again what the model precomputes from its parameters (laws
    /// with their constants, calibrations), after a tunable parameter
    /// changed between steps and [`Self::validate`] accepted it. The
    /// model's own `initialize` derives them the first time. An error
    /// refuses the change like a failed validation.
    fn parameters_changed(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    /// Compute initial states and outputs from the parameters and inputs at
    /// `t0`. Called in initialization mode, possibly more than once (when a
    /// value is read there) and always when initialization ends.
    fn initialize(&mut self, cx: &StepContext, t0: f64) -> Result<(), ModelError>;

    /// Advance from `t` to `t + h` with the inputs held constant (or, for
    /// a model with [`Self::input_ramps`], moving along the derivatives the
    /// host gave for this step), and update the outputs.
    fn do_step(&mut self, cx: &StepContext, t: f64, h: f64) -> Result<StepOutcome, ModelError>;

    /// Recompute the outputs that depend directly on inputs (those declared
    /// with `depends_on`) after the host set an input between steps. Called
    /// lazily, before the next read. Models without direct feedthrough
    /// leave it empty.
    fn calculate_outputs(&mut self) {}

    /// The ramps of this model's continuous Real inputs, if it interpolates
    /// them (`canInterpolateInputs`): the export layer fills them from
    /// `fmi2SetRealInputDerivatives`, starts them at each step and clears
    /// them after it. The model must then read those inputs through
    /// [`InputRamps::at`] in its right-hand side. `None` (the default):
    /// the model holds its inputs and refuses their derivatives.
    fn input_ramps(&mut self) -> Option<&mut InputRamps> {
        None
    }

    /// `maxOutputDerivativeOrder`: the highest order of
    /// [`Self::output_derivative`] the model gives for every continuous
    /// Real output (0: it gives none).
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 0;

    /// The `order`-th time derivative (1 ..= `MAX_OUTPUT_DERIVATIVE_ORDER`)
    /// of the continuous Real output `vr` at the current communication
    /// point. The export layer has checked `vr` and `order`; discrete
    /// outputs are not asked (their derivatives are zero). `None` for an
    /// output the model has no derivative of (a bug of the model: the
    /// host gets an error naming the output).
    fn output_derivative(&self, _vr: u32, _order: u32) -> Option<f64> {
        None
    }

    /// The continuous states as model variables, in the order of
    /// [`crate::ode::OdeModel::states`], for model exchange. A model that
    /// offers model exchange lists every state (possibly none).
    const CONTINUOUS_STATES: &'static [ContinuousState] = &[];

    /// What the initial unknown `vr` (an output or calculated parameter
    /// with initial approx/calculated, a state or a derivative computed in
    /// initialization) depends on at the end of [`Self::initialize`]: the
    /// knowns that code reads for it. `None` (the default): on all knowns,
    /// the standard's default, which a host must treat as an algebraic
    /// loop through every input.
    fn initial_dependencies(_vr: u32) -> Option<InitialDependencies> {
        None
    }

    /// The model's model-exchange side, if it offers that interface
    /// (`<ModelExchange>` in its description, `fmi2ModelExchange` accepted
    /// by `fmi2Instantiate`). `None` (the default): co-simulation only.
    fn model_exchange(&mut self) -> Option<&mut dyn ModelExchange> {
        None
    }
}

/// The knowns an initial unknown depends on (`<InitialUnknowns>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InitialDependencies {
    /// Every parameter with initial exact (the model reads its whole
    /// parameter set to initialize), and these inputs.
    ParametersAnd(&'static [u32]),
    /// Exactly these knowns (value references of inputs and parameters).
    Only(&'static [u32]),
}
