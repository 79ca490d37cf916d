//! The 34 functions of the FMI 2.0 co-simulation API, resolved once per
//! loaded library.
//!
//! Statuses come back as raw `c_int` (not the Rust enum): a buggy FMU that
//! returns 7 is then an error we report, not undefined behaviour.

use std::os::raw::{c_char, c_int};
use std::path::Path;

use fmi2::c_api::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Integer,
    fmi2Real, fmi2StatusKind, fmi2String, fmi2Type, fmi2ValueReference,
};

use crate::Error;

type Vr = fmi2ValueReference;
type C = fmi2Component;

/// Declares the table and its loader from one list, so that the struct, the
/// symbol names and the count cannot drift apart (a unit test checks the
/// names against [`fmi2::c_api::COSIMULATION_FUNCTIONS`]).
macro_rules! functions {
    ($( $field:ident = $symbol:literal : fn($($arg:ty),*) $(-> $ret:ty)? ;)*) => {
        /// Raw pointers to the FMU's functions. Valid as long as the
        /// [`libloading::Library`] they came from is loaded: [`super::Fmu`]
        /// keeps both together.
        #[allow(clippy::type_complexity)]
        pub struct Functions {
            $( pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?, )*
        }

        /// The symbol names in table order.
        pub const SYMBOLS: &[&str] = &[$($symbol),*];

        impl Functions {
            /// Resolves every function; the error names the first missing
            /// symbol, the FMU file and its binary.
            ///
            /// # Safety
            /// The library must be an FMI 2.0 library: the symbols are
            /// given the standard's signatures unchecked.
            pub unsafe fn resolve(lib: &libloading::Library, fmu: &Path, binary: &str) -> Result<Self, Error> {
                Ok(Self {
                    $( $field: {
                        let symbol = lib
                            .get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(concat!($symbol, "\0").as_bytes())
                            .map_err(|e| Error::fmu(fmu, format!("{binary} does not export {} ({e})", $symbol)))?;
                        *symbol
                    }, )*
                })
            }
        }
    };
}

functions! {
    get_types_platform = "fmi2GetTypesPlatform": fn() -> *const c_char;
    get_version = "fmi2GetVersion": fn() -> *const c_char;
    set_debug_logging = "fmi2SetDebugLogging": fn(C, fmi2Boolean, usize, *const fmi2String) -> c_int;
    instantiate = "fmi2Instantiate":
        fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> C;
    free_instance = "fmi2FreeInstance": fn(C);
    setup_experiment = "fmi2SetupExperiment": fn(C, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> c_int;
    enter_initialization_mode = "fmi2EnterInitializationMode": fn(C) -> c_int;
    exit_initialization_mode = "fmi2ExitInitializationMode": fn(C) -> c_int;
    terminate = "fmi2Terminate": fn(C) -> c_int;
    reset = "fmi2Reset": fn(C) -> c_int;
    get_real = "fmi2GetReal": fn(C, *const Vr, usize, *mut fmi2Real) -> c_int;
    get_integer = "fmi2GetInteger": fn(C, *const Vr, usize, *mut fmi2Integer) -> c_int;
    get_boolean = "fmi2GetBoolean": fn(C, *const Vr, usize, *mut fmi2Boolean) -> c_int;
    get_string = "fmi2GetString": fn(C, *const Vr, usize, *mut fmi2String) -> c_int;
    set_real = "fmi2SetReal": fn(C, *const Vr, usize, *const fmi2Real) -> c_int;
    set_integer = "fmi2SetInteger": fn(C, *const Vr, usize, *const fmi2Integer) -> c_int;
    set_boolean = "fmi2SetBoolean": fn(C, *const Vr, usize, *const fmi2Boolean) -> c_int;
    set_string = "fmi2SetString": fn(C, *const Vr, usize, *const fmi2String) -> c_int;
    get_fmu_state = "fmi2GetFMUstate": fn(C, *mut fmi2FMUstate) -> c_int;
    set_fmu_state = "fmi2SetFMUstate": fn(C, fmi2FMUstate) -> c_int;
    free_fmu_state = "fmi2FreeFMUstate": fn(C, *mut fmi2FMUstate) -> c_int;
    serialized_fmu_state_size = "fmi2SerializedFMUstateSize": fn(C, fmi2FMUstate, *mut usize) -> c_int;
    serialize_fmu_state = "fmi2SerializeFMUstate": fn(C, fmi2FMUstate, *mut fmi2Byte, usize) -> c_int;
    de_serialize_fmu_state = "fmi2DeSerializeFMUstate": fn(C, *const fmi2Byte, usize, *mut fmi2FMUstate) -> c_int;
    get_directional_derivative = "fmi2GetDirectionalDerivative":
        fn(C, *const Vr, usize, *const Vr, usize, *const fmi2Real, *mut fmi2Real) -> c_int;
    set_real_input_derivatives = "fmi2SetRealInputDerivatives":
        fn(C, *const Vr, usize, *const fmi2Integer, *const fmi2Real) -> c_int;
    get_real_output_derivatives = "fmi2GetRealOutputDerivatives":
        fn(C, *const Vr, usize, *const fmi2Integer, *mut fmi2Real) -> c_int;
    do_step = "fmi2DoStep": fn(C, fmi2Real, fmi2Real, fmi2Boolean) -> c_int;
    cancel_step = "fmi2CancelStep": fn(C) -> c_int;
    get_status = "fmi2GetStatus": fn(C, fmi2StatusKind, *mut c_int) -> c_int;
    get_real_status = "fmi2GetRealStatus": fn(C, fmi2StatusKind, *mut fmi2Real) -> c_int;
    get_integer_status = "fmi2GetIntegerStatus": fn(C, fmi2StatusKind, *mut fmi2Integer) -> c_int;
    get_boolean_status = "fmi2GetBooleanStatus": fn(C, fmi2StatusKind, *mut fmi2Boolean) -> c_int;
    get_string_status = "fmi2GetStringStatus": fn(C, fmi2StatusKind, *mut fmi2String) -> c_int;
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_table_is_the_standard_list_in_order() {
        assert_eq!(super::SYMBOLS, &fmi2::c_api::COSIMULATION_FUNCTIONS[..]);
    }
}
