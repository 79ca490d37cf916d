//! One instance of an FMU: a safe wrapper over `fmi2Component` that checks
//! every status, knows where the instance is in the FMI 2.0 state machine,
//! and cleans up on drop the way the standard allows.

use std::collections::HashSet;
use std::ffi::{CStr, CString};
use std::os::raw::{c_int, c_void};
use std::sync::{Arc, Mutex};

use fmi2::c_api::{
    fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Status, fmi2String, FMI2_CO_SIMULATION,
    FMI2_FALSE, FMI2_LAST_SUCCESSFUL_TIME, FMI2_TERMINATED, FMI2_TRUE,
};

use super::log::{pneutronic_fmi2_logger, InstanceLog, LogSink};
use super::Fmu;
use crate::error::LOG_LINES_IN_ERROR;
use crate::simulator::{length_mismatch, SavedState};
use crate::Error;

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// Where the instance is (FMI 2.0 co-simulation state machine, 4.2.4), as
/// far as the master needs to know it for the calls it may still make.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepMode,
    Terminated,
    /// A call returned fmi2Error: only fmi2FreeInstance (or fmi2Reset and
    /// getters for debugging) may follow; fmi2Terminate may not.
    Error,
    /// A call returned fmi2Fatal: "it is not possible to call any other
    /// function for any of the FMU instances" (2.1.3), not even
    /// fmi2FreeInstance.
    Fatal,
}

#[derive(Debug, Clone, Default)]
pub struct InstanceOptions {
    /// `loggingOn` of fmi2Instantiate, and fmi2SetDebugLogging(all
    /// categories) when set.
    pub debug_logging: bool,
    /// Pass OK-status (debug) lines to `sink` too, not only warnings and
    /// errors.
    pub echo_debug: bool,
    /// Where log lines go as they come (they are kept in the instance's
    /// log either way); `None`: nowhere, the library prints nothing.
    pub sink: Option<LogSink>,
}

/// GUIDs of live instances of FMUs that may be instantiated only once per
/// process (`canBeInstantiatedOnlyOncePerProcess`).
static ONCE_PER_PROCESS: Mutex<Option<HashSet<String>>> = Mutex::new(None);

