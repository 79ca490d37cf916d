//! Jacobi that passes direct feedthrough within the communication point:
//! every instance steps from the outputs of the previous point, as in
//! plain Jacobi; then, in dependency order, each instance whose inputs
//! reach its outputs directly gets the inputs of the new point and its
//! outputs are read again (OMSimulator's way). Plain Jacobi leaves such an
//! output answering the inputs of the previous point, one step late.

use super::{Algorithm, Coupling, Jacobi};
use crate::simulator::Simulator;
use crate::Error;

#[derive(Debug, Clone, Copy, Default)]
pub struct JacobiFeedthrough;

impl<S: Simulator> Algorithm<S> for JacobiFeedthrough {
    fn name(&self) -> &str {
        "jacobi-feedthrough"
    }

    fn step(&mut self, c: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error> {
        Algorithm::<S>::step(&mut Jacobi, c, n, t, h)?;
        c.pass_feedthrough(n, t + h)
    }
}
