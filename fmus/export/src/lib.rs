//! FMI 2.0 export (co-simulation and model exchange in one binary),
//! written once, generic over a model.
//!
//! A model crate holds only its physics:
//!
//! ```ignore
//! use fmu_export::{FmuModel, Model, StepContext, StepOutcome, ModelError};
//!
//! /// A first-order lag.
//! #[derive(FmuModel, Clone, serde::Serialize, serde::Deserialize)]
//! #[fmu(model_identifier = "lag", stop_time = 1.0, step_size = 1e-3)]
//! pub struct Lag { /* #[variable(...)] fields */ }
//!
//! impl Model for Lag { /* validate, initialize, do_step */ }
//! ```
//!
//! and its FMU is a separate `cdylib` crate of one line,
//! `fmu_export::export_fmu!(lag::Lag);`.
//!
//! - [`variables`]: the variable table the derive generates;
//! - [`model`]: the [`Model`] trait a model implements; [`checks`]: the
//!   parameter checks its `validate` uses;
//! - [`input_ramps`]: inputs that move over a step, from the host's
//!   input derivatives;
//! - [`ode`]: the stiff, event-locating integrator continuous models use;
//! - [`instance`]: the semantics of each fmi2 function, in safe Rust;
//! - [`state_machine`], [`logger`], [`fmu_state`], [`description`]: the
//!   parts of the standard those functions need;
//! - [`ffi`] and [`export_fmu!`]: the thin `extern "C"` layer.

// Lets the derive's `::fmu_export::...` paths resolve inside this crate's
// own tests too.
extern crate self as fmu_export;

pub mod alloc_count;
pub mod checks;
pub mod description;
pub mod ffi;
pub mod fmu_state;
pub mod input_ramps;
pub mod instance;
pub mod logger;
pub mod me_driver;
pub mod me_state_machine;
pub mod model;
pub mod model_exchange;
pub mod ode;
pub mod seeded;
pub mod state_machine;
pub mod structure_probe;
pub mod variables;

pub use description::{describe, Described};
pub use fmi2;
pub use fmu_export_derive::FmuModel;
pub use input_ramps::InputRamps;
pub use instance::{EventInfo, Instance, Interface};
pub use logger::{LogLine, Logger};
pub use model::{InitialDependencies, Model, ModelError, StepContext, StepOutcome};
pub use model_exchange::{ContinuousState, ModelExchange};
pub use variables::{DefaultExperiment, Kind, ModelVariables, Value, VariableSpec};

