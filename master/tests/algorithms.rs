//! The built-in algorithms and the execution against in-process
//! simulators (no FMU): two first-order lags in a chain, stepped exactly,
//! whose Gauss-Seidel and Jacobi results are closed-form recurrences of
//! the step; multi-rate steps; per-instance tolerances; a failing step.

use pneutronic::algorithm::{Algorithm, Builtin};
use pneutronic::execution::{End, Execution};
use pneutronic::experiment::tolerances;
use pneutronic::fmi2::model_description::VariableKind;
use pneutronic::graph::Graph;
use pneutronic::observer::sampler::Sampler;
use pneutronic::observer::trace::{Trace, TraceObserver};
use pneutronic::simulator::in_process::{InProcess, Probe};

const TAU: f64 = 0.1;
const H: f64 = 0.01;
const STEPS: u64 = 50;

/// lag1 (input held at 1) -> lag2, both with time constant TAU, from 0.
fn chain(lag2_multiple: u32) -> Graph {
    let mut g = Graph::chain(&["lag1", "lag2"]);
    g.connect_real(0, 1, 1, 0);
    g.nodes[1].step_multiple = lag2_multiple;
    g
}

fn run(graph: Graph, algorithm: Box<dyn Algorithm<InProcess>>) -> (End, Trace, Vec<Probe>) {
    let mut sims: Vec<Option<InProcess>> = vec![
        Some(InProcess::lag("lag1", TAU, 1.0, 0.0)),
        Some(InProcess::lag("lag2", TAU, 0.0, 0.0)),
    ];
    let probes = sims.iter().map(|s| s.as_ref().unwrap().probe()).collect();
    let execution = Execution::new(graph, 0.0, STEPS as f64 * H, H, algorithm).unwrap();
    let mut sampler = Sampler::new(2);
    sampler.add(0, VariableKind::Real, 1);
    sampler.add(1, VariableKind::Real, 1);
    let mut trace = TraceObserver::new(vec!["lag1.y".into(), "lag2.y".into()], sampler);
    let end = execution.run(|i, _| Ok(sims[i].take().unwrap()), &mut [&mut trace]);
    (end, trace.trace, probes)
}

fn assert_close(what: &str, got: &[f64], expected: impl Fn(u64) -> f64) {
    assert_eq!(got.len() as u64, STEPS + 1, "{what}: one value per point");
    for (n, &y) in got.iter().enumerate() {
        let e = expected(n as u64);
        assert!((y - e).abs() < 1e-13, "{what} at n = {n}: {y} != {e}");
    }
}

/// exp(-h/tau): the exact decay of one step.
fn decay(h: f64) -> f64 {
    (-h / TAU).exp()
}

#[test]
fn gauss_seidel_gives_the_downstream_lag_the_new_upstream_output() {
    let (end, trace, _) = run(chain(1), Builtin::GaussSeidel.build());
    assert!(end.error.is_none(), "{:?}", end.error);
    let a = decay(H);
    let an = |n: u64| a.powi(n as i32);
    assert_close("lag1.y", trace.column("lag1.y").unwrap(), |n| 1.0 - an(n));
    // y2[n+1] = a·y2[n] + (1-a)·y1[n+1], solved: 1 - a^n - n(1-a)a^n.
    assert_close("lag2.y", trace.column("lag2.y").unwrap(), |n| {
        1.0 - an(n) - n as f64 * (1.0 - a) * an(n)
    });
    assert_eq!(end.algorithm, "gauss-seidel");
    assert_eq!(end.steps, STEPS);
    assert!(end.instances.iter().all(|i| i.do_step_calls == STEPS));
}

#[test]
fn jacobi_gives_the_downstream_lag_the_previous_upstream_output() {
    let (end, trace, _) = run(chain(1), Builtin::Jacobi.build());
    assert!(end.error.is_none(), "{:?}", end.error);
    let a = decay(H);
    let an = |n: u64| a.powi(n as i32);
    assert_close("lag1.y", trace.column("lag1.y").unwrap(), |n| 1.0 - an(n));
    // y2[n+1] = a·y2[n] + (1-a)·y1[n], solved: 1 - a^n - n(1-a)a^(n-1).
    assert_close("lag2.y", trace.column("lag2.y").unwrap(), |n| {
        1.0 - an(n) - n as f64 * (1.0 - a) * a.powi(n as i32 - 1)
    });
    assert_eq!(end.algorithm, "jacobi");
}

#[test]
fn a_slow_instance_steps_by_its_multiple_and_shows_outputs_at_its_step_ends() {
    let (end, trace, probes) = run(chain(2), Builtin::GaussSeidel.build());
    assert!(end.error.is_none(), "{:?}", end.error);
    let lag2 = probes[1].calls();
    assert_eq!(lag2.steps.len() as u64, STEPS / 2);
    for (k, &(t, h)) in lag2.steps.iter().enumerate() {
        assert_eq!((t, h), (2.0 * k as f64 * H, 2.0 * H));
    }
    // lag2 steps at even n by 2h, from lag1's output at n+1 (lag1 comes
    // first in the order); its value is held at the odd points between.
    let (a, a2) = (decay(H), decay(2.0 * H));
    let y1 = |n: u64| 1.0 - a.powi(n as i32);
    let mut expected = vec![0.0; STEPS as usize + 1];
    for n in (0..STEPS).step_by(2) {
        let u = y1(n + 1);
        let next = u + (expected[n as usize] - u) * a2;
        expected[n as usize + 1] = expected[n as usize];
        expected[n as usize + 2] = next;
    }
    assert_close("lag2.y", trace.column("lag2.y").unwrap(), |n| {
        expected[n as usize]
    });
}

