//! The controller through model exchange: its samples are time events,
//! each at exactly t0 + k·T_s, and with the plant's position held it
//! gives the outputs of its co-simulation run sample by sample.

use controller::Controller;
use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::seeded::uniform;
use fmu_export::{me_driver, Instance, Interface, Logger, ModelVariables};

const T0: f64 = 0.1;

fn started(interface: Interface, y: f64) -> Instance<Controller> {
    let d = fmu_export::describe::<Controller>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = match interface {
        Interface::ModelExchange => Instance::new_model_exchange(guid, Logger::silent(), None),
        Interface::CoSimulation => Instance::new(guid, Logger::silent(), None),
    };
    assert_eq!(i.setup_experiment(None, T0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    let vr = Controller::spec_by_name("y").unwrap().value_reference;
    assert_eq!(i.set_real(&[vr], &[y]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i
}

fn outputs(i: &mut Instance<Controller>) -> Vec<f64> {
    let vrs: Vec<u32> = Controller::VARIABLES
        .iter()
        .filter(|v| v.causality == fmu_export::variables::Causality::Output)
        .filter(|v| v.kind == fmu_export::Kind::Real)
        .map(|v| v.value_reference)
        .collect();
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(i.get_real(&vrs, &mut out), OK);
    out
}

#[test]
fn samples_are_time_events_at_t0_plus_k_ts_with_the_co_simulation_outputs() {
    let ts = Controller::start().t_s;
    let n = 300;
    let t_end = T0 + n as f64 * ts;
    let mut me = started(Interface::ModelExchange, 0.0);
    let mut me_rows = Vec::new();
    let run = me_driver::run(&mut me, T0, t_end, 10.0 * ts, 1e-12, ts, |i, _| {
        me_rows.push(outputs(i))
    })
    .unwrap();
    // Every sample after the first (taken in the initial event iteration)
    // is a time event, bit for bit at t0 + k T_s: no drift.
    let expected: Vec<f64> = (1..=n).map(|k| T0 + k as f64 * ts).collect();
    assert_eq!(run.time_events.len(), n);
    for (got, want) in run.time_events.iter().zip(&expected) {
        assert_eq!(got.to_bits(), want.to_bits(), "{got} vs {want}");
    }
    assert!(run.events.is_empty(), "no state events");
    assert_eq!(me_rows.len(), n);
    // CS with h = T_s: the step ending at t_(k+1) takes sample k, which ME
    // takes at its time event t_k.
    let mut cs = started(Interface::CoSimulation, 0.0);
    let mut cs_rows = Vec::new();
    for k in 0..=n {
        assert_eq!(cs.do_step(T0 + k as f64 * ts, ts), OK);
        cs_rows.push(outputs(&mut cs));
    }
    for (k, row) in me_rows.iter().enumerate() {
        assert_eq!(row, &cs_rows[k + 1], "sample {}", k + 1);
    }
    // The program did something: the outputs moved.
    assert_ne!(cs_rows[0], cs_rows[n]);
}

/// The controller has no continuous states: its outputs are discrete,
/// held between samples, so their derivative along the position y is
/// exactly zero at any point of continuous time. Checked at 100 seeded
/// points through a run (half of them between samples, half at them),
/// each at a random y: fmi2GetDirectionalDerivative against central
/// differences through fmi2SetReal / fmi2GetReal.
#[test]
fn outputs_have_zero_directional_derivative_along_y_between_samples() {
    let ts = Controller::start().t_s;
    let y_vr = Controller::spec_by_name("y").unwrap().value_reference;
    let out_vrs: Vec<u32> = Controller::VARIABLES
        .iter()
        .filter(|v| v.causality == fmu_export::variables::Causality::Output)
        .filter(|v| v.kind == fmu_export::Kind::Real)
        .map(|v| v.value_reference)
        .collect();
    let mut me = started(Interface::ModelExchange, 0.0);
    let mut seed = 17;
    let mut points = 0;
    let mut moved = false;
    let mut first: Option<Vec<f64>> = None;
    me_driver::run(
        &mut me,
        T0,
        T0 + 50.0 * ts,
        10.0 * ts,
        1e-12,
        ts / 2.0,
        |i, _| {
            points += 1;
            let mut held = [0.0];
            assert_eq!(i.get_real(&[y_vr], &mut held), OK);
            let y = 0.2 * (2.0 * uniform(&mut seed) - 1.0);
            assert_eq!(i.set_real(&[y_vr], &[y]), OK);
            let mut jv = vec![f64::NAN; out_vrs.len()];
            assert_eq!(
                i.get_directional_derivative(&out_vrs, &[y_vr], &[1.0], &mut jv),
                OK
            );
            let e = 1e-4;
            let at = |i: &mut Instance<Controller>, y: f64| {
                assert_eq!(i.set_real(&[y_vr], &[y]), OK);
                outputs(i)
            };
            let (fp, fm) = (at(i, y + e), at(i, y - e));
            for k in 0..out_vrs.len() {
                let fd = (fp[k] - fm[k]) / (2.0 * e);
                assert_eq!(fd, 0.0, "output {k} moved with y between samples");
                assert_eq!(jv[k], 0.0, "output {k}: directional derivative {}", jv[k]);
            }
            assert_eq!(i.set_real(&[y_vr], &held), OK);
            let now = outputs(i);
            moved |= first.get_or_insert_with(|| now.clone()) != &now;
        },
    )
    .unwrap();
    assert_eq!(points, 100);
    assert!(moved, "the samples changed the outputs during the run");
}
