//! Direct feedthrough within a communication point and algebraic loops,
//! against in-process simulators: a lag feeding a static gain feeding a
//! lag, and loops of two gains whose fixed point is known in closed form.

use pneutronic::algorithm::{Algorithm, Builtin};
use pneutronic::execution::{End, Execution};
use pneutronic::fmi2::model_description::VariableKind;
use pneutronic::graph::Graph;
use pneutronic::observer::sampler::Sampler;
use pneutronic::observer::trace::{Trace, TraceObserver};
use pneutronic::simulator::in_process::InProcess;

const TAU: f64 = 0.1;
const H: f64 = 0.01;
const STEPS: u64 = 40;
const K: f64 = 3.0;

/// Run `sims` on `graph` and trace variable 1 (`y`) of every instance.
fn run(
    graph: Graph,
    sims: Vec<InProcess>,
    algorithm: Box<dyn Algorithm<InProcess>>,
) -> (End, Trace) {
    let names: Vec<String> = graph
        .nodes
        .iter()
        .map(|n| format!("{}.y", n.name))
        .collect();
    let mut sampler = Sampler::new(sims.len());
    for i in 0..sims.len() {
        sampler.add(i, VariableKind::Real, 1);
    }
    let mut trace = TraceObserver::new(names, sampler);
    let mut sims: Vec<Option<InProcess>> = sims.into_iter().map(Some).collect();
    let execution = Execution::new(graph, 0.0, STEPS as f64 * H, H, algorithm).unwrap();
    let end = execution.run(|i, _| Ok(sims[i].take().unwrap()), &mut [&mut trace]);
    (end, trace.trace)
}

/// lag1 (input held at 1) -> gain K (feeds through) -> lag2.
fn lag_gain_lag(algorithm: Builtin) -> (End, Trace) {
    let mut g = Graph::chain(&["lag1", "gain", "lag2"]);
    g.connect_feedthrough(0, 1, 1, 0);
    g.connect_real(1, 1, 2, 0);
    let sims = vec![
        InProcess::lag("lag1", TAU, 1.0, 0.0),
        InProcess::gain("gain", K, 0.0),
        InProcess::lag("lag2", TAU, 0.0, 0.0),
    ];
    run(g, sims, algorithm.build())
}

fn a() -> f64 {
    (-H / TAU).exp()
}

/// lag1's output at point n: 1 - a^n (exact steps of a held input).
fn y1(n: i64) -> f64 {
    if n < 0 {
        0.0
    } else {
        1.0 - a().powi(n as i32)
    }
}

#[test]
fn jacobi_with_feedthrough_shows_the_gain_of_the_same_point() {
    let (end, trace) = lag_gain_lag(Builtin::JacobiFeedthrough);
    assert!(end.error.is_none(), "{:?}", end.error);
    assert_eq!(end.algorithm, "jacobi-feedthrough");
    let gain = trace.column("gain.y").unwrap();
    let lag2 = trace.column("lag2.y").unwrap();
    let a = a();
    for n in 0..=STEPS as i64 {
        // The gain answers lag1's output of the same point ...
        let g = gain[n as usize];
        assert!((g - K * y1(n)).abs() < 1e-13, "gain at n = {n}: {g}");
        // ... so lag2 steps from K·y1[n] as in a Jacobi chain of two lags:
        // y2[n+1] = a·y2[n] + (1-a)·K·y1[n], solved:
        // y2[n] = K·(1 - a^n - n(1-a)a^(n-1)).
        let e = if n == 0 {
            0.0
        } else {
            K * (1.0 - a.powi(n as i32) - n as f64 * (1.0 - a) * a.powi(n as i32 - 1))
        };
        let y = lag2[n as usize];
        assert!((y - e).abs() < 1e-13, "lag2 at n = {n}: {y} != {e}");
    }
}

