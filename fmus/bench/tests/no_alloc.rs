//! The shipped FMUs allocate nothing per doStep in steady operation,
//! driven (coil switching, a moving slide, a piezo command changed every
//! step, events included) and at rest: a counting global allocator around
//! the same instances the C functions use.

use fmu_export::alloc_count::{allocations, Counting};

use fmu_bench::{Case, CylinderCase, PiezoCase, ValveCase};
use fmu_export::fmi2::c_api::fmi2Status;
use fmu_export::fmi2::model_description::{Causality, Variability};
use fmu_export::ode::{override_method, Method};
use fmu_export::{Instance, Kind, Model, ModelVariables};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations during steps `warm..warm + steps` of `case`: fmi2SetReal
/// of the inputs (and, for the cylinder's drive, the valve's own steps and
/// fmi2GetReal of its outputs) and fmi2DoStep.
fn allocations_in(case: &mut dyn Case, warm: u64, steps: u64) -> u64 {
    for k in 0..warm {
        case.step(k);
    }
    let before = allocations();
    for k in warm..warm + steps {
        case.step(k);
    }
    allocations() - before
}

/// Allocations of fmi2GetRealOutputDerivatives (every order up to
/// `maxOutputDerivativeOrder`, every continuous Real output), asked after
/// each of `steps` more steps of `case` as the interpolating algorithms
/// ask it at every point.
fn derivative_allocations<C: Case, M: Model + ModelVariables>(
    case: &mut C,
    instance: fn(&mut C) -> &mut Instance<M>,
    steps: u64,
) -> u64 {
    let vrs: Vec<u32> = M::VARIABLES
        .iter()
        .filter(|v| {
            v.causality == Causality::Output
                && v.kind == Kind::Real
                && v.variability == Variability::Continuous
        })
        .map(|v| v.value_reference)
        .collect();
    assert!(!vrs.is_empty());
    let orders: Vec<Vec<i32>> = (1..=M::MAX_OUTPUT_DERIVATIVE_ORDER as i32)
        .map(|order| vec![order; vrs.len()])
        .collect();
    let mut values = vec![0.0; vrs.len()];
    case.step(0);
    let before = allocations();
    for k in 1..=steps {
        case.step(k);
        for orders in &orders {
            let status = instance(case).get_real_output_derivatives(&vrs, orders, &mut values);
            assert_eq!(status, fmi2Status::OK);
        }
    }
    allocations() - before
}

// One test: the integrator override of the last check is process-wide,
// and tests of one binary run in parallel.
#[test]
fn steady_stepping_allocates_nothing() {
    let mut valve = ValveCase::new(true);
    // 0.8 s: two periods of coil switching, every spool event on the way.
    assert_eq!(allocations_in(&mut valve, 50, 800), 0, "valve, driven");
    assert!(valve.i.model().physics().integrator.events > 4);
    assert_eq!(
        allocations_in(&mut ValveCase::new(false), 50, 500),
        0,
        "valve, at rest"
    );

    let mut cylinder = CylinderCase::new(true);
    assert_eq!(
        allocations_in(&mut cylinder, 50, 500),
        0,
        "cylinder, driven"
    );
    // Stopped at 0.55 s, when coil 1 drives the slide out a second time
    // (it went out, came back to its stop and waited there before).
    assert!(cylinder.i.model().y > 0.0, "the slide moved");
    assert_eq!(
        allocations_in(&mut CylinderCase::new(false), 50, 500),
        0,
        "cylinder, at rest"
    );

    assert_eq!(
        allocations_in(&mut PiezoCase::new(true), 50, 800),
        0,
        "piezo, driven"
    );
    assert_eq!(
        allocations_in(&mut PiezoCase::new(false), 50, 500),
        0,
        "piezo, at rest"
    );

    // The controller between two phase changes (a change logs a message):
    // the slide moving out, y set at every sample instant (which runs the
    // provisional sample), the outputs read, and the step that commits it.
    let mut bec = fmu_bench::started::<controller::Controller>();
    let (y, u) = (
        fmu_bench::vr::<controller::Controller>("y"),
        ["u1", "u2", "u3", "u_a"].map(fmu_bench::vr::<controller::Controller>),
    );
    let h = fmu_bench::step_size();
    let mut outputs = [0.0; 4];
    let mut sample = |bec: &mut Instance<controller::Controller>, k: u64| {
        let t = k as f64 * h;
        assert_eq!(bec.set_real(&[y], &[0.2 + 0.02 * t]), fmi2Status::OK);
        assert_eq!(bec.get_real(&u, &mut outputs), fmi2Status::OK);
        assert_eq!(bec.do_step(t, h), fmi2Status::OK);
    };
    (0..100).for_each(|k| sample(&mut bec, k));
    let (phase, count) = (bec.model().phase, bec.model().y_q);
    let before = allocations();
    (100..600).for_each(|k| sample(&mut bec, k));
    assert_eq!(allocations() - before, 0, "controller, slide moving");
    assert_eq!(bec.model().phase, phase, "no phase change in the window");
    assert!(bec.model().y_q > count + 0.005, "the counts moved");

    // The output derivatives the interpolating algorithms read at every
    // communication point, driven.
    assert_eq!(
        derivative_allocations(&mut ValveCase::new(true), |c| &mut c.i, 300),
        0,
        "valve derivatives"
    );
    assert_eq!(
        derivative_allocations(&mut CylinderCase::new(true), |c| &mut c.i, 300),
        0,
        "cylinder derivatives"
    );
    assert_eq!(
        derivative_allocations(&mut PiezoCase::new(true), |c| &mut c.i, 300),
        0,
        "piezo derivatives"
    );

    // The counter does count: the restarted diffsol BDF builds a solver on
    // the heap at every step.
    override_method(Some(Method::DiffsolBdfRestart));
    let n = allocations_in(&mut ValveCase::new(true), 5, 5);
    override_method(None);
    assert!(n > 0);
}
