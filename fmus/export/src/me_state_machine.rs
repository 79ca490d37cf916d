//! The states in which each function only model exchange has may be
//! called (FMI 2.0, section 3.2.3). The functions both interfaces share
//! keep their masks in [`crate::state_machine::allowed`], which include
//! the model-exchange states.
//!
//! A co-simulation instance never enters `EventMode` or
//! `ContinuousTimeMode`, so every function here is an "illegal call
//! sequence" for it, with no extra check.

use crate::state_machine::{Mask, State::*};

pub const SET_TIME: Mask = Mask::of(&[EventMode, ContinuousTimeMode]);
pub const SET_CONTINUOUS_STATES: Mask = Mask::of(&[ContinuousTimeMode]);
/// Derivatives, event indicators and states can be read wherever values
/// can (`fmi2GetReal`'s mask, less the co-simulation states).
pub const GET_CONTINUOUS: Mask = Mask::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
/// The nominals are known from instantiation on: they do not depend on
/// the initial values.
pub const GET_NOMINALS: Mask = Mask::of(&[
    Instantiated,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
pub const ENTER_EVENT_MODE: Mask = Mask::of(&[EventMode, ContinuousTimeMode]);
pub const NEW_DISCRETE_STATES: Mask = Mask::of(&[EventMode]);
pub const ENTER_CONTINUOUS_TIME_MODE: Mask = Mask::of(&[EventMode]);
pub const COMPLETED_INTEGRATOR_STEP: Mask = Mask::of(&[ContinuousTimeMode]);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state_machine::{allowed, State};

    const ALL: [State; 9] = [
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        Fatal,
        EventMode,
        ContinuousTimeMode,
    ];

    #[test]
    fn no_model_exchange_function_is_allowed_in_a_co_simulation_state() {
        for mask in [
            SET_TIME,
            SET_CONTINUOUS_STATES,
            GET_CONTINUOUS,
            GET_NOMINALS,
            ENTER_EVENT_MODE,
            NEW_DISCRETE_STATES,
            ENTER_CONTINUOUS_TIME_MODE,
            COMPLETED_INTEGRATOR_STEP,
        ] {
            assert!(!mask.contains(StepComplete) && !mask.contains(StepFailed));
            assert!(!mask.contains(Fatal));
        }
    }

    #[test]
    fn co_simulation_stepping_is_refused_in_the_model_exchange_states() {
        for s in [EventMode, ContinuousTimeMode] {
            assert!(!allowed::DO_STEP.contains(s));
            assert!(!allowed::GET_STATUS.contains(s));
            assert!(!allowed::SET_INPUT_DERIVATIVES.contains(s));
            assert!(!allowed::GET_OUTPUT_DERIVATIVES.contains(s));
        }
    }

    #[test]
    fn the_event_iteration_has_one_way_in_and_one_way_out() {
        let only =
            |mask: Mask| -> Vec<State> { ALL.into_iter().filter(|s| mask.contains(*s)).collect() };
        assert_eq!(only(NEW_DISCRETE_STATES), [EventMode]);
        assert_eq!(only(ENTER_CONTINUOUS_TIME_MODE), [EventMode]);
        assert_eq!(only(SET_CONTINUOUS_STATES), [ContinuousTimeMode]);
        assert_eq!(only(COMPLETED_INTEGRATOR_STEP), [ContinuousTimeMode]);
    }
}
