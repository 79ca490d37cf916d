//! Jacobi with interpolation by a predictor pass, on in-process
//! simulators with a closed form: a source feeds a first-order lag that
//! follows the input line it is given exactly. The predictor steps the
//! lag along the extrapolated line (at the first step, with nothing
//! before it, a held input); the corrector sets it back and steps it
//! along the chord of the source's values at both ends, or the two end
//! tangents where the source bends inside the step.

mod common;

use pneutronic::algorithm::{Algorithm, Builtin, JacobiInterpolating};
use pneutronic::execution::End;
use pneutronic::graph::Graph;
use pneutronic::observer::trace::Trace;
use pneutronic::simulator::in_process::InProcess;

const TAU: f64 = 0.1;
const RATE: f64 = 2.0;
const T_K: f64 = 0.0123;
const H: f64 = 0.01;
const STOP: f64 = 0.05;

/// The lag's answer to R·max(0, t - at) from rest:
/// R·(s - τ·(1 - e^(-s/τ))), s = t - at.
fn ramp_answer(t: f64, at: f64) -> f64 {
    let s = (t - at).max(0.0);
    RATE * (s - TAU * (1.0 - (-s / TAU).exp()))
}

/// R·max(0, t - at) as variable 0, with its output derivative if
/// `derivative`.
fn ramp(at: f64, derivative: bool) -> InProcess {
    let ramp = InProcess::new(
        "ramp",
        vec![0.0],
        Box::new(move |t, h, v| {
            v[0] = RATE * (t + h - at).max(0.0);
            Ok(())
        }),
    );
    if !derivative {
        return ramp;
    }
    ramp.with_output_derivative(Box::new(|v, vr| {
        (vr == 0).then(|| if v[0] > 0.0 { RATE } else { 0.0 })
    }))
}

/// `ramp -> lag` run by `algorithm`: the end, lag.y at every point.
fn run(source: InProcess, lag: InProcess, algorithm: Builtin) -> (End, Trace) {
    let mut graph = Graph::chain(&["ramp", "lag"]);
    graph.connect_real(0, 0, 1, 0);
    common::run_in_process(
        graph,
        vec![source, lag],
        STOP,
        H,
        algorithm.build(),
        (1, 1, "lag.y"),
    )
}

fn lag_y(trace: &Trace) -> impl Iterator<Item = (f64, f64)> + '_ {
    let y = trace.column("lag.y").unwrap();
    trace.time.iter().copied().zip(y.iter().copied())
}

#[test]
fn the_corrector_gives_the_receiver_the_exact_ramp() {
    // No output derivative, so the predictor's first step holds the input
    // at 0: only the chord of the predicted end values gets the ramp.
    let lag = InProcess::interpolating_lag("lag", TAU, 0.0, 0.0);
    let probe = lag.probe();
    let (end, trace) = run(ramp(0.0, false), lag, Builtin::JacobiInterpolating);
    assert!(end.error.is_none(), "{:?}", end.error);
    assert_eq!(trace.time.len(), 6);
    for (t, y) in lag_y(&trace) {
        let want = ramp_answer(t, 0.0);
        assert!(
            (y - want).abs() < 1e-12,
            "lag.y({t}) = {y}, closed form {want}"
        );
    }
    // Each step twice from its start: predictor and corrector, the lag
    // set back in between.
    let calls = probe.calls();
    assert_eq!(calls.steps.len(), 10, "{:?}", calls.steps);
    for (k, pair) in calls.steps.chunks(2).enumerate() {
        let t = k as f64 * H;
        let from_start = |&(s, h): &(f64, f64)| (s - t).abs() < 1e-12 && (h - H).abs() < 1e-15;
        assert!(pair.iter().all(from_start), "{pair:?}");
    }
    assert_eq!(calls.restores, 5);

    // Extrapolated alone (jacobi-extrapolating), the held first step
    // leaves the lag off the ramp's answer for the rest of the run.
    let lag = InProcess::interpolating_lag("lag", TAU, 0.0, 0.0);
    let (_, trace) = run(ramp(0.0, false), lag, Builtin::JacobiExtrapolating);
    let (t, y) = lag_y(&trace).last().unwrap();
    assert!((y - ramp_answer(t, 0.0)).abs() > 1e-4, "{y}");
}

