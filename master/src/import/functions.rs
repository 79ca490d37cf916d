//! The 34 functions of the FMI 2.0 co-simulation API, resolved once per
//! loaded library.
//!
//! Statuses come back as raw `c_int` (not the Rust enum): a buggy FMU that
//! returns 7 is then an error we report, not undefined behaviour.

use std::path::Path;

use fmi2::c_api::*;

use crate::Error;

/// Declares the table and its loader from one list, so that the struct, the
/// symbol names and the count cannot drift apart (a unit test checks the
/// names against [`fmi2::c_api::COSIMULATION_FUNCTIONS`]). Each symbol is
/// loaded as the standard's function type from [`fmi2::c_api`], the very
/// type the export layer checks its definitions against.
macro_rules! functions {
    ($( $field:ident = $symbol:ident : $ty:ty ;)*) => {
        /// Raw pointers to the FMU's functions. Valid as long as the
        /// [`libloading::Library`] they came from is loaded: [`super::Fmu`]
        /// keeps both together.
        pub struct Functions {
            $( pub $field: $ty, )*
        }

        /// The symbol names in table order.
        pub const SYMBOLS: &[&str] = &[$(stringify!($symbol)),*];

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
                        // SAFETY: the caller promises an FMI 2.0 library, whose
                        // symbol of this name has the standard's signature.
                        let symbol = unsafe { lib.get::<$ty>(concat!(stringify!($symbol), "\0").as_bytes()) }
                            .map_err(|e| Error::fmu(fmu, format!("{binary} does not export {} ({e})", stringify!($symbol))))?;
                        *symbol
                    }, )*
                })
            }
        }
    };
}

functions! {
    get_types_platform = fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE;
    get_version = fmi2GetVersion: fmi2GetVersionTYPE;
    set_debug_logging = fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE;
    instantiate = fmi2Instantiate: fmi2InstantiateTYPE;
    free_instance = fmi2FreeInstance: fmi2FreeInstanceTYPE;
    setup_experiment = fmi2SetupExperiment: fmi2SetupExperimentTYPE;
    enter_initialization_mode = fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE;
    exit_initialization_mode = fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE;
    terminate = fmi2Terminate: fmi2TerminateTYPE;
    reset = fmi2Reset: fmi2ResetTYPE;
    get_real = fmi2GetReal: fmi2GetRealTYPE;
    get_integer = fmi2GetInteger: fmi2GetIntegerTYPE;
    get_boolean = fmi2GetBoolean: fmi2GetBooleanTYPE;
    get_string = fmi2GetString: fmi2GetStringTYPE;
    set_real = fmi2SetReal: fmi2SetRealTYPE;
    set_integer = fmi2SetInteger: fmi2SetIntegerTYPE;
    set_boolean = fmi2SetBoolean: fmi2SetBooleanTYPE;
    set_string = fmi2SetString: fmi2SetStringTYPE;
    get_fmu_state = fmi2GetFMUstate: fmi2GetFMUstateTYPE;
    set_fmu_state = fmi2SetFMUstate: fmi2SetFMUstateTYPE;
    free_fmu_state = fmi2FreeFMUstate: fmi2FreeFMUstateTYPE;
    serialized_fmu_state_size = fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE;
    serialize_fmu_state = fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE;
    de_serialize_fmu_state = fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE;
    get_directional_derivative = fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE;
    set_real_input_derivatives = fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE;
    get_real_output_derivatives = fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE;
    do_step = fmi2DoStep: fmi2DoStepTYPE;
    cancel_step = fmi2CancelStep: fmi2CancelStepTYPE;
    get_status = fmi2GetStatus: fmi2GetStatusTYPE;
    get_real_status = fmi2GetRealStatus: fmi2GetRealStatusTYPE;
    get_integer_status = fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE;
    get_boolean_status = fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE;
    get_string_status = fmi2GetStringStatus: fmi2GetStringStatusTYPE;
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_table_is_the_standard_list_in_order() {
        assert_eq!(super::SYMBOLS, &fmi2::c_api::COSIMULATION_FUNCTIONS[..]);
    }
}
