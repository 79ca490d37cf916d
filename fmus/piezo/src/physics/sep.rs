//! The whole compensator SEP: amplifier -> stack (eqs. 16-17, hysteresis,
//! creep) -> stage (eq. 18), as one ODE system
//!
//! ```text
//! dV/dt   = amplifier(u, V)
//! dh/dt   = Bouc-Wen rate(h, dV/dt)         (0 for the other models)
//! dz_i/dt = (y_h - z_i)/τ_i                 (creep, 0 when off)
//! dx/dt   = v
//! dv/dt   = (F_a + F_stop - c·v - k·x)/m - a_base,   F_a = β·(y_h + creep - x)
//! ```
//!
//! plus the Prandtl-Ishlinskii memory committed between steps (in model
//! exchange: at events, see `fmu::model_exchange`).
//!
//! The state vector has the same eight entries whatever the parameters:
//! the creep states stay at rest (zero rate) when creep is off, so that
//! model exchange can declare one fixed list of states. (The persistent
//! Rosenbrock method of the co-simulation step factors its 8x8 matrix
//! only when it refreshes the Jacobian; the right-hand side costs the
//! same.)

use serde::{Deserialize, Serialize};

use super::amplifier::Amplifier;
use super::creep;
use super::hysteresis::{BoucWen, PrandtlIshlinskii};
use super::stack::Stack;
use super::stage::Stage;

/// Indices in the state vector.
pub const V: usize = 0;
pub const H: usize = 1;
pub const X: usize = 2;
pub const XDOT: usize = 3;
pub const Z0: usize = 4;
pub const N_STATES: usize = Z0 + creep::TIME_CONSTANTS.len();

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Hysteresis {
    BoucWen(BoucWen),
    PrandtlIshlinskii(PrandtlIshlinskii),
    /// Linear stack, d = stroke / V_nominal [m/V].
    Linear {
        d: f64,
    },
}

impl Default for Hysteresis {
    fn default() -> Self {
        Self::Linear { d: 0.0 }
    }
}

/// `Default`: all parameters zero, a placeholder until the FMU's
/// initialization builds the real one.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Sep {
    pub amplifier: Amplifier,
    pub stack: Stack,
    pub stage: Stage,
    pub hysteresis: Hysteresis,
    /// Creep per decade γ_c, or None when creep is off.
    pub creep: Option<f64>,
}

/// What the FMU reports besides the states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    pub v_amp: f64,
    pub x: f64,
    pub x_dot: f64,
    pub y_free: f64,
    pub f_a: f64,
    pub i_stack: f64,
}

impl Sep {
    /// Length of the state vector (fixed, see the module's docs).
    pub fn n_states(&self) -> usize {
        N_STATES
    }

    /// The states that move: the creep states only when creep is on.
    pub fn n_active_states(&self) -> usize {
        if self.creep.is_some() {
            N_STATES
        } else {
            Z0
        }
    }

    /// Number of event indicators: the clearances to the two stops.
    pub fn n_events(&self) -> usize {
        2
    }

    /// Event indicators: the stage's clearance to each stop.
    pub fn event_indicators(&self, s: &[f64], g: &mut [f64]) {
        g.copy_from_slice(&self.stage.stops.clearances(s[X]));
    }

    /// Hysteresis output y_h [m] (free displacement without creep).
    pub fn hysteresis_output(&self, s: &[f64], memory: &[f64]) -> f64 {
        match &self.hysteresis {
            Hysteresis::BoucWen(bw) => bw.output(s[V], s[H]),
            Hysteresis::PrandtlIshlinskii(pi) => pi.output(s[V], memory),
            Hysteresis::Linear { d } => d * s[V],
        }
    }

    /// Free displacement of the actuator [m]: hysteresis plus creep.
    pub fn free_displacement(&self, s: &[f64], memory: &[f64]) -> f64 {
        let y_h = self.hysteresis_output(s, memory);
        match self.creep {
            Some(per_decade) => y_h + creep::displacement(per_decade, &s[Z0..N_STATES]),
            None => y_h,
        }
    }

    pub fn derivatives(&self, s: &[f64], u: f64, a_base: f64, memory: &[f64], ds: &mut [f64]) {
        let v_dot = self.amplifier.rate(s[V], u);
        ds[V] = v_dot;
        ds[H] = match &self.hysteresis {
            Hysteresis::BoucWen(bw) => bw.rate(s[H], v_dot),
            _ => 0.0,
        };
        if self.creep.is_some() {
            let y_h = self.hysteresis_output(s, memory);
            for (i, tau) in creep::TIME_CONSTANTS.iter().enumerate() {
                ds[Z0 + i] = creep::rate(s[Z0 + i], y_h, *tau);
            }
        } else {
            // At rest; absent from the co-simulation step's shorter vector.
            let from = Z0.min(ds.len());
            ds[from..].fill(0.0);
        }
        let f_a = self.stack.force(self.free_displacement(s, memory), s[X]);
        ds[X] = s[XDOT];
        ds[XDOT] = self.stage.acceleration(s[X], s[XDOT], f_a, a_base);
    }

    /// Initial states and memory: the stack brought slowly from rest at
    /// 0 V to the amplifier's set point for `u`, creep not yet started,
    /// the stage in static equilibrium under `a_base`.
    pub fn initial(&self, u: f64, a_base: f64) -> (Vec<f64>, Vec<f64>) {
        let v0 = self.amplifier.set_point(u);
        let mut s = vec![0.0; self.n_states()];
        s[V] = v0;
        let memory = match &self.hysteresis {
            Hysteresis::BoucWen(bw) => {
                s[H] = bw.sweep(bw.h_ref, v0);
                Vec::new()
            }
            Hysteresis::PrandtlIshlinskii(pi) => pi.rest_memory(v0),
            Hysteresis::Linear { .. } => Vec::new(),
        };
        let y_free = self.free_displacement(&s, &memory);
        s[X] = self
            .stage
            .static_displacement(self.stack.beta, y_free, a_base);
        (s, memory)
    }

    /// End of a communication step: commit the play-operator memory.
    pub fn commit(&self, s: &[f64], memory: &mut [f64]) {
        if let Hysteresis::PrandtlIshlinskii(pi) = &self.hysteresis {
            pi.commit(s[V], memory);
        }
    }

    pub fn outputs(&self, s: &[f64], u: f64, memory: &[f64]) -> Outputs {
        let y_free = self.free_displacement(s, memory);
        Outputs {
            v_amp: s[V],
            x: s[X],
            x_dot: s[XDOT],
            y_free,
            f_a: self.stack.force(y_free, s[X]),
            i_stack: self.stack.current(self.amplifier.rate(s[V], u), s[XDOT]),
        }
    }

    /// Typical magnitudes of the states (absolute tolerance = rtol·nominal).
    pub fn nominals(&self, stroke: f64, v_nominal: f64, nominal: &mut [f64]) {
        nominal[V] = v_nominal;
        nominal[H] = stroke;
        nominal[X] = stroke;
        // Stroke over a quarter period of the stage resonance.
        nominal[XDOT] =
            stroke * 2.0 * std::f64::consts::PI * self.stage.natural_frequency(self.stack.beta);
        for z in &mut nominal[Z0..] {
            *z = stroke;
        }
    }
}
