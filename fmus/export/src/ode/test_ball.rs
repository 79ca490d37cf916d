//! The bouncing ball the integrator tests share: a state event at every
//! bounce, a reset of the velocity there, and a stop at the third bounce.

use super::{EventAction, Integrator, OdeModel};
use crate::StepContext;

pub(crate) const G: f64 = 9.81;

/// A ball falling from height x[0], bouncing with restitution `e`.
pub(crate) struct Ball {
    pub e: f64,
    pub x: [f64; 2],
    pub bounces: Vec<f64>,
    pub ig: Integrator,
}

impl OdeModel for Ball {
    fn n_states(&self) -> usize {
        2
    }
    fn n_events(&self) -> usize {
        1
    }
    fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x);
    }
    fn set_states(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }
    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -G;
    }
    fn event_indicators(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0];
    }
    fn on_event(&mut self, _cx: &StepContext, t: f64, x: &mut [f64], _index: usize) -> EventAction {
        self.bounces.push(t);
        x[0] = 0.0;
        x[1] *= -self.e;
        if self.bounces.len() == 3 {
            EventAction::Terminate("third bounce".into())
        } else {
            EventAction::Continue
        }
    }
    fn autonomous(&self) -> bool {
        true
    }
    fn integrator(&mut self) -> &mut Integrator {
        &mut self.ig
    }
}
