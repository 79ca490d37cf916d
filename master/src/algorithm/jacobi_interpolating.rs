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
//!    continuous input following the lines of
//!    [`super::GaussSeidelInterpolating`] between its values at `t` and
//!    the predictor's at `t + h` (the chord, or the quadratic from the
//!    source's output derivatives; each end's polynomial where they show a
//!    bend inside the step, a valve's section opening from zero; see
//!    [`InputSlopes::step_corrector`]). No instance
//!    waits for another within the pass. Then feedthrough is passed at
//!    `t + h` as [`super::JacobiFeedthrough`] does. With `correctors > 1`
//!    the corrector is repeated from its own end values (waveform
//!    relaxation).
//!
//! An instance that gets no interpolated input (a sampled controller, a
//! valve that holds its commands) would step again from the same state
//! with the same inputs, the values at `t` (discrete inputs as
//! jacobi-feedthrough gives them): its predictor step is its corrector
//! step, so it is stepped once and its state is not taken for it (only
//! for an early end, below). Only the instances stepped again need
//! `canGetAndSetFMUstate`.
//!
//! An event inside a step (a sampled controller's braking timer): the
//! first instance of the order, if it is stepped once and can be set back,
//! is stepped before the others with its state held, and may end its step
//! early at t_e (see [`super::early_end`]); every other instance then
//! takes both passes to t_e, and the rest of the step is taken from there.
//! In that rest the leader steps first and its outputs are read before
//! the others step: its step began with the event, and what it gives after
//! it shows only once it has stepped (a controller's commands hold until
//! its next sample, so they are the values from t_e on). On the paper
//! system at 1 ms this turns 2 trials into the reference's 3: fired at the
//! nearest communication point instead, the AR -> AL switch of a trial
//! moves by up to h/2.

use super::early_end::EarlyEnd;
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
    /// The instance that may end a step early at an event.
    early_end: EarlyEnd,
    /// The connected values at the step's start.
    at_start: Pools,
}

impl Default for JacobiInterpolating {
    fn default() -> Self {
        Self::new(1)
    }
}

impl<S: Simulator> Algorithm<S> for JacobiInterpolating {
    fn name(&self) -> &str {
        "jacobi-interpolating"
    }

    fn setup(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        // The sources' second and third derivatives too, as in
        // gauss-seidel-interpolating: the corrector follows the same lines.
        let slopes = InputSlopes::plan(c).with_curvatures(c);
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
        // The first of the order that is stepped once: set back only to
        // end its step at an event (a sampled controller's braking timer).
        let first = c.order().first().copied();
        let first = first.filter(|&i| !slopes.receives(i));
        self.early_end = EarlyEnd::plan(c, first);
        self.slopes = Some(slopes);
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling<'_, S>, n: u64, t: f64, h: f64) -> Result<(), Error> {
        let Some(leader) = self.early_end.leader() else {
            self.slopes_mut()?.begin(c, h)?;
            return self.substep(c, n, t, h, None);
        };
        // Every instance at multiple 1: substeps from `s` until the leader
        // steps to `end` without an event.
        let end = t + h;
        let mut s = t;
        let mut after_event = false;
        loop {
            // Before the leader steps: the sources' derivatives at `s`.
            self.slopes_mut()?.begin(c, end - s)?;
            let reached = self
                .early_end
                .step_leader(c, leader, s, end, |c, _| c.write_inputs(leader))?;
            if reached < end {
                self.slopes_mut()?.shorten(reached - s);
            }
            if after_event {
                // Its step began with the event: what it gives from `s`
                // on shows only once it has stepped past it (a sampled
                // controller's commands hold until its next sample, so
                // these are the values from `s` on, not those of its end).
                c.read_outputs(leader)?;
                let slopes = self.slopes_mut()?;
                slopes.restart_source(c, leader);
            }
            let hs = if s == t && reached == end {
                h
            } else {
                reached - s
            };
            self.substep(c, n, s, hs, Some(leader))?;
            if reached >= end {
                return Ok(());
            }
            s = reached;
            after_event = true;
        }
    }
}

impl JacobiInterpolating {
    /// With `correctors` corrector passes per step (0 counts as 1).
    pub fn new(correctors: usize) -> Self {
        Self {
            correctors: correctors.max(1),
            slopes: None,
            restepped: Vec::new(),
            early_end: EarlyEnd::default(),
            at_start: Pools::default(),
        }
    }

    fn slopes_mut(&mut self) -> Result<&mut InputSlopes, Error> {
        self.slopes
            .as_mut()
            .ok_or_else(|| Error::system("jacobi-interpolating: step before setup"))
    }

    /// The predictor and corrector passes from `t` by `h` (the slopes
    /// begun at `t`), every instance stepped in them but `stepped`
    /// (already at `t + h`).
    fn substep<S: Simulator>(
        &mut self,
        c: &mut Coupling<'_, S>,
        n: u64,
        t: f64,
        h: f64,
        stepped: Option<usize>,
    ) -> Result<(), Error> {
        let Self {
            correctors,
            slopes,
            restepped,
            at_start,
            ..
        } = self;
        let slopes = slopes
            .as_mut()
            .ok_or_else(|| Error::system("jacobi-interpolating: step before setup"))?;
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
            stepped,
        };
        let outcome = pass.run(c, slopes, n, t, h);
        let mut freed = Ok(());
        for (&i, state) in restepped.iter().zip(states) {
            freed = freed.and(c.simulator(i).free_state(state));
        }
        outcome.and(freed)
    }
}

/// What the passes of one step share.
struct Passes<'a> {
    restepped: &'a [usize],
    /// Their states at the step's start.
    states: &'a [SavedState],
    at_start: &'a Pools,
    correctors: usize,
    /// An instance already stepped to the end (the early-end leader).
    stepped: Option<usize>,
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
            stepped,
        } = *self;
        let predicts = |c: &Coupling<'_, S>, i: usize| c.starts(i, n) && stepped != Some(i);
        for i in 0..c.len() {
            if predicts(c, i) {
                slopes.write_inputs(c, i, h, false)?;
            }
        }
        for i in 0..c.len() {
            if predicts(c, i) {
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
