//! A simulator in plain Rust, without an FMU: its variables are Reals
//! addressed by index (value reference = index), and one function steps
//! them. For testing algorithms and the execution without building FMUs,
//! and for what the tests need to see from inside a simulator: a
//! [`Probe`] records what the master asked of it.

use std::os::raw::c_int;
use std::sync::{Arc, Mutex};

use super::{length_mismatch, Capabilities, SavedState, Simulator};
use crate::import::Phase;
use crate::Error;

/// `step(t, h, variables)`: advance from `t` to `t + h`. Every state of
/// the model must live in `variables` (that is what get/set state saves).
pub type StepFn = Box<dyn FnMut(f64, f64, &mut [f64]) -> Result<(), String> + Send>;

/// `step(t, h, variables, slopes)`: as [`StepFn`], with the first time
/// derivative of each input over the step (0 where none was set) for a
/// simulator that interpolates its inputs.
pub type SlopeStepFn = Box<dyn FnMut(f64, f64, &mut [f64], &[f64]) -> Result<(), String> + Send>;

/// `derivative(variables, vr)`: the first time derivative of output `vr`
/// at the current point, `None` for a variable that has none.
pub type DerivativeFn = Box<dyn Fn(&[f64], usize) -> Option<f64> + Send>;

/// `outputs(variables)`: the outputs that follow from the inputs at the
/// same instant (direct feedthrough), recomputed after every `set_real`
/// and every step.
pub type OutputFn = Box<dyn Fn(&mut [f64]) + Send>;

/// What a simulator was asked to do, readable after the run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Calls {
    /// The tolerance of each `setup_experiment` call.
    pub tolerances: Vec<Option<f64>>,
    /// Every `do_step` as `(t, h)`.
    pub steps: Vec<(f64, f64)>,
    /// How often a saved state was restored.
    pub restores: usize,
    pub terminated: bool,
}

/// A shared handle on a simulator's [`Calls`].
#[derive(Debug, Clone, Default)]
pub struct Probe(Arc<Mutex<Calls>>);

impl Probe {
    pub fn calls(&self) -> Calls {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    fn record(&self, f: impl FnOnce(&mut Calls)) {
        f(&mut self.0.lock().unwrap_or_else(|p| p.into_inner()));
    }
}

pub struct InProcess {
    name: String,
    variables: Vec<f64>,
    step: SlopeStepFn,
    outputs: Option<OutputFn>,
    /// `Some` for a simulator that interpolates its inputs: the slope of
    /// every variable for the next step.
    slopes: Option<Vec<f64>>,
    derivative: Option<DerivativeFn>,
    /// Declares `canGetAndSetFMUstate` (and the state calls work).
    has_state: bool,
    /// What it declares of its continuous states (`None`: nothing).
    continuous_states: Option<usize>,
    phase: Phase,
    saved: Vec<Option<Vec<f64>>>,
    /// Instants at which it ends a step early when the host holds a state
    /// to set back (see [`Self::with_events`]).
    events: Vec<f64>,
    /// The last step ended early: only a state restore may follow (FMI
    /// 2.0's stepFailed).
    step_failed: bool,
    probe: Probe,
}

impl InProcess {
    pub fn new(name: &str, variables: Vec<f64>, mut step: StepFn) -> Self {
        Self::interpolating(
            name,
            variables,
            Box::new(move |t, h, v, _slopes| step(t, h, v)),
        )
        .holding()
    }

    /// A simulator that declares `canInterpolateInputs`: `step` receives
    /// the input slopes set by `set_real_input_derivatives` (order 1),
    /// which hold for one step.
    pub fn interpolating(name: &str, variables: Vec<f64>, step: SlopeStepFn) -> Self {
        Self {
            name: name.to_string(),
            slopes: Some(vec![0.0; variables.len()]),
            derivative: None,
            has_state: true,
            continuous_states: None,
            variables,
            step,
            outputs: None,
            phase: Phase::Instantiated,
            saved: Vec::new(),
            events: Vec::new(),
            step_failed: false,
            probe: Probe::default(),
        }
    }

