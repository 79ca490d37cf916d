//! One call sequence against one FMU, through its C functions, checked
//! call by call.
//!
//! The calls are a table ([`CALLS`]): a name, a weight and a function
//! that draws its arguments, calls the FMU and checks the answer. A new
//! FMI function (the Model Exchange ones, say) is one more entry.

use std::ffi::{c_char, c_int, c_void, CString};
use std::io::Write;

use fmi2::c_api::*;
use fmi2::model_description::Causality;
use pneutronic::import::{Functions, InstanceLog};
use pneutronic::Fmu;

use crate::mirror::{allowed, State, States};
use crate::rng::Rng;
use crate::values::{self, Variables};

extern "C" {
    /// The master's variadic logger (its C shim, `logger.c`, linked in
    /// with the `pneutronic` crate): an FMU gets the same logger as in a
    /// real run, and formats its messages through it.
    fn pneutronic_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// What broke an invariant; ends the FMU's run with the seed printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Violation {
    /// fmi2Fatal: the FMU caught a panic of its own code.
    Fatal,
    /// A status outside the enum, or fmi2Pending from a synchronous FMU.
    BadStatus,
    /// A NaN or infinity read under fmi2OK or fmi2Warning.
    NonFinite,
    /// A damaged serialized state deserialized with fmi2OK.
    TamperedAccepted,
    /// A call allowed in no state the instance can be in answered other
    /// than fmi2Error.
    WrongStateAccepted,
    /// fmi2Instantiate with a wrong GUID returned an instance, or with the
    /// right one returned none.
    Instantiate,
    /// A state the FMU serialized itself, handed back intact, refused.
    RoundTripRefused,
}

#[derive(Debug, Clone, Default)]
pub struct Counts {
    pub calls: u64,
    pub errors: u64,
    pub discards: u64,
}

/// A saved FMU state and the states the instance may have been in when
/// it was taken.
struct Slot {
    ptr: fmi2FMUstate,
    taken_in: States,
}

const SLOTS: usize = 3;

pub struct Driver<'a> {
    fmu: &'a Fmu,
    f: &'a Functions,
    vars: &'a Variables,
    rng: Rng,
    trace: Option<&'a mut dyn Write>,
    c: fmi2Component,
    /// The states the instance may be in now.
    now: States,
    /// The last communication point, as the host computes it.
    time: f64,
    stop: Option<f64>,
    step: f64,
    slots: Vec<Option<Slot>>,
    pub counts: Counts,
    guid: CString,
    name: CString,
    callbacks: Box<fmi2CallbackFunctions>,
    _log: Box<InstanceLog>,
}

pub type Checked = Result<(), (Violation, String)>;

fn fail(v: Violation, message: String) -> Checked {
    Err((v, message))
}

/// One FMI function as the fuzzer calls it.
pub struct Call {
    pub name: &'static str,
    /// Relative frequency in a sequence.
    pub weight: u32,
    pub run: fn(&mut Driver) -> Checked,
}

/// Every co-simulation function but instantiate and free, which open and
/// close each sequence (fmi2FreeInstance also ends one early, from here).
pub const CALLS: &[Call] = &[
    Call {
        name: "fmi2GetTypesPlatform",
        weight: 1,
        run: |d| d.types_platform(),
    },
    Call {
        name: "fmi2SetDebugLogging",
        weight: 2,
        run: |d| d.set_debug_logging(),
    },
    Call {
        name: "fmi2SetupExperiment",
        weight: 3,
        run: |d| d.setup_experiment(),
    },
    Call {
        name: "fmi2EnterInitializationMode",
        weight: 4,
        run: |d| d.enter_initialization_mode(),
    },
    Call {
        name: "fmi2ExitInitializationMode",
        weight: 4,
        run: |d| d.exit_initialization_mode(),
    },
    Call {
        name: "fmi2Terminate",
        weight: 2,
        run: |d| d.terminate(),
    },
    Call {
        name: "fmi2Reset",
        weight: 2,
        run: |d| d.reset(),
    },
    Call {
        name: "fmi2GetReal",
        weight: 10,
        run: |d| d.get_real(),
    },
    Call {
        name: "fmi2GetInteger",
        weight: 3,
        run: |d| d.get_integer(),
    },
    Call {
        name: "fmi2GetBoolean",
        weight: 3,
        run: |d| d.get_boolean(),
    },
    Call {
        name: "fmi2GetString",
        weight: 1,
        run: |d| d.get_string(),
    },
    Call {
        name: "fmi2SetReal",
        weight: 10,
        run: |d| d.set_real(),
    },
    Call {
        name: "fmi2SetInteger",
        weight: 3,
        run: |d| d.set_integer(),
    },
    Call {
        name: "fmi2SetBoolean",
        weight: 3,
        run: |d| d.set_boolean(),
    },
    Call {
        name: "fmi2SetString",
        weight: 1,
        run: |d| d.set_string(),
    },
    Call {
        name: "fmi2GetFMUstate",
        weight: 4,
        run: |d| d.get_fmu_state(),
    },
    Call {
        name: "fmi2SetFMUstate",
        weight: 4,
        run: |d| d.set_fmu_state(),
    },
    Call {
        name: "fmi2FreeFMUstate",
        weight: 2,
        run: |d| d.free_fmu_state(),
    },
    Call {
        name: "fmi2SerializeFMUstate",
        weight: 4,
        run: |d| d.serialize_round_trip(),
    },
    Call {
        name: "fmi2GetDirectionalDerivative",
        weight: 1,
        run: |d| d.directional_derivative(),
    },
    Call {
        name: "fmi2SetRealInputDerivatives",
        weight: 3,
        run: |d| d.set_input_derivatives(),
    },
    Call {
        name: "fmi2GetRealOutputDerivatives",
        weight: 3,
        run: |d| d.get_output_derivatives(),
    },
    Call {
        name: "fmi2DoStep",
        weight: 25,
        run: |d| d.do_step(),
    },
    Call {
        name: "fmi2CancelStep",
        weight: 1,
        run: |d| d.cancel_step(),
    },
    Call {
        name: "fmi2GetStatus",
        weight: 2,
        run: |d| d.get_status(),
    },
    Call {
        name: "fmi2FreeInstance",
        weight: 1,
        run: |d| d.free_instance_early(),
    },
];

