//! Continuous models: integrate across a communication step with a stiff,
//! error-controlled solver (diffsol's BDF), locating state events.
//!
//! A model gives its states, derivatives and event indicators
//! ([`OdeModel`]); [`integrate`] runs diffsol from `t` to `t + h` with the
//! inputs held. When an indicator changes sign the solver stops at the
//! root (diffsol's root finder, the method of SUNDIALS), the model handles
//! the event (switches a mode, resets a state) and integration restarts
//! from there, so no discontinuity is stepped over.
//!
//! Why a fresh solver per segment: the inputs jump at every communication
//! point and the dynamics jump at every event, so multistep history from
//! before the jump is worthless anyway. Restarting also keeps the whole
//! integrator state in the model value (the last step size, see
//! [`Integrator`]), which makes FMU-state snapshots exact.
//!
//! That is [`Method::DiffsolBdfRestart`], still the enum's default so that
//! a model written before the Rosenbrock methods keeps its results. It
//! pays a solver set-up, a Jacobian and an LU at every communication step,
//! so the shipped models select [`Method::Rosenbrock34`] ([`rosenbrock`]):
//! a one-step stiff method whose step size and Jacobian persist across
//! communication steps, restarted only where the dynamics jump (an event,
//! or [`Integrator::reset`] / [`Integrator::reset_on_jump`] from the model
//! when an input stepped), and which skips a step whose states are at
//! rest. [`Method::Rosenbrock23`] is cheaper per step but its larger error
//! moved a discrete outcome of the paper run (the time a positioning
//! finished), so no shipped model uses it.

use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU8, Ordering};

use crate::model::{ModelError, StepContext, StepOutcome};

mod dense;
pub mod rosenbrock;

pub use dense::MAX_N;

/// What a model does after an event.
#[derive(Debug, Clone, PartialEq)]
pub enum EventAction {
    /// Go on integrating (modes and states as the handler left them).
    Continue,
    /// The model cannot go on: the step ends here with `fmi2Discard`.
    Terminate(String),
}

/// A system of ODEs `dx/dt = f(t, x)` whose right-hand side may also use
/// the inputs, parameters and discrete modes held in `self`.
pub trait OdeModel {
    /// Number of continuous states.
    fn n_states(&self) -> usize;

    /// Number of event indicators.
    fn n_events(&self) -> usize {
        0
    }

    /// Copy the states out of the model.
    fn states(&self, x: &mut [f64]);

    /// Store states into the model (and update what follows from them).
    fn set_states(&mut self, x: &[f64]);

    /// The derivatives at `(t, x)`.
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]);

    /// Event indicators at `(t, x)`: an event happens where one changes
    /// sign. Design them never to stay exactly at zero (e.g. switch the
    /// indicator with the mode), or every step would be an event.
    fn event_indicators(&self, _t: f64, _x: &[f64], _g: &mut [f64]) {}

    /// Handle the event of indicator `index` at time `t`; `x` may be reset.
    fn on_event(
        &mut self,
        _cx: &StepContext,
        _t: f64,
        _x: &mut [f64],
        _index: usize,
    ) -> EventAction {
        EventAction::Continue
    }

    /// Typical magnitude of each state: absolute tolerance = rtol * nominal.
    fn nominals(&self, nominal: &mut [f64]) {
        nominal.fill(1.0);
    }

    /// The Jacobian `∂f/∂x` at `(t, x)`, row-major (`jac[i * n + j] =
    /// ∂f_i/∂x_j`). Return false (the default) to have it estimated by
    /// difference quotients. Used by the Rosenbrock methods, evaluated
    /// when they start, after an event and when a step fails.
    fn jacobian(&self, _t: f64, _x: &[f64], _jac: &mut [f64]) -> bool {
        false
    }

    /// Whether, with the inputs held over a step, neither the derivatives
    /// nor the event indicators depend on `t` itself (true of a model whose
    /// time enters only through its inputs). Only then can one evaluation
    /// prove a state at rest, and the time derivative be left out of a
    /// Rosenbrock step. The safe default is false.
    fn autonomous(&self) -> bool {
        false
    }

    /// The integrator's memory between steps, kept in the model value.
    fn integrator(&mut self) -> &mut Integrator;
}

