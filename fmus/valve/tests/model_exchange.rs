//! The valve through model exchange: a host's explicit Runge-Kutta loop
//! (fmu_export::me_driver) with event location, against the valve's own
//! co-simulation run, on the step of the FMPy tests (u1 = 24 V at t = 0,
//! the spool travels to its stop).

use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::{me_driver, Instance, Interface, Logger, ModelVariables};
use valve::Valve;

fn vr(name: &str) -> u32 {
    Valve::spec_by_name(name).unwrap().value_reference
}

fn started(interface: Interface) -> Instance<Valve> {
    let d = fmu_export::describe::<Valve>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = match interface {
        Interface::ModelExchange => Instance::new_model_exchange(guid, Logger::silent(), None),
        Interface::CoSimulation => Instance::new(guid, Logger::silent(), None),
    };
    assert_eq!(i.setup_experiment(Some(1e-8), 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_real(&[vr("u1")], &[24.0]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i
}

fn outputs(i: &mut Instance<Valve>) -> [f64; 3] {
    let mut v = [0.0; 3];
    assert_eq!(
        i.get_real(&[vr("z"), vr("phi1"), vr("opening")], &mut v),
        OK
    );
    v
}

#[test]
fn the_step_in_model_exchange_follows_the_co_simulation_run() {
    let h = 1e-4;
    let mut cs = started(Interface::CoSimulation);
    let mut cs_rows = Vec::new();
    let mut t = 0.0;
    for k in 1..=300 {
        assert_eq!(cs.do_step(t, h), OK);
        t = k as f64 * h;
        cs_rows.push(outputs(&mut cs));
    }
    let mut me = started(Interface::ModelExchange);
    let mut me_rows = Vec::new();
    let run = me_driver::run(&mut me, 0.0, 0.03, 1e-6, 1e-12, h, |i, _| {
        me_rows.push(outputs(i))
    })
    .unwrap();
    assert_eq!(me_rows.len(), cs_rows.len());
    assert!(!run.events.is_empty(), "the spool reaches its stop");
    let z_max = Valve::start().z_max;
    let mut worst = [0.0f64; 3];
    for (a, b) in me_rows.iter().zip(&cs_rows) {
        for k in 0..3 {
            worst[k] = worst[k].max((a[k] - b[k]).abs());
        }
    }
    println!(
        "worst ME - CS: z {:e} m, phi1 {:e} Wb, opening {:e}",
        worst[0], worst[1], worst[2]
    );
    let phi_range = cs_rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    assert!(worst[0] < 1e-5 * z_max, "z: {worst:?}");
    assert!(worst[1] < 1e-5 * phi_range, "phi1: {worst:?}");
    assert!(worst[2] < 1e-4, "opening: {worst:?}");
}
