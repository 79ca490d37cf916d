//! An event inside a fixed communication step: the instance stepped first
//! may end its step early at an instant it wants the others to step to
//! (a sampled controller's timer between two samples), and the fixed-step
//! algorithms then split the communication step there instead of moving
//! the event to a communication point, which is an error of the order of
//! the step no input interpolation can remove.
//!
//! The FMI 2.0 protocol (section 4.2.3): an FMU may end a step early only
//! when it can be set back, i.e. the host took its state at the step's
//! start and passed `noSetFMUStatePriorToCurrentPoint = fmi2False`. The
//! step then returns fmi2Discard (not terminated) with
//! `fmi2LastSuccessfulTime` at the instant, and the FMU is in stepFailed,
//! where fmi2DoStep is refused. So the state of the leading instance is
//! taken before each step; when it ends early at t_e it is set back and
//! stepped again from t to t_e (a step that ends at the instant is not
//! cut short), and every other instance steps to t_e.
//!
//! Only the instance stepped first in the step can do this: every other
//! instance is still at t when it ends early, so nothing has to be set
//! back but itself. In Gauss-Seidel that is the first of the order (in the
//! paper system the controller, which feeds every other instance). An
//! instance stepped later keeps the behaviour of any other host: it is
//! never offered a rollback, so it never ends early (the controller then
//! fires its timer at the nearest communication point). It needs every
//! instance at step multiple 1 and able to take a step of any size, and
//! the leader able to get and set its state; otherwise no state is taken
//! and nothing changes.
//!
//! Not in plain Jacobi: there the others step from the leader's outputs of
//! the step's start, and after a step that ends at the event those still
//! hold the values before it (the event takes effect at the start of the
//! leader's next step), so splitting the step would change nothing they
//! see. jacobi-interpolating splits it and, from the event on, lets the
//! leader step first (see [`super::jacobi_interpolating`]).

use super::Coupling;
use crate::simulator::Simulator;
use crate::Error;

/// Which instance may end a fixed step early, if any.
#[derive(Debug, Clone, Copy, Default)]
pub struct EarlyEnd {
    leader: Option<usize>,
}

impl EarlyEnd {
    /// The instance `first` may end its steps early in the system `c` if
    /// it can get and set its state and every instance steps every
    /// communication step and takes steps of any size.
    pub fn plan<S: Simulator>(c: &mut Coupling<'_, S>, first: Option<usize>) -> Self {
        let every_step_splits = (0..c.len())
            .all(|i| c.multiple(i) == 1 && c.simulator(i).capabilities().can_handle_variable_step);
        let leader = first
            .filter(|&i| every_step_splits && c.simulator(i).capabilities().can_get_and_set_state);
        Self { leader }
    }

    /// The instance that may end its steps early.
    pub fn leader(&self) -> Option<usize> {
        self.leader
    }

    /// Step the leader `i` from `t` to at most `end`, its inputs set by
    /// `write(c, h)` for a step of `h`: where its step ended (`end`, or
    /// the instant inside the step where it ended early, stepped to
    /// exactly). Its state is taken before the step and freed after,
    /// whatever happens.
    pub fn step_leader<S: Simulator>(
        &self,
        c: &mut Coupling<'_, S>,
        i: usize,
        t: f64,
        end: f64,
        mut write: impl FnMut(&mut Coupling<'_, S>, f64) -> Result<(), Error>,
    ) -> Result<f64, Error> {
        write(c, end - t)?;
        let state = c.simulator(i).get_state()?;
        let stepped = c.do_step(i, t, end - t);
        let reached = match stepped {
            Err(Error::EndedEarly { time, .. }) if time > t && time < end => {
                c.simulator(i).set_state(&state).map(|()| Some(time))
            }
            r => r.map(|()| None),
        };
        let freed = c.simulator(i).free_state(state);
        let Some(time) = reached? else {
            freed?;
            return Ok(end);
        };
        freed?;
        write(c, time - t)?;
        c.do_step(i, t, time - t)?;
        Ok(time)
    }
}
