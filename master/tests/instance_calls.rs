//! Calls on a real FMU instance whose slices do not match are refused
//! before they reach the FMU (which would read or write past the shorter
//! one), with the function and both lengths in the message.

mod common;

use common::*;
use pneutronic::import::{InstanceOptions, Phase};
use pneutronic::{Fmu, Instance};

#[test]
fn mismatched_value_references_and_values_are_refused_by_name() {
    if !packaged(&["lag"]) {
        return;
    }
    let fmu = std::sync::Arc::new(Fmu::open(&fmu("lag")).unwrap());
    let vr = |name: &str| fmu.variable(name).unwrap().1.value_reference;
    let (k, tau, crossings, above) = (vr("k"), vr("tau"), vr("crossings"), vr("above"));
    let mut inst = Instance::new(fmu.clone(), "lag1", &InstanceOptions::default()).unwrap();
    let expect = |r: Result<(), pneutronic::Error>, function: &str, n: usize, m: usize| {
        let e = r.expect_err(function).to_string();
        assert_eq!(
            e,
            format!("instance lag1: {function} called with {n} value reference(s) but {m} value(s); not called")
        );
    };
    expect(inst.set_real(&[k, tau], &[1.0]), "fmi2SetReal", 2, 1);
    expect(inst.get_real(&[k], &mut [0.0; 3]), "fmi2GetReal", 1, 3);
    expect(
        inst.set_integer(&[crossings, crossings], &[1]),
        "fmi2SetInteger",
        2,
        1,
    );
    expect(
        inst.get_integer(&[crossings; 4], &mut [0]),
        "fmi2GetInteger",
        4,
        1,
    );
    expect(
        inst.set_boolean(&[above, above], &[]),
        "fmi2SetBoolean",
        2,
        0,
    );
    expect(
        inst.get_boolean(&[above; 2], &mut [0]),
        "fmi2GetBoolean",
        2,
        1,
    );
    expect(inst.set_string(&[k], &[]), "fmi2SetString", 1, 0);
    // Nothing reached the FMU: the instance is still usable.
    assert_eq!(inst.phase(), Phase::Instantiated);
    let mut x = [0.0; 2];
    inst.set_real(&[k], &[2.5]).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.get_real(&[k, tau], &mut x).unwrap();
    assert_eq!(x, [2.5, 0.1]);
}

#[test]
fn a_saved_state_brings_the_values_back() {
    if !packaged(&["lag"]) {
        return;
    }
    let fmu = std::sync::Arc::new(Fmu::open(&fmu("lag")).unwrap());
    let mut inst = Instance::new(fmu.clone(), "lag1", &InstanceOptions::default()).unwrap();
    if !fmu.co_simulation.can_get_and_set_fmu_state {
        let e = inst.get_state().unwrap_err().to_string();
        assert!(
            e.contains("instance lag1: fmi2GetFMUstate needs canGetAndSetFMUstate"),
            "{e}"
        );
        return;
    }
    let k = fmu.variable("k").unwrap().1.value_reference;
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real(&[k], &[3.0]).unwrap();
    let saved = inst.get_state().unwrap();
    inst.set_real(&[k], &[4.0]).unwrap();
    inst.set_state(&saved).unwrap();
    let mut x = [0.0];
    inst.get_real(&[k], &mut x).unwrap();
    assert_eq!(x, [3.0], "the saved value is back");
    inst.free_state(saved).unwrap();
}

#[test]
fn derivative_calls_are_checked_against_what_the_fmu_declares() {
    if !packaged(&["lag"]) {
        return;
    }
    let fmu = std::sync::Arc::new(Fmu::open(&fmu("lag")).unwrap());
    let vr = |name: &str| fmu.variable(name).unwrap().1.value_reference;
    let (u, y) = (vr("u"), vr("y"));
    let cs = &fmu.co_simulation;
    let mut inst = Instance::new(fmu.clone(), "lag1", &InstanceOptions::default()).unwrap();
    let e = inst
        .set_real_input_derivatives(&[u, u], &[1], &[0.5, 0.5])
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "instance lag1: fmi2SetRealInputDerivatives called with 2 value reference(s), 1 order(s) and 2 value(s); not called"
    );
    // An order past maxOutputDerivativeOrder never reaches the FMU.
    let past = cs.max_output_derivative_order as i32 + 1;
    let e = inst
        .get_real_output_derivatives(&[y], &[past], &mut [0.0])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("fmi2GetRealOutputDerivatives not called: an order is outside 1 ..= maxOutputDerivativeOrder")
            && e.contains(&format!("orders [{past}]")),
        "{e}"
    );
    if !cs.can_interpolate_inputs {
        let e = inst
            .set_real_input_derivatives(&[u], &[1], &[0.5])
            .unwrap_err()
            .to_string();
        assert!(e.contains("canInterpolateInputs is not true"), "{e}");
    }
    assert_eq!(inst.phase(), Phase::Instantiated, "no call reached the FMU");
}
