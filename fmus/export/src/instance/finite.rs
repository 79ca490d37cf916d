//! What the host reads is finite: a model whose step or initialization
//! left a NaN or an infinity in a calculated parameter, an output or a
//! local variable answers fmi2Error naming it, never fmi2OK.
//!
//! Checked once here for every model, after `initialize` and after every
//! `do_step`: a loop over the model's static variable table, without
//! allocation, so that it costs a few nanoseconds per variable per step.

use crate::model::Model;
use crate::variables::{Causality, Kind, VariableSpec};

use super::Instance;

/// The variables the model computes (the host sets the others, bounded
/// and finite on the way in).
fn computed(spec: &VariableSpec) -> bool {
    spec.kind == Kind::Real
        && matches!(
            spec.causality,
            Causality::Output | Causality::CalculatedParameter | Causality::Local
        )
}

impl<M: Model> Instance<M> {
    /// The first computed Real that is not finite, and its value.
    pub(super) fn first_non_finite(&self) -> Option<(&'static VariableSpec, f64)> {
        M::VARIABLES.iter().filter(|s| computed(s)).find_map(|s| {
            let v = self.model.get_real(s.value_reference)?;
            (!v.is_finite()).then_some((s, v))
        })
    }

    /// `Err` with the message naming the first non-finite computed Real.
    pub(super) fn computed_values_finite(&self) -> Result<(), String> {
        match self.first_non_finite() {
            None => Ok(()),
            Some((spec, v)) => Err(format!(
                "the {} '{}' = {v} is not finite",
                spec.role(),
                spec.name
            )),
        }
    }
}
