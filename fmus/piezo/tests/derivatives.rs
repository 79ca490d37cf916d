//! The piezo's output derivatives against the change of its outputs, and
//! the slide's motion given by its derivatives.

use fmu_export::fmi2::c_api::fmi2Status::{Error, OK};
use fmu_export::{Instance, Logger, ModelVariables};
use piezo::Piezo;

fn vr(name: &str) -> u32 {
    Piezo::spec_by_name(name).unwrap().value_reference
}

fn started() -> Instance<Piezo> {
    let d = fmu_export::describe::<Piezo>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = Instance::<Piezo>::new(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i
}

const OUTPUTS: [&str; 5] = ["x", "y_load", "V_amp", "i_stack", "F_a"];

fn read(i: &mut Instance<Piezo>) -> (Vec<f64>, Vec<f64>) {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let (mut v, mut d) = (vec![0.0; vrs.len()], vec![0.0; vrs.len()]);
    assert_eq!(i.get_real(&vrs, &mut v), OK);
    assert_eq!(
        i.get_real_output_derivatives(&vrs, &vec![1; vrs.len()], &mut d),
        OK
    );
    (v, d)
}

#[test]
fn output_derivatives_match_the_change_of_the_outputs_over_a_small_step() {
    let mut i = started();
    assert_eq!(i.set_real(&[vr("u")], &[5.0]), OK);
    for k in 0..3 {
        assert_eq!(i.do_step(k as f64 * 1e-4, 1e-4), OK);
    }
    let t = 3e-4;
    let (y0, d0) = read(&mut i);
    assert!(d0[0].abs() > 1e-4, "the stage moves: x' = {}", d0[0]);
    let h = 1e-7;
    assert_eq!(i.do_step(t, h), OK);
    let (y1, d1) = read(&mut i);
    for (k, name) in OUTPUTS.iter().enumerate() {
        let change = (y1[k] - y0[k]) / h;
        let mean = 0.5 * (d0[k] + d1[k]);
        let scale = d0[k].abs().max(d1[k].abs()).max(1e-300);
        assert!(
            (change - mean).abs() <= 2e-3 * scale,
            "{name}: change {change}, derivatives {} .. {}",
            d0[k],
            d1[k]
        );
    }
}

#[test]
fn the_slide_s_velocity_given_moves_y_load_and_its_derivative() {
    let mut i = started();
    let (y_base, y_load, x) = (vr("y_base"), vr("y_load"), vr("x"));
    assert_eq!(i.set_real(&[y_base], &[0.1]), OK);
    assert_eq!(i.set_real_input_derivatives(&[y_base], &[1], &[0.2]), OK);
    let mut d = [0.0; 2];
    assert_eq!(
        i.get_real_output_derivatives(&[y_load, x], &[1, 1], &mut d),
        OK
    );
    assert_eq!(d[0], d[1] + 0.2, "y_load' = x' + y_base'");
    assert_eq!(i.do_step(0.0, 1e-3), OK);
    let mut v = [0.0; 2];
    assert_eq!(i.get_real(&[y_load, x], &mut v), OK);
    // At the end of the step the slide is 0.2 mm further on.
    assert!((v[0] - v[1] - (0.1 + 0.2e-3)).abs() < 1e-15, "{v:?}");
    // The amplifier input is discrete: no derivative.
    assert_eq!(
        i.set_real_input_derivatives(&[vr("u")], &[1], &[1.0]),
        Error
    );
}
