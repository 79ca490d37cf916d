//! Jacobi: every instance steps from the outputs of the previous
//! communication point; outputs are read only once all have stepped.

use super::{Algorithm, Coupling};
use crate::simulator::Simulator;
use crate::Error;

#[derive(Debug, Clone, Copy, Default)]
pub struct Jacobi;

impl<S: Simulator> Algorithm<S> for Jacobi {
    fn name(&self) -> &str {
        "jacobi"
    }

    fn step(&mut self, c: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error> {
        for i in 0..c.len() {
            if c.starts(i, n) {
                c.write_inputs(i)?;
            }
        }
        for i in 0..c.len() {
            if c.starts(i, n) {
                c.do_step(i, t, c.multiple(i) as f64 * h)?;
            }
        }
        for i in 0..c.len() {
            if c.ends(i, n) {
                c.read_outputs(i)?;
            }
        }
        Ok(())
    }
}
