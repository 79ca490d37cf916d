//! The valve through model exchange: a host's explicit Runge-Kutta loop
//! (fmu_export::me_driver) with event location, against the valve's own
//! co-simulation run, on the step of the FMPy tests (u1 = 24 V at t = 0,
//! the spool travels to its stop).

use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::seeded::uniform;
use fmu_export::{me_driver, Instance, Interface, Logger, Model, ModelVariables};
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

#[test]
fn directional_derivatives_agree_with_differences_through_the_interface() {
    let mut me = started(Interface::ModelExchange);
    me.new_discrete_states().unwrap();
    assert_eq!(me.enter_continuous_time_mode(), OK);
    let states: Vec<u32> = Valve::CONTINUOUS_STATES.iter().map(|s| s.state).collect();
    let ders: Vec<u32> = Valve::CONTINUOUS_STATES
        .iter()
        .map(|s| s.derivative.value_reference)
        .collect();
    let z_max = Valve::start().z_max;
    let f = |i: &mut Instance<Valve>, x: &[f64]| {
        assert_eq!(i.set_continuous_states(x), OK);
        let mut dx = [0.0; 4];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        dx
    };
    let mut seed = 7;
    for point in 0..100 {
        // Fluxes up to 4e-5 Wb, the spool inside its stroke at up to 1 m/s
        // (in the mode the run is in: the spool held at its rest place).
        let x = [
            4e-5 * uniform(&mut seed),
            4e-5 * uniform(&mut seed),
            z_max * (2.0 * uniform(&mut seed) - 1.0) * 0.9,
            2.0 * uniform(&mut seed) - 1.0,
        ];
        let v: Vec<f64> = (0..4).map(|_| 2.0 * uniform(&mut seed) - 1.0).collect();
        let scale = [4e-5, 4e-5, z_max, 1.0];
        assert_eq!(me.set_continuous_states(&x), OK);
        let mut jv = [0.0; 4];
        let seed_v: Vec<f64> = v.iter().zip(scale).map(|(v, s)| v * s).collect();
        assert_eq!(
            me.get_directional_derivative(&ders, &states, &seed_v, &mut jv),
            OK
        );
        // Independently: central differences through fmi2SetContinuousStates
        // and fmi2GetDerivatives, with a step of 1e-4 of each state's
        // scale (truncation ~1e-8 relative for these smooth laws).
        let e = 1e-4;
        let xp: Vec<f64> = x.iter().zip(&seed_v).map(|(x, s)| x + e * s).collect();
        let xm: Vec<f64> = x.iter().zip(&seed_v).map(|(x, s)| x - e * s).collect();
        let (fp, fm) = (f(&mut me, &xp), f(&mut me, &xm));
        // 1e-6 relative to the component, or to a thousandth of the
        // largest one for a component that is (near) zero.
        let largest = jv.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for k in 0..4 {
            let fd = (fp[k] - fm[k]) / (2.0 * e);
            let size = fd.abs().max(1e-3 * largest);
            assert!(
                (jv[k] - fd).abs() <= 1e-6 * size,
                "point {point}, derivative {k}: {} vs {fd}",
                jv[k]
            );
        }
    }
}