/// Which integrator advances the model.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// diffsol's BDF, built afresh for every communication step and after
    /// every event, started from the last step size.
    #[default]
    DiffsolBdfRestart,
    /// The L-stable Rosenbrock-W 2(3) method of [`rosenbrock`] (ode23s),
    /// for at most [`MAX_N`] states: step size and Jacobian persist across
    /// steps.
    Rosenbrock23,
    /// The same with the L-stable Rosenbrock-W method ROS34PW2 of order 3:
    /// twice the derivatives per step, fewer steps at tight tolerances.
    Rosenbrock34,
}

/// What the integrator remembers between communication steps. Part of the
/// model value, so it is in every FMU-state snapshot.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Integrator {
    /// Last internal step size, to start the next segment with.
    pub last_step: Option<f64>,
    /// Statistics, for logs and benchmarks: accepted steps, events.
    pub steps: u64,
    pub events: u64,
    /// The method; see [`Method`].
    pub method: Method,
    /// Statistics of the Rosenbrock methods: rejected steps, Jacobians
    /// evaluated, communication steps skipped at rest.
    pub rejected: u64,
    pub jacobians: u64,
    pub quiet_steps: u64,
    /// The persistent state of the Rosenbrock methods.
    pub(crate) rosenbrock: rosenbrock::RosenbrockMemory,
    /// The discontinuous inputs as the last step saw them, see
    /// [`Integrator::reset_on_jump`].
    watched: [f64; MAX_WATCHED],
    /// Whether the inputs change inside the current step (interpolated
    /// from input derivatives), see [`Integrator::set_inputs_vary`].
    inputs_vary: bool,
    /// The model's own tolerance as a fraction of the host's, see
    /// [`Integrator::with_tolerance_factor`]; `None`: the host's.
    tolerance_factor: Option<f64>,
}

/// Most discontinuous inputs [`Integrator::reset_on_jump`] watches.
pub const MAX_WATCHED: usize = 4;

impl Integrator {
    /// A fresh integrator using `method`.
    pub fn with_method(method: Method) -> Self {
        Self {
            method,
            ..Self::default()
        }
    }

    /// Integrate at `factor` times the relative tolerance the host gives
    /// (`0 < factor <= 1`). For a model whose outputs feed a system that
    /// is judged below the host's tolerance: its own solver error then
    /// stays well under the coupling error.
    pub fn with_tolerance_factor(mut self, factor: f64) -> Self {
        assert!(
            factor > 0.0 && factor <= 1.0,
            "a tolerance factor is in (0, 1], got {factor}"
        );
        self.tolerance_factor = Some(factor);
        self
    }

    /// The relative tolerance to integrate at, from the host's.
    pub fn tolerance(&self, host: f64) -> f64 {
        host * self.tolerance_factor.unwrap_or(1.0)
    }

    /// Tell the integrator that the dynamics jumped between steps (an
    /// input stepped, a parameter or a mode changed, a state was set from
    /// outside): the next step starts afresh, with a new Jacobian and a
    /// small first step. Smoothly changing inputs need no call. With
    /// [`Method::DiffsolBdfRestart`], which starts afresh at every step
    /// anyway, this changes nothing (its results stay as they were).
    pub fn reset(&mut self) {
        self.rosenbrock.reset();
    }