    /// A first-order lag `dy/dt = (u - y)/tau`, stepped exactly for an
    /// input held over the step: `y(t+h) = u + (y(t) - u)·exp(-h/tau)`.
    /// Variables: 0 = `u` (input, start `u0`), 1 = `y` (output, start
    /// `y0`), 2 = `tau`.
    pub fn lag(name: &str, tau: f64, u0: f64, y0: f64) -> Self {
        Self::new(
            name,
            vec![u0, y0, tau],
            Box::new(|_t, h, v| {
                let (u, y, tau) = (v[0], v[1], v[2]);
                if tau.is_nan() || tau <= 0.0 {
                    return Err(format!("tau = {tau} must be > 0"));
                }
                v[1] = u + (y - u) * (-h / tau).exp();
                Ok(())
            }),
        )
    }

    /// Declare `canGetAndSetFMUstate=false`: the state calls fail.
    pub fn without_state(mut self) -> Self {
        self.has_state = false;
        self
    }

    /// End a step early at each of `events` that falls inside it, as an
    /// FMU does for an event it wants the host to step to (fmi2Discard,
    /// not terminated, fmi2LastSuccessfulTime = the instant; FMI 2.0,
    /// section 4.2.3): only while the host holds a saved state, as an FMU
    /// may only when the host took its state at the step's start. The
    /// step is then taken to the instant, and the next call must be a
    /// state restore. A host that holds no state gets the whole step.
    pub fn with_events(mut self, events: Vec<f64>) -> Self {
        self.events = events;
        self
    }

    /// A source that switches its output (variable 0) from 0 to 1 at
    /// `at` (variable 1), decided at the start of each step: a step that
    /// starts before `at` gives 0 over the whole step, one that starts
    /// at or after it gives 1. It ends a step early at `at` for a host
    /// that can set it back ([`Self::with_events`]), so that host gets
    /// the switch at the instant; any other gets it at the first
    /// communication point after it.
    pub fn switch(name: &str, at: f64) -> Self {
        Self::new(
            name,
            vec![0.0, at],
            Box::new(|t, _h, v| {
                v[0] = if t >= v[1] * (1.0 - 1e-12) { 1.0 } else { 0.0 };
                Ok(())
            }),
        )
        .with_events(vec![at])
    }

    /// Declare how many continuous states it integrates.
    pub fn with_continuous_states(mut self, n: usize) -> Self {
        self.continuous_states = Some(n);
        self
    }

    fn holding(mut self) -> Self {
        self.slopes = None;
        self
    }

    /// A first-order lag as [`Self::lag`] that interpolates its input:
    /// stepped exactly for `u(t+s) = u + s·du`:
    /// `y(t+h) = u + du·(h - tau) + (y(t) - u + du·tau)·exp(-h/tau)`
    /// (the particular solution `u + du·(s - tau)` plus the homogeneous
    /// one that meets `y(t)`).
    pub fn interpolating_lag(name: &str, tau: f64, u0: f64, y0: f64) -> Self {
        Self::interpolating(
            name,
            vec![u0, y0, tau],
            Box::new(|_t, h, v, slopes| {
                let (u, y, tau, du) = (v[0], v[1], v[2], slopes[0]);
                if tau.is_nan() || tau <= 0.0 {
                    return Err(format!("tau = {tau} must be > 0"));
                }
                v[1] = u + du * (h - tau) + (y - u + du * tau) * (-h / tau).exp();
                // The input at the end of the step, as the line went.
                v[0] = u + du * h;
                Ok(())
            }),
        )
    }

    /// Declare `maxOutputDerivativeOrder = 1`, with `derivative`.
    pub fn with_output_derivative(mut self, derivative: DerivativeFn) -> Self {
        self.derivative = Some(derivative);
        self
    }

    /// A lag's output derivative, `dy/dt = (u - y)/tau` (variables of
    /// [`Self::lag`]).
    pub fn lag_derivative() -> DerivativeFn {
        Box::new(|v, vr| (vr == 1).then(|| (v[0] - v[1]) / v[2]))
    }

    /// Outputs computed from the inputs at once (direct feedthrough).
    pub fn with_outputs(mut self, outputs: OutputFn) -> Self {
        outputs(&mut self.variables);
        self.outputs = Some(outputs);
        self
    }

