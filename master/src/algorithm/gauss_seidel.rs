//! Gauss-Seidel: instances step one after the other in the graph's
//! order, each from the newest outputs of those before it (and the
//! previous communication point's outputs of those after it). An
//! algebraic loop is iterated at the point to the loop solver's tolerance.

use super::{Algorithm, Coupling};
use crate::simulator::Simulator;
use crate::Error;

#[derive(Debug, Clone, Copy, Default)]
pub struct GaussSeidel;

impl<S: Simulator> Algorithm<S> for GaussSeidel {
    fn name(&self) -> &str {
        "gauss-seidel"
    }

    #[inline]
    fn step(&mut self, c: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error> {
        for &i in c.order() {
            if c.starts(i, n) {
                c.write_inputs(i)?;
                c.do_step(i, t, c.multiple(i) as f64 * h)?;
            }
            if c.ends(i, n) {
                c.read_outputs(i)?;
            }
        }
        // A loop of direct feedthrough has no order that gives every
        // instance its inputs of this point: iterate it.
        c.solve_loop(n, t + h)
    }
}
