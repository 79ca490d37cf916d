//! What a model gives so that a host's own solver can integrate it (FMI
//! 2.0 model exchange), beside the co-simulation step it takes itself.
//!
//! The continuous part is the model's [`OdeModel`]: the same states,
//! derivatives, event indicators and event handlers the co-simulation
//! integrator drives, so one physics serves both interfaces. What model
//! exchange needs on top is here: the model variables of the states and
//! their derivatives, the outputs as functions of the states, the
//! discrete updates that are no state event (inputs that jumped, time
//! events) and the time of the next time event.

use crate::model::{ModelError, StepContext};
use crate::ode::{EventAction, OdeModel};
use crate::variables::VariableSpec;

/// One continuous state as a model variable, and its derivative.
#[derive(Debug, Clone, Copy)]
pub struct ContinuousState {
    /// Value reference of the Real variable that holds the state: one the
    /// model declares (an output such as a position), or `added`'s.
    pub state: u32,
    /// The variable the export layer adds for a state the model does not
    /// declare (a scaled or internal state); `None` when `state` is the
    /// model's own.
    pub added: Option<VariableSpec>,
    /// The derivative variable the export layer adds (`derivative=` the
    /// state's index). Its value reference comes after the model's own,
    /// so that none of those changes.
    pub derivative: VariableSpec,
    /// Value references of the states and inputs the derivative depends
    /// on; `None`: on all of them (the standard's default).
    pub depends_on: Option<&'static [u32]>,
}

impl ContinuousState {
    /// The specification of a derivative variable: a local continuous
    /// Real, computed.
    pub const fn derivative(
        name: &'static str,
        value_reference: u32,
        description: &'static str,
        unit: Option<&'static str>,
    ) -> VariableSpec {
        Self::local(name, value_reference, description, unit)
    }

    /// The specification of an added state variable: a local continuous
    /// Real, computed in initialization.
    pub const fn local(
        name: &'static str,
        value_reference: u32,
        description: &'static str,
        unit: Option<&'static str>,
    ) -> VariableSpec {
        use crate::variables::{Causality, Initial, Kind, Variability};
        VariableSpec {
            name,
            value_reference,
            description,
            kind: Kind::Real,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            start: None,
            unit,
            min: None,
            max: None,
            depends_on: &[],
        }
    }
}

/// The model-exchange side of a model; the export layer calls these in
/// the order of the standard's event iteration.
pub trait ModelExchange {
    /// The continuous part: the [`OdeModel`] the co-simulation step
    /// integrates (the model itself, or its physics), with the inputs as
    /// the host last set them.
    fn continuous(&mut self) -> &mut dyn OdeModel;

    /// Bring the outputs up to date with the states, inputs and time `t`
    /// (the host moved one of them in continuous-time mode). Outputs that
    /// are states themselves need nothing.
    fn update_outputs(&mut self, _t: f64) {}

    /// In event mode at time `t`, after the state events were handled:
    /// the discrete updates no indicator announced (an input that jumped
    /// switches a mode; a sample instant, see [`Self::next_time_event`]).
    fn event_update(&mut self, _cx: &StepContext, _t: f64) -> Result<EventAction, ModelError> {
        Ok(EventAction::Continue)
    }

    /// The next time event after the event iteration at `t` ended, if
    /// any (`nextEventTime`). Compute it from the start time and an index
    /// (`t0 + k T`), not by adding periods, so it never drifts.
    fn next_time_event(&self, _t: f64) -> Option<f64> {
        None
    }
}
