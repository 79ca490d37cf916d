//! The min/max of every parameter and input in the modelDescription are
//! the ranges validate() enforces: a value just outside is refused by
//! name, the bound itself passes the range check.

use fmu_export::{Model, ModelVariables};
use piezo::Piezo;

#[test]
fn every_parameter_and_input_declares_the_range_validate_enforces() {
    fmu_export::checks::declared_bounds_agree::<Piezo>().unwrap_or_else(|e| panic!("{e}"));
}

/// The start model with the Real `name` set to `value`.
fn with(name: &str, value: f64) -> Piezo {
    let mut m = Piezo::start();
    let vr = Piezo::spec_by_name(name).unwrap().value_reference;
    assert!(m.set_real(vr, value));
    m
}

fn refused_by_name(m: &Piezo, name: &str) {
    let e = m.validate().expect_err(name);
    assert!(
        e.0.starts_with(&format!("parameter {name} = ")),
        "{name}: {e}"
    );
}

#[test]
fn an_overflowing_damping_is_refused_by_name_with_any_hysteresis() {
    // c = 1e300 made the stage's terms overflow (a panic with
    // Prandtl-Ishlinskii hysteresis); it is far beyond any guide's damping.
    for hysteresis in [0, 1, 2] {
        let mut m = with("c", 1e300);
        let vr = Piezo::spec_by_name("hysteresis").unwrap().value_reference;
        assert!(m.set_integer(vr, hysteresis));
        refused_by_name(&m, "c");
    }
}
