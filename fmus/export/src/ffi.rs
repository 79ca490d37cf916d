//! The C ABI: generic bodies of the 44 fmi2 functions (34 common and
//! co-simulation, 10 model exchange).
//!
//! [`crate::export_fmu!`] instantiates them for one model as `#[no_mangle]
//! extern "C"` symbols. Each body: null checks, turn C arrays into slices,
//! call the [`Instance`] method inside `catch_unwind`. A panic never crosses
//! the ABI: it becomes `fmi2Fatal`, a logged message and the Fatal state.
//!
//! # Safety
//! All functions here are `unsafe`: they trust the host to pass pointers
//! that the FMI 2.0 standard allows (valid instance pointers from
//! `fmi2Instantiate`, arrays of at least the given length). That one
//! contract holds for every function, so it is said here once.
#![allow(clippy::missing_safety_doc)]
// Every unsafe operation stands in a block that says why it holds.
#![deny(unsafe_op_in_unsafe_fn)]

use std::any::Any;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use fmi2::c_api::*;

use crate::description::Described;
use crate::fmu_state::StateBox;
use crate::instance::{Instance, INSTANCE_MAGIC};
use crate::logger::Logger;
use crate::model::Model;
use crate::state_machine::{allowed, State};

fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}

unsafe fn str_arg<'a>(p: fmi2String) -> Option<&'a str> {
    // SAFETY: non-null, and the host passes NUL-terminated strings that
    // outlive the call (module contract).
    unsafe {
        if p.is_null() {
            None
        } else {
            CStr::from_ptr(p).to_str().ok()
        }
    }
}

/// Run `f` on the instance behind `c`, turning a panic into fmi2Fatal.
unsafe fn with_instance<M: Model>(
    c: fmi2Component,
    func: &str,
    f: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    // SAFETY: non-null, and a non-null fmi2Component is one that
    // fmi2Instantiate returned for this model and fmi2FreeInstance has not
    // freed (module contract); the magic number catches a stale or foreign
    // pointer before any field but `magic` is used.
    unsafe {
        if c.is_null() {
            return fmi2Status::Error;
        }
        let inst = &mut *(c as *mut Instance<M>);
        if inst.magic != INSTANCE_MAGIC {
            return fmi2Status::Error;
        }
        match catch_unwind(AssertUnwindSafe(|| f(&mut *inst))) {
            Ok(status) => status,
            Err(payload) => {
                inst.run.state = State::Fatal;
                let msg = panic_message(&*payload);
                inst.logger.fatal(&format!(
                    "{func}: panic in model code: {msg}; the instance is unusable (fmi2Fatal)"
                ));
                fmi2Status::Fatal
            }
        }
    }
}

/// Slices from a C array pair; `None` (an error) when a pointer is NULL
/// with a non-zero length.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    // SAFETY: non-null, and the host passes at least n elements that
    // outlive the call (module contract).
    unsafe {
        if n == 0 {
            Some(&[])
        } else if p.is_null() {
            None
        } else {
            Some(std::slice::from_raw_parts(p, n))
        }
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    // SAFETY: non-null, and the host passes at least n writable elements
    // that outlive the call and that nothing else reads meanwhile (module
    // contract).
    unsafe {
        if n == 0 {
            Some(&mut [])
        } else if p.is_null() {
            None
        } else {
            Some(std::slice::from_raw_parts_mut(p, n))
        }
    }
}

pub fn get_types_platform() -> fmi2String {
    c"default".as_ptr()
}

