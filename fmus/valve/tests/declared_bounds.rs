//! The min/max of every parameter and input in the modelDescription are
//! the ranges validate() enforces: a value just outside is refused by
//! name, the bound itself passes the range check.

use fmu_export::{Model, ModelVariables};
use valve::Valve;

#[test]
fn every_parameter_and_input_declares_the_range_validate_enforces() {
    fmu_export::checks::declared_bounds_agree::<Valve>().unwrap_or_else(|e| panic!("{e}"));
}

/// The start model with the Real `name` set to `value`.
fn with(name: &str, value: f64) -> Valve {
    let mut m = Valve::start();
    let vr = Valve::spec_by_name(name).unwrap().value_reference;
    assert!(m.set_real(vr, value));
    m
}

fn refused_by_name(m: &Valve, name: &str) {
    let e = m.validate().expect_err(name);
    assert!(
        e.0.starts_with(&format!("parameter {name} = ")),
        "{name}: {e}"
    );
}

#[test]
fn a_subnormal_diameter_or_resistance_is_refused_by_name() {
    // Positive, so the old checks let them through, to NaN sections and
    // an infinite coil time constant.
    refused_by_name(&with("d_n", 5e-324), "d_n");
    refused_by_name(&with("R", 5e-324), "R");
}
