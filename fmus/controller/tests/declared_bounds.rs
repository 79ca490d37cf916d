//! The min/max of every parameter and input in the modelDescription are
//! the ranges validate() enforces: a value just outside is refused by
//! name, the bound itself passes the range check.

use controller::Controller;
use fmu_export::{Model, ModelVariables};

#[test]
fn every_parameter_and_input_declares_the_range_validate_enforces() {
    fmu_export::checks::declared_bounds_agree::<Controller>().unwrap_or_else(|e| panic!("{e}"));
}

/// The start model with the Real `name` set to `value`.
fn with(name: &str, value: f64) -> Controller {
    let mut m = Controller::start();
    let vr = Controller::spec_by_name(name).unwrap().value_reference;
    assert!(m.set_real(vr, value));
    m
}

fn refused_by_name(m: &Controller, name: &str) {
    let e = m.validate().expect_err(name);
    assert!(
        e.0.starts_with(&format!("parameter {name} = ")),
        "{name}: {e}"
    );
}

#[test]
fn a_coil_voltage_the_valve_would_refuse_is_refused_here_first() {
    // The valve's coil inputs are declared 0..30 V.
    refused_by_name(&with("u_coil", 48.0), "u_coil");
    assert!(with("u_coil", 30.0).validate().is_ok());
}
