//! Parameter checks every model's `validate` needs. A NaN fails them all
//! (the comparisons are written so that it does), and the message names
//! the parameter and its value.

use crate::model::ModelError;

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
