//! What a careless or hostile host cannot do to the probe: read a
//! non-finite value under fmi2OK, restore a state the instance never had,
//! or leak a state by freeing it after an error.

use super::*;
use crate::ffi;
use fmi2::c_api::{fmi2Component, fmi2FMUstate};

#[test]
fn an_initialization_that_computes_an_infinity_is_an_error_naming_the_output() {
    let (mut i, lines) = fresh();
    // y = 10 fixed_gain overflows: every value set is finite and legal.
    assert_eq!(i.set_real(&[vr("fixed_gain")], &[1e308]), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    let mut v = [0.0];
    assert_eq!(i.get_real(&[vr("y")], &mut v), ERR);
    assert!(
        last_error(&lines).contains("'y' = inf is not finite"),
        "{}",
        last_error(&lines)
    );
    assert_eq!(i.exit_initialization_mode(), ERR);
    assert_eq!(i.state(), State::InitializationMode);
    // A finite gain initializes: the refusal was the value, not the state.
    assert_eq!(i.set_real(&[vr("fixed_gain")], &[2.0]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    assert_eq!(y(&mut i), 20.0);
}

#[test]
fn a_step_that_overflows_is_an_error_naming_the_output() {
    let (mut i, lines) = started();
    assert_eq!(
        i.set_real(&[vr("u"), vr("tunable_gain")], &[1.0, 1e308]),
        OK
    );
    // y = 20 + 1e308 h: finite after one step of 1 s, infinite after two.
    assert_eq!(i.do_step(0.0, 1.0), OK);
    assert_eq!(y(&mut i), 20.0 + 1e308);
    assert_eq!(i.do_step(1.0, 1.0), ERR);
    let e = last_error(&lines);
    assert!(e.contains("output 'y' = inf is not finite"), "{e}");
    assert_eq!(i.state(), State::Error);
    // Nothing non-finite is read under OK afterwards either.
    let mut v = [0.0];
    assert_eq!(i.get_real(&[vr("y")], &mut v), ERR);
    assert_eq!(v[0], 0.0, "the refused value was not written");
    // A state may be taken in Error, and restored: the failed step's
    // infinity stays unread.
    let saved = i.get_fmu_state(None).unwrap().unwrap();
    let bytes = i
        .serialize_fmu_state("fmi2SerializeFMUstate", &saved)
        .unwrap();
    let back = i
        .deserialize_fmu_state(&bytes)
        .expect("a state taken in Error");
    assert_eq!(i.set_fmu_state(&back), OK);
    assert_eq!(i.get_real(&[vr("y")], &mut v), ERR);
}

#[test]
fn a_feedthrough_output_that_is_not_finite_is_refused_when_read() {
    let (mut i, lines) = started();
    // `direct` is computed on reading; a model bug that makes it NaN
    // must not reach the host.
    i.model.direct = f64::NAN;
    let mut v = [7.0];
    assert_eq!(i.get_real(&[vr("direct")], &mut v), ERR);
    assert!(last_error(&lines).contains("'direct' = NaN"));
    assert_eq!(v[0], 7.0);
}

/// A serialized state of `i` whose model was edited first: a buffer with
/// a right digest, as a deliberate forger would make it.
fn forged(i: &Instance<Probe>, edit: impl FnOnce(&mut Probe)) -> Vec<u8> {
    let mut copy = Instance::<Probe>::new(i.guid, Logger::recording(false).0, None);
    copy.run = i.run.clone();
    copy.model = i.model.clone();
    edit(&mut copy.model);
    let saved = copy.get_fmu_state(None).unwrap().unwrap();
    copy.serialize_fmu_state("fmi2SerializeFMUstate", &saved)
        .unwrap()
}

#[test]
fn tampered_serialized_states_are_refused_and_change_nothing() {
    let (mut i, lines) = started();
    assert_eq!(i.set_real(&[vr("u")], &[0.5]), OK);
    assert_eq!(i.do_step(0.0, 0.1), OK);
    let before = (y(&mut i).to_bits(), i.time(), i.state());

    let good = forged(&i, |_| {});
    assert!(
        i.deserialize_fmu_state(&good).is_ok(),
        "an untouched state is accepted"
    );

    // Every single flipped byte is caught: in the header by its checks,
    // in the payload by the digest.
    for at in 0..good.len() {
        let mut bad = good.clone();
        bad[at] ^= 0x10;
        assert!(i.deserialize_fmu_state(&bad).is_err(), "byte {at} flipped");
    }
    assert!(
        last_error(&lines).contains("does not match its digest"),
        "{}",
        last_error(&lines)
    );

    type Edit = fn(&mut Probe);
    let cases: [(Edit, &str); 4] = [
        (|m| m.y = f64::NAN, "model.y = NaN"),
        (
            |m| m.derived_gain = f64::INFINITY,
            "model.derived_gain = inf",
        ),
        (
            |m| m.u = 5.0,
            "input u = 5: must be <= its declared max = 1",
        ),
        (
            |m| m.tunable_gain = -1.0,
            "parameter tunable_gain = -1: must be >= 0",
        ),
    ];
    for (edit, why) in cases {
        assert!(i.deserialize_fmu_state(&forged(&i, edit)).is_err(), "{why}");
        let e = last_error(&lines);
        assert!(
            e.contains("no valid state") && e.contains(why),
            "{why}: {e}"
        );
    }
    for cut in [1, 20, good.len() / 2, good.len() - 1] {
        assert!(
            i.deserialize_fmu_state(&good[..cut]).is_err(),
            "cut at {cut}"
        );
    }
    assert_eq!((y(&mut i).to_bits(), i.time(), i.state()), before);
    assert_eq!(i.do_step(0.1, 0.1), OK, "the instance goes on as before");
}

#[test]
fn a_state_taken_before_initialization_may_hold_parameters_not_yet_validated() {
    let (mut i, _) = fresh();
    // Refused by validate only when initialization ends, as a host may set
    // a parameter in several calls; its state is a state all the same.
    i.model.tunable_gain = -1.0;
    assert!(i.deserialize_fmu_state(&forged(&i, |_| {})).is_ok());
}

#[test]
fn a_state_is_freed_in_the_error_and_fatal_states_too() {
    for state in [State::Error, State::Fatal] {
        let (mut i, _) = started();
        let saved = i.get_fmu_state(None).unwrap().unwrap();
        i.run.state = state;
        assert_eq!(i.free_fmu_state(saved), OK, "{state:?}");
    }
}

#[test]
fn the_c_abi_frees_a_state_after_fmi2_fatal_and_clears_the_hosts_pointer() {
    let (i, _) = started();
    let c = Box::into_raw(Box::new(i)) as fmi2Component;
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: `c` is a live instance of Probe made above, `state` a local
    // the functions write; the instance is freed at the end, once.
    unsafe {
        assert_eq!(ffi::get_fmu_state::<Probe>(c, &mut state), OK);
        assert!(!state.is_null());
        (*(c as *mut Instance<Probe>)).run.state = State::Fatal;
        assert_eq!(ffi::free_fmu_state::<Probe>(c, &mut state), OK);
        assert!(state.is_null(), "the host's pointer is cleared once freed");
        ffi::free_instance::<Probe>(c);
    }
}

#[test]
fn the_bounds_checker_finds_a_model_whose_validate_ignores_its_declared_range() {
    // The probe declares u in [-1, 1] but its validate never looks, and
    // its gains declare no range at all.
    let e = crate::checks::declared_bounds_agree::<Probe>().unwrap_err();
    assert!(
        e.contains("'u' = 1.0000000000000002, outside its declared max, is accepted"),
        "{e}"
    );
    assert!(
        e.contains("'u' = -1.0000000000000002, outside its declared min, is accepted"),
        "{e}"
    );
    assert!(
        e.contains("fixed parameter 'fixed_gain' declares no min or no max"),
        "{e}"
    );
    // Integers step by one past their bounds.
    assert!(e.contains("'n' = 6, outside its declared max"), "{e}");
}

#[test]
fn a_state_taken_after_a_failed_initialization_is_restored() {
    let (mut i, _) = fresh();
    assert_eq!(i.set_real(&[vr("fixed_gain")], &[1e308]), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    // y = 10 fixed_gain = inf: refused, and left in the model until the
    // next initialization computes it again.
    assert_eq!(i.exit_initialization_mode(), ERR);
    let saved = i.get_fmu_state(None).unwrap().unwrap();
    let bytes = i
        .serialize_fmu_state("fmi2SerializeFMUstate", &saved)
        .unwrap();
    let back = i
        .deserialize_fmu_state(&bytes)
        .expect("the host's own state");
    assert_eq!(i.set_fmu_state(&back), OK);
    assert_eq!(i.set_real(&[vr("fixed_gain")], &[2.0]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    assert_eq!(y(&mut i), 20.0);
}
