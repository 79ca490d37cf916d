//! A sample instant runs when its input arrives: setting `y` at a
//! communication point that is a sample instant not yet taken runs that
//! sample provisionally, the outputs answer it, and the step from there
//! commits it once. Through the export layer's safe `Instance`.

use controller::Controller;
use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::{Instance, Logger, ModelVariables};

fn vr(name: &str) -> u32 {
    Controller::spec_by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

fn started() -> Instance<Controller> {
    let d = fmu_export::describe::<Controller>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = Instance::<Controller>::new(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_real(&[vr("y")], &[0.0]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i
}

/// In AR at t = 30 ms (30 samples at rest end Reference), with the
/// sample of t = 30 ms not yet taken.
fn in_ar_at_30_ms() -> Instance<Controller> {
    let mut i = started();
    assert_eq!(i.do_step(0.0, 0.030), OK);
    assert_eq!(phase(&mut i), 1, "AR");
    i
}

fn phase(i: &mut Instance<Controller>) -> i32 {
    let mut p = [0];
    assert_eq!(i.get_integer(&[vr("phase")], &mut p), OK);
    p[0]
}

fn reals(i: &mut Instance<Controller>, names: &[&str]) -> Vec<f64> {
    let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
    let mut v = vec![0.0; vrs.len()];
    assert_eq!(i.get_real(&vrs, &mut v), OK);
    v
}

fn set_y(i: &mut Instance<Controller>, y: f64) {
    assert_eq!(i.set_real(&[vr("y")], &[y]), OK);
}

/// The whole instance (run bookkeeping and model) as the bytes of its
/// serialized FMU state: equal bytes, equal instances.
fn state_bytes(i: &Instance<Controller>) -> Vec<u8> {
    let b = i.get_fmu_state(None).unwrap().expect("a new state");
    let bytes = i.serialize_fmu_state("test", &b).unwrap();
    assert_eq!(i.free_fmu_state(b), OK);
    bytes
}

/// Past y_f,0 = 220 mm: the sample that sees it switches AR -> AL and
/// releases solenoid 1.
const PAST_Y_F: f64 = 0.221;
const SHORT_OF_Y_F: f64 = 0.1;

#[test]
fn every_output_declares_that_it_depends_on_y() {
    for name in [
        "u1", "u2", "u3", "u_a", "phase", "trial", "y_f", "epsilon", "done", "lambda", "y_q",
    ] {
        let spec = Controller::spec_by_name(name).unwrap();
        assert_eq!(spec.depends_on, [vr("y")], "{name}");
    }
}

#[test]
fn outputs_keep_the_left_limit_until_y_is_set_then_answer_it() {
    let mut i = in_ar_at_30_ms();
    assert_eq!(reals(&mut i, &["u1", "y_q"]), [24.0, 0.0], "left limit");
    set_y(&mut i, PAST_Y_F);
    assert_eq!(phase(&mut i), 2, "the sample at 30 ms sees y past y_f: AL");
    let [u1, y_q] = reals(&mut i, &["u1", "y_q"])[..] else {
        unreachable!()
    };
    assert_eq!(u1, 0.0, "AL releases solenoid 1");
    assert!((y_q - PAST_Y_F).abs() <= 0.5 * 0.025e-3, "y_q = {y_q}");
}

#[test]
fn the_last_y_set_at_an_instant_wins() {
    let mut i = in_ar_at_30_ms();
    set_y(&mut i, PAST_Y_F);
    assert_eq!(phase(&mut i), 2);
    set_y(&mut i, SHORT_OF_Y_F);
    assert_eq!(phase(&mut i), 1, "re-run from the state before the sample");
    assert_eq!(i.do_step(0.030, 0.001), OK);
    assert_eq!(
        phase(&mut i),
        1,
        "the step commits the sample of the last y"
    );

    // The same as a host that set only the last value: bit for bit.
    let mut once = in_ar_at_30_ms();
    set_y(&mut once, SHORT_OF_Y_F);
    assert_eq!(once.do_step(0.030, 0.001), OK);
    assert_eq!(state_bytes(&i), state_bytes(&once));
}

#[test]
fn the_step_commits_the_provisional_sample_once() {
    // Read after the set (provisional sample) or not: the same instance
    // after the step, so the sample was not applied twice.
    let mut read = in_ar_at_30_ms();
    set_y(&mut read, PAST_Y_F);
    assert_eq!(phase(&mut read), 2);
    assert_eq!(read.do_step(0.030, 0.001), OK);
    let mut unread = in_ar_at_30_ms();
    set_y(&mut unread, PAST_Y_F);
    assert_eq!(unread.do_step(0.030, 0.001), OK);
    assert_eq!(phase(&mut read), 2);
    assert_eq!(state_bytes(&read), state_bytes(&unread));
    // The next instant is a new sample: its set answers it again.
    set_y(&mut read, PAST_Y_F + 0.001);
    let y_q = reals(&mut read, &["y_q"])[0];
    assert!((y_q - (PAST_Y_F + 0.001)).abs() <= 0.5 * 0.025e-3, "{y_q}");
}

#[test]
fn between_sample_instants_setting_y_changes_nothing() {
    let mut i = in_ar_at_30_ms();
    assert_eq!(i.do_step(0.030, 0.0005), OK); // takes the sample of 30 ms
    set_y(&mut i, PAST_Y_F);
    assert_eq!(phase(&mut i), 1, "30.5 ms is no sample instant");
    assert_eq!(reals(&mut i, &["u1"]), [24.0]);
    assert_eq!(i.do_step(0.0305, 0.0005), OK);
    assert_eq!(
        phase(&mut i),
        1,
        "the sample of 31 ms belongs to the next step"
    );
    set_y(&mut i, PAST_Y_F);
    assert_eq!(phase(&mut i), 2, "set at 31 ms: that sample answers it");
}

#[test]
fn an_fmu_state_carries_the_provisional_sample() {
    let mut i = in_ar_at_30_ms();
    set_y(&mut i, PAST_Y_F);
    assert_eq!(phase(&mut i), 2);
    let saved = i.get_fmu_state(None).unwrap().expect("a new state");
    let before = state_bytes(&i);
    assert_eq!(i.do_step(0.030, 0.001), OK);
    let after_step = state_bytes(&i);
    assert_eq!(i.set_fmu_state(&saved), OK);
    assert_eq!(state_bytes(&i), before, "restored bit for bit");
    assert_eq!(phase(&mut i), 2, "the provisional outputs come back");
    assert_eq!(i.do_step(0.030, 0.001), OK);
    assert_eq!(state_bytes(&i), after_step, "and the step commits it alike");
    assert_eq!(i.free_fmu_state(saved), OK);
}

/// Every output, as f64.
fn outputs(i: &mut Instance<Controller>) -> Vec<f64> {
    let mut v = reals(
        i,
        &["u1", "u2", "u3", "u_a", "y_f", "epsilon", "lambda", "y_q"],
    );
    v.push(f64::from(phase(i)));
    v
}

#[test]
fn a_set_at_each_sample_answers_what_the_step_from_there_gives() {
    // A slide that ramps through y_f at several speeds: the braking timer
    // arms between samples, nearer the one before or the one after. At
    // every communication point the outputs read after setting y are
    // those a host reads after the step from there (the Gauss-Seidel
    // host stepping the controller first): no sample of delay.
    for v in [0.3, 0.45, 0.6, 0.75, 0.8] {
        let (mut early, mut late) = (started(), started());
        let (h, mut t) = (0.001, 0.0);
        let mut switched = false;
        for k in 0..1000 {
            // At rest for 40 ms (Reference -> AR), then moving.
            let y = (v * (k as f64 * h - 0.04)).clamp(0.0, 0.25);
            set_y(&mut early, y);
            let answered = outputs(&mut early);
            assert_eq!(early.do_step(t, h), OK);
            set_y(&mut late, y);
            assert_eq!(late.do_step(t, h), OK);
            assert_eq!(answered, outputs(&mut late), "v = {v} m/s, t = {t} s");
            switched |= phase(&mut late) == 2;
            t += h;
        }
        assert!(switched, "v = {v} m/s: AR -> AL happened");
    }
}
