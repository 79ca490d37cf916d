//! An event inside a fixed communication step: a source that switches its
//! output from 0 to 1 at T_E, between two communication points, feeds a
//! first-order lag (exact for an input held over its step). The source
//! ends its step early at T_E when the master can set it back (FMI 2.0,
//! section 4.2.3), which the interpolating Gauss-Seidel offers the
//! instance it steps first; the lag then steps to T_E and on from there,
//! and its output is the closed form of the switch at T_E at every
//! communication point. A master that never takes the state (plain
//! Gauss-Seidel, any third-party host) gets the switch at the first
//! communication point after T_E, as before.

mod common;

use pneutronic::algorithm::Builtin;
use pneutronic::execution::End;
use pneutronic::graph::Graph;
use pneutronic::observer::trace::Trace;
use pneutronic::simulator::in_process::{InProcess, Probe};

const TAU: f64 = 0.1;
const T_E: f64 = 0.0123;
const H: f64 = 0.01;
const STOP: f64 = 0.05;

/// The lag's answer to a unit step of its input at `at`.
fn closed_form(t: f64, at: f64) -> f64 {
    if t <= at {
        0.0
    } else {
        1.0 - (-(t - at) / TAU).exp()
    }
}

struct Outcome {
    end: End,
    trace: Trace,
    source: Probe,
    lag: Probe,
}

/// `switch -> lag` with `source` first in the order (or last when
/// `source_first` is false), run by `algorithm`.
fn run(source: InProcess, algorithm: Builtin, source_first: bool) -> Outcome {
    let lag = InProcess::lag("lag", TAU, 0.0, 0.0);
    let probes = (source.probe(), lag.probe());
    let mut graph = Graph::chain(&["switch", "lag"]);
    graph.connect_real(0, 0, 1, 0);
    if !source_first {
        graph.order = vec![1, 0];
    }
    let (end, trace) = common::run_in_process(
        graph,
        vec![source, lag],
        STOP,
        H,
        algorithm.build(),
        (1, 1, "lag.y"),
    );
    Outcome {
        end,
        trace,
        source: probes.0,
        lag: probes.1,
    }
}

/// Largest |lag.y - closed form of a switch at `at`| over the points.
fn gap_to(o: &Outcome, at: f64) -> f64 {
    let y = o.trace.column("lag.y").unwrap();
    o.trace
        .time
        .iter()
        .zip(y)
        .map(|(&t, &y)| (y - closed_form(t, at)).abs())
        .fold(0.0, f64::max)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn interpolating_gauss_seidel_steps_every_instance_to_the_event() {
    let o = run(
        InProcess::switch("switch", T_E),
        Builtin::GaussSeidelInterpolating,
        true,
    );
    assert!(o.end.error.is_none(), "{:?}", o.end.error);
    assert_eq!(o.trace.time.len(), 6, "the points stay t0 + n·h");
    let gap = gap_to(&o, T_E);
    assert!(gap < 1e-12, "lag.y is {gap} off the switch at T_E");
    // Held at the next point instead, the lag would be this far off:
    assert!(closed_form(0.03, T_E) - closed_form(0.03, 0.02) > 0.02);

    // The source: set back once, stepped again to the instant, then on.
    let source = o.source.calls();
    assert_eq!(source.restores, 1);
    let (at, rest) = (T_E - H, 2.0 * H - T_E);
    let split = source
        .steps
        .windows(3)
        .position(|w| {
            close(w[0].0, H) && close(w[0].1, at) // ended early
                && close(w[1].0, H) && close(w[1].1, at) // stepped again
                && close(w[2].0, T_E) && close(w[2].1, rest)
        })
        .is_some();
    assert!(split, "source steps {:?}", source.steps);
    // The lag: one step to the instant and one from it, no other split.
    let lag = o.lag.calls();
    assert_eq!(lag.steps.len(), 6, "lag steps {:?}", lag.steps);
    assert!(close(lag.steps[1].1, at) && close(lag.steps[2].0, T_E));
    assert_eq!(lag.restores, 0, "nothing but the source is set back");
}

#[test]
fn a_master_that_keeps_no_state_gets_the_switch_at_the_next_point() {
    let o = run(InProcess::switch("switch", T_E), Builtin::GaussSeidel, true);
    assert!(o.end.error.is_none(), "{:?}", o.end.error);
    assert!(gap_to(&o, 0.02) < 1e-12);
    let source = o.source.calls();
    assert_eq!(source.restores, 0);
    assert!(source.steps.iter().all(|&(_, h)| close(h, H)));
}

#[test]
fn only_the_instance_stepped_first_and_able_to_be_set_back_ends_early() {
    // Stepped after the lag, the source is never offered a rollback.
    let o = run(
        InProcess::switch("switch", T_E),
        Builtin::GaussSeidelInterpolating,
        false,
    );
    assert!(o.end.error.is_none(), "{:?}", o.end.error);
    // Its switch now reaches the lag a step later still (a feedback).
    assert!(gap_to(&o, 0.03) < 1e-12);
    assert_eq!(o.source.calls().restores, 0);

    // First, but without canGetAndSetFMUstate: no state, no early end.
    let o = run(
        InProcess::switch("switch", T_E).without_state(),
        Builtin::GaussSeidelInterpolating,
        true,
    );
    assert!(o.end.error.is_none(), "{:?}", o.end.error);
    assert!(gap_to(&o, 0.02) < 1e-12);
}

#[test]
fn the_stand_in_refuses_a_step_before_its_state_is_set_back() {
    use pneutronic::simulator::Simulator;
    let mut s = InProcess::switch("switch", T_E);
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode(0.0).unwrap();
    let state = s.get_state().unwrap();
    match s.do_step(0.0, 0.02) {
        Err(pneutronic::Error::EndedEarly { time, .. }) => assert!(close(time, T_E)),
        r => panic!("expected an early end at T_E, got {r:?}"),
    }
    let refused = s.do_step(T_E, 0.01).unwrap_err().to_string();
    assert!(refused.contains("ended early"), "{refused}");
    s.set_state(&state).unwrap();
    s.free_state(state).unwrap();
    // Without a saved state the whole step is taken.
    s.do_step(0.0, 0.02).unwrap();
}
