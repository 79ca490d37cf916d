//! Input interpolation and extrapolation against in-process simulators:
//! lag1 (input held at 1) -> lag2, both exact for their input over a step,
//! lag2 following the line `u(t) + s·du` it is given. Each algorithm's
//! values are a recurrence of the step derived below from the lag's exact
//! solution, and the coupling error against the monolithic solution of
//! the chain shrinks with the order the algorithm promises.

use pneutronic::algorithm::Builtin;
use pneutronic::execution::{End, Execution};
use pneutronic::fmi2::model_description::VariableKind;
use pneutronic::graph::Graph;
use pneutronic::observer::sampler::Sampler;
use pneutronic::observer::trace::{Trace, TraceObserver};
use pneutronic::simulator::in_process::InProcess;

const TAU: f64 = 0.1;
const STOP: f64 = 0.5;

/// The chain at step `h`; `lag1` and `lag2` are made by the caller.
fn run(h: f64, lag1: InProcess, lag2: InProcess, graph: Graph, algorithm: Builtin) -> (End, Trace) {
    let mut sims = [Some(lag1), Some(lag2)];
    let execution = Execution::new(graph, 0.0, STOP, h, algorithm.build()).unwrap();
    let mut sampler = Sampler::new(2);
    sampler.add(0, VariableKind::Real, 1);
    sampler.add(1, VariableKind::Real, 1);
    let mut trace = TraceObserver::new(vec!["lag1.y".into(), "lag2.y".into()], sampler);
    let end = execution.run(|i, _| Ok(sims[i].take().unwrap()), &mut [&mut trace]);
    (end, trace.trace)
}

fn chain() -> Graph {
    let mut g = Graph::chain(&["lag1", "lag2"]);
    g.connect_real(0, 1, 1, 0);
    g
}

fn lag2_of(h: f64, algorithm: Builtin, derivatives: bool) -> Vec<f64> {
    let mut lag1 = InProcess::lag("lag1", TAU, 1.0, 0.0);
    if derivatives {
        lag1 = lag1.with_output_derivative(InProcess::lag_derivative());
    }
    let lag2 = InProcess::interpolating_lag("lag2", TAU, 0.0, 0.0);
    let (end, trace) = run(h, lag1, lag2, chain(), algorithm);
    assert!(end.error.is_none(), "{}: {:?}", algorithm.name(), end.error);
    trace.column("lag2.y").unwrap().to_vec()
}

/// One exact step of lag2 from `y` with input `u + s·du`, `s` in [0, h]:
/// the particular solution `u + du·(s - tau)` plus `C·exp(-s/tau)` with
/// `C = y - u + du·tau`.
fn lag_step(y: f64, u: f64, du: f64, h: f64) -> f64 {
    u + du * (h - TAU) + (y - u + du * TAU) * (-h / TAU).exp()
}

/// lag1's exact output at point n: 1 - a^n, a = exp(-h/tau).
fn y1(n: usize, h: f64) -> f64 {
    1.0 - (-h / TAU).exp().powi(n as i32)
}

/// The chain solved as one system: y2(t) = 1 - (1 + t/tau)·exp(-t/tau).
fn monolithic(t: f64) -> f64 {
    1.0 - (1.0 + t / TAU) * (-t / TAU).exp()
}

fn assert_recurrence(what: &str, got: &[f64], h: f64, du: impl Fn(usize) -> f64) {
    let mut y = 0.0;
    for n in 0..got.len() - 1 {
        y = lag_step(y, y1(n, h), du(n), h);
        let g = got[n + 1];
        assert!((g - y).abs() < 1e-13, "{what} at n = {}: {g} != {y}", n + 1);
    }
}