    /// A static gain with offset, `y = k·u + b`, without state (its step
    /// does nothing): the smallest model with direct feedthrough.
    /// Variables: 0 = `u` (input), 1 = `y` (output), 2 = `k`, 3 = `b`
    /// (an input too).
    pub fn gain(name: &str, k: f64, b: f64) -> Self {
        Self::new(name, vec![0.0, 0.0, k, b], Box::new(|_t, _h, _v| Ok(())))
            .with_outputs(Box::new(|v| v[1] = v[2] * v[0] + v[3]))
    }

    pub fn probe(&self) -> Probe {
        self.probe.clone()
    }

    fn fail(&mut self, function: &'static str, detail: String) -> Error {
        self.phase = Phase::Error;
        Error::Call {
            instance: self.name.clone(),
            function,
            status: "fmi2Error",
            time: None,
            detail,
            log: Vec::new(),
        }
    }

    fn index(&mut self, function: &'static str, vr: u32) -> Result<usize, Error> {
        let i = vr as usize;
        if i < self.variables.len() {
            Ok(i)
        } else {
            let n = self.variables.len();
            Err(self.fail(
                function,
                format!("no variable with value reference {vr} (it has {n})"),
            ))
        }
    }

    /// Integer, Boolean and String calls: there are none of those
    /// variables, so only an empty call succeeds.
    fn none_of(&mut self, function: &'static str, vrs: usize, values: usize) -> Result<(), Error> {
        if vrs != values {
            return Err(length_mismatch(&self.name, function, vrs, values));
        }
        if vrs == 0 {
            return Ok(());
        }
        Err(self.fail(
            function,
            "an in-process simulator has Real variables only".into(),
        ))
    }
}

impl Simulator for InProcess {
    fn name(&self) -> &str {
        &self.name
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            can_get_and_set_state: self.has_state,
            can_handle_variable_step: true,
            can_interpolate_inputs: self.slopes.is_some(),
            max_output_derivative_order: self.derivative.is_some() as u32,
            // Its slopes are lines: order 1 only (see set_real_input_derivatives).
            max_input_derivative_order: self.slopes.is_some() as u32,
            continuous_states: self.continuous_states,
        }
    }

    fn phase(&self) -> Phase {
        self.phase
    }

    fn setup_experiment(
        &mut self,
        tol: Option<f64>,
        _start: f64,
        _stop: Option<f64>,
    ) -> Result<(), Error> {
        self.probe.record(|c| c.tolerances.push(tol));
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        self.phase = Phase::InitializationMode;
        Ok(())
    }

