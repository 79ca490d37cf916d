//! The valve's output derivatives against the change of its outputs, and
//! its inputs declared discrete (no interpolation of a sampled voltage).

use fmu_export::fmi2::c_api::fmi2Status::{Error, OK};
use fmu_export::{Instance, Logger, ModelVariables};
use valve::Valve;

fn vr(name: &str) -> u32 {
    Valve::spec_by_name(name).unwrap().value_reference
}

fn started(configuration: i32) -> Instance<Valve> {
    let d = fmu_export::describe::<Valve>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = Instance::<Valve>::new(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_integer(&[vr("configuration")], &[configuration]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i
}

const OUTPUTS: [&str; 10] = [
    "section_supply_1",
    "section_1_exhaust",
    "section_supply_2",
    "section_2_exhaust",
    "opening",
    "z",
    "i1",
    "i2",
    "phi1",
    "phi2",
];

fn read(i: &mut Instance<Valve>) -> (Vec<f64>, Vec<f64>) {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let mut v = vec![0.0; vrs.len()];
    assert_eq!(i.get_real(&vrs, &mut v), OK);
    (v, derivatives(i, 1))
}

fn derivatives(i: &mut Instance<Valve>, order: i32) -> Vec<f64> {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let mut d = vec![0.0; vrs.len()];
    assert_eq!(
        i.get_real_output_derivatives(&vrs, &vec![order; vrs.len()], &mut d),
        OK
    );
    d
}

/// Coil 1 on at 24 V from t = 0, 0.1 ms steps to `t`; then the trapezoid
/// of the derivatives of order `order + 1` over a 1 µs step against the
/// change of those of order `order`.
fn check_next_order_at(configuration: i32, t: f64, moving: &str, order: i32) {
    let mut i = started(configuration);
    assert_eq!(i.set_real(&[vr("u1")], &[24.0]), OK);
    let n = (t / 1e-4).round() as usize;
    for k in 0..n {
        assert_eq!(i.do_step(k as f64 * 1e-4, 1e-4), OK);
    }
    let (d0, c0) = (derivatives(&mut i, order), derivatives(&mut i, order + 1));
    let h = 1e-6;
    assert_eq!(i.do_step(t, h), OK);
    let (d1, c1) = (derivatives(&mut i, order), derivatives(&mut i, order + 1));
    let k = OUTPUTS.iter().position(|n| *n == moving).unwrap();
    assert!(
        c0[k].abs() > 0.0,
        "{moving}: order {} at t = {t}",
        order + 1
    );
    for (k, name) in OUTPUTS.iter().enumerate() {
        let change = (d1[k] - d0[k]) / h;
        let mean = 0.5 * (c0[k] + c1[k]);
        let scale = c0[k].abs().max(c1[k].abs()).max(1e-300);
        assert!(
            (change - mean).abs() <= 2e-3 * scale,
            "{name} at t = {t}: change of order {order} {change}, order {} {} .. {}",
            order + 1,
            c0[k],
            c1[k]
        );
    }
}

/// Coil 1 on at 24 V from t = 0, 0.1 ms steps to `t`; then the trapezoid
/// of the derivatives over a 1 µs step against the change of each output.
fn check_at(configuration: i32, t: f64, moving: &str) {
    let mut i = started(configuration);
    assert_eq!(i.set_real(&[vr("u1")], &[24.0]), OK);
    let n = (t / 1e-4).round() as usize;
    for k in 0..n {
        assert_eq!(i.do_step(k as f64 * 1e-4, 1e-4), OK);
    }
    let (y0, d0) = read(&mut i);
    let h = 1e-6;
    assert_eq!(i.do_step(t, h), OK);
    let (y1, d1) = read(&mut i);
    let k = OUTPUTS.iter().position(|n| *n == moving).unwrap();
    assert!(d0[k].abs() > 0.0, "{moving} moves at t = {t}");
    for (k, name) in OUTPUTS.iter().enumerate() {
        let change = (y1[k] - y0[k]) / h;
        let mean = 0.5 * (d0[k] + d1[k]);
        let scale = d0[k].abs().max(d1[k].abs()).max(1e-300);
        assert!(
            (change - mean).abs() <= 2e-3 * scale,
            "{name} at t = {t}: change {change}, derivatives {} .. {}",
            d0[k],
            d1[k]
        );
    }
}

#[test]
fn section_rates_are_the_spool_velocity_through_the_edges_5_3() {
    // The spool is on its way (t_1 = 8 ms), supply 2 closing (z < z_n).
    check_at(0, 0.0125, "section_supply_2");
}

#[test]
fn section_rates_are_the_spool_velocity_through_the_edges_3_2() {
    check_at(1, 0.0125, "z");
}

#[test]
fn section_second_derivatives_are_the_spool_acceleration_through_the_edges_5_3() {
    check_next_order_at(0, 0.0125, "section_supply_2", 1);
}

#[test]
fn section_third_derivatives_are_the_acceleration_rate_through_the_edges_5_3() {
    check_next_order_at(0, 0.0125, "section_supply_2", 2);
}

#[test]
fn section_third_derivatives_are_the_acceleration_rate_through_the_edges_3_2() {
    check_next_order_at(1, 0.0125, "z", 2);
}

#[test]
fn section_second_derivatives_are_the_spool_acceleration_through_the_edges_3_2() {
    check_next_order_at(1, 0.0125, "z", 1);
}

#[test]
fn a_fourth_order_is_refused() {
    let mut i = started(0);
    let mut d = [0.0];
    assert_eq!(
        i.get_real_output_derivatives(&[vr("z")], &[4], &mut d),
        Error
    );
}

#[test]
fn the_coil_voltages_take_no_derivatives() {
    let mut i = started(0);
    assert_eq!(
        i.set_real_input_derivatives(&[vr("u1")], &[1], &[100.0]),
        Error
    );
    let cs = fmu_export::describe::<Valve>()
        .unwrap()
        .description
        .co_simulation
        .unwrap();
    assert!(!cs.can_interpolate_inputs);
    assert_eq!(cs.max_output_derivative_order, 3);
}
