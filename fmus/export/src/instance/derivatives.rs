//! `fmi2SetRealInputDerivatives` and `fmi2GetRealOutputDerivatives`.

use fmi2::c_api::fmi2Status;

use super::Instance;
use crate::input_ramps::MAX_ORDER as MAX_INPUT_ORDER;
use crate::model::Model;
use crate::state_machine::allowed;
use crate::variables::{Causality, Kind, Variability};

impl<M: Model> Instance<M> {
    /// `canInterpolateInputs` of this model.
    pub fn can_interpolate_inputs() -> bool {
        M::start().input_ramps().is_some()
    }

    /// Check every triple first, then record them all: a refused call
    /// leaves the derivatives as they were.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> fmi2Status {
        const F: &str = "fmi2SetRealInputDerivatives";
        if let Err(s) = self.check(F, allowed::SET_INPUT_DERIVATIVES) {
            return s;
        }
        if vrs.is_empty() {
            return fmi2Status::OK;
        }
        if self.model.input_ramps().is_none() {
            return self.fail(
                F,
                format!(
                    "not supported: {} holds its inputs over a step (canInterpolateInputs is false)",
                    M::MODEL_IDENTIFIER
                ),
            );
        }
        for ((vr, order), v) in vrs.iter().zip(orders).zip(values) {
            let spec = match self.spec(F, *vr, Kind::Real) {
                Ok(s) => s,
                Err(s) => return s,
            };
            if spec.causality != Causality::Input || spec.variability != Variability::Continuous {
                return self.fail(
                    F,
                    format!(
                        "'{}' is a {} of variability {:?}: only continuous Real inputs take derivatives",
                        spec.name,
                        spec.role(),
                        spec.variability
                    ),
                );
            }
            if !(1..=MAX_INPUT_ORDER as i32).contains(order) {
                return self.fail(
                    F,
                    format!(
                        "order {order} of '{}' is not supported (orders 1 ..= {MAX_INPUT_ORDER})",
                        spec.name
                    ),
                );
            }
            if !v.is_finite() {
                return self.fail(
                    F,
                    format!(
                        "derivative of order {order} of '{}' = {v}: the value must be finite",
                        spec.name
                    ),
                );
            }
        }
        let ramps = self.model.input_ramps().expect("checked above");
        let before = *ramps;
        for ((vr, order), v) in vrs.iter().zip(orders).zip(values) {
            if let Err(e) = ramps.set(*vr, *order as u32, *v) {
                *ramps = before;
                return self.fail(F, e);
            }
        }
        fmi2Status::OK
    }

    /// Before a step: the ramps start at its communication point.
    pub(super) fn begin_ramps(&mut self, t: f64) {
        if let Some(r) = self.model.input_ramps() {
            r.begin_step(t);
        }
    }

    /// After a step (whatever its outcome): the derivatives were for it
    /// only.
    pub(super) fn end_ramps(&mut self) {
        if let Some(r) = self.model.input_ramps() {
            r.clear();
        }
    }

    /// New values of inputs `vrs` replace their polynomials: a value set
    /// alone means the value holds.
    #[inline]
    pub(super) fn input_values_set(&mut self, vrs: &[u32]) {
        if let Some(r) = self.model.input_ramps() {
            for vr in vrs {
                r.clear_input(*vr);
            }
        }
    }

    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> fmi2Status {
        const F: &str = "fmi2GetRealOutputDerivatives";
        if let Err(s) = self.check(F, allowed::GET_OUTPUT_DERIVATIVES) {
            return s;
        }
        if vrs.is_empty() {
            return fmi2Status::OK;
        }
        // Derivatives of feedthrough outputs follow the inputs set since.
        if self.run.outputs_dirty {
            self.model.calculate_outputs();
            self.run.outputs_dirty = false;
        }
        if M::MAX_OUTPUT_DERIVATIVE_ORDER == 0 {
            return self.fail(
                F,
                format!(
                    "not supported: {} gives no output derivatives (maxOutputDerivativeOrder is 0)",
                    M::MODEL_IDENTIFIER
                ),
            );
        }
        for ((vr, order), out) in vrs.iter().zip(orders).zip(values.iter_mut()) {
            let spec = match self.spec(F, *vr, Kind::Real) {
                Ok(s) => s,
                Err(s) => return s,
            };
            if spec.causality != Causality::Output {
                return self.fail(
                    F,
                    format!(
                        "'{}' is a {}, not an output: only outputs have derivatives here",
                        spec.name,
                        spec.role()
                    ),
                );
            }
            if !(1..=M::MAX_OUTPUT_DERIVATIVE_ORDER as i32).contains(order) {
                return self.fail(
                    F,
                    format!(
                        "order {order} of '{}' is not supported (orders 1 ..= maxOutputDerivativeOrder = {})",
                        spec.name,
                        M::MAX_OUTPUT_DERIVATIVE_ORDER
                    ),
                );
            }
            *out = if spec.variability == Variability::Continuous {
                match self.model.output_derivative(*vr, *order as u32) {
                    Some(d) => d,
                    None => {
                        return self.fail(
                            F,
                            format!(
                            "{} gives no derivative of order {order} of '{}' (a bug of the model)",
                            M::MODEL_IDENTIFIER,
                            spec.name
                        ),
                        )
                    }
                }
            } else {
                // Piecewise constant between events: zero almost everywhere.
                0.0
            };
            if !out.is_finite() {
                return self.fail(
                    F,
                    format!(
                        "the derivative of order {order} of '{}' = {} is not finite",
                        spec.name, out
                    ),
                );
            }
        }
        fmi2Status::OK
    }
}
