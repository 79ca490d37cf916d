//! One FMU instance: the semantics of every fmi2 function, in safe Rust.
//!
//! [`crate::ffi`] only turns C arguments into slices and calls these
//! methods; everything they check is testable from Rust without a host.
//!
//! Policy for refused calls: a call in the wrong state, an unknown value
//! reference or a bad value returns `fmi2Error`, logs why, and leaves the
//! instance exactly as it was, so a host that shows the error to a user can
//! go on. A failure of the model itself (a step or initialization that
//! cannot be computed) moves the instance to the Error state, as the
//! standard says; a panic moves it to Fatal.

use fmi2::c_api::{self, fmi2Status};
use serde::{Deserialize, Serialize};

use crate::logger::Logger;
use crate::model::{Model, StepContext, StepOutcome};
use crate::state_machine::{allowed, Mask, State};
use crate::variables::{Causality, Kind, ModelVariables, Variability, VariableSpec};
use model_exchange::MeRun;
pub use model_exchange::{EventInfo, Interface};

/// Marks a live instance; checked on every call so that a freed or foreign
/// pointer is refused instead of used, as far as such a check can.
pub(crate) const INSTANCE_MAGIC: u64 = 0x504e_5554_524f_4e49; // "PNUTRONI"

/// The export layer's own, snapshot-able bookkeeping of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct RunState {
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub terminated: bool,
    pub last_successful_time: f64,
    /// Set by a value change in initialization mode: the model's
    /// initial values must be recomputed before they are read.
    pub values_dirty: bool,
    /// Set by an input change between steps: outputs with direct
    /// feedthrough must be recomputed before they are read. In model
    /// exchange also by a new time or new states.
    pub outputs_dirty: bool,
    /// The interface and what model exchange remembers.
    pub me: MeRun,
}

impl RunState {
    fn new() -> Self {
        Self {
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            terminated: false,
            last_successful_time: 0.0,
            values_dirty: true,
            outputs_dirty: false,
            me: MeRun::default(),
        }
    }
}

#[repr(C)]
pub struct Instance<M: Model> {
    pub(crate) magic: u64,
    pub(crate) guid: &'static str,
    pub(crate) logger: Logger,
    pub(crate) resource_location: Option<String>,
    pub(crate) run: RunState,
    pub(crate) model: M,
    /// The time at which the host last took an FMU state (fmi2GetFMUstate):
    /// only a host that recorded the state at a step's start can redo the
    /// step (FMI 2.0, section 4.2.3), so only then may a model end it early.
    pub(crate) state_taken_at: std::cell::Cell<Option<f64>>,
}

/// Relative slack when comparing communication points: the host computes
/// `t0 + n*h`, we remember `t + h`; the two may differ by a few ulps.
const TIME_SLACK: f64 = 1e3 * f64::EPSILON;

fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= TIME_SLACK * a.abs().max(b.abs()).max(1.0)
}

impl<M: Model> Instance<M> {
    pub fn new(guid: &'static str, logger: Logger, resource_location: Option<String>) -> Self {
        Self {
            magic: INSTANCE_MAGIC,
            guid,
            logger,
            resource_location,
            run: RunState::new(),
            model: M::start(),
            state_taken_at: std::cell::Cell::new(None),
        }
    }

    /// The model, for Rust-side tests and tools.
    pub fn model(&self) -> &M {
        &self.model
    }

    pub fn state(&self) -> State {
        self.run.state
    }

    pub fn time(&self) -> f64 {
        self.run.time
    }

    /// `file:` URI of the unzipped `resources/` folder, if the host gave one.
    pub fn resource_location(&self) -> Option<&str> {
        self.resource_location.as_deref()
    }

    /// Log an error for `func` and return `fmi2Error`. Out of line: the
    /// formatting stays off the paths of calls that succeed.
    #[cold]
    #[inline(never)]
    pub(crate) fn fail(&self, func: &str, message: impl std::fmt::Display) -> fmi2Status {
        self.logger.error(&format!("{func}: {message}"));
        fmi2Status::Error
    }

