//! Parameter checks every model's `validate` needs. A NaN fails them all
//! (the comparisons are written so that it does), and the message names
//! the parameter and its value.

use crate::model::ModelError;
use crate::variables::{Causality, Kind, ModelVariables};

/// `value` must be finite and > 0.
pub fn positive(name: &str, value: f64) -> Result<(), ModelError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::parameter(name, value, "must be > 0"))
    }
}

/// `value` must be finite and >= 0.
pub fn non_negative(name: &str, value: f64) -> Result<(), ModelError> {
    if value >= 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::parameter(name, value, "must be >= 0"))
    }
}

/// Every parameter and input of `model` within the `min`/`max` its
/// modelDescription declares, and every Real of them finite. A model's
/// `validate` calls this first, so that what the description declares and
/// what the model accepts are one and the same rule (a value set through
/// fmi2SetReal is bounded on the way in already; this catches the values
/// that reach the model another way: start values, a deserialized state).
pub fn declared_bounds<M: ModelVariables>(model: &M) -> Result<(), ModelError> {
    for spec in M::VARIABLES {
        if !matches!(spec.causality, Causality::Parameter | Causality::Input) {
            continue;
        }
        let value = match spec.kind {
            Kind::Real => model.get_real(spec.value_reference),
            Kind::Integer => model.get_integer(spec.value_reference).map(f64::from),
            Kind::Boolean => None,
        };
        let Some(value) = value else { continue };
        let what = if spec.causality == Causality::Input {
            "input"
        } else {
            "parameter"
        };
        let refuse = |why: String| ModelError(format!("{what} {} = {value}: {why}", spec.name));
        // Finite from here on, so the comparisons below are total.
        if !value.is_finite() {
            return Err(refuse("must be finite".into()));
        }
        if let Some(min) = spec.min.filter(|min| value < *min) {
            return Err(refuse(format!("must be >= its declared min = {min}")));
        }
        if let Some(max) = spec.max.filter(|max| value > *max) {
            return Err(refuse(format!("must be <= its declared max = {max}")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_and_infinity_fail_and_the_message_names_the_parameter() {
        assert!(positive("m", 1.0).is_ok());
        assert!(non_negative("c", 0.0).is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(positive("m", bad).is_err(), "{bad}");
        }
        assert_eq!(
            non_negative("c", -2.0).unwrap_err().0,
            "parameter c = -2: must be >= 0"
        );
        assert!(non_negative("c", f64::NAN).is_err());
    }
}
