//! The cylinder through model exchange: a host's explicit Runge-Kutta
//! loop (fmu_export::me_driver) with event location, against the
//! cylinder's own co-simulation run, on the first phase of the FMPy
//! tests' ideal-valve cycle (supply 1 and exhaust 2 open at the nominal
//! section, brake released: the slide breaks away and accelerates).

use cylinder::Cylinder;
use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::{me_driver, Instance, Interface, Logger, ModelVariables};

const S_NOMINAL: f64 = std::f64::consts::PI * 4e-3 * 4e-3 / 4.0;

fn vr(name: &str) -> u32 {
    Cylinder::spec_by_name(name).unwrap().value_reference
}

fn started(interface: Interface) -> Instance<Cylinder> {
    let d = fmu_export::describe::<Cylinder>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = match interface {
        Interface::ModelExchange => Instance::new_model_exchange(guid, Logger::silent(), None),
        Interface::CoSimulation => Instance::new(guid, Logger::silent(), None),
    };
    assert_eq!(i.setup_experiment(Some(1e-8), 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    let inputs = [
        vr("section_supply_1"),
        vr("section_2_exhaust"),
        vr("brake_opening"),
    ];
    assert_eq!(i.set_real(&inputs, &[S_NOMINAL, S_NOMINAL, 1.0]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i
}

fn outputs(i: &mut Instance<Cylinder>) -> [f64; 4] {
    let mut v = [0.0; 4];
    assert_eq!(
        i.get_real(&[vr("y"), vr("v"), vr("P1"), vr("P2")], &mut v),
        OK
    );
    v
}

#[test]
fn the_advance_in_model_exchange_follows_the_co_simulation_run() {
    let (h, n) = (1e-3, 150);
    let mut cs = started(Interface::CoSimulation);
    let mut cs_rows = Vec::new();
    for k in 0..n {
        assert_eq!(cs.do_step(k as f64 * h, h), OK);
        cs_rows.push(outputs(&mut cs));
    }
    let mut me = started(Interface::ModelExchange);
    let mut me_rows = Vec::new();
    let run = me_driver::run(&mut me, 0.0, n as f64 * h, 2e-6, 1e-12, h, |i, _| {
        me_rows.push(outputs(i))
    })
    .unwrap();
    assert_eq!(me_rows.len(), cs_rows.len());
    let mut worst = [0.0f64; 4];
    let mut range = [0.0f64; 4];
    for (a, b) in me_rows.iter().zip(&cs_rows) {
        for k in 0..4 {
            worst[k] = worst[k].max((a[k] - b[k]).abs());
            range[k] = range[k].max(b[k].abs());
        }
    }
    println!("events {:?}", run.events);
    println!(
        "worst ME - CS: y {:e} m, v {:e} m/s, P1 {:e} Pa, P2 {:e} Pa",
        worst[0], worst[1], worst[2], worst[3]
    );
    assert!(cs_rows[n - 1][0] > cs_rows[0][0] + 1e-3, "the slide moved");
    for k in 0..4 {
        assert!(
            worst[k] < 1e-5 * range[k],
            "signal {k}: {worst:?} of {range:?}"
        );
    }
}
