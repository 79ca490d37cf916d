//! A bend inside a communication step: a source at rest until T_K, then
//! rising at R (a valve's section opening), with its output derivative,
//! feeds a first-order lag that follows the input line it is given
//! exactly. The interpolating Gauss-Seidel gives the lag the two tangents
//! at the step's ends and steps it in two pieces where they meet, at T_K,
//! so the lag's output is the closed form at every communication point;
//! the chord across the bend (any step that straddles T_K) is not.

mod common;

use pneutronic::algorithm::Builtin;
use pneutronic::graph::Graph;
use pneutronic::simulator::in_process::InProcess;

const TAU: f64 = 0.1;
const T_K: f64 = 0.0123;
const RATE: f64 = 2.0;
const H: f64 = 0.01;
const STOP: f64 = 0.05;

/// The lag's answer to R·max(0, t - T_K): R·(s - τ·(1 - e^(-s/τ))), s = t - T_K.
fn closed_form(t: f64) -> f64 {
    let s = (t - T_K).max(0.0);
    RATE * (s - TAU * (1.0 - (-s / TAU).exp()))
}

/// The ramp from rest: variable 0 its output, with its derivative.
fn ramp() -> InProcess {
    InProcess::new(
        "ramp",
        vec![0.0],
        Box::new(|t, h, v| {
            v[0] = RATE * (t + h - T_K).max(0.0);
            Ok(())
        }),
    )
    .with_output_derivative(Box::new(|v, vr| {
        (vr == 0).then(|| if v[0] > 0.0 { RATE } else { 0.0 })
    }))
}

#[test]
fn the_receiver_follows_the_two_tangents_of_a_bend() {
    let lag = InProcess::interpolating_lag("lag", TAU, 0.0, 0.0);
    let probe = lag.probe();
    let mut graph = Graph::chain(&["ramp", "lag"]);
    graph.connect_real(0, 0, 1, 0);
    let (end, trace) = common::run_in_process(
        graph,
        vec![ramp(), lag],
        STOP,
        H,
        Builtin::GaussSeidelInterpolating.build(),
        (1, 1, "lag.y"),
    );
    assert!(end.error.is_none(), "{:?}", end.error);
    let y = trace.column("lag.y").unwrap();
    for (&t, &y) in trace.time.iter().zip(y) {
        let want = closed_form(t);
        assert!(
            (y - want).abs() < 1e-12,
            "lag.y({t}) = {y}, closed form {want}"
        );
    }
    // The chord from 0 to R·(0.02 - T_K) over [0.01, 0.02] would have
    // given the lag a different answer at 0.02:
    let chord = {
        let du = RATE * (0.02 - T_K) / H;
        du * (H - TAU) + du * TAU * (-H / TAU).exp()
    };
    assert!((chord - closed_form(0.02)).abs() > 1e-6);
    // One step in two pieces, split at T_K; every other step whole.
    let steps = probe.calls().steps;
    assert_eq!(steps.len(), 6, "{steps:?}");
    assert!((steps[1].0 - H).abs() < 1e-15 && (steps[1].1 - (T_K - H)).abs() < 1e-15);
    assert!((steps[2].0 - T_K).abs() < 1e-15 && (steps[2].0 + steps[2].1 - 2.0 * H).abs() < 1e-15);
}
