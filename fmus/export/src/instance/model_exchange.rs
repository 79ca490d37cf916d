//! The functions only model exchange has (FMI 2.0, section 3.2), and the
//! bookkeeping of an instance a host's solver integrates.
//!
//! The host owns time and the continuous states: it sets them, reads the
//! derivatives and event indicators, and stops where an indicator changes
//! sign or a time event is due. In event mode
//! [`Instance::new_discrete_states`] compares the indicators with the
//! ones the last event iteration left ([`MeRun::pre_indicators`]): each
//! that changed sign (see [`crossed`]) is a state event, handled by the model's own [`crate::ode::OdeModel::on_event`]
//! exactly as the co-simulation integrator handles it.

use fmi2::c_api::fmi2Status;
use serde::{Deserialize, Serialize};

use super::Instance;
use crate::me_state_machine as allowed_me;
use crate::model::{Model, StepContext};
use crate::model_exchange::ModelExchange;
use crate::ode::{EventAction, OdeModel};
use crate::state_machine::State;
use crate::variables::VariableSpec;

/// Which interface an instance was created for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Interface {
    #[default]
    CoSimulation,
    ModelExchange,
}

/// The model-exchange part of an instance's run, in every FMU-state
/// snapshot with the rest of it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct MeRun {
    pub interface: Interface,
    /// The event indicators as initialization or the last event iteration
    /// left them: a state event is a sign change against these.
    pub pre_indicators: Vec<f64>,
}

/// What `fmi2NewDiscreteStates` reports (`fmi2EventInfo`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time: Option<f64>,
}

/// A variable the export layer adds for model exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MeVariable {
    /// The `i`-th continuous state (when the model does not declare it).
    State(usize),
    /// The derivative of the `i`-th continuous state.
    Derivative(usize),
}

/// A state event: an indicator that was not zero and is now zero or of
/// the other sign; the rule of the co-simulation integrator
/// ([`crate::ode::rosenbrock`]), so that both interfaces see the same
/// events. An indicator that starts at zero (a mode entered on its own
/// boundary, as a spool that starts moving at zero velocity) and leaves
/// it is no event: that is the mode beginning, not ending.
pub(crate) fn crossed(before: f64, now: f64) -> bool {
    before != 0.0 && (now == 0.0 || now.signum() != before.signum())
}

/// Room for the states on the stack, so that the host's inner loop
/// (`fmi2SetContinuousStates`, `fmi2GetDerivatives`) allocates nothing.
const STACK_STATES: usize = 32;

impl<M: Model> Instance<M> {
    /// Whether `M` offers model exchange.
    pub fn offers_model_exchange() -> bool {
        M::start().model_exchange().is_some()
    }

    /// The number of event indicators model exchange declares.
    pub fn number_of_event_indicators() -> usize {
        M::start()
            .model_exchange()
            .map_or(0, |m| m.continuous().n_events())
    }

    /// A new instance for model exchange (`fmi2Instantiate` with
    /// `fmi2ModelExchange`); the caller has checked
    /// [`Self::offers_model_exchange`].
    pub fn new_model_exchange(
        guid: &'static str,
        logger: crate::Logger,
        resource_location: Option<String>,
    ) -> Self {
        let mut inst = Self::new(guid, logger, resource_location);
        inst.run.me.interface = Interface::ModelExchange;
        inst
    }

    pub fn interface(&self) -> Interface {
        self.run.me.interface
    }

    pub(crate) fn is_model_exchange(&self) -> bool {
        self.run.me.interface == Interface::ModelExchange
    }

    /// The variable of an added value reference (a state the model does
    /// not declare, or a derivative).
    pub(crate) fn me_variable(vr: u32) -> Option<(&'static VariableSpec, MeVariable)> {
        M::CONTINUOUS_STATES.iter().enumerate().find_map(|(i, s)| {
            if s.derivative.value_reference == vr {
                Some((&s.derivative, MeVariable::Derivative(i)))
            } else {
                s.added
                    .as_ref()
                    .filter(|a| a.value_reference == vr)
                    .map(|a| (a, MeVariable::State(i)))
            }
        })
    }

    pub(super) fn me(&mut self) -> &mut dyn ModelExchange {
        self.model
            .model_exchange()
            .expect("only a model offering model exchange has added variables or ME instances")
    }

    /// The continuous part, with the inputs as last set.
    pub(super) fn ode(&mut self) -> &mut dyn OdeModel {
        self.me().continuous()
    }

    /// The value of an added variable, at the present time and states.
    pub(crate) fn me_real(&mut self, var: MeVariable) -> f64 {
        let t = self.run.time;
        let me = self.ode();
        let n = me.n_states();
        let mut buf = [0.0; STACK_STATES];
        let mut heap = Vec::new();
        let x = scratch(&mut buf, &mut heap, n);
        me.states(x);
        match var {
            MeVariable::State(i) => x[i],
            MeVariable::Derivative(i) => {
                let mut dbuf = [0.0; STACK_STATES];
                let mut dheap = Vec::new();
                let dx = scratch(&mut dbuf, &mut dheap, n);
                me.derivatives(t, x, dx);
                dx[i]
            }
        }
    }

