//! Jacobi with extrapolated inputs: as [`super::JacobiFeedthrough`]
//! (feedthrough passed within the communication point), and a continuous
//! input into a simulator that can interpolate follows the line from
//! `u(t)` with the source's output derivative at `t`, or else the slope of
//! its last two communication points (see [`super::interpolation`]).

use super::interpolation::InputSlopes;
use super::{Algorithm, Coupling};
use crate::simulator::Simulator;
use crate::Error;

#[derive(Debug, Clone, Default)]
pub struct JacobiExtrapolating {
    slopes: Option<InputSlopes>,
}

impl<S: Simulator> Algorithm<S> for JacobiExtrapolating {
    fn name(&self) -> &str {
        "jacobi-extrapolating"
    }

    fn setup(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        self.slopes = Some(InputSlopes::plan(c));
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error> {
        let slopes = self
            .slopes
            .as_mut()
            .ok_or_else(|| Error::system("jacobi-extrapolating: step before setup"))?;
        slopes.begin(c, h)?;
        for i in 0..c.len() {
            if c.starts(i, n) {
                slopes.write_inputs(c, i, h, false)?;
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
        c.pass_feedthrough(n, t + h)
    }
}