    /// The state-machine check every function starts with: inlined, a
    /// bit test and the logging flag; the trace line and the refusal are
    /// made out of line.
    #[inline]
    pub(crate) fn check(&self, func: &str, mask: Mask) -> Result<(), fmi2Status> {
        if self.logger.tracing() {
            self.trace_call(func);
        }
        if mask.contains(self.run.state) {
            Ok(())
        } else {
            Err(self.illegal_call(func, mask))
        }
    }

    #[cold]
    #[inline(never)]
    fn trace_call(&self, func: &str) {
        self.logger
            .trace(|| format!("{func} in state {:?}", self.run.state));
    }

    #[cold]
    #[inline(never)]
    fn illegal_call(&self, func: &str, mask: Mask) -> fmi2Status {
        let allowed = mask.describe();
        self.fail(
            func,
            format!(
                "illegal call sequence: called in state {:?}, allowed in: {}",
                self.run.state,
                if allowed.is_empty() {
                    "none (this FMU never steps asynchronously)".into()
                } else {
                    allowed
                }
            ),
        )
    }

    fn tolerance(&self) -> f64 {
        self.run
            .tolerance
            .or(M::DEFAULT_EXPERIMENT.tolerance)
            .unwrap_or(1e-6)
    }

    // ---- logging -------------------------------------------------------

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> fmi2Status {
        const F: &str = "fmi2SetDebugLogging";
        if let Err(s) = self.check(F, allowed::SET_DEBUG_LOGGING) {
            return s;
        }
        match self.logger.set_debug_logging(on, categories) {
            Ok(()) => fmi2Status::OK,
            Err(e) => self.fail(F, e),
        }
    }