pub fn get_version() -> fmi2String {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`. Returns NULL (after logging why, when a logger was
/// given) for a wrong GUID, a wrong fmuType or a NULL instance name.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    described: fn() -> Result<&'static Described, &'static str>,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        let functions = *functions;
        let name = str_arg(instance_name);
        let logger = Logger::new(
            functions.logger,
            functions.component_environment,
            name.unwrap_or(""),
            logging_on != FMI2_FALSE,
        );
        const F: &str = "fmi2Instantiate";
        let result = catch_unwind(AssertUnwindSafe(|| -> Result<Box<Instance<M>>, String> {
            let d =
                described().map_err(|e| format!("cannot generate the model description: {e}"))?;
            let Some(name) = name else {
                return Err("instanceName is NULL or not UTF-8".into());
            };
            if name.is_empty() {
                return Err("instanceName is empty".into());
            }
            let model_exchange = match fmu_type {
                FMI2_CO_SIMULATION => false,
                FMI2_MODEL_EXCHANGE if Instance::<M>::offers_model_exchange() => true,
                FMI2_MODEL_EXCHANGE => {
                    return Err(format!(
                        "fmuType fmi2ModelExchange is not supported: '{}' is a co-simulation FMU",
                        M::MODEL_IDENTIFIER
                    ))
                }
                other => return Err(format!("fmuType {other} is not a valid fmi2Type")),
            };
            let given = str_arg(guid).ok_or("fmuGUID is NULL or not UTF-8")?;
            if given != d.guid {
                return Err(format!(
                    "wrong GUID {given}: this binary of '{}' has GUID {} (modelDescription.xml and binary do not match)",
                    M::MODEL_IDENTIFIER,
                    d.guid
                ));
            }
            // NULL resourceLocation is tolerated: these models need no files.
            let resources = str_arg(resource_location).map(str::to_string);
            let logger = logger.clone();
            Ok(Box::new(if model_exchange {
                Instance::<M>::new_model_exchange(&d.guid, logger, resources)
            } else {
                Instance::<M>::new(&d.guid, logger, resources)
            }))
        }));
        match result {
            Ok(Ok(inst)) => Box::into_raw(inst) as fmi2Component,
            Ok(Err(message)) => {
                logger.error(&format!("{F}: {message}"));
                std::ptr::null_mut()
            }
            Err(payload) => {
                logger.fatal(&format!("{F}: panic: {}", panic_message(&*payload)));
                std::ptr::null_mut()
            }
        }
    }
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        if c.is_null() {
            return;
        }
        let inst = c as *mut Instance<M>;
        if (*inst).magic != INSTANCE_MAGIC {
            return;
        }
        if (*inst)
            .check("fmi2FreeInstance", allowed::FREE_INSTANCE)
            .is_err()
        {
            return;
        }
        (*inst).magic = 0;
        let boxed = Box::from_raw(inst);
        // A panicking Drop of model code must not unwind into the host.
        let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
    }
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2SetDebugLogging", |inst| {
            let Some(raw) = slice(categories, n) else {
                return inst.fail(
                    "fmi2SetDebugLogging",
                    "categories is NULL with nCategories > 0",
                );
            };
            let mut names = Vec::with_capacity(n);
            for p in raw {
                match str_arg(*p) {
                    Some(s) => names.push(s),
                    None => {
                        return inst.fail("fmi2SetDebugLogging", "a category is NULL or not UTF-8")
                    }
                }
            }
            inst.set_debug_logging(on != FMI2_FALSE, &names)
        })
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: fmi2Boolean,
    stop_time: f64,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.setup_experiment(
                (tolerance_defined != FMI2_FALSE).then_some(tolerance),
                start_time,
                (stop_time_defined != FMI2_FALSE).then_some(stop_time),
            )
        })
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2EnterInitializationMode", |i| {
            i.enter_initialization_mode()
        })
    }
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2ExitInitializationMode", |i| {
            i.exit_initialization_mode()
        })
    }
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe { with_instance::<M>(c, "fmi2Terminate", |i| i.terminate()) }
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe { with_instance::<M>(c, "fmi2Reset", |i| i.reset()) }
}

const NULL_ARRAYS: &str = "vr or value is NULL with nvr > 0";

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    value: *mut f64,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2GetReal", |inst| {
            match (slice(vr, n), slice_mut(value, n)) {
                (Some(vr), Some(v)) => inst.get_real(vr, v),
                _ => inst.fail("fmi2GetReal", NULL_ARRAYS),
            }
        })
    }
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2GetInteger", |inst| {
            match (slice(vr, n), slice_mut(value, n)) {
                (Some(vr), Some(v)) => inst.get_integer(vr, v),
                _ => inst.fail("fmi2GetInteger", NULL_ARRAYS),
            }
        })
    }
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2GetBoolean", |inst| {
            match (slice(vr, n), slice_mut(value, n)) {
                (Some(vr), Some(out)) => inst.get_boolean_c(vr, out),
                _ => inst.fail("fmi2GetBoolean", NULL_ARRAYS),
            }
        })
    }
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    _value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2GetString", |inst| match slice(vr, n) {
            Some(vr) => inst.get_or_set_string("fmi2GetString", vr),
            None => inst.fail("fmi2GetString", NULL_ARRAYS),
        })
    }
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const f64,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2SetReal", |inst| {
            match (slice(vr, n), slice(value, n)) {
                (Some(vr), Some(v)) => inst.set_real(vr, v),
                _ => inst.fail("fmi2SetReal", NULL_ARRAYS),
            }
        })
    }
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2SetInteger", |inst| {
            match (slice(vr, n), slice(value, n)) {
                (Some(vr), Some(v)) => inst.set_integer(vr, v),
                _ => inst.fail("fmi2SetInteger", NULL_ARRAYS),
            }
        })
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2SetBoolean", |inst| {
            match (slice(vr, n), slice(value, n)) {
                (Some(vr), Some(v)) => inst.set_boolean_c(vr, v),
                _ => inst.fail("fmi2SetBoolean", NULL_ARRAYS),
            }
        })
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    _value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2SetString", |inst| match slice(vr, n) {
            Some(vr) => inst.get_or_set_string("fmi2SetString", vr),
            None => inst.fail("fmi2SetString", NULL_ARRAYS),
        })
    }
}

/// The host's state pointer as one of our boxes, checked.
unsafe fn state_ref<'a, M: Model>(
    inst: &Instance<M>,
    func: &str,
    p: fmi2FMUstate,
) -> Result<&'a mut StateBox<M>, fmi2Status> {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        if p.is_null() {
            return Err(inst.fail(func, "FMUstate is NULL"));
        }
        let b = &mut *(p as *mut StateBox<M>);
        inst.check_box(func, b)?;
        Ok(b)
    }
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        const F: &str = "fmi2GetFMUstate";
        with_instance::<M>(c, F, |inst| {
            if state.is_null() {
                return inst.fail(F, "FMUstate is NULL");
            }
            let existing = if (*state).is_null() {
                None
            } else {
                match state_ref::<M>(inst, F, *state) {
                    Ok(b) => Some(b),
                    Err(s) => return s,
                }
            };
            match inst.get_fmu_state(existing) {
                Ok(Some(b)) => {
                    *state = Box::into_raw(b) as fmi2FMUstate;
                    fmi2Status::OK
                }
                Ok(None) => fmi2Status::OK,
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        const F: &str = "fmi2SetFMUstate";
        with_instance::<M>(c, F, |inst| match state_ref::<M>(inst, F, state) {
            Ok(b) => inst.set_fmu_state(b),
            Err(s) => s,
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        const F: &str = "fmi2FreeFMUstate";
        with_instance::<M>(c, F, |inst| {
            if state.is_null() || (*state).is_null() {
                return fmi2Status::OK;
            }
            if let Err(s) = state_ref::<M>(inst, F, *state) {
                return s;
            }
            let b = Box::from_raw(*state as *mut StateBox<M>);
            // A refused free keeps the box (leaked, never freed twice), so
            // the host's pointer stays as it was.
            let status = inst.free_fmu_state(b);
            if status == fmi2Status::OK {
                *state = std::ptr::null_mut();
            }
            status
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        const F: &str = "fmi2SerializedFMUstateSize";
        with_instance::<M>(c, F, |inst| {
            if size.is_null() {
                return inst.fail(F, "size is NULL");
            }
            match state_ref::<M>(inst, F, state).and_then(|b| inst.serialize_fmu_state(F, b)) {
                Ok(bytes) => {
                    *size = bytes.len();
                    fmi2Status::OK
                }
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        const F: &str = "fmi2SerializeFMUstate";
        with_instance::<M>(c, F, |inst| {
            let bytes =
                match state_ref::<M>(inst, F, state).and_then(|b| inst.serialize_fmu_state(F, b)) {
                    Ok(b) => b,
                    Err(s) => return s,
                };
            if bytes.len() > size {
                return inst.fail(F, format!("buffer of {size} bytes, the state needs {} (ask fmi2SerializedFMUstateSize)", bytes.len()));
            }
            match slice_mut(out as *mut u8, bytes.len()) {
                Some(dst) => {
                    dst.copy_from_slice(&bytes);
                    fmi2Status::OK
                }
                None => inst.fail(F, "serializedState is NULL"),
            }
        })
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        const F: &str = "fmi2DeSerializeFMUstate";
        with_instance::<M>(c, F, |inst| {
            if state.is_null() {
                return inst.fail(F, "FMUstate is NULL");
            }
            let Some(bytes) = slice(bytes as *const u8, size) else {
                return inst.fail(F, "serializedState is NULL");
            };
            // Always a new state (standard, 2.1.8): whatever *state held before
            // is not ours to read; it may be an uninitialised variable.
            match inst.deserialize_fmu_state(bytes) {
                Ok(new) => {
                    *state = Box::into_raw(new) as fmi2FMUstate;
                    fmi2Status::OK
                }
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        const F: &str = "fmi2GetDirectionalDerivative";
        with_instance::<M>(c, F, |inst| {
            match (
                slice(unknowns, n_unknowns),
                slice(knowns, n_knowns),
                slice(dv_known, n_knowns),
                slice_mut(dv_unknown, n_unknowns),
            ) {
                (Some(u), Some(k), Some(dk), Some(du)) => {
                    inst.get_directional_derivative(u, k, dk, du)
                }
                _ => inst.fail(F, "an array is NULL with a length > 0"),
            }
        })
    }
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    order: *const fmi2Integer,
    value: *const f64,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        const F: &str = "fmi2SetRealInputDerivatives";
        with_instance::<M>(c, F, |inst| {
            match (slice(vr, n), slice(order, n), slice(value, n)) {
                (Some(vr), Some(o), Some(v)) => inst.set_real_input_derivatives(vr, o, v),
                _ => inst.fail(F, NULL_ARRAYS),
            }
        })
    }
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    order: *const fmi2Integer,
    value: *mut f64,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        const F: &str = "fmi2GetRealOutputDerivatives";
        with_instance::<M>(c, F, |inst| {
            match (slice(vr, n), slice(order, n), slice_mut(value, n)) {
                (Some(vr), Some(o), Some(v)) => inst.get_real_output_derivatives(vr, o, v),
                _ => inst.fail(F, NULL_ARRAYS),
            }
        })
    }
}

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    t: f64,
    h: f64,
    no_set_prior: fmi2Boolean,
) -> fmi2Status {
    let may_roll_back = no_set_prior == FMI2_FALSE;
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2DoStep", |i| {
            i.do_step_with_rollback(t, h, may_roll_back)
        })
    }
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe { with_instance::<M>(c, "fmi2CancelStep", |i| i.cancel_step()) }
}

unsafe fn write_status<T>(
    inst: &Instance<impl Model>,
    func: &str,
    out: *mut T,
    r: Result<T, fmi2Status>,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        match r {
            Ok(v) if !out.is_null() => {
                *out = v;
                fmi2Status::OK
            }
            Ok(_) => inst.fail(func, "value is NULL"),
            Err(s) => s,
        }
    }
}

pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2GetStatus", |i| {
            write_status(i, "fmi2GetStatus", value, i.get_status(kind))
        })
    }
}

pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut f64,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2GetRealStatus", |i| {
            write_status(i, "fmi2GetRealStatus", value, i.get_real_status(kind))
        })
    }
}

pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2GetIntegerStatus", |i| {
            write_status(i, "fmi2GetIntegerStatus", value, i.get_integer_status(kind))
        })
    }
}

pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2GetBooleanStatus", |i| {
            let r = i
                .get_boolean_status(kind)
                .map(|b| if b { FMI2_TRUE } else { FMI2_FALSE });
            write_status(i, "fmi2GetBooleanStatus", value, r)
        })
    }
}

pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, array arguments have the given
    // lengths, pointers to results are writable.
    unsafe {
        with_instance::<M>(c, "fmi2GetStringStatus", |i| {
            match i.get_string_status(kind) {
                Ok(()) => fmi2Status::OK,
                Err(s) => s,
            }
        })
    }
}

// ---- model exchange ------------------------------------------------------

fn boolean(b: bool) -> fmi2Boolean {
    if b {
        FMI2_TRUE
    } else {
        FMI2_FALSE
    }
}

pub unsafe fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model.
    unsafe { with_instance::<M>(c, "fmi2EnterEventMode", |i| i.enter_event_mode()) }
}

pub unsafe fn new_discrete_states<M: Model>(
    c: fmi2Component,
    info: *mut fmi2EventInfo,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, `info` (if not NULL) is writable.
    unsafe {
        const F: &str = "fmi2NewDiscreteStates";
        with_instance::<M>(c, F, |inst| {
            if info.is_null() {
                return inst.fail(F, "fmi2EventInfo is NULL");
            }
            match inst.new_discrete_states() {
                Ok(e) => {
                    *info = fmi2EventInfo {
                        new_discrete_states_needed: boolean(e.new_discrete_states_needed),
                        terminate_simulation: boolean(e.terminate_simulation),
                        nominals_of_continuous_states_changed: boolean(
                            e.nominals_of_continuous_states_changed,
                        ),
                        values_of_continuous_states_changed: boolean(
                            e.values_of_continuous_states_changed,
                        ),
                        next_event_time_defined: boolean(e.next_event_time.is_some()),
                        next_event_time: e.next_event_time.unwrap_or(0.0),
                    };
                    fmi2Status::OK
                }
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model.
    unsafe {
        with_instance::<M>(c, "fmi2EnterContinuousTimeMode", |i| {
            i.enter_continuous_time_mode()
        })
    }
}

pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_fmu_state_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, the two flags (if not NULL) are
    // writable.
    unsafe {
        const F: &str = "fmi2CompletedIntegratorStep";
        with_instance::<M>(c, F, |inst| {
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                return inst.fail(F, "enterEventMode or terminateSimulation is NULL");
            }
            match inst.completed_integrator_step() {
                Ok((event, stop)) => {
                    *enter_event_mode = boolean(event);
                    *terminate_simulation = boolean(stop);
                    fmi2Status::OK
                }
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn set_time<M: Model>(c: fmi2Component, time: f64) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model.
    unsafe { with_instance::<M>(c, "fmi2SetTime", |i| i.set_time(time)) }
}

pub unsafe fn set_continuous_states<M: Model>(
    c: fmi2Component,
    x: *const f64,
    nx: usize,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, `x` has `nx` elements.
    unsafe {
        const F: &str = "fmi2SetContinuousStates";
        with_instance::<M>(c, F, |inst| match slice(x, nx) {
            Some(x) => inst.set_continuous_states(x),
            None => inst.fail(F, "x is NULL with nx > 0"),
        })
    }
}

/// The four functions that fill an array of the host's.
unsafe fn fill<M: Model>(
    c: fmi2Component,
    func: &'static str,
    out: *mut f64,
    n: usize,
    f: fn(&mut Instance<M>, &mut [f64]) -> fmi2Status,
) -> fmi2Status {
    // SAFETY: the module contract: `c` (if not NULL) came from
    // fmi2Instantiate of this model, `out` has `n` writable elements.
    unsafe {
        with_instance::<M>(c, func, |inst| match slice_mut(out, n) {
            Some(out) => f(inst, out),
            None => inst.fail(func, "the array is NULL with a length > 0"),
        })
    }
}

pub unsafe fn get_derivatives<M: Model>(c: fmi2Component, dx: *mut f64, nx: usize) -> fmi2Status {
    // SAFETY: forwarded under the module contract.
    unsafe { fill::<M>(c, "fmi2GetDerivatives", dx, nx, Instance::get_derivatives) }
}

pub unsafe fn get_event_indicators<M: Model>(
    c: fmi2Component,
    g: *mut f64,
    ni: usize,
) -> fmi2Status {
    // SAFETY: forwarded under the module contract.
    unsafe {
        fill::<M>(
            c,
            "fmi2GetEventIndicators",
            g,
            ni,
            Instance::get_event_indicators,
        )
    }
}

pub unsafe fn get_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut f64,
    nx: usize,
) -> fmi2Status {
    // SAFETY: forwarded under the module contract.
    unsafe {
        fill::<M>(
            c,
            "fmi2GetContinuousStates",
            x,
            nx,
            Instance::get_continuous_states,
        )
    }
}

pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut f64,
    nx: usize,
) -> fmi2Status {
    // SAFETY: forwarded under the module contract.
    unsafe {
        fill::<M>(
            c,
            "fmi2GetNominalsOfContinuousStates",
            x,
            nx,
            Instance::get_nominals_of_continuous_states,
        )
    }
}

/// `fmu_export_model_description`: the XML as a C string, NULL if it
/// cannot be generated.
pub fn model_description_c(
    described: fn() -> Result<&'static Described, &'static str>,
) -> *const c_char {
    match catch_unwind(described) {
        Ok(Ok(d)) => d.xml_c.as_ptr(),
        _ => std::ptr::null(),
    }
}