    /// Give the inputs that change only in jumps (a coil voltage switched
    /// by a controller, an amplifier command held between its samples) at
    /// the start of a step: when one differs from what the last step saw,
    /// the step starts afresh ([`Integrator::reset`]), as it must after a
    /// jump; otherwise the step size and Jacobian carry over. Returns
    /// whether it reset. Inputs that move continuously need no watching:
    /// the W-methods' error control absorbs their small changes. At most
    /// [`MAX_WATCHED`] inputs, checked when the model is compiled.
    pub fn reset_on_jump<const K: usize>(&mut self, inputs: [f64; K]) -> bool {
        const {
            assert!(
                K <= MAX_WATCHED,
                "reset_on_jump watches at most MAX_WATCHED inputs"
            )
        };
        let seen = &mut self.watched[..K];
        // Bit for bit, so that a held NaN (refused elsewhere) does not
        // restart every step.
        let jumped = seen
            .iter()
            .zip(&inputs)
            .any(|(a, b)| a.to_bits() != b.to_bits());
        seen.copy_from_slice(&inputs);
        if jumped {
            self.reset();
        }
        jumped
    }

    /// Say whether the inputs the derivatives read change inside the next
    /// step (a host gave input derivatives, so they are polynomials in
    /// time) or are held (the default). A model whose time enters only
    /// through its inputs answers [`OdeModel::autonomous`] with
    /// `!inputs_vary()`: with held inputs one evaluation can prove a rest
    /// state and the Rosenbrock step needs no time derivative; with ramping
    /// inputs neither holds.
    pub fn set_inputs_vary(&mut self, vary: bool) {
        self.inputs_vary = vary;
    }

    /// See [`Integrator::set_inputs_vary`].
    pub fn inputs_vary(&self) -> bool {
        self.inputs_vary
    }
}

/// A method forced on every model of this process, for benchmarks that
/// compare the integrators on the same FMU code; 0: none.
static OVERRIDE: AtomicU8 = AtomicU8::new(0);

/// Make [`integrate`] use `method` for every model in this process
/// (`None`: each model's own). For benchmarks and comparisons only: an
/// exported FMU never calls it, so a host cannot change how it integrates.
/// Switch between runs, not while a model is mid-run (a Rosenbrock run
/// resumed after a diffsol stretch starts from a stale memory).
pub fn override_method(method: Option<Method>) {
    let code = match method {
        None => 0,
        Some(Method::DiffsolBdfRestart) => 1,
        Some(Method::Rosenbrock23) => 2,
        Some(Method::Rosenbrock34) => 3,
    };
    OVERRIDE.store(code, Ordering::Relaxed);
}

#[inline]
fn method_override() -> Option<Method> {
    match OVERRIDE.load(Ordering::Relaxed) {
        1 => Some(Method::DiffsolBdfRestart),
        2 => Some(Method::Rosenbrock23),
        3 => Some(Method::Rosenbrock34),
        _ => None,
    }
}

/// Events in one communication step beyond which the model is considered
/// to chatter (Zeno behaviour) and the step fails.
pub const MAX_EVENTS_PER_STEP: usize = 10_000;

type M = NalgebraMat<f64>;
type LS = NalgebraLU<f64>;

/// How a segment of integration ended.
enum Segment {
    Reached {
        x: Vec<f64>,
        h_last: f64,
        steps: u64,
    },
    Event {
        t: f64,
        x: Vec<f64>,
        index: usize,
        /// The indicators at the last accepted step before `t`.
        before: Vec<f64>,
        h_last: f64,
        steps: u64,
    },
}

/// Jacobian-vector product by a forward difference, `J v ≈ (f(x + σv) -
/// f(x)) / σ`. σ is chosen per component scale `s_i = max(|x_i|,
/// nominal_i)`: the perturbation of no component exceeds √ε·s_i, so a
/// pressure of 7e5 Pa next to a position of 0.2 m does not push the
/// position by centimetres. For the unit vectors diffsol uses to build a
/// dense Jacobian this is the classic column-wise difference quotient.
fn jacobian_times<T: OdeModel + ?Sized>(
    m: &T,
    t: f64,
    x: &[f64],
    v: &[f64],
    nominal: &[f64],
    jv: &mut [f64],
) {
    let reach = x
        .iter()
        .zip(v)
        .zip(nominal)
        .map(|((xi, vi), ni)| vi.abs() / xi.abs().max(ni.abs()).max(f64::MIN_POSITIVE))
        .fold(0.0f64, f64::max);
    if reach == 0.0 {
        jv.fill(0.0);
        return;
    }
    let sigma = f64::EPSILON.sqrt() / reach;
    let xp: Vec<f64> = x.iter().zip(v).map(|(a, b)| a + sigma * b).collect();
    let mut f0 = vec![0.0; x.len()];
    m.derivatives(t, x, &mut f0);
    m.derivatives(t, &xp, jv);
    for (j, f) in jv.iter_mut().zip(&f0) {
        *j = (*j - f) / sigma;
    }
}

