//! What the host reads is finite: a model whose step or initialization
//! left a NaN or an infinity in a calculated parameter, an output or a
//! local variable answers fmi2Error naming it, never fmi2OK.
//!
//! Checked once here for every model, after `initialize` and after every
//! `do_step`: first all at once on the fields
//! ([`crate::ModelVariables::computed_reals_finite`], a multiply and an add per
//! variable), and only if that fails variable by variable through the
//! table, to name the culprit. No allocation either way.

use crate::model::Model;
use crate::variables::VariableSpec;

use super::Instance;

impl<M: Model> Instance<M> {
    /// The first computed Real that is not finite, and its value.
    pub(super) fn first_non_finite(&self) -> Option<(&'static VariableSpec, f64)> {
        M::VARIABLES
            .iter()
            .filter(|s| s.is_computed_real())
            .find_map(|s| {
                let v = self.model.get_real(s.value_reference)?;
                (!v.is_finite()).then_some((s, v))
            })
    }

    /// `Err` with the message naming the first non-finite computed Real.
    pub(super) fn computed_values_finite(&self) -> Result<(), String> {
        if self.model.computed_reals_finite() {
            return Ok(());
        }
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