    fn exit_initialization_mode(&mut self, _start: f64) -> Result<(), Error> {
        self.phase = Phase::StepMode;
        Ok(())
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        if vrs.len() != values.len() {
            return Err(length_mismatch(
                &self.name,
                "fmi2SetReal",
                vrs.len(),
                values.len(),
            ));
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            let i = self.index("fmi2SetReal", vr)?;
            self.variables[i] = x;
        }
        if let Some(outputs) = &self.outputs {
            outputs(&mut self.variables);
        }
        Ok(())
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error> {
        if vrs.len() != values.len() {
            return Err(length_mismatch(
                &self.name,
                "fmi2GetReal",
                vrs.len(),
                values.len(),
            ));
        }
        for (&vr, x) in vrs.iter().zip(values) {
            let i = self.index("fmi2GetReal", vr)?;
            *x = self.variables[i];
        }
        Ok(())
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        self.none_of("fmi2SetInteger", vrs.len(), values.len())
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Error> {
        self.none_of("fmi2GetInteger", vrs.len(), values.len())
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[c_int]) -> Result<(), Error> {
        self.none_of("fmi2SetBoolean", vrs.len(), values.len())
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [c_int]) -> Result<(), Error> {
        self.none_of("fmi2GetBoolean", vrs.len(), values.len())
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        self.none_of("fmi2SetString", vrs.len(), values.len())
    }

    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error> {
        self.none_of("fmi2GetString", vrs.len(), vrs.len())?;
        Ok(Vec::new())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        if self.step_failed {
            return Err(self.fail(
                "fmi2DoStep",
                format!(
                    "illegal call sequence: step from t = {t} after a step that ended early \
                     (set a saved state first)"
                ),
            ));
        }
        let holds_state = self.saved.iter().any(Option::is_some);
        let margin = 1e-9 * h;
        let early = self
            .events
            .iter()
            .copied()
            .filter(|&e| holds_state && e > t + margin && e < t + h - margin)
            .reduce(f64::min);
        let h = early.map_or(h, |e| e - t);
        self.probe.record(|c| c.steps.push((t, h)));
        let none = [0.0; 0];
        let slopes = self.slopes.as_deref().unwrap_or(&none);
        let result = (self.step)(t, h, &mut self.variables, slopes);
        // Input derivatives hold for one step.
        if let Some(s) = &mut self.slopes {
            s.fill(0.0);
        }
        if let Err(why) = result {
            let mut e = self.fail(
                "fmi2DoStep",
                format!("step from t = {t} to {}: {why}", t + h),
            );
            if let Error::Call { time, .. } = &mut e {
                *time = Some(t);
            }
            return Err(e);
        }
        if let Some(outputs) = &self.outputs {
            outputs(&mut self.variables);
        }
        if let Some(time) = early {
            self.step_failed = true;
            return Err(Error::EndedEarly {
                instance: self.name.clone(),
                time,
            });
        }
        Ok(())
    }

    fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Error> {
        const F: &str = "fmi2SetRealInputDerivatives";
        if vrs.len() != values.len() || orders.len() != values.len() {
            return Err(length_mismatch(&self.name, F, vrs.len(), values.len()));
        }
        if self.slopes.is_none() {
            return Err(super::unsupported(&self.name, F));
        }
        for ((&vr, &order), &x) in vrs.iter().zip(orders).zip(values) {
            let i = self.index(F, vr)?;
            if order != 1 {
                return Err(self.fail(
                    F,
                    format!(
                        "derivative order {order} of variable {vr}: only order 1 is interpolated"
                    ),
                ));
            }
            if let Some(s) = &mut self.slopes {
                s[i] = x;
            }
        }
        Ok(())
    }

    fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), Error> {
        const F: &str = "fmi2GetRealOutputDerivatives";
        if vrs.len() != values.len() || orders.len() != values.len() {
            return Err(length_mismatch(&self.name, F, vrs.len(), values.len()));
        }
        if self.derivative.is_none() {
            return Err(super::unsupported(&self.name, F));
        }
        for ((&vr, &order), x) in vrs.iter().zip(orders).zip(values) {
            let i = self.index(F, vr)?;
            let d = match (&self.derivative, order) {
                (Some(f), 1) => f(&self.variables, i),
                _ => None,
            };
            *x = match d {
                Some(d) => d,
                None => {
                    return Err(self.fail(
                        F,
                        format!("variable {vr} has no output derivative of order {order}"),
                    ))
                }
            };
        }
        Ok(())
    }

    fn get_state(&mut self) -> Result<SavedState, Error> {
        if !self.has_state {
            return Err(super::unsupported(&self.name, "fmi2GetFMUstate"));
        }
        self.saved.push(Some(self.variables.clone()));
        Ok(SavedState(self.saved.len() - 1))
    }

    fn set_state(&mut self, state: &SavedState) -> Result<(), Error> {
        match self.saved.get(state.0) {
            Some(Some(v)) => {
                self.variables.clone_from(v);
                self.step_failed = false;
                self.probe.record(|c| c.restores += 1);
                Ok(())
            }
            _ => Err(self.fail(
                "fmi2SetFMUstate",
                format!("state {} was freed or never saved", state.0),
            )),
        }
    }

    fn free_state(&mut self, state: SavedState) -> Result<(), Error> {
        match self.saved.get_mut(state.0) {
            Some(slot @ Some(_)) => {
                *slot = None;
                Ok(())
            }
            _ => Err(self.fail(
                "fmi2FreeFMUstate",
                format!("state {} was freed or never saved", state.0),
            )),
        }
    }

    fn terminate(&mut self) -> Result<(), Error> {
        self.phase = Phase::Terminated;
        self.probe.record(|c| c.terminated = true);
        Ok(())
    }

    fn cleanup_plan(&self) -> &'static str {
        match self.phase {
            Phase::StepMode => "terminated and freed",
            _ => "freed",
        }
    }
}
