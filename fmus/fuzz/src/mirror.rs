//! What the fuzzer expects of an instance: the FMI 2.0 co-simulation state
//! machine (standard, section 4.2.4, the table of which function may be
//! called in which state), written here from the standard and not taken
//! from the export layer, so that the two can disagree and a test fail.
//!
//! The fuzzer does not see the instance's state, so it keeps the set of
//! states the instance may be in after the statuses it saw. A call that is
//! allowed in none of them must answer fmi2Error.

/// The states of the standard's co-simulation table this fuzzer can reach
/// (stepInProgress and stepCanceled need an asynchronous FMU).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

/// A set of states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct States(u8);

impl States {
    pub const NONE: States = States(0);

    pub const fn of(states: &[State]) -> States {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= 1 << states[i] as u8;
            i += 1;
        }
        States(bits)
    }

    pub fn one(s: State) -> States {
        States(1 << s as u8)
    }

    pub fn with(self, s: State) -> States {
        States(self.0 | 1 << s as u8)
    }

    pub fn union(self, other: States) -> States {
        States(self.0 | other.0)
    }

    /// Every state of `self` is one of `other`'s.
    pub fn within(self, other: States) -> bool {
        self.0 & !other.0 == 0
    }

    pub fn meets(self, other: States) -> bool {
        self.0 & other.0 != 0
    }

    pub fn contains(self, s: State) -> bool {
        self.0 & (1 << s as u8) != 0
    }
}

impl std::fmt::Display for States {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use State::*;
        let names: Vec<String> = [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            Terminated,
            Error,
            Fatal,
        ]
        .into_iter()
        .filter(|s| self.contains(*s))
        .map(|s| format!("{s:?}"))
        .collect();
        write!(f, "{{{}}}", names.join(", "))
    }
}

use State::*;

/// Where the standard allows each function. After fmi2Fatal it allows
/// nothing; both frees are tolerated there too (the FMU releases memory, a
/// harmless leniency the export layer documents), so they are not checked.
pub mod allowed {
    use super::*;
    const ALIVE: States = States::of(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ]);
    pub const SET_DEBUG_LOGGING: States = ALIVE;
    pub const SETUP_EXPERIMENT: States = States::of(&[Instantiated]);
    pub const ENTER_INITIALIZATION_MODE: States = States::of(&[Instantiated]);
    pub const EXIT_INITIALIZATION_MODE: States = States::of(&[InitializationMode]);
    pub const TERMINATE: States = States::of(&[StepComplete, StepFailed]);
    pub const RESET: States = ALIVE;
    pub const GET: States = States::of(&[
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ]);
    pub const SET: States = States::of(&[Instantiated, InitializationMode, StepComplete]);
    pub const FMU_STATE: States = ALIVE;
    pub const FREE: States = ALIVE.with_fatal();
    pub const DIRECTIONAL_DERIVATIVE: States = GET;
    pub const SET_INPUT_DERIVATIVES: States =
        States::of(&[Instantiated, InitializationMode, StepComplete]);
    pub const GET_OUTPUT_DERIVATIVES: States =
        States::of(&[StepComplete, StepFailed, Terminated, Error]);
    pub const DO_STEP: States = States::of(&[StepComplete]);
    /// stepInProgress only.
    pub const CANCEL_STEP: States = States::NONE;
    pub const GET_STATUS: States = States::of(&[StepComplete, StepFailed, Terminated]);
}

impl States {
    const fn with_fatal(self) -> States {
        States(self.0 | 1 << Fatal as u8)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_hold_what_was_put_in() {
        let s = States::one(Instantiated).with(Error);
        assert!(s.contains(Error) && s.contains(Instantiated) && !s.contains(Fatal));
        assert!(s.meets(allowed::RESET));
        assert!(!s.meets(allowed::DO_STEP));
        assert!(s.within(allowed::RESET) && !s.within(allowed::SETUP_EXPERIMENT));
        assert_eq!(s.to_string(), "{Instantiated, Error}");
    }

    #[test]
    fn after_fatal_only_the_frees_are_tolerated() {
        let fatal = States::one(Fatal);
        assert!(fatal.meets(allowed::FREE));
        for mask in [
            allowed::GET,
            allowed::RESET,
            allowed::FMU_STATE,
            allowed::DO_STEP,
        ] {
            assert!(!fatal.meets(mask));
        }
    }
}