/// Export the 44 fmi2 functions (34 common and co-simulation, 10 model
/// exchange) (and `fmu_export_model_description`, which
/// `cargo xtask dist` reads to write modelDescription.xml) for one model.
/// Use it once, in the model's shell crate (a `cdylib` of a few lines, e.g.
/// `fmus/valve/fmu/`), never in the model crate itself: a `#[no_mangle]`
/// symbol in an rlib would be defined again by every program that links two
/// models.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        #[doc(hidden)]
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        pub mod __fmi2_exports {
            use super::*;
            use $crate::ffi;
            use $crate::fmi2::c_api::*;
            type M = $model;

            /// The description, generated once per process: the GUID that
            /// fmi2Instantiate checks is the one in the shipped XML.
            fn described() -> ::core::result::Result<&'static $crate::Described, &'static str> {
                static D: ::std::sync::OnceLock<::core::result::Result<$crate::Described, String>> =
                    ::std::sync::OnceLock::new();
                D.get_or_init(|| $crate::describe::<M>())
                    .as_ref()
                    .map_err(|e| e.as_str())
            }

            // Each body hands the host's arguments to `ffi`, whose functions
            // carry the one safety contract of the FMI standard (see the
            // `ffi` module docs); nothing here dereferences anything.

            // Every definition has the signature of the standard's function
            // type (fmi2::c_api), the one the importer loads it as: a
            // mismatch is a compile error here, not a crash in a host.
            const _: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform;
            const _: fmi2GetVersionTYPE = fmi2GetVersion;
            const _: fmi2SetDebugLoggingTYPE = fmi2SetDebugLogging;
            const _: fmi2InstantiateTYPE = fmi2Instantiate;
            const _: fmi2FreeInstanceTYPE = fmi2FreeInstance;
            const _: fmi2SetupExperimentTYPE = fmi2SetupExperiment;
            const _: fmi2EnterInitializationModeTYPE = fmi2EnterInitializationMode;
            const _: fmi2ExitInitializationModeTYPE = fmi2ExitInitializationMode;
            const _: fmi2TerminateTYPE = fmi2Terminate;
            const _: fmi2ResetTYPE = fmi2Reset;
            const _: fmi2GetRealTYPE = fmi2GetReal;
            const _: fmi2GetIntegerTYPE = fmi2GetInteger;
            const _: fmi2GetBooleanTYPE = fmi2GetBoolean;
            const _: fmi2GetStringTYPE = fmi2GetString;
            const _: fmi2SetRealTYPE = fmi2SetReal;
            const _: fmi2SetIntegerTYPE = fmi2SetInteger;
            const _: fmi2SetBooleanTYPE = fmi2SetBoolean;
            const _: fmi2SetStringTYPE = fmi2SetString;
            const _: fmi2GetFMUstateTYPE = fmi2GetFMUstate;
            const _: fmi2SetFMUstateTYPE = fmi2SetFMUstate;
            const _: fmi2FreeFMUstateTYPE = fmi2FreeFMUstate;
            const _: fmi2SerializedFMUstateSizeTYPE = fmi2SerializedFMUstateSize;
            const _: fmi2SerializeFMUstateTYPE = fmi2SerializeFMUstate;
            const _: fmi2DeSerializeFMUstateTYPE = fmi2DeSerializeFMUstate;
            const _: fmi2GetDirectionalDerivativeTYPE = fmi2GetDirectionalDerivative;
            const _: fmi2SetRealInputDerivativesTYPE = fmi2SetRealInputDerivatives;
            const _: fmi2GetRealOutputDerivativesTYPE = fmi2GetRealOutputDerivatives;
            const _: fmi2DoStepTYPE = fmi2DoStep;
            const _: fmi2CancelStepTYPE = fmi2CancelStep;
            const _: fmi2GetStatusTYPE = fmi2GetStatus;
            const _: fmi2GetRealStatusTYPE = fmi2GetRealStatus;
            const _: fmi2GetIntegerStatusTYPE = fmi2GetIntegerStatus;
            const _: fmi2GetBooleanStatusTYPE = fmi2GetBooleanStatus;
            const _: fmi2GetStringStatusTYPE = fmi2GetStringStatus;
            const _: fmi2EnterEventModeTYPE = fmi2EnterEventMode;
            const _: fmi2NewDiscreteStatesTYPE = fmi2NewDiscreteStates;
            const _: fmi2EnterContinuousTimeModeTYPE = fmi2EnterContinuousTimeMode;
            const _: fmi2CompletedIntegratorStepTYPE = fmi2CompletedIntegratorStep;
            const _: fmi2SetTimeTYPE = fmi2SetTime;
            const _: fmi2SetContinuousStatesTYPE = fmi2SetContinuousStates;
            const _: fmi2GetDerivativesTYPE = fmi2GetDerivatives;
            const _: fmi2GetEventIndicatorsTYPE = fmi2GetEventIndicators;
            const _: fmi2GetContinuousStatesTYPE = fmi2GetContinuousStates;
            const _: fmi2GetNominalsOfContinuousStatesTYPE = fmi2GetNominalsOfContinuousStates;

            #[no_mangle]
            pub extern "C" fn fmu_export_model_description() -> *const ::std::ffi::c_char {
                ffi::model_description_c(described)
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
                ffi::get_types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> fmi2String {
                ffi::get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> fmi2StatusRaw {
                ffi::set_debug_logging::<M>(c, on, n, cats) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                fmu_type: fmi2Type,
                guid: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                ffi::instantiate::<M>(
                    described, name, fmu_type, guid, resources, functions, visible, logging_on,
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                ffi::free_instance::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop)
                    as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(
                c: fmi2Component,
            ) -> fmi2StatusRaw {
                ffi::enter_initialization_mode::<M>(c) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2StatusRaw {
                ffi::exit_initialization_mode::<M>(c) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2StatusRaw {
                ffi::terminate::<M>(c) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2StatusRaw {
                ffi::reset::<M>(c) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::get_real::<M>(c, vr, n, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2StatusRaw {
                ffi::get_integer::<M>(c, vr, n, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::get_boolean::<M>(c, vr, n, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> fmi2StatusRaw {
                ffi::get_string::<M>(c, vr, n, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::set_real::<M>(c, vr, n, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2StatusRaw {
                ffi::set_integer::<M>(c, vr, n, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::set_boolean::<M>(c, vr, n, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> fmi2StatusRaw {
                ffi::set_string::<M>(c, vr, n, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2StatusRaw {
                ffi::get_fmu_state::<M>(c, s) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
            ) -> fmi2StatusRaw {
                ffi::set_fmu_state::<M>(c, s) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2StatusRaw {
                ffi::free_fmu_state::<M>(c, s) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2StatusRaw {
                ffi::serialized_fmu_state_size::<M>(c, s, size) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2StatusRaw {
                ffi::serialize_fmu_state::<M>(c, s, bytes, size) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2StatusRaw {
                ffi::deserialize_fmu_state::<M>(c, bytes, size, s) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                unknowns: *const fmi2ValueReference,
                n_unknowns: usize,
                knowns: *const fmi2ValueReference,
                n_knowns: usize,
                dv_known: *const fmi2Real,
                dv_unknown: *mut fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::get_directional_derivative::<M>(
                    c, unknowns, n_unknowns, knowns, n_knowns, dv_known, dv_unknown,
                ) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                order: *const fmi2Integer,
                v: *const fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::set_real_input_derivatives::<M>(c, vr, n, order, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                order: *const fmi2Integer,
                v: *mut fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::get_real_output_derivatives::<M>(c, vr, n, order, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_set_prior: fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::do_step::<M>(c, t, h, no_set_prior) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2StatusRaw {
                ffi::cancel_step::<M>(c) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2StatusRaw,
            ) -> fmi2StatusRaw {
                // fmi2Status is repr(C) with the size of a C int: writing one
                // into the host's int is writing that int.
                ffi::get_status::<M>(c, k, v.cast()) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::get_real_status::<M>(c, k, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Integer,
            ) -> fmi2StatusRaw {
                ffi::get_integer_status::<M>(c, k, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::get_boolean_status::<M>(c, k, v) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2StatusRaw {
                ffi::enter_event_mode::<M>(c) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: fmi2Component,
                info: *mut fmi2EventInfo,
            ) -> fmi2StatusRaw {
                ffi::new_discrete_states::<M>(c, info) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
                c: fmi2Component,
            ) -> fmi2StatusRaw {
                ffi::enter_continuous_time_mode::<M>(c) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: fmi2Component,
                no_set_prior: fmi2Boolean,
                enter_event_mode: *mut fmi2Boolean,
                terminate: *mut fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::completed_integrator_step::<M>(c, no_set_prior, enter_event_mode, terminate)
                    as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, t: fmi2Real) -> fmi2StatusRaw {
                ffi::set_time::<M>(c, t) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: fmi2Component,
                x: *const fmi2Real,
                nx: usize,
            ) -> fmi2StatusRaw {
                ffi::set_continuous_states::<M>(c, x, nx) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: fmi2Component,
                dx: *mut fmi2Real,
                nx: usize,
            ) -> fmi2StatusRaw {
                ffi::get_derivatives::<M>(c, dx, nx) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: fmi2Component,
                g: *mut fmi2Real,
                ni: usize,
            ) -> fmi2StatusRaw {
                ffi::get_event_indicators::<M>(c, g, ni) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: fmi2Component,
                x: *mut fmi2Real,
                nx: usize,
            ) -> fmi2StatusRaw {
                ffi::get_continuous_states::<M>(c, x, nx) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: fmi2Component,
                x: *mut fmi2Real,
                nx: usize,
            ) -> fmi2StatusRaw {
                ffi::get_nominals_of_continuous_states::<M>(c, x, nx) as fmi2StatusRaw
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2String,
            ) -> fmi2StatusRaw {
                ffi::get_string_status::<M>(c, k, v) as fmi2StatusRaw
            }
        }
    };
}
