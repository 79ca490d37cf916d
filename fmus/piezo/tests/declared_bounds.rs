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

#[test]
fn a_forged_state_whose_vectors_do_not_fit_its_system_is_refused() {
    use fmu_export::{Instance, Logger};
    let guid: &'static str = Box::leak(
        fmu_export::describe::<Piezo>()
            .unwrap()
            .guid
            .clone()
            .into_boxed_str(),
    );
    let mut i = Instance::<Piezo>::new(guid, Logger::recording(false).0, None);
    assert_eq!(
        i.enter_initialization_mode(),
        fmu_export::fmi2::c_api::fmi2Status::OK
    );
    assert_eq!(
        i.exit_initialization_mode(),
        fmu_export::fmi2::c_api::fmi2Status::OK
    );
    let saved = i.get_fmu_state(None).unwrap().unwrap();
    let bytes = i
        .serialize_fmu_state("fmi2SerializeFMUstate", &saved)
        .unwrap();
    assert!(
        i.deserialize_fmu_state(&bytes).is_ok(),
        "a true state is accepted"
    );
    // Prandtl-Ishlinskii hysteresis in the parameters, the Bouc-Wen system
    // (no operator memory) in the state: what a forger who edits one
    // field gets. Rebuilt through the model so that the digest is right.
    let mut forged = i.model().clone();
    let vr = Piezo::spec_by_name("hysteresis").unwrap().value_reference;
    assert!(forged.set_integer(vr, 1));
    assert!(forged.validate().is_ok(), "the parameters alone are valid");
    let e = forged.check_restored().unwrap_err();
    assert!(e.0.contains("does not follow from its parameters"), "{e}");
    assert!(i.model().check_restored().is_ok());
}
