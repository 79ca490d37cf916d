//! Adaptive substeps with error control and rollback, against
//! in-process simulators: lag1 (input held at 1) -> lag2, with lag2 first
//! in the order so that it must assume lag1's output over each step (the
//! case the error control estimates). Judged against the monolithic
//! solution of the chain, y2(t) = 1 - (1 + t/tau)·exp(-t/tau).

use pneutronic::algorithm::{Adaptive, AdaptiveSettings, Algorithm, Builtin};
use pneutronic::execution::{End, Execution};
use pneutronic::fmi2::model_description::VariableKind;
use pneutronic::graph::Graph;
use pneutronic::observer::sampler::Sampler;
use pneutronic::observer::trace::TraceObserver;
use pneutronic::simulator::in_process::{InProcess, Probe};

const TAU: f64 = 0.1;
const H: f64 = 0.05;
const STOP: f64 = 0.5;

fn monolithic(t: f64) -> f64 {
    1.0 - (1.0 + t / TAU) * (-t / TAU).exp()
}

/// The run's largest gap of lag2 to the monolithic solution, its end and
/// lag2's probe.
fn run(lag2: InProcess, algorithm: Box<dyn Algorithm<InProcess>>) -> (f64, End, Probe) {
    let mut g = Graph::chain(&["lag1", "lag2"]);
    g.connect_real(0, 1, 1, 0);
    g.order = vec![1, 0];
    let probe = lag2.probe();
    let mut sims = [Some(InProcess::lag("lag1", TAU, 1.0, 0.0)), Some(lag2)];
    let mut sampler = Sampler::new(2);
    sampler.add(1, VariableKind::Real, 1);
    let mut trace = TraceObserver::new(vec!["lag2.y".into()], sampler);
    let execution = Execution::new(g, 0.0, STOP, H, algorithm).unwrap();
    let end = execution.run(|i, _| Ok(sims[i].take().unwrap()), &mut [&mut trace]);
    let t = &trace.trace;
    let gap = t
        .time
        .iter()
        .zip(t.column("lag2.y").unwrap())
        .map(|(&t, &y)| (y - monolithic(t)).abs())
        .fold(0.0, f64::max);
    (gap, end, probe)
}

#[test]
fn adaptive_substeps_shrink_the_coupling_error_and_never_cross_a_point() {
    let lag2 = || InProcess::interpolating_lag("lag2", TAU, 0.0, 0.0);
    let (fixed, end, _) = run(lag2(), Builtin::GaussSeidelInterpolating.build());
    assert!(end.error.is_none(), "{:?}", end.error);
    let settings = AdaptiveSettings {
        tolerance: 1e-3,
        min_fraction: 1.0 / 64.0,
    };
    let (adaptive, end, probe) = run(lag2(), Box::new(Adaptive::new(settings)));
    assert!(end.error.is_none(), "{:?}", end.error);
    assert_eq!(end.algorithm, "adaptive");
    assert_eq!(end.steps, (STOP / H).round() as u64);
    assert!(
        adaptive < fixed / 5.0,
        "adaptive gap {adaptive} vs fixed-step {fixed}"
    );
    let calls = probe.calls();
    // More substeps than communication steps, some rolled back.
    assert!(
        calls.steps.len() > 2 * end.steps as usize,
        "{}",
        calls.steps.len()
    );
    assert!(calls.restores > 0, "no step was rejected");
    // No substep jumps over a communication point k·H, and each point is
    // where a substep ends (the next one starts exactly there).
    for &(t, hs) in &calls.steps {
        assert!(hs > 0.0 && hs <= H * (1.0 + 1e-12), "substep {hs} at {t}");
        let k = (t / H).floor() + 1.0;
        assert!(
            t + hs <= k * H + 1e-12,
            "substep [{t}, {}] crosses {}",
            t + hs,
            k * H
        );
    }
    for k in 0..end.steps {
        let point = k as f64 * H;
        assert!(
            calls.steps.iter().any(|&(t, _)| (t - point).abs() < 1e-12),
            "no substep starts at the point {point}"
        );
    }
}

#[test]
fn adaptive_needs_every_instance_to_get_and_set_its_state() {
    let lag2 = InProcess::interpolating_lag("lag2", TAU, 0.0, 0.0).without_state();
    let (_, end, _) = run(lag2, Builtin::Adaptive.build());
    let message = end.error.expect("refused").to_string();
    assert!(
        message.contains("instance lag2 cannot get and set its state"),
        "{message}"
    );
    assert_eq!(end.steps, 0);
}

/// lag1 -> lag2 in the natural order: lag2 follows the chord between
/// lag1's two known values over each step, and the chord misses the bend
/// of lag1's exponential. The error control estimates that bend and
/// subdivides the steps where it is large.
#[test]
fn adaptive_substeps_where_the_chord_of_an_upstream_output_bends() {
    let run_in_order = |algorithm: Box<dyn Algorithm<InProcess>>| {
        let mut g = Graph::chain(&["lag1", "lag2"]);
        g.connect_real(0, 1, 1, 0);
        g.order = vec![0, 1];
        let lag2 = InProcess::interpolating_lag("lag2", TAU, 0.0, 0.0);
        let probe = lag2.probe();
        let mut sims = [Some(InProcess::lag("lag1", TAU, 1.0, 0.0)), Some(lag2)];
        let mut sampler = Sampler::new(2);
        sampler.add(1, VariableKind::Real, 1);
        let mut trace = TraceObserver::new(vec!["lag2.y".into()], sampler);
        let execution = Execution::new(g, 0.0, STOP, H, algorithm).unwrap();
        let end = execution.run(|i, _| Ok(sims[i].take().unwrap()), &mut [&mut trace]);
        assert!(end.error.is_none(), "{:?}", end.error);
        let t = &trace.trace;
        let gap = t
            .time
            .iter()
            .zip(t.column("lag2.y").unwrap())
            .map(|(&t, &y)| (y - monolithic(t)).abs())
            .fold(0.0, f64::max);
        (gap, end, probe)
    };
    let (fixed, _, _) = run_in_order(Builtin::GaussSeidelInterpolating.build());
    let settings = AdaptiveSettings {
        tolerance: 1e-4,
        min_fraction: 1.0 / 64.0,
    };
    let (adaptive, end, probe) = run_in_order(Box::new(Adaptive::new(settings)));
    assert!(
        probe.calls().steps.len() > 2 * end.steps as usize,
        "{} substeps for {} steps",
        probe.calls().steps.len(),
        end.steps
    );
    assert!(
        adaptive < fixed / 5.0,
        "adaptive gap {adaptive} vs fixed-step {fixed}"
    );
}

/// A receiver that declares no continuous states sees its inputs only at
/// the points it is stepped from, where they are exact: what it assumed
/// in between is no error, and the adaptive steps stay whole.
#[test]
fn inputs_of_a_receiver_without_continuous_states_are_not_checked() {
    let lag2 = InProcess::interpolating_lag("lag2", TAU, 0.0, 0.0).with_continuous_states(0);
    let (_, end, probe) = run(lag2, Builtin::Adaptive.build());
    assert!(end.error.is_none(), "{:?}", end.error);
    assert_eq!(probe.calls().steps.len(), end.steps as usize);
    assert_eq!(probe.calls().restores, 0);
}
