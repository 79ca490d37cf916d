//! What a coupling algorithm may do with one simulator (one FMU instance,
//! or a plain-Rust stand-in): exchange values by value reference, step,
//! save and restore its state, and say what it can do.
//!
//! [`crate::import::Instance`] implements it over an FMU
//! ([`fmu`]); [`in_process::InProcess`] implements it in plain Rust, so
//! that algorithms and the execution can be tested without building FMUs.

pub mod either;
pub mod fmu;
pub mod in_process;
pub mod isolated;

use std::os::raw::c_int;

use crate::import::{LogLine, Phase};
use crate::Error;

/// What a simulator declares it can do (FMI 2.0 `<CoSimulation>`
/// capability flags, as far as a coupling algorithm cares).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Capabilities {
    /// `canGetAndSetFMUstate`: [`Simulator::get_state`] and
    /// [`Simulator::set_state`] work (rollback, repeated steps).
    pub can_get_and_set_state: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_step: bool,
    /// `canInterpolateInputs`.
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    pub max_output_derivative_order: u32,
    /// The highest order [`Simulator::set_real_input_derivatives`] takes
    /// (0: none; FMI 2.0 declares none, see
    /// [`crate::import::Fmu::max_input_derivative_order`]).
    pub max_input_derivative_order: u32,
    /// How many continuous states the simulator integrates, where it says
    /// (an FMU's `<ModelStructure><Derivatives>`, or 0 for one that offers
    /// `<ModelExchange>` and lists no derivatives); `None`: unknown. A
    /// simulator with none sees its inputs only at the points it is
    /// stepped from, so what it assumed of them in between cannot matter.
    pub continuous_states: Option<usize>,
}

/// A saved simulator state, valid for the simulator that returned it
/// until it is freed with [`Simulator::free_state`].
#[derive(Debug, PartialEq, Eq)]
pub struct SavedState(pub(crate) usize);

/// One simulator of a co-simulation.
///
/// Every call returns an error that names the simulator and the call
/// instead of panicking; after an error the execution only cleans up.
/// The vectors of value references and values of one call have the same
/// length, or the call fails without reaching the model.
pub trait Simulator {
    /// The instance name (unique in its system).
    fn name(&self) -> &str;
    fn capabilities(&self) -> Capabilities;
    /// Where the simulator is in the FMI 2.0 life cycle.
    fn phase(&self) -> Phase;

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Error>;
    fn enter_initialization_mode(&mut self) -> Result<(), Error>;
    /// Leaves initialization; the simulator is then at `start`.
    fn exit_initialization_mode(&mut self, start: f64) -> Result<(), Error>;

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error>;
    /// Integer and Enumeration variables.
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error>;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Error>;
    /// Booleans as `fmi2Boolean` (0 / 1).
    fn set_boolean(&mut self, vrs: &[u32], values: &[c_int]) -> Result<(), Error>;
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [c_int]) -> Result<(), Error>;
    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error>;
    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error>;

    /// From communication point `t` to `t + h`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error>;

    /// `fmi2SetRealInputDerivatives`: the `orders[k]`-th time derivative
    /// of Real input `vrs[k]` for the next step (input interpolation;
    /// requires `can_interpolate_inputs`).
    fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Error> {
        let _ = (vrs, orders, values);
        Err(unsupported(self.name(), "fmi2SetRealInputDerivatives"))
    }

    /// `fmi2GetRealOutputDerivatives` (requires
    /// `max_output_derivative_order` >= every order asked).
    fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), Error> {
        let _ = (vrs, orders, values);
        Err(unsupported(self.name(), "fmi2GetRealOutputDerivatives"))
    }

    /// Save the current state (requires `can_get_and_set_state`).
    fn get_state(&mut self) -> Result<SavedState, Error>;
    /// Go back to a saved state; the state stays saved.
    fn set_state(&mut self, state: &SavedState) -> Result<(), Error>;
    fn free_state(&mut self, state: SavedState) -> Result<(), Error>;

    /// End a simulator that reached step mode (the execution calls it
    /// only then); freeing is the simulator's `Drop`.
    fn terminate(&mut self) -> Result<(), Error>;
    /// What dropping the simulator will do now, for the summary.
    fn cleanup_plan(&self) -> &'static str;
    /// Every line the simulator logged so far.
    fn log_lines(&self) -> Vec<LogLine> {
        Vec::new()
    }
}

/// A box of any simulator is one too, so that a system can mix kinds
/// (`Box<dyn Simulator>`); static dispatch stays the fast path.
impl<S: Simulator + ?Sized> Simulator for Box<S> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn capabilities(&self) -> Capabilities {
        (**self).capabilities()
    }
    fn phase(&self) -> Phase {
        (**self).phase()
    }
    fn setup_experiment(
        &mut self,
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Error> {
        (**self).setup_experiment(tol, start, stop)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        (**self).enter_initialization_mode()
    }
    fn exit_initialization_mode(&mut self, start: f64) -> Result<(), Error> {
        (**self).exit_initialization_mode(start)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        (**self).set_real(vrs, values)
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error> {
        (**self).get_real(vrs, values)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        (**self).set_integer(vrs, values)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Error> {
        (**self).get_integer(vrs, values)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[c_int]) -> Result<(), Error> {
        (**self).set_boolean(vrs, values)
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [c_int]) -> Result<(), Error> {
        (**self).get_boolean(vrs, values)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        (**self).set_string(vrs, values)
    }
    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error> {
        (**self).get_string(vrs)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        (**self).do_step(t, h)
    }
    fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Error> {
        (**self).set_real_input_derivatives(vrs, orders, values)
    }
    fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), Error> {
        (**self).get_real_output_derivatives(vrs, orders, values)
    }
    fn get_state(&mut self) -> Result<SavedState, Error> {
        (**self).get_state()
    }
    fn set_state(&mut self, state: &SavedState) -> Result<(), Error> {
        (**self).set_state(state)
    }
    fn free_state(&mut self, state: SavedState) -> Result<(), Error> {
        (**self).free_state(state)
    }
    fn terminate(&mut self) -> Result<(), Error> {
        (**self).terminate()
    }
    fn cleanup_plan(&self) -> &'static str {
        (**self).cleanup_plan()
    }
    fn log_lines(&self) -> Vec<LogLine> {
        (**self).log_lines()
    }
}

/// The error of a call whose value references and values differ in
/// length: the call is refused before it reaches the model (an FMU would
/// read or write past the shorter slice).
#[cold]
pub fn length_mismatch(instance: &str, function: &'static str, vrs: usize, values: usize) -> Error {
    Error::system(format!(
        "instance {instance}: {function} called with {vrs} value reference(s) but {values} value(s); not called"
    ))
}

/// The error of a call the simulator does not offer.
pub fn unsupported(instance: &str, function: &'static str) -> Error {
    Error::system(format!(
        "instance {instance}: {function} is not supported by this simulator"
    ))
}