    /// After initialization: model exchange starts in event mode, with
    /// the indicators of the initial values as the ones before.
    pub(crate) fn start_event_mode(&mut self) {
        self.run.state = State::EventMode;
        self.record_indicators();
    }

    fn record_indicators(&mut self) {
        let t = self.run.time;
        let me = self.ode();
        let mut x = vec![0.0; me.n_states()];
        let mut g = vec![0.0; me.n_events()];
        me.states(&mut x);
        me.event_indicators(t, &x, &mut g);
        self.run.me.pre_indicators = g;
    }

    /// The state check of the functions only model exchange has: a
    /// co-simulation instance is refused whatever its state.
    fn check_me(&self, func: &str, mask: crate::state_machine::Mask) -> Result<(), fmi2Status> {
        if !self.is_model_exchange() {
            return Err(self.fail(
                func,
                "illegal call sequence: a model-exchange function called on a co-simulation instance",
            ));
        }
        self.check(func, mask)
    }

    /// The array-length check of the functions that take `nx` or `ni`.
    fn expect_len(&self, func: &str, what: &str, given: usize, n: usize) -> Result<(), fmi2Status> {
        if given == n {
            Ok(())
        } else {
            Err(self.fail(
                func,
                format!("{what} = {given}, but {} has {n}", M::MODEL_IDENTIFIER),
            ))
        }
    }

    /// Before reading: state check, and initial values up to date.
    fn prepare_continuous(&mut self, func: &str) -> Result<(), fmi2Status> {
        self.check_me(func, allowed_me::GET_CONTINUOUS)?;
        if self.run.state == State::InitializationMode {
            self.refresh_initial_values(func)?;
        }
        Ok(())
    }

