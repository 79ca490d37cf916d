//! The cost of model exchange per FMU, side by side in one run
//! (`cargo run --release -p fmu-bench --bin me_cost`): one right-hand
//! side as a host's solver pays it (fmi2SetContinuousStates +
//! fmi2GetDerivatives) and one directional derivative (every state
//! derivative along a seed in every state, fmi2GetDirectionalDerivative),
//! on an instance in continuous-time mode at its initial point.

use std::hint::black_box;
use std::time::Instant;

use fmu_export::fmi2::c_api::fmi2Status::OK;
use fmu_export::{describe, Instance, Logger, Model};

fn continuous_time<M: Model>(inputs: &[(u32, f64)]) -> Instance<M> {
    let d = describe::<M>().expect("the model describes itself");
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = Instance::<M>::new_model_exchange(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(Some(1e-8), 0.0, None), OK);
    assert_eq!(i.enter_initialization_mode(), OK);
    for (vr, v) in inputs {
        assert_eq!(i.set_real(&[*vr], &[*v]), OK);
    }
    assert_eq!(i.exit_initialization_mode(), OK);
    i.new_discrete_states()
        .expect("the initial event iteration");
    assert_eq!(i.enter_continuous_time_mode(), OK);
    i
}

/// Nanoseconds per call of `f`, over enough calls for 0.3 s.
fn per_call(mut f: impl FnMut()) -> f64 {
    let mut n = 1u64;
    loop {
        let t = Instant::now();
        for _ in 0..n {
            f();
        }
        let s = t.elapsed().as_secs_f64();
        if s > 0.3 {
            return s / n as f64 * 1e9;
        }
        n *= 2;
    }
}

fn measure<M: Model>(name: &str, inputs: &[(u32, f64)]) {
    let mut i = continuous_time::<M>(inputs);
    let n = M::CONTINUOUS_STATES.len();
    let mut x = vec![0.0; n];
    assert_eq!(i.get_continuous_states(&mut x), OK);
    let mut dx = vec![0.0; n];
    let rhs = per_call(|| {
        assert_eq!(i.set_continuous_states(black_box(&x)), OK);
        assert_eq!(i.get_derivatives(&mut dx), OK);
        black_box(&dx);
    });
    let knowns: Vec<u32> = M::CONTINUOUS_STATES.iter().map(|s| s.state).collect();
    let unknowns: Vec<u32> = M::CONTINUOUS_STATES
        .iter()
        .map(|s| s.derivative.value_reference)
        .collect();
    let seed: Vec<f64> = (0..n).map(|k| 1.0 / (k + 1) as f64).collect();
    let mut out = vec![0.0; n];
    let dd = per_call(|| {
        assert_eq!(
            i.get_directional_derivative(&unknowns, &knowns, black_box(&seed), &mut out),
            OK
        );
        black_box(&out);
    });
    println!(
        "{name:<9} {n:>2} states   RHS {rhs:>9.0} ns   directional derivative {dd:>9.0} ns ({:.1} RHS)",
        dd / rhs
    );
}

fn main() {
    let s_nominal = std::f64::consts::PI * 4e-3 * 4e-3 / 4.0;
    measure::<lag::Lag>("lag", &[(0, 1.0)]);
    measure::<valve::Valve>("valve", &[(0, 24.0)]);
    measure::<cylinder::Cylinder>("cylinder", &[(0, s_nominal), (3, s_nominal), (4, 1.0)]);
    // u = 5 V (mid-travel), the slide decelerating at 3 m/s2: Bouc-Wen.
    measure::<piezo::Piezo>("piezo", &[(0, 5.0), (2, 3.0)]);
}