    // ---- life cycle ----------------------------------------------------

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> fmi2Status {
        const F: &str = "fmi2SetupExperiment";
        if let Err(s) = self.check(F, allowed::SETUP_EXPERIMENT) {
            return s;
        }
        if !start_time.is_finite() {
            return self.fail(F, format!("startTime = {start_time} is not finite"));
        }
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return self.fail(F, format!("tolerance = {tol} must be a positive number"));
            }
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return self.fail(
                    F,
                    format!("stopTime = {stop} must be finite and >= startTime = {start_time}"),
                );
            }
        }
        self.run.tolerance = tolerance;
        self.run.start_time = start_time;
        self.run.time = start_time;
        self.run.stop_time = stop_time;
        fmi2Status::OK
    }

    pub fn enter_initialization_mode(&mut self) -> fmi2Status {
        if let Err(s) = self.check(
            "fmi2EnterInitializationMode",
            allowed::ENTER_INITIALIZATION_MODE,
        ) {
            return s;
        }
        self.run.state = State::InitializationMode;
        self.run.values_dirty = true;
        fmi2Status::OK
    }

    /// Validate and compute the initial values if a value changed since.
    fn refresh_initial_values(&mut self, func: &str) -> Result<(), fmi2Status> {
        if !self.run.values_dirty {
            return Ok(());
        }
        if let Err(e) = self.model.validate() {
            return Err(self.fail(func, e));
        }
        let cx = StepContext::new(self.tolerance(), &self.logger);
        if let Err(e) = self.model.initialize(&cx, self.run.start_time) {
            return Err(self.fail(func, format!("initialization failed: {e}")));
        }
        if let Err(e) = self.computed_values_finite() {
            return Err(self.fail(
                func,
                format!("initialization failed: {e} (with these parameters)"),
            ));
        }
        self.run.values_dirty = false;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> fmi2Status {
        const F: &str = "fmi2ExitInitializationMode";
        if let Err(s) = self.check(F, allowed::EXIT_INITIALIZATION_MODE) {
            return s;
        }
        // Always recompute: the last word on the initial values is here.
        self.run.values_dirty = true;
        if let Err(s) = self.refresh_initial_values(F) {
            return s;
        }
        self.run.state = State::StepComplete;
        self.run.time = self.run.start_time;
        self.run.last_successful_time = self.run.start_time;
        if self.is_model_exchange() {
            self.start_event_mode();
        }
        fmi2Status::OK
    }

    pub fn terminate(&mut self) -> fmi2Status {
        if let Err(s) = self.check("fmi2Terminate", allowed::TERMINATE) {
            return s;
        }
        self.run.state = State::Terminated;
        fmi2Status::OK
    }

    /// Back to the state after `fmi2Instantiate`, every variable at its
    /// start value. The logging settings stay.
    pub fn reset(&mut self) -> fmi2Status {
        if let Err(s) = self.check("fmi2Reset", allowed::RESET) {
            return s;
        }
        let interface = self.run.me.interface;
        self.run = RunState::new();
        self.run.me.interface = interface;
        self.model = M::start();
        fmi2Status::OK
    }

    // ---- stepping ------------------------------------------------------

    /// fmi2DoStep from a host that will not set an earlier state.
    pub fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        self.do_step_with_rollback(t, h, false)
    }

    /// fmi2DoStep; `may_roll_back`: the host passed
    /// noSetFMUStatePriorToCurrentPoint = fmi2False. The model is told the
    /// host can redo the step only if it also took the FMU state at `t`.
    pub fn do_step_with_rollback(&mut self, t: f64, h: f64, may_roll_back: bool) -> fmi2Status {
        let recorded = self.state_taken_at.get().is_some_and(|at| same_time(at, t));
        let may_roll_back = may_roll_back && recorded;
        const F: &str = "fmi2DoStep";
        if let Err(s) = self.check(F, allowed::DO_STEP) {
            return s;
        }
        if !crate::checks::is_positive_finite(h) {
            return self.fail(F, format!("communicationStepSize = {h} must be > 0"));
        }
        if !t.is_finite() || !same_time(t, self.run.time) {
            return self.fail(
                F,
                format!(
                    "currentCommunicationPoint = {t} is not the last communication point reached, {}",
                    self.run.time
                ),
            );
        }
        if let Some(stop) = self.run.stop_time {
            if t + h > stop && !same_time(t + h, stop) {
                return self.fail(
                    F,
                    format!("the step to {} goes past stopTime = {stop}", t + h),
                );
            }
        }
        self.begin_ramps(t);
        let cx = StepContext::new(self.tolerance(), &self.logger).with_rollback(may_roll_back);
        self.run.outputs_dirty = false;
        let outcome = self.model.do_step(&cx, t, h);
        let ended_early = cx.take_ended_early();
        self.end_ramps();
        let outcome = outcome.and_then(|o| {
            self.computed_values_finite()
                .map(|()| o)
                .map_err(crate::ModelError)
        });
        match outcome {
            Ok(StepOutcome::Completed) if ended_early.is_some() => {
                let (at, reason) = ended_early.unwrap_or_default();
                if !(at > t && at < t + h) {
                    self.run.state = State::Error;
                    return self.fail(
                        F,
                        format!("the model ended the step from t = {t} with h = {h} early at t = {at}, outside the step"),
                    );
                }
                self.run.time = at;
                self.run.last_successful_time = at;
                self.run.state = State::StepFailed;
                // An event, not a failure: logged as one (logEvents), not
                // as a Discard that every host shows.
                self.logger.event(|| {
                    format!("{F}: fmi2Discard: the step ends early at t = {at}, to be stepped again up to it: {reason}")
                });
                fmi2Status::Discard
            }
            Ok(StepOutcome::Completed) => {
                self.run.time = t + h;
                self.run.last_successful_time = t + h;
                fmi2Status::OK
            }
            Ok(StepOutcome::Terminated { at, reason }) => {
                let at = at.clamp(t, t + h);
                self.run.time = at;
                self.run.last_successful_time = at;
                self.run.terminated = true;
                self.run.state = State::StepFailed;
                self.logger.discard(&format!(
                    "{F}: the model cannot go on past t = {at}: {reason}"
                ));
                fmi2Status::Discard
            }
            Err(e) => {
                self.run.state = State::Error;
                self.fail(F, format!("step from t = {t} with h = {h} failed: {e}"))
            }
        }
    }

    pub fn cancel_step(&mut self) -> fmi2Status {
        match self.check("fmi2CancelStep", allowed::CANCEL_STEP) {
            Err(s) => s,
            Ok(()) => fmi2Status::OK,
        }
    }

    // ---- status --------------------------------------------------------

    fn status_kind_error(&self, func: &str, kind: c_api::fmi2StatusKind, what: &str) -> fmi2Status {
        self.fail(func, format!("status kind {kind} is not available as {what} (fmi2LastSuccessfulTime is Real, fmi2Terminated is Boolean; this FMU never returns fmi2Pending)"))
    }

    pub fn get_status(&self, kind: c_api::fmi2StatusKind) -> Result<fmi2Status, fmi2Status> {
        const F: &str = "fmi2GetStatus";
        self.check(F, allowed::GET_STATUS)?;
        Err(self.status_kind_error(F, kind, "fmi2Status"))
    }

    pub fn get_real_status(&self, kind: c_api::fmi2StatusKind) -> Result<f64, fmi2Status> {
        const F: &str = "fmi2GetRealStatus";
        self.check(F, allowed::GET_STATUS)?;
        match kind {
            c_api::FMI2_LAST_SUCCESSFUL_TIME => Ok(self.run.last_successful_time),
            _ => Err(self.status_kind_error(F, kind, "Real")),
        }
    }

    pub fn get_integer_status(&self, kind: c_api::fmi2StatusKind) -> Result<i32, fmi2Status> {
        const F: &str = "fmi2GetIntegerStatus";
        self.check(F, allowed::GET_STATUS)?;
        Err(self.status_kind_error(F, kind, "Integer"))
    }

    pub fn get_boolean_status(&self, kind: c_api::fmi2StatusKind) -> Result<bool, fmi2Status> {
        const F: &str = "fmi2GetBooleanStatus";
        self.check(F, allowed::GET_STATUS)?;
        match kind {
            c_api::FMI2_TERMINATED => Ok(self.run.terminated),
            _ => Err(self.status_kind_error(F, kind, "Boolean")),
        }
    }

    pub fn get_string_status(&self, kind: c_api::fmi2StatusKind) -> Result<(), fmi2Status> {
        const F: &str = "fmi2GetStringStatus";
        self.check(F, allowed::GET_STATUS)?;
        Err(self.status_kind_error(F, kind, "String"))
    }

    // ---- variables -----------------------------------------------------

    fn spec(&self, func: &str, vr: u32, kind: Kind) -> Result<&'static VariableSpec, fmi2Status> {
        match M::spec(vr).or_else(|| Self::me_variable(vr).map(|(s, _)| s)) {
            Some(s) if s.kind == kind => Ok(s),
            Some(s) => Err(self.fail(
                func,
                format!(
                    "value reference {vr} is '{}', a {}, not a {}",
                    s.name,
                    s.kind.name(),
                    kind.name()
                ),
            )),
            None => Err(self.fail(
                func,
                format!(
                    "unknown value reference {vr} (no variable of {} has it)",
                    M::MODEL_IDENTIFIER
                ),
            )),
        }
    }

    /// Before reading: state check, and initial values up to date.
    #[inline]
    fn prepare_get(&mut self, func: &str, n: usize) -> Result<(), fmi2Status> {
        self.check(func, allowed::GET)?;
        if n > 0 && self.run.state == State::InitializationMode {
            self.refresh_initial_values(func)?;
        }
        if self.run.outputs_dirty {
            self.refresh_outputs();
        }
        Ok(())
    }

    /// The outputs after an input change since the last step: once, at
    /// the first read (a step computes them itself, so most reads between
    /// steps do not come here).
    #[inline(never)]
    fn refresh_outputs(&mut self) {
        if self.is_model_exchange() {
            let t = self.run.time;
            self.me_update_outputs(t);
        } else {
            self.model.calculate_outputs();
        }
        self.run.outputs_dirty = false;
    }

    /// The shared part of the three getters. The fast path is one
    /// dispatch per value: the derived accessor answers only for a value
    /// reference of this kind, so a `Some` that is finite needs no table
    /// look-up; everything else (an unknown or mistyped value reference, a
    /// model-exchange variable, a value that is not finite) takes
    /// [`Self::get_slow`], which says what is wrong.
    #[inline]
    fn get_values<T: Scalar, O>(
        &mut self,
        func: &str,
        vrs: &[u32],
        out: &mut [O],
        convert: impl Fn(T) -> O,
    ) -> fmi2Status {
        if let Err(s) = self.prepare_get(func, vrs.len()) {
            return s;
        }
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let v = match T::get(&self.model, *vr) {
                Some(v) if v.is_finite() => v,
                _ => match self.get_slow::<T>(func, *vr) {
                    Ok(v) => v,
                    Err(s) => return s,
                },
            };
            *o = convert(v);
        }
        fmi2Status::OK
    }

    /// One value the fast path of [`Self::get_values`] could not give:
    /// checked against the table, with the error that names the problem.
    #[cold]
    #[inline(never)]
    fn get_slow<T: Scalar>(&mut self, func: &str, vr: u32) -> Result<T, fmi2Status> {
        let spec = self.spec(func, vr, T::KIND)?;
        let v = match T::get(&self.model, vr) {
            Some(v) => v,
            None => {
                let (_, var) = Self::me_variable(vr).expect("table and dispatch agree");
                T::from_real(self.me_real(var)).expect("added variables are Reals")
            }
        };
        // Outputs with direct feedthrough are computed on reading, after
        // the last step's check.
        if !v.is_finite() {
            return Err(self.fail(
                func,
                format!(
                    "the {} '{}' = {} is not finite",
                    spec.role(),
                    spec.name,
                    v.as_f64()
                ),
            ));
        }
        Ok(v)
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> fmi2Status {
        self.get_values("fmi2GetReal", vrs, values, |v: f64| v)
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> fmi2Status {
        self.get_values("fmi2GetInteger", vrs, values, |v: i32| v)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> fmi2Status {
        self.get_values("fmi2GetBoolean", vrs, values, |v: bool| v)
    }

    /// fmi2GetBoolean into the C array: fmi2True / fmi2False written
    /// directly, without a Rust `bool` copy of the array.
    pub fn get_boolean_c(&mut self, vrs: &[u32], values: &mut [c_api::fmi2Boolean]) -> fmi2Status {
        self.get_values("fmi2GetBoolean", vrs, values, |v: bool| {
            if v {
                c_api::FMI2_TRUE
            } else {
                c_api::FMI2_FALSE
            }
        })
    }

    /// This layer's models have no String variables: any value reference
    /// is unknown.
    pub fn get_or_set_string(&mut self, func: &str, vrs: &[u32]) -> fmi2Status {
        let mask = if func == "fmi2GetString" {
            allowed::GET
        } else {
            allowed::SET
        };
        if let Err(s) = self.check(func, mask) {
            return s;
        }
        match vrs.first() {
            None => fmi2Status::OK,
            Some(vr) => self.fail(
                func,
                format!(
                    "unknown value reference {vr}: {} has no String variables",
                    M::MODEL_IDENTIFIER
                ),
            ),
        }
    }

    /// May `spec` be set now? Inlined into the setters' loop; the
    /// message is made out of line, only for a refusal.
    #[inline]
    fn writable(&self, func: &str, spec: &VariableSpec) -> Result<(), fmi2Status> {
        let ok = match self.run.state {
            State::Instantiated | State::InitializationMode => spec.settable_before_init(),
            // Model exchange (section 3.2.3): between events only the
            // continuous inputs move; the rest changes at events.
            State::ContinuousTimeMode => {
                spec.causality == Causality::Input && spec.variability == Variability::Continuous
            }
            _ => spec.settable_after_init(),
        };
        if ok {
            Ok(())
        } else {
            Err(self.not_writable(func, spec))
        }
    }

    #[cold]
    #[inline(never)]
    fn not_writable(&self, func: &str, spec: &VariableSpec) -> fmi2Status {
        let when = match self.run.state {
            State::Instantiated | State::InitializationMode => "",
            State::ContinuousTimeMode => {
                " in continuous-time mode (only continuous inputs; the rest in event mode)"
            }
            _ => " after initialization",
        };
        self.fail(
            func,
            format!(
                "'{}' is a {} and cannot be set{when}",
                spec.name,
                spec.role()
            ),
        )
    }

    /// Finite and within min/max. Inlined as [`Self::writable`] is; a NaN
    /// fails the first test.
    #[inline]
    fn check_bounds(&self, func: &str, spec: &VariableSpec, v: f64) -> Result<(), fmi2Status> {
        if v.is_finite()
            && spec.min.is_none_or(|min| v >= min)
            && spec.max.is_none_or(|max| v <= max)
        {
            Ok(())
        } else {
            Err(self.out_of_bounds(func, spec, v))
        }
    }

    #[cold]
    #[inline(never)]
    fn out_of_bounds(&self, func: &str, spec: &VariableSpec, v: f64) -> fmi2Status {
        let message = if !v.is_finite() {
            format!("'{}' = {v}: the value must be finite", spec.name)
        } else if let Some(min) = spec.min.filter(|&min| v < min) {
            format!("'{}' = {v} is below its min = {min}", spec.name)
        } else {
            let max = spec.max.unwrap_or(f64::NAN);
            format!("'{}' = {v} is above its max = {max}", spec.name)
        };
        self.fail(func, message)
    }

    /// The shared part of the three setters: check everything first, then
    /// write everything, then let the model refuse a tunable change.
    /// `convert` turns the host's element into the variable's type (a C
    /// fmi2Boolean into a `bool`) without a converted copy of the array.
    fn set_values<S: Copy, T: Scalar>(
        &mut self,
        func: &str,
        vrs: &[u32],
        values: &[S],
        convert: impl Fn(S) -> T,
    ) -> fmi2Status {
        if let Err(s) = self.check(func, allowed::SET) {
            return s;
        }
        let mut parameter_changed = false;
        for (vr, v) in vrs.iter().zip(values) {
            let v = convert(*v);
            // The table entry directly; only a miss asks `spec` for the
            // message that names it.
            let spec = match M::spec(*vr) {
                Some(s) if s.kind == T::KIND => s,
                _ => match self.spec(func, *vr, T::KIND) {
                    Ok(s) => s,
                    Err(s) => return s,
                },
            };
            if let Err(s) = self.writable(func, spec) {
                return s;
            }
            if let Some(x) = v.bounded() {
                if let Err(s) = self.check_bounds(func, spec, x) {
                    return s;
                }
            }
            parameter_changed |= spec.causality == Causality::Parameter;
        }
        // Only a tunable parameter change while stepping can be refused
        // (below) and rolled back: the old values are copied for that case
        // alone, so setting inputs between steps allocates nothing.
        let rollback_possible = parameter_changed
            && !matches!(
                self.run.state,
                State::Instantiated | State::InitializationMode
            );
        let old: Vec<T> = if rollback_possible {
            vrs.iter()
                .map(|vr| T::get(&self.model, *vr).expect("checked above"))
                .collect()
        } else {
            Vec::new()
        };
        for (vr, v) in vrs.iter().zip(values) {
            T::set(&mut self.model, *vr, convert(*v));
        }
        match self.run.state {
            State::Instantiated | State::InitializationMode => self.run.values_dirty = true,
            _ if !parameter_changed => self.run.outputs_dirty = true,
            // Inputs are bounded by min/max; only a tunable parameter change
            // asks the model (and costs a validation) on the stepping path.
            _ => {
                let accepted = self
                    .model
                    .validate()
                    .and_then(|()| self.model.parameters_changed());
                if let Err(e) = accepted {
                    for (vr, v) in vrs.iter().zip(old) {
                        T::set(&mut self.model, *vr, v);
                    }
                    // The previous values were accepted once: derive from
                    // them again in case the refused ones got that far.
                    let _ = self.model.parameters_changed();
                    return self.fail(
                        func,
                        format!("{e} (value refused, the previous one is kept)"),
                    );
                }
                self.run.outputs_dirty = true;
            }
        }
        self.input_values_set(vrs);
        fmi2Status::OK
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        self.set_values("fmi2SetReal", vrs, values, |v: f64| v)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        self.set_values("fmi2SetInteger", vrs, values, |v: i32| v)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> fmi2Status {
        self.set_values("fmi2SetBoolean", vrs, values, |v: bool| v)
    }

    /// fmi2SetBoolean from the C array: any value but fmi2False is true.
    pub fn set_boolean_c(&mut self, vrs: &[u32], values: &[c_api::fmi2Boolean]) -> fmi2Status {
        self.set_values("fmi2SetBoolean", vrs, values, |v: c_api::fmi2Boolean| {
            v != c_api::FMI2_FALSE
        })
    }

    // ---- features this FMU does not offer --------------------------------

    pub fn unsupported(&self, func: &str, mask: Mask, why: &str) -> fmi2Status {
        if let Err(s) = self.check(func, mask) {
            return s;
        }
        self.fail(func, format!("not supported: {why}"))
    }
}

/// What differs between the Real, Integer and Boolean setters.
trait Scalar: Copy {
    const KIND: Kind;
    /// The value as f64 for the min/max check, if the type has bounds.
    fn bounded(self) -> Option<f64>;
    /// Only a Real can be NaN or infinite.
    fn is_finite(self) -> bool;
    /// For messages.
    fn as_f64(self) -> f64;
    /// A Real value (of a model-exchange variable) as this type: `None`
    /// unless this type is Real.
    fn from_real(x: f64) -> Option<Self>;
    fn get<M: ModelVariables>(m: &M, vr: u32) -> Option<Self>;
    fn set<M: ModelVariables>(m: &mut M, vr: u32, v: Self) -> bool;
}

impl Scalar for f64 {
    const KIND: Kind = Kind::Real;
    fn bounded(self) -> Option<f64> {
        Some(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    fn as_f64(self) -> f64 {
        self
    }
    fn from_real(x: f64) -> Option<Self> {
        Some(x)
    }
    fn get<M: ModelVariables>(m: &M, vr: u32) -> Option<Self> {
        m.get_real(vr)
    }
    fn set<M: ModelVariables>(m: &mut M, vr: u32, v: Self) -> bool {
        m.set_real(vr, v)
    }
}

impl Scalar for i32 {
    const KIND: Kind = Kind::Integer;
    fn bounded(self) -> Option<f64> {
        Some(self as f64)
    }
    #[inline]
    fn is_finite(self) -> bool {
        true
    }
    fn as_f64(self) -> f64 {
        self as f64
    }
    fn from_real(_: f64) -> Option<Self> {
        None
    }
    fn get<M: ModelVariables>(m: &M, vr: u32) -> Option<Self> {
        m.get_integer(vr)
    }
    fn set<M: ModelVariables>(m: &mut M, vr: u32, v: Self) -> bool {
        m.set_integer(vr, v)
    }
}

impl Scalar for bool {
    const KIND: Kind = Kind::Boolean;
    fn bounded(self) -> Option<f64> {
        None
    }
    #[inline]
    fn is_finite(self) -> bool {
        true
    }
    fn as_f64(self) -> f64 {
        self as u8 as f64
    }
    fn from_real(_: f64) -> Option<Self> {
        None
    }
    fn get<M: ModelVariables>(m: &M, vr: u32) -> Option<Self> {
        m.get_boolean(vr)
    }
    fn set<M: ModelVariables>(m: &mut M, vr: u32, v: Self) -> bool {
        m.set_boolean(vr, v)
    }
}

mod derivatives;
mod directional;
mod finite;
mod model_exchange;

#[cfg(test)]
mod tests;
