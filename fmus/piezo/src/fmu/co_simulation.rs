//! The states the co-simulation step integrates: the four of amplifier,
//! Bouc-Wen and stage, and the creep states only when creep is on.
//!
//! Model exchange declares all eight (one list in the description, see
//! `model_exchange`); the persistent Rosenbrock method of the step would
//! pay for the four resting ones at every step (its LU grows with n³,
//! its Jacobian by differences with n), so the step leaves them out.
//! Measured (`cargo run --release -p fmu-bench`, piezo driven, two runs
//! back to back): 36.0 us per doStep with all eight, 18.7 us with four.

use fmu_export::ode::{Integrator, OdeModel};

use super::Piezo;

/// `Piezo`'s `OdeModel` restricted to its moving states (a prefix of
/// the state vector).
pub(super) struct ActiveStates<'a>(pub &'a mut Piezo);

impl OdeModel for ActiveStates<'_> {
    fn n_states(&self) -> usize {
        self.0.sep.n_active_states()
    }

    fn n_events(&self) -> usize {
        self.0.n_events()
    }

    fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.0.states[..x.len()]);
    }

    fn set_states(&mut self, x: &[f64]) {
        self.0.states[..x.len()].copy_from_slice(x);
    }

    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.0.derivatives(t, x, dx);
    }

    fn event_indicators(&self, t: f64, x: &[f64], g: &mut [f64]) {
        self.0.event_indicators(t, x, g);
    }

    fn nominals(&self, nominal: &mut [f64]) {
        self.0.nominals(nominal);
    }

    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) -> bool {
        self.0.jacobian(t, x, jac)
    }

    fn autonomous(&self) -> bool {
        self.0.autonomous()
    }

    fn integrator(&mut self) -> &mut Integrator {
        self.0.integrator()
    }
}