#[test]
fn each_instance_receives_its_own_tolerance() {
    let mut graph = Graph::chain(&["lag1", "lag2"]);
    // lag1's FMU declares 1e-8, lag2's none: nothing set by the user.
    let own = [("lag1", Some(1e-8)), ("lag2", None)];
    // (the user's global tolerance, per instance, what each receives)
    type Case<'a> = (Option<f64>, &'a [(&'a str, f64)], [Option<f64>; 2]);
    let cases: [Case; 3] = [
        (None, &[], [Some(1e-8), None]),
        (Some(1e-4), &[], [Some(1e-4), Some(1e-4)]),
        (Some(1e-4), &[("lag2", 1e-3)], [Some(1e-4), Some(1e-3)]),
    ];
    for (global, per, expected) in cases {
        let per = per.iter().map(|(n, t)| (n.to_string(), *t)).collect();
        let resolved = tolerances(own, global, &per).unwrap();
        for (node, t) in graph.nodes.iter_mut().zip(&resolved) {
            node.tolerance = *t;
        }
        let (end, _, probes) = run(graph.clone(), Builtin::Jacobi.build());
        assert!(end.error.is_none());
        let received: Vec<Option<f64>> = probes.iter().map(|p| p.calls().tolerances[0]).collect();
        assert_eq!(
            received, expected,
            "global {global:?}, per instance {per:?}"
        );
    }
}

#[test]
fn a_failing_step_ends_the_run_cleanly_and_keeps_what_was_observed() {
    let graph = chain(1);
    let mut sims: Vec<Option<InProcess>> = vec![
        Some(InProcess::lag("lag1", TAU, 1.0, 0.0)),
        Some(InProcess::new(
            "lag2",
            vec![0.0, 0.0],
            Box::new(|t, _h, _v| {
                if t >= 0.2 - 1e-12 {
                    Err("gave up".into())
                } else {
                    Ok(())
                }
            }),
        )),
    ];
    let probes: Vec<Probe> = sims.iter().map(|s| s.as_ref().unwrap().probe()).collect();
    let execution = Execution::new(graph, 0.0, 0.5, H, Builtin::GaussSeidel.build()).unwrap();
    let mut sampler = Sampler::new(2);
    sampler.add(0, VariableKind::Real, 1);
    let mut trace = TraceObserver::new(vec!["lag1.y".into()], sampler);
    let end = execution.run(|i, _| Ok(sims[i].take().unwrap()), &mut [&mut trace]);
    let message = end.error.as_ref().expect("the step fails").to_string();
    assert!(
        message.contains("instance lag2: fmi2DoStep returned fmi2Error at t = 0.2")
            && message.contains("gave up"),
        "{message}"
    );
    assert_eq!(end.steps, 20);
    assert!((end.time_reached - 0.2).abs() < 1e-12);
    assert_eq!(trace.trace.time.len(), 21, "points 0 ..= 20 observed");
    let cleanup: Vec<&str> = end.instances.iter().map(|i| i.cleanup.as_str()).collect();
    assert_eq!(cleanup, ["terminated and freed", "freed"]);
    assert!(probes[0].calls().terminated && !probes[1].calls().terminated);
}

#[test]
fn an_impossible_graph_or_experiment_is_refused_with_its_reason() {
    let mut g = chain(1);
    g.order = vec![1, 1];
    let e = Execution::<InProcess>::new(g, 0.0, 1.0, H, Builtin::Jacobi.build())
        .err()
        .unwrap();
    assert_eq!(
        e.to_string(),
        "execution order [1, 1]: not a permutation of the 2 instances"
    );
    let mut g = chain(1);
    g.connect_real(0, 1, 1, 0);
    let e = Execution::<InProcess>::new(g, 0.0, 1.0, H, Builtin::Jacobi.build())
        .err()
        .unwrap();
    assert!(
        e.to_string()
            .contains("its input is fed by lag1.1 -> lag2.0 too"),
        "{e}"
    );
    let e = Execution::<InProcess>::new(chain(3), 0.0, 0.5, H, Builtin::Jacobi.build())
        .err()
        .unwrap();
    assert_eq!(
        e.to_string(),
        "instance lag2: step multiple 3 does not divide the 50 steps of the run"
    );
}

#[test]
fn an_in_process_simulator_refuses_what_it_does_not_offer() {
    use pneutronic::Simulator;
    let mut s = InProcess::lag("l", TAU, 0.0, 0.0);
    let e = s
        .set_real_input_derivatives(&[0], &[1], &[1.0])
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "instance l: fmi2SetRealInputDerivatives is not supported by this simulator"
    );
    let e = s.set_integer(&[0], &[1]).unwrap_err().to_string();
    assert!(e.contains("Real variables only"), "{e}");
    let e = s.get_real(&[7], &mut [0.0]).unwrap_err().to_string();
    assert!(
        e.contains("no variable with value reference 7 (it has 3)"),
        "{e}"
    );
    let e = s.set_real(&[0, 1], &[1.0]).unwrap_err().to_string();
    assert!(
        e.contains("fmi2SetReal called with 2 value reference(s) but 1 value(s)"),
        "{e}"
    );
}
