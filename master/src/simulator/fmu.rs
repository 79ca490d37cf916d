//! An FMU instance is a simulator: each call is the [`Instance`] method
//! of the same name (which checks lengths and statuses).

use std::os::raw::c_int;

use super::{Capabilities, SavedState, Simulator};
use crate::import::{Instance, LogLine, Phase};
use crate::Error;

impl Simulator for Instance {
    fn name(&self) -> &str {
        Instance::name(self)
    }

    fn capabilities(&self) -> Capabilities {
        let cs = &self.fmu().co_simulation;
        Capabilities {
            can_get_and_set_state: cs.can_get_and_set_fmu_state,
            can_handle_variable_step: cs.can_handle_variable_communication_step_size,
            can_interpolate_inputs: cs.can_interpolate_inputs,
            max_output_derivative_order: cs.max_output_derivative_order,
            max_input_derivative_order: self.fmu().max_input_derivative_order(),
            continuous_states: self.fmu().continuous_states(),
        }
    }

    fn phase(&self) -> Phase {
        Instance::phase(self)
    }

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Error> {
        Instance::setup_experiment(self, tolerance, start, stop)
    }

    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        Instance::enter_initialization_mode(self)
    }

    fn exit_initialization_mode(&mut self, start: f64) -> Result<(), Error> {
        Instance::exit_initialization_mode(self, start)
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        Instance::set_real(self, vrs, values)
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error> {
        Instance::get_real(self, vrs, values)
    }

    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        Instance::set_integer(self, vrs, values)
    }

    #[inline]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Error> {
        Instance::get_integer(self, vrs, values)
    }

    #[inline]
    fn set_boolean(&mut self, vrs: &[u32], values: &[c_int]) -> Result<(), Error> {
        Instance::set_boolean(self, vrs, values)
    }

    #[inline]
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [c_int]) -> Result<(), Error> {
        Instance::get_boolean(self, vrs, values)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        Instance::set_string(self, vrs, values)
    }

    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error> {
        Instance::get_string(self, vrs)
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        Instance::do_step(self, t, h)
    }

    fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Error> {
        Instance::set_real_input_derivatives(self, vrs, orders, values)
    }

    fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), Error> {
        Instance::get_real_output_derivatives(self, vrs, orders, values)
    }

    fn get_state(&mut self) -> Result<SavedState, Error> {
        Instance::get_state(self)
    }

    fn set_state(&mut self, state: &SavedState) -> Result<(), Error> {
        Instance::set_state(self, state)
    }

    fn free_state(&mut self, state: SavedState) -> Result<(), Error> {
        Instance::free_state(self, state)
    }

    fn terminate(&mut self) -> Result<(), Error> {
        Instance::terminate(self)
    }

    fn cleanup_plan(&self) -> &'static str {
        Instance::cleanup_plan(self)
    }

    fn log_lines(&self) -> Vec<LogLine> {
        self.log().lines()
    }
}