#[test]
fn plain_jacobi_shows_the_gain_one_point_late() {
    let (end, trace) = lag_gain_lag(Builtin::Jacobi);
    assert!(end.error.is_none(), "{:?}", end.error);
    let gain = trace.column("gain.y").unwrap();
    // Read after its step with the inputs of the previous point: K·y1[n-1]
    // (and K·y1[0] = 0 at the start, set by the initialization).
    for n in 0..=STEPS as i64 {
        let g = gain[n as usize];
        assert!((g - K * y1(n - 1)).abs() < 1e-13, "gain at n = {n}: {g}");
    }
    assert!((gain[STEPS as usize] - K * y1(STEPS as i64)).abs() > 1e-3);
}

#[test]
fn gauss_seidel_shows_the_gain_of_the_same_point() {
    let (end, trace) = lag_gain_lag(Builtin::GaussSeidel);
    assert!(end.error.is_none(), "{:?}", end.error);
    let gain = trace.column("gain.y").unwrap();
    for n in 0..=STEPS as i64 {
        assert!((gain[n as usize] - K * y1(n)).abs() < 1e-13, "n = {n}");
    }
}

/// A lag (input 1) drives the offset b1 of gain g1; g1.y -> g2.u and
/// g2.y -> g1.u, both feeding through: at every point
/// x1 = k1·x2 + b1, x2 = k2·x1 + b2, so
/// x1 = (b1 + k1·b2)/(1 - k1·k2) and x2 = (b2 + k2·b1)/(1 - k1·k2).
fn gain_loop(k1: f64, k2: f64, b2: f64, algorithm: Builtin) -> (End, Trace) {
    let mut g = Graph::chain(&["lag", "g1", "g2"]);
    g.connect_feedthrough(0, 1, 1, 3);
    g.connect_feedthrough(1, 1, 2, 0);
    g.connect_feedthrough(2, 1, 1, 0);
    let sims = vec![
        InProcess::lag("lag", TAU, 1.0, 0.5),
        InProcess::gain("g1", k1, 0.0),
        InProcess::gain("g2", k2, b2),
    ];
    run(g, sims, algorithm.build())
}

#[test]
fn a_converging_loop_reaches_the_closed_form_fixed_point_at_every_point() {
    let (k1, k2, b2) = (0.5, -0.8, 2.0);
    for algorithm in [Builtin::GaussSeidel, Builtin::JacobiFeedthrough] {
        let (end, trace) = gain_loop(k1, k2, b2, algorithm);
        assert!(end.error.is_none(), "{}: {:?}", algorithm.name(), end.error);
        let (lag, x1, x2) = (
            trace.column("lag.y").unwrap(),
            trace.column("g1.y").unwrap(),
            trace.column("g2.y").unwrap(),
        );
        for n in 0..=STEPS as usize {
            // The offset b1 is the lag's output of the same point (it
            // feeds through, so both algorithms pass it at the point).
            let b1 = lag[n];
            let e1 = (b1 + k1 * b2) / (1.0 - k1 * k2);
            let e2 = (b2 + k2 * b1) / (1.0 - k1 * k2);
            assert!(
                (x1[n] - e1).abs() < 1e-10 && (x2[n] - e2).abs() < 1e-10,
                "{} at n = {n}: ({}, {}) != ({e1}, {e2})",
                algorithm.name(),
                x1[n],
                x2[n]
            );
        }
        // The lag is not part of the loop and moves: the fixed point is
        // solved anew at each point, not once.
        assert!((lag[STEPS as usize] - lag[0]).abs() > 0.1);
    }
}

#[test]
fn a_diverging_loop_stops_with_a_message_naming_the_loop() {
    // |k1·k2| > 1: the fixed-point passes grow without bound.
    let (end, _) = gain_loop(2.0, 1.5, 1.0, Builtin::GaussSeidel);
    let message = end.error.expect("the loop diverges").to_string();
    assert!(
        message.contains("g1.1 -> g2.0") && message.contains("g2.1 -> g1.0"),
        "{message}"
    );
    assert!(
        !message.contains("lag.1"),
        "the lag is no part of it: {message}"
    );
    assert_eq!(end.steps, 0, "stopped at the initialization: {message}");
}
