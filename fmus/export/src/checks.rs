//! Parameter checks every model's `validate` needs. A NaN fails them all
//! (the comparisons are written so that it does), and the message names
//! the parameter and its value.

use crate::model::Model;
use crate::model::ModelError;
use crate::variables::{Causality, Kind, ModelVariables, VariableSpec};

/// Whether `x` is finite and > 0 (false for a NaN), in three
/// instructions: as an integer, a positive finite float's bits minus one
/// lie below those of the largest finite float, and +0 (wrapping round),
/// any negative (sign bit set), infinity and NaN all land above. LLVM
/// turns `x > 0.0 && x.is_finite()` into a classification five times as
/// long, a tenth of a one-state model's integration step.
#[inline(always)]
pub(crate) fn is_positive_finite(x: f64) -> bool {
    x.to_bits().wrapping_sub(1) < f64::MAX.to_bits()
}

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

/// For a model's own tests: every Real parameter and input declares both
/// a min and a max, the start values lie inside and validate, and
/// `validate` agrees with each declared bound, one variable at a time from
/// the start values: the nearest value outside is refused, naming the
/// variable; the bound itself passes the bound check (the model may still
/// refuse it for a relation with another parameter, as `z_max` below the
/// air gap `d`, but not for its range). The error lists every
/// disagreement.
pub fn declared_bounds_agree<M: Model>() -> Result<(), String> {
    let mut wrong = Vec::new();
    if let Err(e) = M::start().validate() {
        wrong.push(format!("the start values are refused: {e}"));
    }
    for spec in M::VARIABLES {
        if !matches!(spec.causality, Causality::Parameter | Causality::Input) {
            continue;
        }
        if spec.kind == Kind::Real && (spec.min.is_none() || spec.max.is_none()) {
            wrong.push(format!(
                "{} '{}' declares no min or no max",
                spec.role(),
                spec.name
            ));
        }
        for (bound, outside) in bound_probes(spec) {
            let Some(mut m) = with_value::<M>(spec, outside) else {
                continue;
            };
            match m.validate() {
                Ok(()) => wrong.push(format!(
                    "'{}' = {outside}, outside its declared {bound}, is accepted",
                    spec.name
                )),
                Err(e) if !e.0.contains(&format!("{} = ", spec.name)) => wrong.push(format!(
                    "'{}' = {outside} is refused without naming it: {e}",
                    spec.name
                )),
                Err(_) => {}
            }
            let at = if bound == "min" { spec.min } else { spec.max };
            if let Some(at) = at {
                m = with_value::<M>(spec, at).expect("the bound itself is representable");
                if let Err(e) = m.validate() {
                    if e.0.contains("its declared") {
                        wrong.push(format!(
                            "'{}' = {at}, its declared {bound}, is refused as out of range: {e}",
                            spec.name
                        ));
                    }
                }
            }
        }
    }
    if wrong.is_empty() {
        Ok(())
    } else {
        Err(wrong.join("\n"))
    }
}

/// ("min" | "max", the nearest value beyond it) for each declared bound.
fn bound_probes(spec: &VariableSpec) -> Vec<(&'static str, f64)> {
    let mut probes = Vec::new();
    let beyond = |x: f64, down: bool| match spec.kind {
        Kind::Integer => x + if down { -1.0 } else { 1.0 },
        _ if down => x.next_down(),
        _ => x.next_up(),
    };
    if let Some(min) = spec.min {
        probes.push(("min", beyond(min, true)));
    }
    if let Some(max) = spec.max {
        probes.push(("max", beyond(max, false)));
    }
    probes
}

/// The start model with `spec` set to `value` (`None` if an Integer
/// cannot hold it).
fn with_value<M: ModelVariables>(spec: &VariableSpec, value: f64) -> Option<M> {
    let mut m = M::start();
    let vr = spec.value_reference;
    let set = match spec.kind {
        Kind::Real => m.set_real(vr, value),
        Kind::Integer => {
            let i = value as i32;
            f64::from(i) == value && m.set_integer(vr, i)
        }
        Kind::Boolean => false,
    };
    set.then_some(m)
}

#[cfg(test)]
mod tests {
    #[test]
    fn positive_finite_by_bits_agrees_with_the_float_comparisons() {
        let tiny = f64::from_bits(1);
        for x in [
            0.0,
            -0.0,
            tiny,
            -tiny,
            f64::MIN_POSITIVE,
            1e-300,
            1.0,
            1e300,
            f64::MAX,
            -f64::MAX,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ] {
            assert_eq!(
                super::is_positive_finite(x),
                x > 0.0 && x.is_finite(),
                "{x:e} ({:#x})",
                x.to_bits()
            );
        }
    }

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