#[test]
fn the_corrector_follows_the_two_tangents_of_a_bend() {
    // At rest until T_K, inside the second step: the chord across it
    // would be wrong; the source's derivatives at both ends show the bend.
    let lag = InProcess::interpolating_lag("lag", TAU, 0.0, 0.0);
    let probe = lag.probe();
    let (end, trace) = run(ramp(T_K, true), lag, Builtin::JacobiInterpolating);
    assert!(end.error.is_none(), "{:?}", end.error);
    for (t, y) in lag_y(&trace) {
        let want = ramp_answer(t, T_K);
        assert!(
            (y - want).abs() < 1e-12,
            "lag.y({t}) = {y}, closed form {want}"
        );
    }
    // The corrector of the second step in two pieces, split at T_K.
    let steps = probe.calls().steps;
    let split = steps.windows(2).any(|w| {
        (w[0].0 - H).abs() < 1e-15
            && (w[0].1 - (T_K - H)).abs() < 1e-15
            && (w[1].0 - T_K).abs() < 1e-15
            && (w[1].0 + w[1].1 - 2.0 * H).abs() < 1e-15
    });
    assert!(split, "{steps:?}");
}

#[test]
fn a_set_back_receiver_ends_as_if_stepped_once_from_its_state() {
    // On a chain, the interpolating Gauss-Seidel gives the lag the same
    // chord once, without a predictor; the predictor stepped it along
    // another line first, so anything the rollback left behind shows as
    // a difference in the last bit. (A source without state, so that the
    // Gauss-Seidel takes its plain sweep and splits no step at events.)
    let (_, jacobi) = run(
        ramp(0.0, false).without_state(),
        InProcess::interpolating_lag("lag", TAU, 0.0, 0.0),
        Builtin::JacobiInterpolating,
    );
    let (_, gauss_seidel) = run(
        ramp(0.0, false).without_state(),
        InProcess::interpolating_lag("lag", TAU, 0.0, 0.0),
        Builtin::GaussSeidelInterpolating,
    );
    let (a, b) = (lag_y(&jacobi), lag_y(&gauss_seidel));
    for ((t, x), (_, y)) in a.zip(b) {
        assert_eq!(x.to_bits(), y.to_bits(), "lag.y({t}): {x} against {y}");
    }
}

#[test]
fn a_receiver_that_cannot_be_set_back_is_named() {
    let lag = InProcess::interpolating_lag("lag", TAU, 0.0, 0.0).without_state();
    let (end, _) = run(ramp(0.0, false), lag, Builtin::JacobiInterpolating);
    let message = end.error.expect("refused").to_string();
    assert!(
        message.contains("instance lag") && message.contains("canGetAndSetFMUstate"),
        "{message}"
    );
}

#[test]
fn a_source_that_cannot_be_set_back_is_stepped_once() {
    // It gets no interpolated input, so it is never stepped again.
    let source = ramp(0.0, false).without_state();
    let probe = source.probe();
    let lag = InProcess::interpolating_lag("lag", TAU, 0.0, 0.0);
    let (end, trace) = run(source, lag, Builtin::JacobiInterpolating);
    assert!(end.error.is_none(), "{:?}", end.error);
    assert_eq!(probe.calls().steps.len(), 5);
    let (t, y) = lag_y(&trace).last().unwrap();
    assert!((y - ramp_answer(t, 0.0)).abs() < 1e-12);
}

/// The lag's answer to a unit step of its input at `at`.
fn switch_answer(t: f64, at: f64) -> f64 {
    if t <= at {
        0.0
    } else {
        1.0 - (-(t - at) / TAU).exp()
    }
}

#[test]
fn a_source_that_ends_its_step_at_an_event_splits_the_step_there() {
    // The switch is stepped once (it gets no slope), first of the order
    // and able to be set back: it ends its step at T_E; every instance
    // then steps to T_E, and from there with its output after the switch.
    let source = InProcess::switch("ramp", T_K);
    let source_probe = source.probe();
    let lag = InProcess::interpolating_lag("lag", TAU, 0.0, 0.0);
    let lag_probe = lag.probe();
    let (end, trace) = run(source, lag, Builtin::JacobiInterpolating);
    assert!(end.error.is_none(), "{:?}", end.error);
    assert_eq!(trace.time.len(), 6, "the points stay t0 + n·h");
    for (t, y) in lag_y(&trace) {
        let want = switch_answer(t, T_K);
        assert!(
            (y - want).abs() < 1e-12,
            "lag.y({t}) = {y}, closed form {want}"
        );
    }
    // Held to the next point instead, the lag would be this far off:
    assert!(switch_answer(0.03, T_K) - switch_answer(0.03, 0.02) > 0.02);
    assert_eq!(source_probe.calls().restores, 1);
    // The lag: predictor and corrector to T_E, then both from it.
    let steps = lag_probe.calls().steps;
    let to_event = |&(s, h): &(f64, f64)| (s - H).abs() < 1e-15 && (s + h - T_K).abs() < 1e-15;
    let from_event =
        |&(s, h): &(f64, f64)| (s - T_K).abs() < 1e-15 && (s + h - 2.0 * H).abs() < 1e-12;
    assert_eq!(steps.iter().filter(|s| to_event(s)).count(), 2, "{steps:?}");
    assert_eq!(
        steps.iter().filter(|s| from_event(s)).count(),
        2,
        "{steps:?}"
    );
}

