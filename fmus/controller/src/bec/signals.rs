//! The phases of the positioning cycle and their control signals (paper,
//! Table 1).
//!
//! | phase        | u1 | u2 | u3 | u_a      |
//! |--------------|----|----|----|----------|
//! | 0 Reference  | 0  | 0  | 0  | 5        |
//! | 1 AR         | 24 | 0  | 24 | 5        |
//! | 2 AL         | 0  | 0  | 24 | 5        |
//! | 3 S          | 0  | 0  | 0  | 5        |
//! | 4 RR         | 0  | 24 | 24 | 5        |
//! | 5 Piezo      | 0  | 0  | 0  | 5 ± Δu_a |
//!
//! u1/u2 drive the two solenoids of the 5/3 pressure-centre valve DPa (both
//! off = centre = both chambers at supply pressure, the AL "inertial
//! motion"); u3 drives the brake valve DPf (on = brake released). Done and
//! Failed (not in the table) keep the S valves, i.e. the brake clamped:
//! Done holds the last u_a of the PI, Failed returns u_a to the nominal 5 V.

use serde::{Deserialize, Serialize};

/// Phase of the cycle; the integer is the `phase` output of the FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Phase {
    /// At rest at the movement origin, before the first trial.
    #[default]
    Reference = 0,
    /// Accelerated quick advance.
    Ar = 1,
    /// Slow (inertial) advance, pressure centre.
    Al = 2,
    /// Stop: brake clamped.
    S = 3,
    /// Retract to the reference position y_r.
    Rr = 4,
    /// Fine positioning with the piezo stage.
    Piezo = 5,
    /// Positioned: |ε| <= ε_piezo held for the settling time.
    Done = 6,
    /// Gave up (reason logged).
    Failed = 7,
}

impl Phase {
    pub fn code(self) -> i32 {
        self as i32
    }

    pub fn is_terminal(self) -> bool {
        matches!(self, Phase::Done | Phase::Failed)
    }
}

/// The commands of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Signals {
    pub u1: f64,
    pub u2: f64,
    pub u3: f64,
    pub u_a: f64,
}

/// Table 1: the valve voltages of `phase` with coil voltage `u_coil`, and
/// the amplifier input `u_a` (nominal outside the piezo phase and Failed
/// where the caller passes the nominal value; the PI output or the held
/// value in Piezo and Done).
pub fn table1(phase: Phase, u_coil: f64, u_a: f64) -> Signals {
    let on = u_coil;
    let (u1, u2, u3) = match phase {
        Phase::Ar => (on, 0.0, on),
        Phase::Al => (0.0, 0.0, on),
        Phase::Rr => (0.0, on, on),
        Phase::Reference | Phase::S | Phase::Piezo | Phase::Done | Phase::Failed => (0.0, 0.0, 0.0),
    };
    Signals { u1, u2, u3, u_a }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_1() {
        let row = |p| {
            let s = table1(p, 24.0, 5.0);
            (s.u1, s.u2, s.u3, s.u_a)
        };
        assert_eq!(row(Phase::Reference), (0.0, 0.0, 0.0, 5.0));
        assert_eq!(row(Phase::Ar), (24.0, 0.0, 24.0, 5.0));
        assert_eq!(row(Phase::Al), (0.0, 0.0, 24.0, 5.0));
        assert_eq!(row(Phase::S), (0.0, 0.0, 0.0, 5.0));
        assert_eq!(row(Phase::Rr), (0.0, 24.0, 24.0, 5.0));
        assert_eq!(row(Phase::Piezo), (0.0, 0.0, 0.0, 5.0));
        assert_eq!((Phase::Reference.code(), Phase::Failed.code()), (0, 7));
    }
}
