//! Jacobi with interpolated inputs, by a predictor pass: the values at a
//! communication step's end exist in a Jacobi scheme only once every
//! instance has stepped, so each step is taken twice.
//!
//! 1. Predictor: the state of every instance that gets an interpolated
//!    input is taken, then the step of [`super::JacobiExtrapolating`]
//!    (inputs along the extrapolated lines, feedthrough passed at
//!    `t + h`); the connected Reals and the sources' output derivatives at
//!    `t + h` are kept.
//! 2. Corrector: those instances are set back to `t` and step again, each
//!    continuous input following the chord between its values at `t` and
//!    the predictor's at `t + h`, or the two end tangents where the
//!    source's derivatives show a bend inside the step (a valve's section
//!    opening from zero; see [`InputSlopes::step_corrector`]). No instance
//!    waits for another within the pass. Then feedthrough is passed at
//!    `t + h` as [`super::JacobiFeedthrough`] does. With `correctors > 1`
//!    the corrector is repeated from its own end values (waveform
//!    relaxation).
//!
//! An instance that gets no interpolated input (a sampled controller, a
//! valve that holds its commands) would step again from the same state
//! with the same inputs, the values at `t` (discrete inputs as
//! jacobi-feedthrough gives them): its predictor step is its corrector
//! step, so it is stepped once and its state is never taken. Only the
//! instances stepped again need `canGetAndSetFMUstate`.
//!
//! That also settles the controller's braking timer: its state is not
//! held, so it is never offered a rollback and never ends a step early; it
//! fires the timer at the communication point nearest the instant, as
//! under any Jacobi host (see [`super::early_end`] for why splitting a
//! Jacobi step there would change nothing the others see).

use super::interpolation::InputSlopes;
use super::{Algorithm, Coupling};
use crate::exchange::Pools;
use crate::simulator::{SavedState, Simulator};
use crate::Error;

#[derive(Debug, Clone)]
pub struct JacobiInterpolating {
    /// Corrector passes per communication step (at least 1).
    pub correctors: usize,
    slopes: Option<InputSlopes>,
    /// The instances the corrector steps again: those that get a slope.
    restepped: Vec<usize>,
    /// The connected values at the step's start.
    at_start: Pools,
}

impl Default for JacobiInterpolating {
    fn default() -> Self {
        Self::new(1)
    }
}

impl JacobiInterpolating {
    /// With `correctors` corrector passes per step (0 counts as 1).
    pub fn new(correctors: usize) -> Self {
        Self {
            correctors: correctors.max(1),
            slopes: None,
            restepped: Vec::new(),
            at_start: Pools::default(),
        }
    }
}

impl<S: Simulator> Algorithm<S> for JacobiInterpolating {
    fn name(&self) -> &str {
        "jacobi-interpolating"
    }

    fn setup(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        let slopes = InputSlopes::plan(c);
        self.restepped = (0..c.len()).filter(|&i| slopes.receives(i)).collect();
        for &i in &self.restepped {
            if !c.simulator(i).capabilities().can_get_and_set_state {
                let name = c.simulator(i).name().to_string();
                return Err(Error::system(format!(
                    "algorithm jacobi-interpolating: instance {name} cannot get and set its state \
                     (canGetAndSetFMUstate=false), which stepping it again from the step's start \
                     with interpolated inputs needs; use jacobi-extrapolating"
                )));
            }
        }
        self.slopes = Some(slopes);
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error> {
        let Self {
            correctors,
            slopes,
            restepped,
            at_start,
        } = self;
        let slopes = slopes
            .as_mut()
            .ok_or_else(|| Error::system("jacobi-interpolating: step before setup"))?;
        slopes.begin(c, h)?;
        at_start.clone_from(c.pools());
        let mut states = Vec::with_capacity(restepped.len());
        for &i in restepped.iter() {
            states.push(c.simulator(i).get_state()?);
        }
        let pass = Passes {
            restepped,
            states: &states,
            at_start,
            correctors: *correctors,
        };
        let stepped = pass.run(c, slopes, n, t, h);
        let mut freed = Ok(());
        for (&i, state) in restepped.iter().zip(states) {
            freed = freed.and(c.simulator(i).free_state(state));
        }
        stepped.and(freed)
    }
}

/// What the passes of one step share.
struct Passes<'a> {
    restepped: &'a [usize],
    /// Their states at the step's start.
    states: &'a [SavedState],
    at_start: &'a Pools,
    correctors: usize,
}

impl Passes<'_> {
    /// The step from `t` by `h`: the predictor pass, then the corrector
    /// passes of the instances stepped again, set back to `t` before each.
    fn run<S: Simulator>(
        &self,
        c: &mut Coupling<'_, S>,
        slopes: &mut InputSlopes,
        n: u64,
        t: f64,
        h: f64,
    ) -> Result<(), Error> {
        let Passes {
            restepped,
            states,
            at_start,
            correctors,
        } = *self;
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
        read_ends(c, n)?;
        c.pass_feedthrough(n, t + h)?;
        if restepped.is_empty() {
            return Ok(());
        }
        for _ in 0..correctors {
            slopes.read_predicted(c)?;
            for (&i, state) in restepped.iter().zip(states) {
                c.simulator(i).set_state(state)?;
            }
            // The inputs that are not interpolated take their values at `t`.
            c.pools_mut().clone_from(at_start);
            for &i in restepped {
                slopes.step_corrector(c, i, t, h)?;
            }
            read_ends(c, n)?;
            c.pass_feedthrough(n, t + h)?;
        }
        Ok(())
    }
}

/// Read the outputs of every instance whose step ends after step `n`.
fn read_ends<S: Simulator>(c: &mut Coupling<'_, S>, n: u64) -> Result<(), Error> {
    for i in 0..c.len() {
        if c.ends(i, n) {
            c.read_outputs(i)?;
        }
    }
    Ok(())
}