    pub fn set_time(&mut self, t: f64) -> fmi2Status {
        const F: &str = "fmi2SetTime";
        if let Err(s) = self.check_me(F, allowed_me::SET_TIME) {
            return s;
        }
        if !t.is_finite() {
            return self.fail(F, format!("time = {t} is not finite"));
        }
        self.run.time = t;
        self.run.outputs_dirty = true;
        fmi2Status::OK
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> fmi2Status {
        const F: &str = "fmi2SetContinuousStates";
        if let Err(s) = self.check_me(F, allowed_me::SET_CONTINUOUS_STATES) {
            return s;
        }
        let n = self.ode().n_states();
        if let Err(s) = self.expect_len(F, "nx", x.len(), n) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return self.fail(
                F,
                format!(
                    "state {i} ({}) = {}: states must be finite",
                    state_name::<M>(i),
                    x[i]
                ),
            );
        }
        self.ode().set_states(x);
        self.run.outputs_dirty = true;
        fmi2Status::OK
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> fmi2Status {
        const F: &str = "fmi2GetDerivatives";
        if let Err(s) = self.prepare_continuous(F) {
            return s;
        }
        let t = self.run.time;
        let me = self.ode();
        let n = me.n_states();
        if let Err(s) = self.expect_len(F, "nx", dx.len(), n) {
            return s;
        }
        let me = self.ode();
        let mut buf = [0.0; STACK_STATES];
        let mut heap = Vec::new();
        let x = scratch(&mut buf, &mut heap, n);
        me.states(x);
        me.derivatives(t, x, dx);
        match dx.iter().position(|v| !v.is_finite()) {
            None => fmi2Status::OK,
            Some(i) => self.fail(
                F,
                format!(
                    "the derivative of state {i} ({}) is {} at t = {t}",
                    state_name::<M>(i),
                    dx[i]
                ),
            ),
        }
    }

    pub fn get_event_indicators(&mut self, g: &mut [f64]) -> fmi2Status {
        const F: &str = "fmi2GetEventIndicators";
        if let Err(s) = self.prepare_continuous(F) {
            return s;
        }
        let t = self.run.time;
        let me = self.ode();
        let (n, ne) = (me.n_states(), me.n_events());
        if let Err(s) = self.expect_len(F, "ni", g.len(), ne) {
            return s;
        }
        let me = self.ode();
        let mut buf = [0.0; STACK_STATES];
        let mut heap = Vec::new();
        let x = scratch(&mut buf, &mut heap, n);
        me.states(x);
        me.event_indicators(t, x, g);
        match g.iter().position(|v| !v.is_finite()) {
            None => fmi2Status::OK,
            Some(i) => self.fail(F, format!("event indicator {i} is {} at t = {t}", g[i])),
        }
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> fmi2Status {
        const F: &str = "fmi2GetContinuousStates";
        if let Err(s) = self.prepare_continuous(F) {
            return s;
        }
        let n = self.ode().n_states();
        if let Err(s) = self.expect_len(F, "nx", x.len(), n) {
            return s;
        }
        self.ode().states(x);
        fmi2Status::OK
    }

    pub fn get_nominals_of_continuous_states(&mut self, nominal: &mut [f64]) -> fmi2Status {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        if let Err(s) = self.check_me(F, allowed_me::GET_NOMINALS) {
            return s;
        }
        let n = self.ode().n_states();
        if let Err(s) = self.expect_len(F, "nx", nominal.len(), n) {
            return s;
        }
        self.ode().nominals(nominal);
        fmi2Status::OK
    }

    pub fn enter_event_mode(&mut self) -> fmi2Status {
        if let Err(s) = self.check_me("fmi2EnterEventMode", allowed_me::ENTER_EVENT_MODE) {
            return s;
        }
        self.run.state = State::EventMode;
        fmi2Status::OK
    }

    /// One pass of the event iteration at the present time: the state
    /// events (indicators that changed sign since the last iteration),
    /// then the model's other discrete updates, then the outputs.
    pub fn new_discrete_states(&mut self) -> Result<EventInfo, fmi2Status> {
        const F: &str = "fmi2NewDiscreteStates";
        self.check_me(F, allowed_me::NEW_DISCRETE_STATES)?;
        let t = self.run.time;
        let cx = StepContext::new(self.tolerance(), &self.logger);
        let me = self
            .model
            .model_exchange()
            .expect("an ME instance's model offers model exchange");
        let ode = me.continuous();
        let (n, ne) = (ode.n_states(), ode.n_events());
        let mut x = vec![0.0; n];
        ode.states(&mut x);
        let before = x.clone();
        let mut nominal_before = vec![1.0; n];
        ode.nominals(&mut nominal_before);
        let mut g = vec![0.0; ne];
        ode.event_indicators(t, &x, &mut g);
        let pre = &self.run.me.pre_indicators;
        let mut stop = None;
        for i in (0..ne).filter(|&i| pre.get(i).is_some_and(|p| crossed(*p, g[i]))) {
            cx.log_event(|| format!("state event: indicator {i} crossed zero at t = {t}"));
            if let EventAction::Terminate(reason) = ode.on_event(&cx, t, &mut x, i) {
                stop = Some(reason);
            }
            ode.set_states(&x);
            ode.integrator().events += 1;
        }
        let update = me.event_update(&cx, t);
        let next = me.next_time_event(t);
        me.update_outputs(t);
        let ode = me.continuous();
        let mut nominal = vec![1.0; n];
        ode.nominals(&mut nominal);
        ode.states(&mut x);
        match update {
            Ok(EventAction::Continue) => {}
            Ok(EventAction::Terminate(reason)) => stop = Some(reason),
            Err(e) => {
                self.run.state = State::Error;
                return Err(self.fail(F, format!("event at t = {t} failed: {e}")));
            }
        }
        self.run.outputs_dirty = false;
        self.record_indicators();
        if let Some(reason) = &stop {
            self.logger.discard(&format!(
                "{F}: the model cannot go on past t = {t}: {reason}"
            ));
            self.run.terminated = true;
        }
        let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
        Ok(EventInfo {
            new_discrete_states_needed: false,
            terminate_simulation: stop.is_some(),
            nominals_of_continuous_states_changed: bits(&nominal) != bits(&nominal_before),
            values_of_continuous_states_changed: bits(&x) != bits(&before),
            next_event_time: next,
        })
    }

    pub fn enter_continuous_time_mode(&mut self) -> fmi2Status {
        if let Err(s) = self.check_me(
            "fmi2EnterContinuousTimeMode",
            allowed_me::ENTER_CONTINUOUS_TIME_MODE,
        ) {
            return s;
        }
        self.run.state = State::ContinuousTimeMode;
        fmi2Status::OK
    }

    /// `(enterEventMode, terminateSimulation)`: this layer's models have
    /// no step events, so both are false.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), fmi2Status> {
        self.check_me(
            "fmi2CompletedIntegratorStep",
            allowed_me::COMPLETED_INTEGRATOR_STEP,
        )?;
        Ok((false, false))
    }
}

/// A buffer of `n` values: on the stack when it fits.
fn scratch<'a>(
    buf: &'a mut [f64; STACK_STATES],
    heap: &'a mut Vec<f64>,
    n: usize,
) -> &'a mut [f64] {
    if n <= STACK_STATES {
        &mut buf[..n]
    } else {
        heap.resize(n, 0.0);
        heap
    }
}

/// The name of the variable of state `i`, for messages.
fn state_name<M: Model>(i: usize) -> &'static str {
    M::CONTINUOUS_STATES
        .get(i)
        .and_then(|s| {
            s.added
                .as_ref()
                .map(|a| a.name)
                .or_else(|| M::spec(s.state).map(|v| v.name))
        })
        .unwrap_or("?")
}

impl<M: Model> Instance<M> {
    /// The outputs at time `t` after the host moved time, states or
    /// inputs (model exchange).
    pub(crate) fn me_update_outputs(&mut self, t: f64) {
        self.me().update_outputs(t);
    }
}

impl<M: Model> Instance<M> {
    /// The number of continuous states model exchange declares.
    pub fn number_of_states() -> usize {
        M::start()
            .model_exchange()
            .map_or(0, |m| m.continuous().n_states())
    }
}
