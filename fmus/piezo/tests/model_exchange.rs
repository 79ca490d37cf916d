//! The piezo through model exchange: directional derivatives of the state
//! derivatives against central differences of the same interface, on 100
//! seeded random states.

use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::seeded::uniform;
use fmu_export::{Instance, Logger, Model, ModelVariables};
use piezo::Piezo;

/// After initialization at u = 5 V (set point 500 V) with the slide
/// decelerating at 3 m/s2, in continuous-time mode.
fn started(hysteresis: i32) -> Instance<Piezo> {
    let d = fmu_export::describe::<Piezo>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = Instance::new_model_exchange(guid, Logger::silent(), None);
    let vr = |name: &str| Piezo::spec_by_name(name).unwrap().value_reference;
    assert_eq!(i.setup_experiment(Some(1e-8), 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_integer(&[vr("hysteresis")], &[hysteresis]), OK);
    assert_eq!(i.set_boolean(&[vr("creep")], &[true]), OK);
    assert_eq!(i.set_real(&[vr("u"), vr("a_base")], &[5.0, 3.0]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i.new_discrete_states().unwrap();
    assert_eq!(i.enter_continuous_time_mode(), OK);
    i
}

#[test]
fn directional_derivatives_agree_with_differences_through_the_interface() {
    let p = Piezo::start();
    let slew_band = p.i_max / p.c_s / (2.0 * std::f64::consts::PI * p.bandwidth);
    let states: Vec<u32> = Piezo::CONTINUOUS_STATES.iter().map(|s| s.state).collect();
    let ders: Vec<u32> = Piezo::CONTINUOUS_STATES
        .iter()
        .map(|s| s.derivative.value_reference)
        .collect();
    let n = states.len();
    assert_eq!(n, 8);
    // The right-hand side is smooth except where the amplifier enters its
    // slew limit (|500 V - V| = I_max/(C_s 2 pi f_bw) = 5.3 V), at V = 500 V
    // (Bouc-Wen's |dV/dt|), at h = 0 (its |h|), at the stops and the play
    // operators' band edges (every 50 V from the committed memory): the
    // points keep 1 V / 1e-7 m / 10 um away from those, far more than the
    // differences' reach (1e-4 of each scale).
    let scale = [1000.0, 1e-4, 7e-4, 0.1, 7e-4, 7e-4, 7e-4, 7e-4];
    for hysteresis in [0, 1, 2] {
        let mut me = started(hysteresis);
        let f = |i: &mut Instance<Piezo>, x: &[f64]| {
            assert_eq!(i.set_continuous_states(x), OK);
            let mut dx = vec![0.0; 8];
            assert_eq!(i.get_derivatives(&mut dx), OK);
            dx
        };
        let mut seed = 3 + hysteresis as u64;
        let mut points = 0;
        while points < 100 {
            let x: Vec<f64> = vec![
                1000.0 * uniform(&mut seed),
                1e-4 * (2.0 * uniform(&mut seed) - 1.0),
                7e-4 * uniform(&mut seed),
                0.1 * (2.0 * uniform(&mut seed) - 1.0),
                7e-4 * uniform(&mut seed),
                7e-4 * uniform(&mut seed),
                7e-4 * uniform(&mut seed),
                7e-4 * uniform(&mut seed),
            ];
            let from_set_point = (x[0] - 500.0).abs();
            let near_kink = (from_set_point - slew_band).abs() < 1.0
                || from_set_point < 1.0
                || x[1].abs() < 1e-7
                || (x[2] - p.x_stop_max).abs() < 1e-5
                || x[2] < 1e-5
                || ((x[0] % 50.0) < 1.0 || (x[0] % 50.0) > 49.0);
            if near_kink {
                continue;
            }
            points += 1;
            let v: Vec<f64> = (0..n)
                .map(|k| (2.0 * uniform(&mut seed) - 1.0) * scale[k])
                .collect();
            assert_eq!(me.set_continuous_states(&x), OK);
            let mut jv = vec![0.0; n];
            assert_eq!(
                me.get_directional_derivative(&ders, &states, &v, &mut jv),
                OK
            );
            // Independently: central differences through
            // fmi2SetContinuousStates and fmi2GetDerivatives.
            let e = 1e-4;
            let xp: Vec<f64> = x.iter().zip(&v).map(|(x, s)| x + e * s).collect();
            let xm: Vec<f64> = x.iter().zip(&v).map(|(x, s)| x - e * s).collect();
            let (fp, fm) = (f(&mut me, &xp), f(&mut me, &xm));
            let largest = jv.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for k in 0..n {
                let fd = (fp[k] - fm[k]) / (2.0 * e);
                // 1e-6 relative to the component, or to a millionth of
                // the largest one for a component that is (near) zero.
                let size = fd.abs().max(1e-6 * largest);
                assert!(
                    (jv[k] - fd).abs() <= 1e-6 * size,
                    "hysteresis {hysteresis}, point {points}, derivative {k}: {} vs {fd}",
                    jv[k]
                );
            }
        }
    }
}