/// Two interpolating lags in a loop, a's input b's output and b's a's,
/// from y_a = 1, y_b = 0: their sum stays 1 and their difference
/// d = y_a - y_b decays as exp(-2t/τ). Both are set back and stepped
/// again, each from the other's predicted end value. b.y at every point.
fn loop_run(h: f64, algorithm: Box<dyn Algorithm<InProcess>>) -> Vec<f64> {
    let lag = |name, y0| {
        InProcess::interpolating_lag(name, TAU, 1.0 - y0, y0)
            .with_output_derivative(InProcess::lag_derivative())
    };
    let mut graph = Graph::chain(&["a", "b"]);
    graph.connect_real(0, 1, 1, 0);
    graph.connect_real(1, 1, 0, 0);
    let sims = vec![lag("a", 1.0), lag("b", 0.0)];
    let (end, trace) = common::run_in_process(graph, sims, 0.5, h, algorithm, (1, 1, "b.y"));
    assert!(end.error.is_none(), "{:?}", end.error);
    trace.column("b.y").unwrap().to_vec()
}

/// The largest gap of b.y to the loop's solution, (1 - exp(-2t/τ))/2.
fn loop_gap(h: f64, algorithm: Box<dyn Algorithm<InProcess>>) -> f64 {
    let exact = |n: usize| (1.0 - (-2.0 * n as f64 * h / TAU).exp()) / 2.0;
    let y = loop_run(h, algorithm);
    y.iter()
        .enumerate()
        .map(|(n, y)| (y - exact(n)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn repeated_correctors_reach_the_fixed_point_of_the_chords() {
    // Converged, each lag's input is the chord between the other's values
    // at the ends: a's input goes from y_b(n) to y_b(n+1), so the
    // difference's input goes from -d(n) to -d(n+1), and the lag's exact
    // step gives d(n+1) = -d(n) + 2·d(n)·e + k·(d(n) - d(n+1)), with
    // e = exp(-h/τ) and k = (h - τ + τ·e)/h: d(n+1) = d(n)·(2e - 1 + k)/(1 + k).
    // Each pass shrinks the distance to it by about h/(2τ) = 1/20.
    let h = 0.01;
    let y = loop_run(h, Box::new(JacobiInterpolating::new(12)));
    let e = (-h / TAU).exp();
    let k = (h - TAU + TAU * e) / h;
    let mut d = 1.0;
    for (n, &y) in y.iter().enumerate() {
        let want = (1.0 - d) / 2.0;
        assert!(
            (y - want).abs() < 1e-13,
            "b.y at n = {n}: {y}, the chords' {want}"
        );
        d *= (2.0 * e - 1.0 + k) / (1.0 + k);
    }
    // One pass is not there yet (it starts from the extrapolated lines).
    let once = loop_run(h, Box::new(JacobiInterpolating::new(1)));
    assert!((once[1] - y[1]).abs() > 1e-6, "{} {}", once[1], y[1]);
}

#[test]
fn a_feedback_loop_converges_at_second_order_closer_than_extrapolated() {
    let (h, half) = (0.01, 0.005);
    let corrected = |h| loop_gap(h, Builtin::JacobiInterpolating.build());
    let extrapolated = |h| loop_gap(h, Builtin::JacobiExtrapolating.build());
    let ratio = corrected(h) / corrected(half);
    // Measured: 4.31; the extrapolated 3.97.
    assert!((3.5..4.5).contains(&ratio), "ratio per halving {ratio}");
    // Measured: 3.56e-4 against 6.02e-4 (converged correctors: 3.07e-4).
    let (c, x) = (corrected(h), extrapolated(h));
    assert!(c < 0.65 * x, "corrected {c}, extrapolated {x}");
}

#[test]
fn receivers_that_take_lines_only_get_no_second_derivatives() {
    // The in-process lag refuses order 2 of fmi2SetRealInputDerivatives
    // (fmi2Error, which would end the run), and its source gives output
    // derivatives, from which the interpolating schemes build quadratics
    // for receivers that take them. Here they must fall back to lines and
    // still follow the loop's solution closer than the same scheme
    // without slopes (held inputs) does.
    let h = 0.01;
    for (algorithm, held) in [
        (Builtin::GaussSeidelInterpolating, Builtin::GaussSeidel),
        (Builtin::JacobiInterpolating, Builtin::JacobiFeedthrough),
    ] {
        let (gap, held_gap) = (loop_gap(h, algorithm.build()), loop_gap(h, held.build()));
        assert!(
            gap < 0.5 * held_gap,
            "{}: gap {gap}, {} {held_gap}",
            algorithm.name(),
            held.name()
        );
    }
}