fn solver_error(t: f64, e: impl std::fmt::Display) -> ModelError {
    ModelError::new(format!("ODE solver failed near t = {t}: {e}"))
}

/// Integrate from `t0`, state `x0`, until `t_end` or the first event.
fn segment<T: OdeModel + ?Sized>(
    m: &T,
    rtol: f64,
    t0: f64,
    t_end: f64,
    x0: &[f64],
    h0: f64,
) -> Result<Segment, ModelError> {
    let n = x0.len();
    let n_roots = m.n_events();
    let mut nominal = vec![1.0; n];
    m.nominals(&mut nominal);
    let atol: Vec<f64> = nominal
        .iter()
        .map(|s| rtol * s.abs().max(f64::MIN_POSITIVE))
        .collect();
    let nominal = &nominal;
    let x_init = x0.to_vec();
    let problem = OdeBuilder::<M>::new()
        .t0(t0)
        .h0(h0)
        .rtol(rtol)
        .atol(atol)
        .rhs_implicit(
            |x: &[f64], _p: &[f64], t: f64, dx: &mut [f64]| m.derivatives(t, x, dx),
            |x: &[f64], _p: &[f64], t: f64, v: &[f64], jv: &mut [f64]| {
                jacobian_times(m, t, x, v, nominal, jv)
            },
        )
        .init(
            move |_p: &[f64], _t: f64, x: &mut [f64]| x.copy_from_slice(&x_init),
            n,
        )
        // diffsol wants at least one root function; a constant one never fires.
        .root(
            |x: &[f64], _p: &[f64], t: f64, g: &mut [f64]| {
                if n_roots == 0 {
                    g[0] = 1.0;
                } else {
                    m.event_indicators(t, x, g);
                }
            },
            n_roots.max(1),
        )
        .build()
        .map_err(|e| solver_error(t0, e))?;
    let mut solver = problem.bdf::<LS>().map_err(|e| solver_error(t0, e))?;
    solver
        .set_stop_time(t_end)
        .map_err(|e| solver_error(t0, e))?;
    let mut steps = 0;
    // The indicators at the last accepted step: where diffsol reports one
    // root, others may have crossed in the same step (two valves driven by
    // the same command release at the same instant), see
    // [`simultaneous`].
    let mut g_last = vec![0.0; n_roots];
    m.event_indicators(t0, x0, &mut g_last);
    loop {
        let reason = solver
            .step()
            .map_err(|e| solver_error(solver.state().t, e))?;
        steps += 1;
        let h_last = solver.state().h.abs();
        if n_roots > 0 && matches!(reason, OdeSolverStopReason::InternalTimestep) {
            let state = solver.state();
            m.event_indicators(state.t, &state.y.clone_as_vec(), &mut g_last);
        }
        match reason {
            OdeSolverStopReason::InternalTimestep => {}
            OdeSolverStopReason::TstopReached => {
                return Ok(Segment::Reached {
                    x: solver.state().y.clone_as_vec(),
                    h_last,
                    steps,
                });
            }
            OdeSolverStopReason::RootFound(t, index) => {
                let x = solver
                    .interpolate(t)
                    .map_err(|e| solver_error(t, e))?
                    .clone_as_vec();
                return Ok(Segment::Event {
                    t,
                    x,
                    index,
                    before: g_last,
                    h_last,
                    steps,
                });
            }
        }
    }
}

