//! The FMU glue through the export layer's safe `Instance` (no C ABI):
//! variable table of the interface, zero-order hold of y across a step
//! and the sampling of long and short steps (the provisional sample when
//! y is set at a sample instant: provisional_sample.rs).

use controller::Controller;
use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::fmi2::model_description::Causality;
use fmu_export::{Instance, Logger, ModelVariables};

fn vr(name: &str) -> u32 {
    Controller::spec_by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

fn started(y: f64) -> Instance<Controller> {
    let d = fmu_export::describe::<Controller>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = Instance::<Controller>::new(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_real(&[vr("y")], &[y]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i
}

#[test]
fn interface_names() {
    for name in [
        "u1", "u2", "u3", "u_a", "phase", "trial", "y_f", "epsilon", "done",
    ] {
        let spec = Controller::spec_by_name(name).unwrap();
        assert_eq!(spec.causality, Causality::Output, "{name}");
    }
    assert_eq!(
        Controller::spec_by_name("y").unwrap().causality,
        Causality::Input
    );
    assert_eq!(Controller::MODEL_IDENTIFIER, "controller");
}

#[test]
fn the_start_values_map_back_onto_the_papers_settings() {
    // The start values are read from Settings::PAPER; the FMU's settings()
    // must put each one back where it came from (a parameter wired to the
    // wrong setting fails here).
    assert_eq!(
        Controller::start().settings(),
        controller::bec::Settings::PAPER
    );
}

#[test]
fn a_step_samples_every_instant_in_it_with_y_held() {
    // Reference needs 30 samples at rest (t_standstill = 30 ms).
    let mut i = started(0.0);
    assert_eq!(i.do_step(0.0, 0.029), OK);
    assert_eq!(i.model().phase, 0, "29 samples: still Reference");
    assert_eq!(i.do_step(0.029, 0.001), OK);
    assert_eq!(i.model().phase, 1, "30th sample: AR");
    assert_eq!((i.model().u1, i.model().u3), (24.0, 24.0));

    // Half-sample steps: every other one takes a sample; sample 29 lies in
    // the 59th step [29 ms, 29.5 ms).
    let mut i = started(0.0);
    let mut t = 0.0;
    for n in 0..58 {
        assert_eq!(i.do_step(t, 0.0005), OK);
        t += 0.0005;
        assert_eq!(i.model().phase, 0, "half step {n}");
    }
    assert_eq!(i.do_step(t, 0.0005), OK);
    assert_eq!(i.model().phase, 1);
}

#[test]
fn outputs_change_only_at_samples() {
    // y jumps past y_f: nothing changes until the sample that sees it.
    let mut i = started(0.0);
    assert_eq!(i.do_step(0.0, 0.030), OK); // AR
    assert_eq!(i.set_real(&[vr("y")], &[0.221]), OK);
    assert_eq!(i.model().phase, 1, "setting y alone runs no sample");
    assert_eq!(i.do_step(0.030, 0.001), OK);
    assert_eq!(
        i.model().phase,
        2,
        "the sample at t = 30 ms sees y past y_f: AL"
    );
}

#[test]
fn one_huge_step_ends_in_failed_quickly_and_stays() {
    let mut i = started(0.0);
    let wall = std::time::Instant::now();
    assert_eq!(i.do_step(0.0, 1e6), OK);
    assert_eq!(i.model().phase, 7, "a slide that never moves stalls");
    assert!(
        wall.elapsed().as_secs_f64() < 1.0,
        "terminal phases skip their samples"
    );
    assert_eq!(i.do_step(1e6, 1.0), OK);
    assert_eq!(i.model().phase, 7);
}

#[test]
fn a_bad_parameter_is_refused_at_initialization() {
    let d = fmu_export::describe::<Controller>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let (logger, lines) = Logger::recording(true);
    let mut i = Instance::<Controller>::new(guid, logger, None);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_real(&[vr("y_f0")], &[0.3]), OK);
    assert_ne!(i.exit_initialization_mode(), OK);
    let log = lines.lock().unwrap();
    assert!(log.iter().any(|l| l.message.contains("y_f0")), "{log:?}");
}
