//! Gauss-Seidel with input interpolation: as [`super::GaussSeidel`], but a
//! continuous input into a simulator that can interpolate follows a line
//! over the step instead of being held. From a source earlier in the
//! order (already at `t + h`) the line joins `u(t)` and `u(t + h)`; from a
//! later one it is extrapolated (see [`super::interpolation`]).

use super::interpolation::InputSlopes;
use super::{Algorithm, Coupling};
use crate::simulator::Simulator;
use crate::Error;

#[derive(Debug, Clone, Default)]
pub struct GaussSeidelInterpolating {
    slopes: Option<InputSlopes>,
}

impl<S: Simulator> Algorithm<S> for GaussSeidelInterpolating {
    fn name(&self) -> &str {
        "gauss-seidel-interpolating"
    }

    fn setup(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        self.slopes = Some(InputSlopes::plan(c));
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error> {
        let slopes = self
            .slopes
            .as_mut()
            .ok_or_else(|| Error::system("gauss-seidel-interpolating: step before setup"))?;
        slopes.begin(c, h)?;
        for &i in c.order() {
            if c.starts(i, n) {
                slopes.write_inputs(c, i, h, true)?;
                c.do_step(i, t, c.multiple(i) as f64 * h)?;
            }
            if c.ends(i, n) {
                c.read_outputs(i)?;
            }
        }
        c.solve_loop(n, t + h)
    }
}