fn largest_gap(got: &[f64], h: f64) -> f64 {
    got.iter()
        .enumerate()
        .map(|(n, y)| (y - monolithic(n as f64 * h)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn gauss_seidel_interpolates_between_the_two_ends_of_the_step() {
    let h = 0.01;
    let got = lag2_of(h, Builtin::GaussSeidelInterpolating, false);
    // lag1 steps first, so lag2 gets u(t) = y1[n] and the slope of the
    // chord to y1[n+1].
    assert_recurrence("lag2.y", &got, h, |n| (y1(n + 1, h) - y1(n, h)) / h);
}

#[test]
fn jacobi_extrapolates_from_the_last_two_points_without_output_derivatives() {
    let h = 0.01;
    let got = lag2_of(h, Builtin::JacobiExtrapolating, false);
    // Slope of the last two points; none before the second point.
    assert_recurrence("lag2.y", &got, h, |n| {
        if n == 0 {
            0.0
        } else {
            (y1(n, h) - y1(n - 1, h)) / h
        }
    });
}

#[test]
fn jacobi_extrapolates_with_the_declared_output_derivative() {
    let h = 0.01;
    let got = lag2_of(h, Builtin::JacobiExtrapolating, true);
    // dy1/dt = (1 - y1)/tau at the start of the step.
    assert_recurrence("lag2.y", &got, h, |n| (1.0 - y1(n, h)) / TAU);
}

#[test]
fn interpolation_makes_gauss_seidel_second_order() {
    let gap = |algorithm, h| largest_gap(&lag2_of(h, algorithm, false), h);
    let (plain, plain_half) = (
        gap(Builtin::GaussSeidel, 0.01),
        gap(Builtin::GaussSeidel, 0.005),
    );
    let (interp, interp_half) = (
        gap(Builtin::GaussSeidelInterpolating, 0.01),
        gap(Builtin::GaussSeidelInterpolating, 0.005),
    );
    // Halving the step halves a first-order error and quarters a
    // second-order one.
    let (r1, r2) = (plain / plain_half, interp / interp_half);
    assert!((1.8..2.2).contains(&r1), "plain gauss-seidel ratio {r1}");
    assert!((3.6..4.4).contains(&r2), "interpolating ratio {r2}");
    assert!(interp < plain / 10.0, "{interp} vs {plain}");
}

#[test]
fn a_receiver_that_cannot_interpolate_or_a_discrete_signal_is_held() {
    let h = 0.01;
    let a = (-h / TAU).exp();
    // y2[n+1] = a·y2[n] + (1-a)·y1[n+1] (plain Gauss-Seidel), solved.
    let held = |n: usize| 1.0 - a.powi(n as i32) - n as f64 * (1.0 - a) * a.powi(n as i32);
    let lag1 = || InProcess::lag("lag1", TAU, 1.0, 0.0);
    // lag2 without canInterpolateInputs:
    let (end, trace) = run(
        h,
        lag1(),
        InProcess::lag("lag2", TAU, 0.0, 0.0),
        chain(),
        Builtin::GaussSeidelInterpolating,
    );
    assert!(end.error.is_none(), "{:?}", end.error);
    // A discrete source (a sampled signal):
    let mut discrete = chain();
    discrete.connections[0].continuous = false;
    let (end2, trace2) = run(
        h,
        lag1(),
        InProcess::interpolating_lag("lag2", TAU, 0.0, 0.0),
        discrete,
        Builtin::GaussSeidelInterpolating,
    );
    assert!(end2.error.is_none(), "{:?}", end2.error);
    for t in [&trace, &trace2] {
        for (n, y) in t.column("lag2.y").unwrap().iter().enumerate() {
            assert!((y - held(n)).abs() < 1e-13, "n = {n}: {y} != {}", held(n));
        }
    }
}

#[test]
fn input_derivatives_of_an_unknown_order_or_variable_are_refused() {
    use pneutronic::simulator::Simulator;
    let mut lag = InProcess::interpolating_lag("lag", TAU, 0.0, 0.0);
    let e = lag
        .set_real_input_derivatives(&[0], &[2], &[1.0])
        .unwrap_err();
    assert!(e.to_string().contains("derivative order 2"), "{e}");
    let e = lag
        .set_real_input_derivatives(&[7], &[1], &[1.0])
        .unwrap_err();
    assert!(e.to_string().contains("value reference 7"), "{e}");
    let mut held = InProcess::lag("held", TAU, 0.0, 0.0);
    let e = held
        .set_real_input_derivatives(&[0], &[1], &[1.0])
        .unwrap_err();
    assert!(e.to_string().contains("not supported"), "{e}");
}