impl<'a> Driver<'a> {
    pub fn new(
        fmu: &'a Fmu,
        vars: &'a Variables,
        seed: u64,
        trace: Option<&'a mut dyn Write>,
    ) -> Self {
        let log = Box::new(InstanceLog::new("fuzzed", false));
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(pneutronic_fmi2_logger),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: &*log as *const InstanceLog as *mut c_void,
        });
        let step = fmu
            .description
            .default_experiment
            .as_ref()
            .and_then(|d| d.step_size)
            .unwrap_or(1e-3);
        Self {
            fmu,
            f: fmu.functions(),
            vars,
            rng: Rng::new(seed),
            trace,
            c: std::ptr::null_mut(),
            now: States::NONE,
            time: 0.0,
            stop: None,
            step,
            slots: (0..SLOTS).map(|_| None).collect(),
            counts: Counts::default(),
            guid: CString::new(fmu.description.guid.clone()).expect("a GUID has no NUL"),
            name: CString::new("fuzzed").unwrap(),
            callbacks,
            _log: log,
        }
    }

    fn say(&mut self, line: std::fmt::Arguments) {
        if let Some(t) = self.trace.as_mut() {
            let _ = writeln!(t, "{line}");
            let _ = t.flush();
        }
    }

    /// Count a call and check its status: a valid one, never Fatal, and
    /// fmi2Error when the call is allowed in no state the instance can be
    /// in. Returns the status.
    fn answer(
        &mut self,
        name: &str,
        raw: c_int,
        allowed: States,
    ) -> Result<fmi2Status, (Violation, String)> {
        self.counts.calls += 1;
        let status = fmi2Status::from_raw(raw);
        self.say(format_args!(
            "  -> {}",
            status.map_or("(invalid)", |s| s.name())
        ));
        let Some(status) = status else {
            return Err((
                Violation::BadStatus,
                format!("{name} returned {raw}, no fmi2Status"),
            ));
        };
        match status {
            fmi2Status::Error => self.counts.errors += 1,
            fmi2Status::Discard => self.counts.discards += 1,
            fmi2Status::Fatal => {
                self.now = States::one(State::Fatal);
                return Err((Violation::Fatal, format!("{name} returned fmi2Fatal")));
            }
            fmi2Status::Pending => {
                return Err((Violation::BadStatus, format!("{name} returned fmi2Pending")))
            }
            _ => {}
        }
        if !self.now.meets(allowed) && status != fmi2Status::Error {
            return Err((
                Violation::WrongStateAccepted,
                format!(
                    "{name} in states {} (allowed in {allowed}) answered {}",
                    self.now,
                    status.name()
                ),
            ));
        }
        Ok(status)
    }

    fn ok(s: fmi2Status) -> bool {
        matches!(s, fmi2Status::OK | fmi2Status::Warning)
    }

    /// The whole sequence: instantiate, the calls, free.
    pub fn run(&mut self, max_calls: usize) -> Checked {
        if self.rng.chance(0.05) {
            self.instantiate_with_wrong_guid()?;
        }
        self.instantiate()?;
        // Most sequences get through initialization, so that the stepping
        // states are fuzzed as much as the early ones.
        if self.rng.chance(0.75) {
            for _ in 0..self.rng.below(4) {
                self.set_any()?;
            }
            self.setup_experiment()?;
            self.enter_initialization_mode()?;
            for _ in 0..self.rng.below(3) {
                self.set_any()?;
            }
            self.exit_initialization_mode()?;
        }
        let total: u32 = CALLS.iter().map(|c| c.weight).sum();
        let n = 1 + self.rng.below(max_calls);
        for _ in 0..n {
            if self.c.is_null() {
                break;
            }
            let mut roll = self.rng.below(total as usize) as u32;
            let call = CALLS
                .iter()
                .find(|c| {
                    if roll < c.weight {
                        true
                    } else {
                        roll -= c.weight;
                        false
                    }
                })
                .expect("the roll is below the total weight");
            (call.run)(self)?;
        }
        self.finish();
        Ok(())
    }

    /// Free what is left: saved states, then the instance.
    pub fn finish(&mut self) {
        if self.c.is_null() {
            return;
        }
        for i in 0..SLOTS {
            if let Some(slot) = self.slots[i].take() {
                let mut p = slot.ptr;
                // SAFETY: `p` came from this instance's fmi2GetFMUstate or
                // fmi2DeSerializeFMUstate and was not freed (a slot is
                // emptied when a free succeeds).
                unsafe { (self.f.free_fmu_state)(self.c, &mut p) };
            }
        }
        self.say(format_args!("fmi2FreeInstance"));
        // SAFETY: `c` is the live instance of this sequence; it is not
        // used again (set to NULL).
        unsafe { (self.f.free_instance)(self.c) };
        self.c = std::ptr::null_mut();
    }

    fn instantiate_raw(&mut self, guid: &CString, logging_on: bool) -> fmi2Component {
        self.counts.calls += 1;
        let resources = CString::new(self.fmu.resource_uri.clone()).unwrap_or_default();
        // SAFETY: every string is NUL-terminated and outlives the call; the
        // callbacks and the log they point to live as long as the driver,
        // which frees the instance before it is dropped.
        unsafe {
            (self.f.instantiate)(
                self.name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                &*self.callbacks,
                FMI2_FALSE,
                if logging_on { FMI2_TRUE } else { FMI2_FALSE },
            )
        }
    }

    fn instantiate_with_wrong_guid(&mut self) -> Checked {
        self.say(format_args!("fmi2Instantiate(wrong GUID)"));
        let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
        let c = self.instantiate_raw(&wrong, false);
        if !c.is_null() {
            // SAFETY: the instance just returned, freed once.
            unsafe { (self.f.free_instance)(c) };
            return fail(
                Violation::Instantiate,
                "a wrong GUID was instantiated".into(),
            );
        }
        Ok(())
    }

    fn instantiate(&mut self) -> Checked {
        let logging_on = self.rng.chance(0.3);
        self.say(format_args!("fmi2Instantiate(loggingOn = {logging_on})"));
        let guid = self.guid.clone();
        self.c = self.instantiate_raw(&guid, logging_on);
        if self.c.is_null() {
            return fail(
                Violation::Instantiate,
                "fmi2Instantiate returned NULL".into(),
            );
        }
        self.now = States::one(State::Instantiated);
        self.time = 0.0;
        self.stop = None;
        Ok(())
    }

    /// A parameter or input of any type, as a host sets up a run.
    fn set_any(&mut self) -> Checked {
        match self.rng.below(4) {
            0 | 1 => self.set_real(),
            2 => self.set_integer(),
            _ => self.set_boolean(),
        }
    }

    // ---- the calls -------------------------------------------------------

    fn types_platform(&mut self) -> Checked {
        self.counts.calls += 1;
        // SAFETY: takes nothing, returns a static string.
        let p = unsafe { (self.f.get_types_platform)() };
        if p.is_null() {
            return fail(
                Violation::BadStatus,
                "fmi2GetTypesPlatform returned NULL".into(),
            );
        }
        Ok(())
    }

    fn set_debug_logging(&mut self) -> Checked {
        let on = self.rng.chance(0.5);
        let pool = [
            c"logAll".as_ptr(),
            c"logStatusError".as_ptr(),
            c"noSuchCategory".as_ptr(),
            c"logEvents".as_ptr(),
        ];
        let n = self.rng.below(3);
        let cats: Vec<*const c_char> = (0..n).map(|_| *self.rng.pick(&pool)).collect();
        self.say(format_args!(
            "fmi2SetDebugLogging(on = {on}, {n} categories)"
        ));
        // SAFETY: `cats` holds n pointers to static C strings.
        let raw =
            unsafe { (self.f.set_debug_logging)(self.c, on as fmi2Boolean, n, cats.as_ptr()) };
        self.answer("fmi2SetDebugLogging", raw, allowed::SET_DEBUG_LOGGING)?;
        Ok(())
    }

    fn setup_experiment(&mut self) -> Checked {
        let tol_defined = self.rng.chance(0.5);
        let tol = *self.rng.pick(&[1e-6, 1e-4, 0.0, -1.0, f64::NAN, 1e-12]);
        let start = *self.rng.pick(&[0.0, 0.0, 0.0, 1.5, -2.0, f64::NAN]);
        let stop_defined = self.rng.chance(0.4);
        let stop = start + *self.rng.pick(&[1.0, 0.01, 0.0, -1.0, f64::INFINITY]);
        self.say(format_args!(
            "fmi2SetupExperiment(tol = {}, start = {start:?}, stop = {})",
            if tol_defined {
                format!("{tol:?}")
            } else {
                "-".into()
            },
            if stop_defined {
                format!("{stop:?}")
            } else {
                "-".into()
            }
        ));
        // SAFETY: plain values.
        let raw = unsafe {
            (self.f.setup_experiment)(
                self.c,
                tol_defined as fmi2Boolean,
                tol,
                start,
                stop_defined as fmi2Boolean,
                stop,
            )
        };
        let s = self.answer("fmi2SetupExperiment", raw, allowed::SETUP_EXPERIMENT)?;
        if Self::ok(s) {
            self.time = start;
            self.stop = stop_defined.then_some(stop);
        }
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Checked {
        self.say(format_args!("fmi2EnterInitializationMode"));
        // SAFETY: the live instance.
        let raw = unsafe { (self.f.enter_initialization_mode)(self.c) };
        if Self::ok(self.answer(
            "fmi2EnterInitializationMode",
            raw,
            allowed::ENTER_INITIALIZATION_MODE,
        )?) {
            self.now = States::one(State::InitializationMode);
        }
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Checked {
        self.say(format_args!("fmi2ExitInitializationMode"));
        // SAFETY: the live instance.
        let raw = unsafe { (self.f.exit_initialization_mode)(self.c) };
        let s = self.answer(
            "fmi2ExitInitializationMode",
            raw,
            allowed::EXIT_INITIALIZATION_MODE,
        )?;
        if Self::ok(s) {
            self.now = States::one(State::StepComplete);
        } else if s == fmi2Status::Error && self.now.meets(allowed::EXIT_INITIALIZATION_MODE) {
            // Refused parameters: the standard says Error, an FMU may keep
            // initialization mode open for a correction.
            self.now = self.now.with(State::Error);
        }
        Ok(())
    }

    fn terminate(&mut self) -> Checked {
        self.say(format_args!("fmi2Terminate"));
        // SAFETY: the live instance.
        let raw = unsafe { (self.f.terminate)(self.c) };
        if Self::ok(self.answer("fmi2Terminate", raw, allowed::TERMINATE)?) {
            self.now = States::one(State::Terminated);
        }
        Ok(())
    }

    fn reset(&mut self) -> Checked {
        self.say(format_args!("fmi2Reset"));
        // SAFETY: the live instance.
        let raw = unsafe { (self.f.reset)(self.c) };
        if Self::ok(self.answer("fmi2Reset", raw, allowed::RESET)?) {
            self.now = States::one(State::Instantiated);
            self.time = 0.0;
            self.stop = None;
        }
        Ok(())
    }

    fn pick_vrs(
        &mut self,
        kind: Kind,
    ) -> Vec<(u32, Option<fmi2::model_description::ScalarVariable>)> {
        let vars = self.vars;
        let list = match kind {
            Kind::Real => &vars.reals,
            Kind::Integer => &vars.integers,
            Kind::Boolean => &vars.booleans,
            Kind::String => &vars.reals,
        };
        values::vrs(&mut self.rng, vars, list)
            .into_iter()
            .map(|(vr, v)| (vr, v.cloned()))
            .collect()
    }

    /// Sometimes a NULL array with n > 0: the FMU must refuse, not read.
    fn null_arrays(&mut self, n: usize) -> bool {
        n > 0 && self.rng.chance(0.03)
    }

    fn get_real(&mut self) -> Checked {
        let picked = self.pick_vrs(Kind::Real);
        let vrs: Vec<u32> = picked.iter().map(|p| p.0).collect();
        let mut out = vec![0.0f64; vrs.len()];
        let null = self.null_arrays(vrs.len());
        self.say(format_args!(
            "fmi2GetReal({vrs:?}{})",
            if null { ", NULL" } else { "" }
        ));
        let vp = if null { std::ptr::null() } else { vrs.as_ptr() };
        // SAFETY: `vrs` and `out` have vrs.len() elements (or vp is NULL,
        // which the FMU must check).
        let raw = unsafe { (self.f.get_real)(self.c, vp, vrs.len(), out.as_mut_ptr()) };
        let s = self.answer("fmi2GetReal", raw, allowed::GET)?;
        if Self::ok(s) {
            for (vr, v) in vrs.iter().zip(&out) {
                if !v.is_finite() {
                    return fail(
                        Violation::NonFinite,
                        format!("fmi2GetReal of {vr} gave {v} under {}", s.name()),
                    );
                }
            }
        }
        Ok(())
    }

    fn get_integer(&mut self) -> Checked {
        let vrs: Vec<u32> = self.pick_vrs(Kind::Integer).iter().map(|p| p.0).collect();
        let mut out = vec![0; vrs.len()];
        self.say(format_args!("fmi2GetInteger({vrs:?})"));
        // SAFETY: arrays of vrs.len() elements.
        let raw =
            unsafe { (self.f.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.answer("fmi2GetInteger", raw, allowed::GET)?;
        Ok(())
    }

    fn get_boolean(&mut self) -> Checked {
        let vrs: Vec<u32> = self.pick_vrs(Kind::Boolean).iter().map(|p| p.0).collect();
        let mut out = vec![0; vrs.len()];
        self.say(format_args!("fmi2GetBoolean({vrs:?})"));
        // SAFETY: arrays of vrs.len() elements.
        let raw =
            unsafe { (self.f.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.answer("fmi2GetBoolean", raw, allowed::GET)?;
        Ok(())
    }

    fn get_string(&mut self) -> Checked {
        let vrs: Vec<u32> = self.pick_vrs(Kind::String).iter().map(|p| p.0).collect();
        let mut out: Vec<fmi2String> = vec![std::ptr::null(); vrs.len()];
        self.say(format_args!("fmi2GetString({vrs:?})"));
        // SAFETY: arrays of vrs.len() elements.
        let raw = unsafe { (self.f.get_string)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.answer("fmi2GetString", raw, allowed::GET)?;
        Ok(())
    }

    fn set_real(&mut self) -> Checked {
        let picked = self.pick_vrs(Kind::Real);
        let vrs: Vec<u32> = picked.iter().map(|p| p.0).collect();
        let vals: Vec<f64> = picked
            .iter()
            .map(|p| values::real(&mut self.rng, p.1.as_ref()))
            .collect();
        let null = self.null_arrays(vrs.len());
        self.say(format_args!(
            "fmi2SetReal({vrs:?}, {vals:?}{})",
            if null { ", NULL" } else { "" }
        ));
        let vp = if null {
            std::ptr::null()
        } else {
            vals.as_ptr()
        };
        // SAFETY: arrays of vrs.len() elements (or a NULL the FMU checks).
        let raw = unsafe { (self.f.set_real)(self.c, vrs.as_ptr(), vrs.len(), vp) };
        self.answer("fmi2SetReal", raw, allowed::SET)?;
        Ok(())
    }

    fn set_integer(&mut self) -> Checked {
        let picked = self.pick_vrs(Kind::Integer);
        let vrs: Vec<u32> = picked.iter().map(|p| p.0).collect();
        let vals: Vec<i32> = picked
            .iter()
            .map(|p| values::integer(&mut self.rng, p.1.as_ref()))
            .collect();
        self.say(format_args!("fmi2SetInteger({vrs:?}, {vals:?})"));
        // SAFETY: arrays of vrs.len() elements.
        let raw = unsafe { (self.f.set_integer)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) };
        self.answer("fmi2SetInteger", raw, allowed::SET)?;
        Ok(())
    }

    fn set_boolean(&mut self) -> Checked {
        let vrs: Vec<u32> = self.pick_vrs(Kind::Boolean).iter().map(|p| p.0).collect();
        let vals: Vec<i32> = vrs.iter().map(|_| values::boolean(&mut self.rng)).collect();
        self.say(format_args!("fmi2SetBoolean({vrs:?}, {vals:?})"));
        // SAFETY: arrays of vrs.len() elements.
        let raw = unsafe { (self.f.set_boolean)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) };
        self.answer("fmi2SetBoolean", raw, allowed::SET)?;
        Ok(())
    }

    fn set_string(&mut self) -> Checked {
        let vrs: Vec<u32> = self.pick_vrs(Kind::String).iter().map(|p| p.0).collect();
        let vals: Vec<fmi2String> = vrs.iter().map(|_| c"text".as_ptr()).collect();
        self.say(format_args!("fmi2SetString({vrs:?})"));
        // SAFETY: arrays of vrs.len() elements, static C strings.
        let raw = unsafe { (self.f.set_string)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) };
        self.answer("fmi2SetString", raw, allowed::SET)?;
        Ok(())
    }

    fn get_fmu_state(&mut self) -> Checked {
        let i = self.rng.below(SLOTS);
        // Into an existing state (the standard's reuse) or a new one.
        let mut p = self.slots[i]
            .as_ref()
            .map_or(std::ptr::null_mut(), |s| s.ptr);
        self.say(format_args!(
            "fmi2GetFMUstate(slot {i}{})",
            if p.is_null() { "" } else { ", reused" }
        ));
        // SAFETY: `p` is NULL or a live state of this instance.
        let raw = unsafe { (self.f.get_fmu_state)(self.c, &mut p) };
        let s = self.answer("fmi2GetFMUstate", raw, allowed::FMU_STATE)?;
        if Self::ok(s) && !p.is_null() {
            self.slots[i] = Some(Slot {
                ptr: p,
                taken_in: self.now,
            });
        }
        Ok(())
    }

    fn set_fmu_state(&mut self) -> Checked {
        let i = self.rng.below(SLOTS);
        let Some((p, taken_in)) = self.slots[i].as_ref().map(|s| (s.ptr, s.taken_in)) else {
            return Ok(());
        };
        self.say(format_args!("fmi2SetFMUstate(slot {i})"));
        // SAFETY: a live state of this instance.
        let raw = unsafe { (self.f.set_fmu_state)(self.c, p) };
        if Self::ok(self.answer("fmi2SetFMUstate", raw, allowed::FMU_STATE)?) {
            self.now = taken_in;
            // The communication point of the state is not known here; the
            // next step asks for it by fmi2GetRealStatus.
            self.time = self.last_successful_time().unwrap_or(self.time);
        }
        Ok(())
    }

    fn last_successful_time(&mut self) -> Option<f64> {
        let mut t = f64::NAN;
        // SAFETY: `t` is a writable f64.
        let raw = unsafe { (self.f.get_real_status)(self.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) };
        (raw == fmi2Status::OK as c_int && t.is_finite()).then_some(t)
    }

    fn free_fmu_state(&mut self) -> Checked {
        let i = self.rng.below(SLOTS);
        let mut p = self.slots[i]
            .as_ref()
            .map_or(std::ptr::null_mut(), |s| s.ptr);
        self.say(format_args!(
            "fmi2FreeFMUstate(slot {i}{})",
            if p.is_null() { ", NULL" } else { "" }
        ));
        // SAFETY: `p` is NULL or a live state of this instance.
        let raw = unsafe { (self.f.free_fmu_state)(self.c, &mut p) };
        self.answer("fmi2FreeFMUstate", raw, allowed::FREE)?;
        if p.is_null() {
            self.slots[i] = None;
        }
        Ok(())
    }

    /// Size, serialize, maybe damage, deserialize into a new slot.
    fn serialize_round_trip(&mut self) -> Checked {
        let i = self.rng.below(SLOTS);
        let Some((p, taken_in)) = self.slots[i].as_ref().map(|s| (s.ptr, s.taken_in)) else {
            return Ok(());
        };
        let mut size = 0usize;
        self.say(format_args!("fmi2SerializedFMUstateSize(slot {i})"));
        // SAFETY: a live state, a writable size.
        let raw = unsafe { (self.f.serialized_fmu_state_size)(self.c, p, &mut size) };
        if !Self::ok(self.answer("fmi2SerializedFMUstateSize", raw, allowed::FMU_STATE)?) {
            return Ok(());
        }
        let mut bytes = vec![0 as fmi2Byte; size];
        // Sometimes a buffer too small: refused, not overrun.
        let given = if size > 0 && self.rng.chance(0.05) {
            size - 1
        } else {
            size
        };
        self.say(format_args!(
            "fmi2SerializeFMUstate(slot {i}, {given} of {size} bytes)"
        ));
        // SAFETY: `bytes` has `size` >= `given` writable bytes.
        let raw = unsafe { (self.f.serialize_fmu_state)(self.c, p, bytes.as_mut_ptr(), given) };
        let s = self.answer("fmi2SerializeFMUstate", raw, allowed::FMU_STATE)?;
        if given < size {
            if Self::ok(s) {
                return fail(
                    Violation::WrongStateAccepted,
                    format!("fmi2SerializeFMUstate wrote {size} bytes into {given}"),
                );
            }
            return Ok(());
        }
        if !Self::ok(s) {
            return Ok(());
        }
        let tamper = self.rng.below(8);
        let what = match tamper {
            0 if !bytes.is_empty() => {
                let at = self.rng.below(bytes.len());
                bytes[at] ^= 1 << self.rng.below(8);
                format!("byte {at} flipped")
            }
            1 if !bytes.is_empty() => {
                let keep = self.rng.below(bytes.len());
                bytes.truncate(keep);
                format!("cut to {keep} bytes")
            }
            2 => {
                bytes.push(0);
                "one byte appended".into()
            }
            _ => String::new(),
        };
        let tampered = !what.is_empty();
        let mut q: fmi2FMUstate = std::ptr::null_mut();
        self.say(format_args!(
            "fmi2DeSerializeFMUstate({} bytes{}{what})",
            bytes.len(),
            if tampered { ", " } else { "" }
        ));
        // SAFETY: `bytes` has bytes.len() readable bytes; `q` is writable.
        let raw =
            unsafe { (self.f.de_serialize_fmu_state)(self.c, bytes.as_ptr(), bytes.len(), &mut q) };
        let s = self.answer("fmi2DeSerializeFMUstate", raw, allowed::FMU_STATE)?;
        if !tampered && s == fmi2Status::Error && self.now.within(allowed::FMU_STATE) {
            return fail(
                Violation::RoundTripRefused,
                "its own serialized state, intact, was refused".into(),
            );
        }
        if Self::ok(s) {
            if tampered {
                return fail(
                    Violation::TamperedAccepted,
                    format!("a serialized state ({what}) was accepted"),
                );
            }
            // Into a free slot, or freed at once.
            match self.slots.iter().position(Option::is_none) {
                Some(j) => self.slots[j] = Some(Slot { ptr: q, taken_in }),
                None => {
                    // SAFETY: the state just made, freed once.
                    unsafe { (self.f.free_fmu_state)(self.c, &mut q) };
                }
            }
        }
        Ok(())
    }

    fn directional_derivative(&mut self) -> Checked {
        let unknown = [0u32];
        let known = [1u32];
        let dv_known = [1.0f64];
        let mut dv_unknown = [0.0f64];
        self.say(format_args!("fmi2GetDirectionalDerivative"));
        // SAFETY: one-element arrays.
        let raw = unsafe {
            (self.f.get_directional_derivative)(
                self.c,
                unknown.as_ptr(),
                1,
                known.as_ptr(),
                1,
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        };
        let s = self.answer(
            "fmi2GetDirectionalDerivative",
            raw,
            allowed::DIRECTIONAL_DERIVATIVE,
        )?;
        if Self::ok(s) && !dv_unknown[0].is_finite() {
            return fail(
                Violation::NonFinite,
                format!("fmi2GetDirectionalDerivative gave {}", dv_unknown[0]),
            );
        }
        Ok(())
    }

    /// Value references for derivatives: mostly of `causality`, else any.
    fn derivative_vrs(
        &mut self,
        causality: Causality,
    ) -> Vec<(u32, Option<fmi2::model_description::ScalarVariable>)> {
        let vars = self.vars;
        let of: Vec<fmi2::model_description::ScalarVariable> =
            vars.real_with(causality).into_iter().cloned().collect();
        let n = self.rng.below(4);
        (0..n)
            .map(|_| {
                if !of.is_empty() && self.rng.chance(0.8) {
                    let v = self.rng.pick(&of).clone();
                    (v.value_reference, Some(v))
                } else {
                    let picked = values::vrs(&mut self.rng, vars, &vars.reals);
                    picked
                        .first()
                        .map_or((*self.rng.pick(&vars.unknown), None), |p| (p.0, None))
                }
            })
            .collect()
    }

    fn set_input_derivatives(&mut self) -> Checked {
        let picked = self.derivative_vrs(Causality::Input);
        let vrs: Vec<u32> = picked.iter().map(|p| p.0).collect();
        let orders: Vec<i32> = vrs
            .iter()
            .map(|_| *self.rng.pick(&[1, 1, 2, 0, 3, -1]))
            .collect();
        let vals: Vec<f64> = picked
            .iter()
            .map(|p| values::real(&mut self.rng, p.1.as_ref()))
            .collect();
        self.say(format_args!(
            "fmi2SetRealInputDerivatives({vrs:?}, {orders:?}, {vals:?})"
        ));
        // SAFETY: three arrays of vrs.len() elements.
        let raw = unsafe {
            (self.f.set_real_input_derivatives)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                vals.as_ptr(),
            )
        };
        self.answer(
            "fmi2SetRealInputDerivatives",
            raw,
            allowed::SET_INPUT_DERIVATIVES,
        )?;
        Ok(())
    }

    fn get_output_derivatives(&mut self) -> Checked {
        let vrs: Vec<u32> = self
            .derivative_vrs(Causality::Output)
            .iter()
            .map(|p| p.0)
            .collect();
        let orders: Vec<i32> = vrs
            .iter()
            .map(|_| *self.rng.pick(&[1, 1, 2, 0, 3, -1]))
            .collect();
        let mut out = vec![0.0f64; vrs.len()];
        self.say(format_args!(
            "fmi2GetRealOutputDerivatives({vrs:?}, {orders:?})"
        ));
        // SAFETY: three arrays of vrs.len() elements.
        let raw = unsafe {
            (self.f.get_real_output_derivatives)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        let s = self.answer(
            "fmi2GetRealOutputDerivatives",
            raw,
            allowed::GET_OUTPUT_DERIVATIVES,
        )?;
        if Self::ok(s) {
            for (vr, v) in vrs.iter().zip(&out) {
                if !v.is_finite() {
                    return fail(
                        Violation::NonFinite,
                        format!(
                            "fmi2GetRealOutputDerivatives of {vr} gave {v} under {}",
                            s.name()
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    fn do_step(&mut self) -> Checked {
        let h = values::step_size(&mut self.rng, self.step);
        // Mostly the point reached; sometimes another one, to be refused.
        let t = match self.rng.below(20) {
            0 => self.time + h,
            1 => f64::NAN,
            _ => self.time,
        };
        // Stay below a stop time most of the time (a step past it is
        // refused, and the rest of the sequence would be refusals too).
        let h = match self.stop {
            Some(stop) if t + h > stop && self.rng.chance(0.8) => (stop - t).max(0.0),
            _ => h,
        };
        self.say(format_args!("fmi2DoStep(t = {t:?}, h = {h:?})"));
        // SAFETY: plain values.
        let raw = unsafe { (self.f.do_step)(self.c, t, h, FMI2_TRUE) };
        let s = self.answer("fmi2DoStep", raw, allowed::DO_STEP)?;
        match s {
            fmi2Status::OK | fmi2Status::Warning => {
                self.now = States::one(State::StepComplete);
                self.time = t + h;
            }
            fmi2Status::Discard => {
                self.now = States::one(State::StepFailed);
            }
            // A refused step leaves the instance as it was; a step that
            // failed in the model moves it to Error. The fuzzer cannot
            // tell the two apart for certain, so it allows both.
            _ if self.now.meets(allowed::DO_STEP) => self.now = self.now.with(State::Error),
            _ => {}
        }
        Ok(())
    }

    fn cancel_step(&mut self) -> Checked {
        self.say(format_args!("fmi2CancelStep"));
        // SAFETY: the live instance.
        let raw = unsafe { (self.f.cancel_step)(self.c) };
        self.answer("fmi2CancelStep", raw, allowed::CANCEL_STEP)?;
        Ok(())
    }

    fn get_status(&mut self) -> Checked {
        let kind = *self.rng.pick(&[
            FMI2_DO_STEP_STATUS,
            FMI2_PENDING_STATUS,
            FMI2_LAST_SUCCESSFUL_TIME,
            FMI2_TERMINATED,
            17,
            -1,
        ]);
        match self.rng.below(5) {
            0 => {
                let mut v = fmi2Status::OK as c_int;
                self.say(format_args!("fmi2GetStatus({kind})"));
                // SAFETY: writable out-value of the size of an fmi2Status.
                let raw = unsafe { (self.f.get_status)(self.c, kind, &mut v) };
                self.answer("fmi2GetStatus", raw, allowed::GET_STATUS)?;
            }
            1 => {
                let mut v = f64::NAN;
                self.say(format_args!("fmi2GetRealStatus({kind})"));
                // SAFETY: writable out-value.
                let raw = unsafe { (self.f.get_real_status)(self.c, kind, &mut v) };
                let s = self.answer("fmi2GetRealStatus", raw, allowed::GET_STATUS)?;
                if Self::ok(s) && !v.is_finite() {
                    return fail(
                        Violation::NonFinite,
                        format!("fmi2GetRealStatus({kind}) gave {v}"),
                    );
                }
            }
            2 => {
                let mut v = 0;
                self.say(format_args!("fmi2GetIntegerStatus({kind})"));
                // SAFETY: writable out-value.
                let raw = unsafe { (self.f.get_integer_status)(self.c, kind, &mut v) };
                self.answer("fmi2GetIntegerStatus", raw, allowed::GET_STATUS)?;
            }
            3 => {
                let mut v = 0;
                self.say(format_args!("fmi2GetBooleanStatus({kind})"));
                // SAFETY: writable out-value.
                let raw = unsafe { (self.f.get_boolean_status)(self.c, kind, &mut v) };
                self.answer("fmi2GetBooleanStatus", raw, allowed::GET_STATUS)?;
            }
            _ => {
                let mut v: fmi2String = std::ptr::null();
                self.say(format_args!("fmi2GetStringStatus({kind})"));
                // SAFETY: writable out-value.
                let raw = unsafe { (self.f.get_string_status)(self.c, kind, &mut v) };
                self.answer("fmi2GetStringStatus", raw, allowed::GET_STATUS)?;
            }
        }
        Ok(())
    }

    fn free_instance_early(&mut self) -> Checked {
        self.counts.calls += 1;
        self.finish();
        Ok(())
    }
}

impl Drop for Driver<'_> {
    fn drop(&mut self) {
        // A sequence that stopped at a violation still frees what it made
        // (unless the instance is Fatal, where the standard allows nothing
        // but the FMU tolerates the frees).
        self.finish();
    }
}

#[derive(Clone, Copy)]
enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}