/// The indicators other than `index` that crossed zero by `(t, x)` since
/// they were `before` (the last accepted step): a root diffsol did not
/// report because another one came first in the same step. Handled at the
/// same instant, in index order; otherwise the next segment would start
/// beyond their zero and never see them cross.
fn simultaneous<T: OdeModel + ?Sized>(
    m: &T,
    t: f64,
    x: &[f64],
    index: usize,
    before: &[f64],
) -> Vec<usize> {
    let mut now = vec![0.0; before.len()];
    m.event_indicators(t, x, &mut now);
    before
        .iter()
        .zip(&now)
        .enumerate()
        .filter(|&(j, (a, b))| j != index && ((*a > 0.0 && *b <= 0.0) || (*a < 0.0 && *b >= 0.0)))
        .map(|(j, _)| j)
        .collect()
}

/// Advance a continuous model from `t0` to `t0 + h`, handling events on
/// the way, with the model's [`Method`]. Leaves the final states in the
/// model.
pub fn integrate<T: OdeModel + ?Sized>(
    m: &mut T,
    cx: &StepContext,
    t0: f64,
    h: f64,
) -> Result<StepOutcome, ModelError> {
    if m.n_states() == 0 {
        return Ok(StepOutcome::Completed);
    }
    match method_override().unwrap_or(m.integrator().method) {
        Method::DiffsolBdfRestart => integrate_restarted(m, cx, t0, h),
        Method::Rosenbrock23 => rosenbrock::integrate(m, cx, t0, h, rosenbrock::Scheme::W23),
        Method::Rosenbrock34 => rosenbrock::integrate(m, cx, t0, h, rosenbrock::Scheme::W34),
    }
}

/// [`Method::DiffsolBdfRestart`]: a fresh diffsol BDF per segment.
fn integrate_restarted<T: OdeModel + ?Sized>(
    m: &mut T,
    cx: &StepContext,
    t0: f64,
    h: f64,
) -> Result<StepOutcome, ModelError> {
    let t_end = t0 + h;
    let n = m.n_states();
    let mut x = vec![0.0; n];
    m.states(&mut x);
    let mut t = t0;
    let mut events = 0;
    loop {
        let remaining = t_end - t;
        let h0 = m
            .integrator()
            .last_step
            .unwrap_or(remaining * 1e-3)
            .min(remaining)
            .max(remaining * 1e-9);
        let rtol = m.integrator().tolerance(cx.tolerance);
        match segment(m, rtol, t, t_end, &x, h0)? {
            Segment::Reached {
                x: xe,
                h_last,
                steps,
            } => {
                let ig = m.integrator();
                ig.last_step = Some(h_last);
                ig.steps += steps;
                m.set_states(&xe);
                return Ok(StepOutcome::Completed);
            }
            Segment::Event {
                t: te,
                x: xe,
                index,
                before,
                h_last,
                steps,
            } => {
                events += 1;
                {
                    let ig = m.integrator();
                    ig.last_step = Some(h_last);
                    ig.steps += steps;
                    ig.events += 1;
                }
                if events > MAX_EVENTS_PER_STEP {
                    return Err(ModelError::new(format!(
                        "more than {MAX_EVENTS_PER_STEP} events between t = {t0} and {t_end}: the model chatters (last: indicator {index} at t = {te})"
                    )));
                }
                x = xe;
                m.set_states(&x);
                let others = simultaneous(m, te, &x, index, &before);
                for i in std::iter::once(index).chain(others) {
                    cx.log_event(|| format!("state event: indicator {i} crossed zero at t = {te}"));
                    match m.on_event(cx, te, &mut x, i) {
                        EventAction::Continue => m.set_states(&x),
                        EventAction::Terminate(reason) => {
                            return Ok(StepOutcome::Terminated { at: te, reason })
                        }
                    }
                }
                t = te;
                if t_end - t <= 1e3 * f64::EPSILON * t_end.abs().max(1.0) {
                    return Ok(StepOutcome::Completed);
                }
            }
        }
    }
}

#[cfg(test)]
mod test_ball;
#[cfg(test)]
mod tests;
