//! The FMI 2.0 co-simulation state machine (standard, section 4.2.4),
//! with the two states model exchange adds (section 3.2.3); the functions
//! only model exchange has are in [`crate::me_state_machine`].
//!
//! Each function has a mask of the states it may be called in; a call
//! outside its mask is refused with `fmi2Error` and an "illegal call
//! sequence" log line, and changes nothing.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    Instantiated,
    InitializationMode,
    /// `slaveInitialized` with no step pending: the stepping state.
    StepComplete,
    /// A step returned `fmi2Discard`.
    StepFailed,
    Terminated,
    /// A call returned `fmi2Error` because the model failed.
    Error,
    /// A call returned `fmi2Fatal` (a panic in model code).
    Fatal,
    /// Model exchange: discrete equations active (after initialization,
    /// `fmi2EnterEventMode`). Last, so the serialized states of the
    /// co-simulation ones keep their codes.
    EventMode,
    /// Model exchange: the host integrates the continuous states.
    ContinuousTimeMode,
}

impl State {
    const fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

/// A set of states.
#[derive(Debug, Clone, Copy)]
pub struct Mask(u16);

impl Mask {
    pub const fn of(states: &[State]) -> Self {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        Mask(bits)
    }

    #[inline]
    pub fn contains(self, s: State) -> bool {
        self.0 & s.bit() != 0
    }

    pub fn describe(self) -> String {
        use State::*;
        let names: Vec<String> = [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            Terminated,
            Error,
            Fatal,
            EventMode,
            ContinuousTimeMode,
        ]
        .into_iter()
        .filter(|s| self.contains(*s))
        .map(|s| format!("{s:?}"))
        .collect();
        names.join(", ")
    }
}

use State::*;

/// The masks, named after the functions. The functions both interfaces
/// have allow the states of both (an instance only ever enters those of
/// its own). Where the standard is silent we
/// are lenient only in harmless ways: `fmi2FreeInstance` is allowed after
/// fmi2Fatal too, so a host can release the memory.
pub mod allowed {
    use super::*;
    pub const SET_DEBUG_LOGGING: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const SETUP_EXPERIMENT: Mask = Mask::of(&[Instantiated]);
    pub const ENTER_INITIALIZATION_MODE: Mask = Mask::of(&[Instantiated]);
    pub const EXIT_INITIALIZATION_MODE: Mask = Mask::of(&[InitializationMode]);
    pub const TERMINATE: Mask =
        Mask::of(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]);
    pub const RESET: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const FREE_INSTANCE: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        Fatal,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const GET: Mask = Mask::of(&[
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const SET: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const FMU_STATE: Mask = Mask::of(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        EventMode,
        ContinuousTimeMode,
    ]);
    /// The standard allows freeing a state wherever it allows freeing the
    /// instance (Error included); after fmi2Fatal we are lenient in the
    /// same harmless way as for `fmi2FreeInstance`, so that a host that
    /// cleans up releases the memory instead of leaking it.
    pub const FREE_FMU_STATE: Mask = FREE_INSTANCE;
    pub const DIRECTIONAL_DERIVATIVE: Mask = Mask::of(&[
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const SET_INPUT_DERIVATIVES: Mask =
        Mask::of(&[Instantiated, InitializationMode, StepComplete]);
    pub const GET_OUTPUT_DERIVATIVES: Mask =
        Mask::of(&[StepComplete, StepFailed, Terminated, Error]);
    pub const DO_STEP: Mask = Mask::of(&[StepComplete]);
    /// Only in stepInProgress, which this synchronous FMU never enters.
    pub const CANCEL_STEP: Mask = Mask::of(&[]);
    pub const GET_STATUS: Mask = Mask::of(&[StepComplete, StepFailed, Terminated]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn do_step_only_when_stepping() {
        assert!(allowed::DO_STEP.contains(StepComplete));
        for s in [
            Instantiated,
            InitializationMode,
            StepFailed,
            Terminated,
            Error,
            Fatal,
        ] {
            assert!(!allowed::DO_STEP.contains(s), "{s:?}");
        }
    }

    #[test]
    fn a_state_can_be_freed_in_every_state_an_instance_can() {
        for s in [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            Terminated,
            Error,
            Fatal,
        ] {
            assert!(allowed::FREE_FMU_STATE.contains(s), "{s:?}");
        }
        assert!(!allowed::FMU_STATE.contains(Fatal));
    }

    #[test]
    fn describe_lists_states() {
        assert_eq!(
            allowed::EXIT_INITIALIZATION_MODE.describe(),
            "InitializationMode"
        );
        assert_eq!(allowed::CANCEL_STEP.describe(), "");
    }
}
