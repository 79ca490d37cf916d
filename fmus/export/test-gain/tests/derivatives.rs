//! The gain's sample of a ramped input and the output's derivatives there.

use fmu_export::fmi2::c_api::fmi2Status::{Error, OK};
use fmu_export::{Instance, Logger, ModelVariables};
use gain::Gain;

fn vr(name: &str) -> u32 {
    Gain::spec_by_name(name).unwrap().value_reference
}

fn started(k: f64) -> Instance<Gain> {
    let d = fmu_export::describe::<Gain>().unwrap();
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = Instance::<Gain>::new(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(None, 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    assert_eq!(i.set_real(&[vr("k")], &[k]), OK);
    assert_eq!(i.exit_initialization_mode(), OK);
    i
}

#[test]
fn the_sample_is_the_input_polynomial_at_the_end_of_the_step() {
    let (k, h) = (3.0, 0.5);
    let mut i = started(k);
    let (u, y) = (vr("u"), vr("y"));
    assert_eq!(i.set_real(&[u], &[1.0]), OK);
    assert_eq!(
        i.set_real_input_derivatives(&[u, u], &[1, 2], &[2.0, -4.0]),
        OK
    );
    assert_eq!(i.do_step(0.0, h), OK);
    // u(h) = 1 + 2 h - 2 h^2 = 1.5; u'(h) = 2 - 4 h = 0; u'' = -4.
    let mut v = [0.0];
    assert_eq!(i.get_real(&[y], &mut v), OK);
    assert!((v[0] - k * 1.5).abs() < 1e-15, "{}", v[0]);
    let mut d = [0.0; 2];
    assert_eq!(i.get_real_output_derivatives(&[y, y], &[1, 2], &mut d), OK);
    assert_eq!(d, [0.0, -4.0 * k]);
    // The next step holds u again: the sample is k u and nothing moves.
    assert_eq!(i.do_step(h, h), OK);
    assert_eq!(i.get_real(&[y], &mut v), OK);
    assert_eq!(v[0], k * 1.0);
    assert_eq!(i.get_real_output_derivatives(&[y, y], &[1, 2], &mut d), OK);
    assert_eq!(d, [0.0, 0.0]);
    assert_eq!(i.get_real_output_derivatives(&[y], &[3], &mut [0.0]), Error);
}
