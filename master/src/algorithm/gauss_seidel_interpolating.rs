//! Gauss-Seidel with input interpolation: as [`super::GaussSeidel`], but a
//! continuous input into a simulator that can interpolate follows a line
//! over the step instead of being held. From a source earlier in the
//! order (already at `t + h`) the line joins `u(t)` and `u(t + h)`; from a
//! later one it is extrapolated (see [`super::interpolation`]).
//!
//! From a source that gives output derivatives the input follows the
//! quadratic through its two values whose slope goes from the source's
//! derivative at `t` to the one at `t + h`; where the source bends inside
//! the step (a valve's section opening from zero), the receiver follows
//! the Taylor polynomial of each end instead (second order where the
//! source gives its second derivatives, else the tangents), its step taken
//! in pieces where they meet (see [`InputSlopes::step_gauss_seidel`]).
//!
//! The first instance of the order may end its step early at an event
//! (see [`super::early_end`]): the others then step to the event, and the
//! rest of the communication step is a second sweep from there, so the
//! event is not moved to a communication point.

use super::early_end::EarlyEnd;
use super::interpolation::InputSlopes;
use super::{Algorithm, Coupling};
use crate::simulator::Simulator;
use crate::Error;

#[derive(Debug, Clone, Default)]
pub struct GaussSeidelInterpolating {
    slopes: Option<InputSlopes>,
    early_end: EarlyEnd,
}

impl<S: Simulator> Algorithm<S> for GaussSeidelInterpolating {
    fn name(&self) -> &str {
        "gauss-seidel-interpolating"
    }

    fn setup(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        self.slopes = Some(InputSlopes::plan(c).with_curvatures(c));
        self.early_end = EarlyEnd::plan(c, c.order().first().copied());
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error> {
        let slopes = self
            .slopes
            .as_mut()
            .ok_or_else(|| Error::system("gauss-seidel-interpolating: step before setup"))?;
        let Some(leader) = self.early_end.leader() else {
            slopes.begin(c, h)?;
            for &i in c.order() {
                if c.starts(i, n) {
                    slopes.step_gauss_seidel(c, i, t, c.multiple(i) as f64 * h)?;
                }
                if c.ends(i, n) {
                    c.read_outputs(i)?;
                    slopes.read_source_end(c, i)?;
                }
            }
            return c.solve_loop(n, t + h);
        };
        // Every instance at multiple 1: sweeps from `s` until the leader
        // steps to `end` without an event.
        let end = t + h;
        let mut s = t;
        loop {
            slopes.begin(c, end - s)?;
            let mut reached = end;
            for &i in c.order() {
                if i == leader {
                    reached = self.early_end.step_leader(c, i, s, end, |c, hs| {
                        slopes.shorten(hs);
                        slopes.write_inputs(c, i, hs, true)
                    })?;
                } else {
                    slopes.step_gauss_seidel(c, i, s, reached - s)?;
                }
                c.read_outputs(i)?;
                slopes.read_source_end(c, i)?;
            }
            c.solve_loop(n, reached)?;
            if reached >= end {
                return Ok(());
            }
            s = reached;
        }
    }
}
