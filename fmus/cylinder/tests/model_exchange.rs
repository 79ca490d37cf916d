//! The cylinder through model exchange: a host's explicit Runge-Kutta
//! loop (fmu_export::me_driver) with event location, against the
//! cylinder's own co-simulation run, on the first phase of the FMPy
//! tests' ideal-valve cycle (supply 1 and exhaust 2 open at the nominal
//! section, brake released: the slide breaks away and accelerates).

use cylinder::Cylinder;
use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::seeded::uniform;
use fmu_export::{me_driver, Instance, Interface, Logger, Model, ModelVariables};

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

#[test]
fn directional_derivatives_agree_with_differences_through_the_interface() {
    // Into the run (t = 0.1 s) the slide moves freely with both chambers
    // filling and emptying: every term of the right-hand side is active.
    let mut me = started(Interface::ModelExchange);
    me_driver::run(&mut me, 0.0, 0.1, 2e-6, 1e-12, 1e-3, |_, _| {}).unwrap();
    let n = Cylinder::CONTINUOUS_STATES.len();
    let states: Vec<u32> = Cylinder::CONTINUOUS_STATES
        .iter()
        .map(|s| s.state)
        .collect();
    let inputs: Vec<u32> = Cylinder::VARIABLES
        .iter()
        .filter(|v| v.causality == fmu_export::variables::Causality::Input)
        .map(|v| v.value_reference)
        .collect();
    let outputs: Vec<u32> = Cylinder::VARIABLES
        .iter()
        .filter(|v| v.causality == fmu_export::variables::Causality::Output)
        .filter(|v| v.variability == fmu_export::variables::Variability::Continuous)
        .map(|v| v.value_reference)
        .collect();
    let unknowns: Vec<u32> = Cylinder::CONTINUOUS_STATES
        .iter()
        .map(|s| s.derivative.value_reference)
        .chain(outputs.iter().copied())
        .collect();
    let knowns: Vec<u32> = states.iter().chain(&inputs).copied().collect();
    let (mut x0, mut u0) = (vec![0.0; n], vec![0.0; inputs.len()]);
    assert_eq!(me.get_continuous_states(&mut x0), OK);
    assert_eq!(me.get_real(&inputs, &mut u0), OK);
    assert!(x0[1] > 1e-3, "the slide moves: v = {} m/s", x0[1]);
    // The unknowns at states x and inputs u, through fmi2SetContinuousStates,
    // fmi2SetReal, fmi2GetDerivatives and fmi2GetReal.
    let f = |i: &mut Instance<Cylinder>, x: &[f64], u: &[f64]| {
        assert_eq!(i.set_continuous_states(x), OK);
        assert_eq!(i.set_real(&inputs, u), OK);
        let mut dx = vec![0.0; n];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        let mut y = vec![0.0; outputs.len()];
        assert_eq!(i.get_real(&outputs, &mut y), OK);
        dx.extend(y);
        dx
    };
    let mut seed = 13;
    for point in 0..100 {
        // Within 2 % of the run's state and inputs (scaled states are O(1);
        // sections and the brake opening by their own size, F_r and P_a
        // likewise), so the modes the run is in stay right.
        let x: Vec<f64> = x0
            .iter()
            .map(|x| x + 0.02 * x.abs().max(1e-2) * (2.0 * uniform(&mut seed) - 1.0))
            .collect();
        // Inputs kept a thousandth of their size inside their declared
        // range (the brake valve is fully open, at its maximum), so the
        // differences below never step outside it.
        let u: Vec<f64> = u0
            .iter()
            .zip(&inputs)
            .map(|(u, vr)| {
                let spec = Cylinder::spec(*vr).unwrap();
                let margin = 1e-3 * u.abs();
                let (lo, hi) = (spec.min.unwrap_or(f64::MIN), spec.max.unwrap_or(f64::MAX));
                (u * (1.0 + 0.02 * (2.0 * uniform(&mut seed) - 1.0)))
                    .clamp(lo + margin, hi - margin)
            })
            .collect();
        // A direction with every known: states by their nominal (1, they
        // are scaled), inputs by their own value; a closed section stays
        // closed (it cannot go negative), the zero load moves by 1 N.
        let input_scale: Vec<f64> = inputs
            .iter()
            .zip(&u)
            .map(|(vr, u)| match Cylinder::spec(*vr).unwrap().min {
                _ if *u != 0.0 => u.abs(),
                Some(min) if min >= 0.0 => 0.0,
                _ => 1.0,
            })
            .collect();
        let scale = std::iter::repeat_n(1.0, n).chain(input_scale);
        let direction: Vec<f64> = scale
            .map(|s| s * (2.0 * uniform(&mut seed) - 1.0))
            .collect();
        assert_eq!(me.set_continuous_states(&x), OK);
        assert_eq!(me.set_real(&inputs, &u), OK);
        let mut jv = vec![0.0; unknowns.len()];
        assert_eq!(
            me.get_directional_derivative(&unknowns, &knowns, &direction, &mut jv),
            OK
        );
        // Independently: central differences along the direction,
        // extrapolated (Richardson) from steps e and e/2 to an error of
        // order e^4: the supply flow near its critical pressure ratio is
        // curved enough that a plain step of 1e-4 is 1e-4 relative off.
        let e = 1e-5;
        let central = |i: &mut Instance<Cylinder>, e: f64| -> Vec<f64> {
            let along = |s: f64| -> (Vec<f64>, Vec<f64>) {
                let xs = x.iter().zip(&direction).map(|(x, d)| x + s * d).collect();
                let us = u
                    .iter()
                    .zip(&direction[n..])
                    .map(|(u, d)| u + s * d)
                    .collect();
                (xs, us)
            };
            let ((xp, up), (xm, um)) = (along(e), along(-e));
            let (fp, fm) = (f(i, &xp, &up), f(i, &xm, &um));
            fp.iter()
                .zip(&fm)
                .map(|(p, m)| (p - m) / (2.0 * e))
                .collect()
        };
        let (coarse, fine) = (central(&mut me, e), central(&mut me, e / 2.0));
        // 1e-6 relative to the component, or to a thousandth of the
        // largest one of its kind (derivatives, outputs) where (near) zero.
        let largest = |r: std::ops::Range<usize>| jv[r].iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let (big_der, big_out) = (largest(0..n), largest(n..unknowns.len()));
        for k in 0..unknowns.len() {
            let fd = (4.0 * fine[k] - coarse[k]) / 3.0;
            let floor = 1e-3 * if k < n { big_der } else { big_out };
            let size = fd.abs().max(floor);
            assert!(
                (jv[k] - fd).abs() <= 1e-6 * size,
                "point {point}, unknown {k}: {} vs {fd}",
                jv[k]
            );
        }
    }
}
