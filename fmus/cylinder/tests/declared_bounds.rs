//! The min/max of every parameter and input in the modelDescription are
//! the ranges validate() enforces: a value just outside is refused by
//! name, the bound itself passes the range check.

use cylinder::Cylinder;
use fmu_export::{Model, ModelVariables};

#[test]
fn every_parameter_and_input_declares_the_range_validate_enforces() {
    fmu_export::checks::declared_bounds_agree::<Cylinder>().unwrap_or_else(|e| panic!("{e}"));
}

/// The start model with the Real `name` set to `value`.
fn with(name: &str, value: f64) -> Cylinder {
    let mut m = Cylinder::start();
    let vr = Cylinder::spec_by_name(name).unwrap().value_reference;
    assert!(m.set_real(vr, value));
    m
}

fn refused_by_name(m: &Cylinder, name: &str) {
    let e = m.validate().expect_err(name);
    assert!(
        e.0.starts_with(&format!("parameter {name} = ")),
        "{name}: {e}"
    );
}

#[test]
fn a_subnormal_start_pressure_is_refused_by_name() {
    // Positive, so the old check let it through, to a NaN temperature.
    refused_by_name(&with("P2_start", 5e-324), "P2_start");
    refused_by_name(&with("P1_start", 5e-324), "P1_start");
}
