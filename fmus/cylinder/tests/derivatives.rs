//! Input interpolation and output derivatives of the cylinder, through the
//! export layer's instance (the calls a master makes).

mod common;

use common::S_NOMINAL;
use cylinder::Cylinder;
use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::{Instance, Logger, ModelVariables};

fn vr(name: &str) -> u32 {
    Cylinder::spec_by_name(name).unwrap().value_reference
}

fn started() -> Instance<Cylinder> {
    let d = fmu_export::describe::<Cylinder>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = Instance::<Cylinder>::new(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i
}

/// The slide driven to the right (supply -> 1, 2 -> exhaust, brake
/// released), 1 ms steps up to `t`.
fn driven(t: f64) -> Instance<Cylinder> {
    let mut i = started();
    let vrs = [
        vr("section_supply_1"),
        vr("section_2_exhaust"),
        vr("brake_opening"),
    ];
    assert_eq!(i.set_real(&vrs, &[S_NOMINAL, S_NOMINAL, 1.0]), OK);
    let n = (t / 1e-3).round() as usize;
    for k in 0..n {
        assert_eq!(i.do_step(k as f64 * 1e-3, 1e-3), OK);
    }
    i
}

const OUTPUTS: [&str; 8] = ["y", "v", "a", "P1", "P2", "qm1", "qm2", "F_friction"];

fn outputs(i: &mut Instance<Cylinder>) -> Vec<f64> {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let mut v = vec![0.0; vrs.len()];
    assert_eq!(i.get_real(&vrs, &mut v), OK);
    v
}

fn derivatives(i: &mut Instance<Cylinder>) -> Vec<f64> {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let mut d = vec![0.0; vrs.len()];
    assert_eq!(i.get_real_output_derivatives(&vrs, &[1; 8], &mut d), OK);
    d
}

#[test]
fn output_derivatives_match_the_change_of_the_outputs_over_a_small_step() {
    let mut i = driven(0.06);
    let (y0, d0) = (outputs(&mut i), derivatives(&mut i));
    assert!(y0[1] > 0.05, "the slide moves: v = {}", y0[1]);
    let h = 1e-5;
    assert_eq!(i.do_step(0.06, h), OK);
    let (y1, d1) = (outputs(&mut i), derivatives(&mut i));
    for (k, name) in OUTPUTS.iter().enumerate() {
        // The trapezoid of the derivatives against the change: second
        // order in h, so 1e-3 of the rate is a loose bound for a right
        // derivative and far below a wrong one.
        let change = (y1[k] - y0[k]) / h;
        let mean = 0.5 * (d0[k] + d1[k]);
        let scale = d0[k].abs().max(d1[k].abs()).max(1e-12);
        assert!(
            (change - mean).abs() <= 2e-3 * scale,
            "{name}: change {change}, derivatives {} .. {}",
            d0[k],
            d1[k]
        );
    }
}

/// The sections open linearly over `ramp` seconds from t = 0, fed to the
/// cylinder at the communication points of `h`, with their slope when
/// `with_slope`; the slide position at 50 ms (the brake releases in 20).
fn opening_ramp(h: f64, with_slope: bool) -> f64 {
    let ramp = 7e-3;
    let mut i = started();
    assert_eq!(i.set_real(&[vr("brake_opening")], &[1.0]), OK);
    let sections = [vr("section_supply_1"), vr("section_2_exhaust")];
    let n = (0.05 / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        let (a, slope) = if t < ramp {
            (S_NOMINAL * t / ramp, S_NOMINAL / ramp)
        } else {
            (S_NOMINAL, 0.0)
        };
        assert_eq!(i.set_real(&sections, &[a, a]), OK);
        if with_slope {
            // The ramp ends inside a step: its slope only up to there is
            // not what a master knows; it extrapolates, and so do we.
            assert_eq!(
                i.set_real_input_derivatives(&sections, &[1, 1], &[slope, slope]),
                OK
            );
        }
        assert_eq!(i.do_step(t, h), OK);
    }
    outputs(&mut i)[0]
}

#[test]
fn sections_given_with_their_slope_follow_the_ramp_closer_than_held_ones() {
    let reference = opening_ramp(1e-5, false);
    let held = (opening_ramp(1e-3, false) - reference).abs();
    let sloped = (opening_ramp(1e-3, true) - reference).abs();
    assert!(held > 1e-6, "the hold is visibly wrong: {held}");
    assert!(
        sloped < 0.2 * held,
        "slope given: {sloped} m off, held: {held} m off"
    );
}

#[test]
fn the_description_declares_interpolation_and_first_derivatives() {
    let cs = fmu_export::describe::<Cylinder>()
        .unwrap()
        .description
        .co_simulation
        .unwrap();
    assert!(cs.can_interpolate_inputs);
    assert_eq!(cs.max_output_derivative_order, 1);
}