pub struct Instance {
    name: String,
    c_name: CString,
    component: fmi2Component,
    phase: Phase,
    /// Last communication point reached (None before initialization ends).
    time: Option<f64>,
    once_key: Option<String>,
    /// Saved FMU states by slot (`SavedState` is the index); NULL once
    /// freed.
    states: Vec<fmi2FMUstate>,
    live_states: usize,
    // Boxed: the FMU keeps both pointers until fmi2FreeInstance.
    _callbacks: Box<fmi2CallbackFunctions>,
    log: Box<InstanceLog>,
    // Last: dropped after the instance is freed.
    fmu: Arc<Fmu>,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

impl Instance {
    /// fmi2Instantiate (co-simulation, visible = false) with the FMU's GUID.
    pub fn new(fmu: Arc<Fmu>, name: &str, options: &InstanceOptions) -> Result<Self, Error> {
        let c_name = CString::new(name)
            .map_err(|_| Error::system(format!("instance name {name:?} contains NUL")))?;
        let once_key = if fmu.co_simulation.can_be_instantiated_only_once_per_process {
            let key = fmu.description.guid.clone();
            let mut live = ONCE_PER_PROCESS.lock().unwrap_or_else(|p| p.into_inner());
            if !live.get_or_insert_with(HashSet::new).insert(key.clone()) {
                return Err(Error::fmu(
                    &fmu.path,
                    format!(
                        "cannot create instance {name}: the FMU declares canBeInstantiatedOnlyOncePerProcess \
                         and an instance of it exists already (--isolate runs each instance in a process of its own)"
                    ),
                ));
            }
            Some(key)
        } else {
            None
        };
        let mut log = Box::new(InstanceLog::new(name, options.echo_debug));
        log.sink = options.sink.clone();
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(pneutronic_fmi2_logger),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: &*log as *const InstanceLog as *mut c_void,
        });
        let mut instance = Self {
            name: name.to_string(),
            c_name,
            component: std::ptr::null_mut(),
            phase: Phase::Instantiated,
            time: None,
            once_key,
            states: Vec::new(),
            live_states: 0,
            _callbacks: callbacks,
            log,
            fmu,
        };
        let guid = CString::new(instance.fmu.description.guid.as_str()).unwrap_or_default();
        let uri = CString::new(instance.fmu.resource_uri.as_str()).unwrap_or_default();
        let logging_on = if options.debug_logging {
            FMI2_TRUE
        } else {
            FMI2_FALSE
        };
        // SAFETY: every pointer lives for the call; callbacks and log live
        // until fmi2FreeInstance (Drop).
        instance.component = unsafe {
            (instance.fmu.functions().instantiate)(
                instance.c_name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &*instance._callbacks,
                FMI2_FALSE,
                logging_on,
            )
        };
        if instance.component.is_null() {
            return Err(Error::Call {
                instance: name.to_string(),
                function: "fmi2Instantiate",
                status: "NULL",
                time: None,
                detail: format!(
                    "{} refused to instantiate (GUID {}){}",
                    instance.fmu.path.display(),
                    instance.fmu.description.guid,
                    if instance.fmu.co_simulation.needs_execution_tool {
                        "; the FMU declares needsExecutionTool = true: the tool it was exported \
                         from must be installed (and licensed) on this machine"
                    } else {
                        ""
                    }
                ),
                log: instance.log.tail(LOG_LINES_IN_ERROR),
            });
        }
        if options.debug_logging {
            // SAFETY: the component was just created and is not NULL;
            // zero categories with a NULL array means all categories.
            let status = unsafe {
                (instance.fmu.functions().set_debug_logging)(
                    instance.component,
                    FMI2_TRUE,
                    0,
                    std::ptr::null(),
                )
            };
            instance.check("fmi2SetDebugLogging", status)?;
        }
        Ok(instance)
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    /// The raw `fmi2Component`, for callers that drive the FMU's
    /// functions ([`Fmu::functions`]) directly (the benchmark's baseline).
    pub fn component(&self) -> fmi2Component {
        self.component
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn log(&self) -> &InstanceLog {
        &self.log
    }

    /// A status other than OK/Warning becomes an error (and moves the
    /// instance to the Error or Fatal phase).
    #[inline]
    fn check(&mut self, function: &'static str, raw: c_int) -> Result<(), Error> {
        if raw == fmi2Status::OK as c_int || raw == fmi2Status::Warning as c_int {
            return Ok(());
        }
        Err(self.failure(function, raw, String::new()))
    }

    #[cold]
    fn failure(&mut self, function: &'static str, raw: c_int, detail: String) -> Error {
        let status = fmi2Status::from_raw(raw);
        self.phase = match status {
            Some(fmi2Status::Fatal) | None => Phase::Fatal,
            Some(fmi2Status::Discard) if function == "fmi2DoStep" => self.phase,
            _ => Phase::Error,
        };
        Error::Call {
            instance: self.name.clone(),
            function,
            status: status.map_or("an invalid status", |s| s.name()),
            time: self.time,
            detail: if status.is_none() {
                invalid_status_detail(raw, &detail)
            } else {
                detail
            },
            log: self.log.tail(LOG_LINES_IN_ERROR),
        }
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Error> {
        let f = self.fmu.functions().setup_experiment;
        // SAFETY: the component is live (freed only in Drop).
        let s = unsafe {
            f(
                self.component,
                tolerance.is_some() as c_int,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: the component is live (freed only in Drop).
        let s = unsafe { (self.fmu.functions().enter_initialization_mode)(self.component) };
        self.check("fmi2EnterInitializationMode", s)?;
        self.phase = Phase::InitializationMode;
        Ok(())
    }

    /// Leaves initialization; the instance is then at `start`.
    pub fn exit_initialization_mode(&mut self, start: f64) -> Result<(), Error> {
        // SAFETY: the component is live (freed only in Drop).
        let s = unsafe { (self.fmu.functions().exit_initialization_mode)(self.component) };
        self.check("fmi2ExitInitializationMode", s)?;
        self.phase = Phase::StepMode;
        self.time = Some(start);
        Ok(())
    }

    /// fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true unless a
    /// saved state is held, which the master may still go back to).
    /// fmi2Discard with fmi2Terminated = true is the FMU asking to end
    /// the simulation: [`Error::Terminated`] at its
    /// fmi2LastSuccessfulTime, the instance still in step mode (its values
    /// can be read, then fmi2Terminate). Any other Discard is an error:
    /// the master does not retry steps.
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        let no_rollback = if self.live_states == 0 {
            FMI2_TRUE
        } else {
            FMI2_FALSE
        };
        // SAFETY: the component is live (freed only in Drop).
        let s = unsafe { (self.fmu.functions().do_step)(self.component, t, h, no_rollback) };
        if s == fmi2Status::OK as c_int || s == fmi2Status::Warning as c_int {
            self.time = Some(t + h);
            return Ok(());
        }
        Err(self.step_failure(t, h, s))
    }

    #[cold]
    fn step_failure(&mut self, t: f64, h: f64, raw: c_int) -> Error {
        self.time = Some(t);
        // Shortest form: a huge time must not print as hundreds of digits.
        let real = fmi2::model_description::format_real;
        let mut detail = format!("step from t = {} to {}", real(t), real(t + h));
        if raw == fmi2Status::Discard as c_int {
            let (terminated, last) = self.discard_status();
            if terminated {
                // A time outside the step (or none) would put a row where
                // the FMU never was: the step's start is all that is known.
                let time = last.filter(|&l| l >= t && l <= t + h).unwrap_or(t);
                self.time = Some(time);
                return Error::Terminated {
                    instance: self.name.clone(),
                    time,
                };
            }
            // Inside the step, and the master kept a state to go back to
            // (it said so with noSetFMUStatePriorToCurrentPoint): an
            // event the master may step to.
            if let Some(time) = last.filter(|&l| l > t && l < t + h && self.live_states > 0) {
                self.time = Some(time);
                return Error::EndedEarly {
                    instance: self.name.clone(),
                    time,
                };
            }
            if let Some(last) = last {
                detail += &format!(", fmi2LastSuccessfulTime = {}", real(last));
            }
        } else if raw == fmi2Status::Pending as c_int {
            detail += ": fmi2Pending, but the master never asks for asynchronous steps";
        }
        self.failure("fmi2DoStep", raw, detail)
    }

    /// After a discarded step: fmi2Terminated, and fmi2LastSuccessfulTime
    /// if the FMU gives it.
    fn discard_status(&mut self) -> (bool, Option<f64>) {
        let f = self.fmu.functions();
        let mut terminated: c_int = 0;
        let mut last = f64::NAN;
        // SAFETY: the component is live; each status function writes one
        // value to the local it is given.
        let (t_ok, l_ok) = unsafe {
            (
                (f.get_boolean_status)(self.component, FMI2_TERMINATED, &mut terminated) == 0,
                (f.get_real_status)(self.component, FMI2_LAST_SUCCESSFUL_TIME, &mut last) == 0,
            )
        };
        (
            t_ok && terminated != 0,
            (l_ok && last.is_finite()).then_some(last),
        )
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        if vrs.len() != values.len() {
            return Err(length_mismatch(
                &self.name,
                "fmi2SetReal",
                vrs.len(),
                values.len(),
            ));
        }
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: the component is live (freed only in Drop); both
        // slices hold vrs.len() elements, as checked above.
        let s = unsafe {
            (self.fmu.functions().set_real)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetReal", s)
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error> {
        if vrs.len() != values.len() {
            return Err(length_mismatch(
                &self.name,
                "fmi2GetReal",
                vrs.len(),
                values.len(),
            ));
        }
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: the component is live (freed only in Drop); both
        // slices hold vrs.len() elements, as checked above.
        let s = unsafe {
            (self.fmu.functions().get_real)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetReal", s)
    }

    /// Integer and Enumeration variables (both `fmi2Integer` in C).
    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        if vrs.len() != values.len() {
            return Err(length_mismatch(
                &self.name,
                "fmi2SetInteger",
                vrs.len(),
                values.len(),
            ));
        }
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: the component is live (freed only in Drop); both
        // slices hold vrs.len() elements, as checked above.
        let s = unsafe {
            (self.fmu.functions().set_integer)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetInteger", s)
    }

    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Error> {
        if vrs.len() != values.len() {
            return Err(length_mismatch(
                &self.name,
                "fmi2GetInteger",
                vrs.len(),
                values.len(),
            ));
        }
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: the component is live (freed only in Drop); both
        // slices hold vrs.len() elements, as checked above.
        let s = unsafe {
            (self.fmu.functions().get_integer)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetInteger", s)
    }

    /// Booleans as `fmi2Boolean` (0 / 1).
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[c_int]) -> Result<(), Error> {
        if vrs.len() != values.len() {
            return Err(length_mismatch(
                &self.name,
                "fmi2SetBoolean",
                vrs.len(),
                values.len(),
            ));
        }
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: the component is live (freed only in Drop); both
        // slices hold vrs.len() elements, as checked above.
        let s = unsafe {
            (self.fmu.functions().set_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetBoolean", s)
    }

    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [c_int]) -> Result<(), Error> {
        if vrs.len() != values.len() {
            return Err(length_mismatch(
                &self.name,
                "fmi2GetBoolean",
                vrs.len(),
                values.len(),
            ));
        }
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: the component is live (freed only in Drop); both
        // slices hold vrs.len() elements, as checked above.
        let s = unsafe {
            (self.fmu.functions().get_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetBoolean", s)
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        if vrs.len() != values.len() {
            return Err(length_mismatch(
                &self.name,
                "fmi2SetString",
                vrs.len(),
                values.len(),
            ));
        }
        let owned: Vec<CString> = values
            .iter()
            .map(|v| CString::new(v.replace('\0', " ")).unwrap_or_default())
            .collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: the component is live; `ptrs` has vrs.len() pointers to
        // NUL-terminated strings that `owned` keeps alive for the call.
        let s = unsafe {
            (self.fmu.functions().set_string)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_ptr(),
            )
        };
        self.check("fmi2SetString", s)
    }

    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error> {
        let mut ptrs: Vec<fmi2String> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: the component is live; `ptrs` has room for vrs.len()
        // pointers, which the FMU fills.
        let s = unsafe {
            (self.fmu.functions().get_string)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_mut_ptr(),
            )
        };
        self.check("fmi2GetString", s)?;
        Ok(ptrs
            .iter()
            .map(|&p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: a non-NULL fmi2String from fmi2GetString is
                    // NUL-terminated and valid until the next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect())
    }

    /// The checks of the two derivative calls: three equal lengths, and
    /// what the FMU declares.
    fn derivative_call(
        &self,
        function: &'static str,
        lengths: (usize, usize, usize),
        orders: &[i32],
    ) -> Result<(), Error> {
        let (vrs, n_orders, values) = lengths;
        if n_orders != vrs || values != vrs {
            return Err(Error::system(format!(
                "instance {}: {function} called with {vrs} value reference(s), {n_orders} order(s) and {values} value(s); not called",
                self.name
            )));
        }
        let cs = &self.fmu.co_simulation;
        let (declared, limit) = if function == "fmi2SetRealInputDerivatives" {
            (
                cs.can_interpolate_inputs,
                "canInterpolateInputs is not true",
            )
        } else {
            (
                orders
                    .iter()
                    .all(|&k| k >= 1 && k as u32 <= cs.max_output_derivative_order),
                "an order is outside 1 ..= maxOutputDerivativeOrder",
            )
        };
        if !declared {
            return Err(Error::fmu(
                &self.fmu.path,
                format!(
                    "instance {}: {function} not called: {limit} (maxOutputDerivativeOrder = {}, orders {orders:?})",
                    self.name, cs.max_output_derivative_order
                ),
            ));
        }
        Ok(())
    }

    /// fmi2SetRealInputDerivatives (see [`crate::Simulator`]).
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Error> {
        const F: &str = "fmi2SetRealInputDerivatives";
        self.derivative_call(F, (vrs.len(), orders.len(), values.len()), orders)?;
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: the component is live; the three slices hold vrs.len()
        // elements each, as checked above.
        let s = unsafe {
            (self.fmu.functions().set_real_input_derivatives)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_ptr(),
            )
        };
        self.check(F, s)
    }

    /// fmi2GetRealOutputDerivatives (see [`crate::Simulator`]).
    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), Error> {
        const F: &str = "fmi2GetRealOutputDerivatives";
        self.derivative_call(F, (vrs.len(), orders.len(), values.len()), orders)?;
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: as in set_real_input_derivatives; the FMU writes
        // vrs.len() values.
        let s = unsafe {
            (self.fmu.functions().get_real_output_derivatives)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_mut_ptr(),
            )
        };
        self.check(F, s)
    }

    fn require_states(&self, function: &'static str) -> Result<(), Error> {
        if self.fmu.co_simulation.can_get_and_set_fmu_state {
            return Ok(());
        }
        Err(Error::fmu(
            &self.fmu.path,
            format!(
                "instance {}: {function} needs canGetAndSetFMUstate, which the FMU does not declare",
                self.name
            ),
        ))
    }

    /// fmi2GetFMUstate: save the instance's state.
    pub fn get_state(&mut self) -> Result<SavedState, Error> {
        self.require_states("fmi2GetFMUstate")?;
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: the component is live; the FMU writes one pointer.
        let s = unsafe { (self.fmu.functions().get_fmu_state)(self.component, &mut state) };
        self.check("fmi2GetFMUstate", s)?;
        if state.is_null() {
            return Err(self.failure(
                "fmi2GetFMUstate",
                fmi2Status::Error as c_int,
                "the FMU returned a NULL state".into(),
            ));
        }
        self.states.push(state);
        self.live_states += 1;
        Ok(SavedState(self.states.len() - 1))
    }

    fn saved(&self, function: &'static str, state: &SavedState) -> Result<fmi2FMUstate, Error> {
        match self.states.get(state.0) {
            Some(p) if !p.is_null() => Ok(*p),
            _ => Err(Error::system(format!(
                "instance {}: {function}: state {} was freed or not saved by this instance",
                self.name, state.0
            ))),
        }
    }

    /// fmi2SetFMUstate: go back to a saved state (it stays saved).
    pub fn set_state(&mut self, state: &SavedState) -> Result<(), Error> {
        let p = self.saved("fmi2SetFMUstate", state)?;
        // SAFETY: the component is live; `p` came from its own
        // fmi2GetFMUstate and was not freed.
        let s = unsafe { (self.fmu.functions().set_fmu_state)(self.component, p) };
        self.check("fmi2SetFMUstate", s)
    }

    /// fmi2FreeFMUstate.
    pub fn free_state(&mut self, state: SavedState) -> Result<(), Error> {
        let mut p = self.saved("fmi2FreeFMUstate", &state)?;
        // SAFETY: as in set_state; the slot is cleared so it is freed once.
        let s = unsafe { (self.fmu.functions().free_fmu_state)(self.component, &mut p) };
        self.states[state.0] = std::ptr::null_mut();
        self.live_states -= 1;
        self.check("fmi2FreeFMUstate", s)
    }

    /// fmi2Terminate, for an instance that reached step mode.
    pub fn terminate(&mut self) -> Result<(), Error> {
        // SAFETY: the component is live (freed only in Drop).
        let s = unsafe { (self.fmu.functions().terminate)(self.component) };
        self.check("fmi2Terminate", s)?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// What [`Drop`] will do, for reports: the calls the standard still
    /// allows in the current phase.
    pub fn cleanup_plan(&self) -> &'static str {
        match self.phase {
            Phase::StepMode => "terminated and freed",
            // fmi2Terminate is allowed only once initialized (4.2.4).
            Phase::Instantiated | Phase::InitializationMode | Phase::Terminated | Phase::Error => {
                "freed"
            }
            Phase::Fatal => "abandoned without further calls (fmi2Fatal)",
        }
    }
}

impl Drop for Instance {
    /// Clean up as the standard allows: fmi2Terminate if the instance is
    /// initialized (step mode), then fmi2FreeInstance, except after
    /// fmi2Fatal, when no call at all is allowed (the memory is lost).
    fn drop(&mut self) {
        if !self.component.is_null() {
            let f = self.fmu.functions();
            if self.phase != Phase::Fatal {
                for p in self.states.iter_mut().filter(|p| !p.is_null()) {
                    // SAFETY: a state of this live component, not freed yet.
                    unsafe { (f.free_fmu_state)(self.component, p) };
                }
            }
            match self.phase {
                Phase::Fatal => {}
                Phase::Instantiated
                | Phase::InitializationMode
                | Phase::Terminated
                | Phase::Error => {
                    // SAFETY: the component is live and freed exactly once
                    // here (set to NULL below); no call at all after Fatal.
                    unsafe { (f.free_instance)(self.component) }
                }
                Phase::StepMode => {
                    // SAFETY: as above; fmi2Terminate is allowed in step
                    // mode, before the instance is freed.
                    unsafe {
                        (f.terminate)(self.component);
                        (f.free_instance)(self.component);
                    }
                }
            }
            self.component = std::ptr::null_mut();
        }
        if let Some(key) = self.once_key.take() {
            if let Some(live) = ONCE_PER_PROCESS
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .as_mut()
            {
                live.remove(&key);
            }
        }
    }
}

/// What to say of a status value outside fmi2Status, before whatever else
/// the call had to say (joined by "; ", never run together).
fn invalid_status_detail(raw: c_int, detail: &str) -> String {
    let mut text = format!("status value {raw} is not an fmi2Status (0 to 5)");
    if !detail.is_empty() {
        text.push_str("; ");
        text.push_str(detail.trim_start_matches([':', ';', ' ']));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::invalid_status_detail;

    #[test]
    fn an_invalid_status_is_named_and_kept_apart_from_the_calls_detail() {
        assert_eq!(
            invalid_status_detail(7, ""),
            "status value 7 is not an fmi2Status (0 to 5)"
        );
        assert_eq!(
            invalid_status_detail(-1, "step from t = 0.1 s"),
            "status value -1 is not an fmi2Status (0 to 5); step from t = 0.1 s"
        );
    }
}
