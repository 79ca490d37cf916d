//! A coupling algorithm written outside the crate, run by the execution
//! unchanged: Jacobi iterated to a fixed point at each communication
//! point, rolling every simulator back with get/set state between
//! iterations. On a chain without feedback it must converge to exactly
//! the Gauss-Seidel result (each instance ends up stepped from its
//! upstream neighbour's new output), in two sweeps a step.

use pneutronic::algorithm::{Algorithm, Coupling};
use pneutronic::execution::Execution;
use pneutronic::fmi2::model_description::VariableKind;
use pneutronic::graph::Graph;
use pneutronic::observer::sampler::Sampler;
use pneutronic::observer::trace::TraceObserver;
use pneutronic::simulator::in_process::InProcess;
use pneutronic::simulator::Simulator;
use pneutronic::Error;

/// Jacobi sweeps from the same start state until the connected outputs
/// stop changing.
struct IteratedJacobi {
    max_sweeps: usize,
}

impl<S: Simulator> Algorithm<S> for IteratedJacobi {
    fn name(&self) -> &str {
        "iterated-jacobi"
    }

    fn setup(&mut self, c: &mut Coupling<'_, S>) -> Result<(), Error> {
        for i in 0..c.len() {
            if !c.simulator(i).capabilities().can_get_and_set_state {
                let name = c.simulator(i).name().to_string();
                return Err(Error::system(format!("{name} cannot roll back")));
            }
        }
        Ok(())
    }

    fn step(&mut self, c: &mut Coupling<'_, S>, _n: u64, t: f64, h: f64) -> Result<(), Error> {
        let saved = (0..c.len())
            .map(|i| c.simulator(i).get_state())
            .collect::<Result<Vec<_>, _>>()?;
        let mut converged = false;
        for sweep in 0..self.max_sweeps {
            if sweep > 0 {
                for (i, s) in saved.iter().enumerate() {
                    c.simulator(i).set_state(s)?;
                }
            }
            let before = c.pools().clone();
            for i in 0..c.len() {
                c.write_inputs(i)?;
            }
            for i in 0..c.len() {
                c.do_step(i, t, h)?;
            }
            for i in 0..c.len() {
                c.read_outputs(i)?;
            }
            if sweep > 0 && c.pools().same_bits(&before) {
                converged = true;
                break;
            }
        }
        for (i, s) in saved.into_iter().enumerate() {
            c.simulator(i).free_state(s)?;
        }
        if !converged {
            return Err(Error::system(format!(
                "no fixed point within {} sweeps at t = {t}",
                self.max_sweeps
            )));
        }
        Ok(())
    }
}

#[test]
fn a_new_algorithm_is_one_type_and_runs_through_the_execution() {
    let (tau, h, steps) = (0.1, 0.01, 40u64);
    let mut graph = Graph::chain(&["lag1", "lag2"]);
    graph.connect_real(0, 1, 1, 0);
    let mut sims = [
        Some(InProcess::lag("lag1", tau, 1.0, 0.0)),
        Some(InProcess::lag("lag2", tau, 0.0, 0.0)),
    ];
    let probes: Vec<_> = sims.iter().map(|s| s.as_ref().unwrap().probe()).collect();
    let algorithm = Box::new(IteratedJacobi { max_sweeps: 5 });
    let execution = Execution::new(graph, 0.0, steps as f64 * h, h, algorithm).unwrap();
    let mut sampler = Sampler::new(2);
    sampler.add(1, VariableKind::Real, 1);
    let mut trace = TraceObserver::new(vec!["lag2.y".into()], sampler);
    let end = execution.run(|i, _| Ok(sims[i].take().unwrap()), &mut [&mut trace]);
    assert!(end.error.is_none(), "{:?}", end.error);
    assert_eq!(end.algorithm, "iterated-jacobi");

    // The Gauss-Seidel closed form: y2[n] = 1 - a^n - n(1-a)a^n.
    let a = (-h / tau).exp();
    let y2 = trace.trace.column("lag2.y").unwrap();
    for (n, &y) in y2.iter().enumerate() {
        let an = a.powi(n as i32);
        let expected = 1.0 - an - n as f64 * (1.0 - a) * an;
        assert!((y - expected).abs() < 1e-13, "n = {n}: {y} != {expected}");
    }
    // Sweep 1 is Jacobi; sweep 2 steps lag2 from lag1's new output and
    // gives the connected output (lag1.y, which does not depend on lag2)
    // back unchanged: a fixed point after one rollback and two steps.
    for (p, e) in probes.iter().zip(&end.instances) {
        assert_eq!(p.calls().restores as u64, steps);
        assert_eq!(e.do_step_calls, 2 * steps);
    }
}

#[test]
fn an_algorithm_error_ends_the_run_with_its_message() {
    // Two lags in a loop: the second sweep still changes what the first
    // gave, so two sweeps find no fixed point.
    let mut graph = Graph::chain(&["a", "b"]);
    graph.connect_real(0, 1, 1, 0).connect_real(1, 1, 0, 0);
    let mut sims = [
        Some(InProcess::lag("a", 0.1, 1.0, 0.0)),
        Some(InProcess::lag("b", 0.1, 0.0, 0.5)),
    ];
    let execution = Execution::new(
        graph,
        0.0,
        0.1,
        0.01,
        Box::new(IteratedJacobi { max_sweeps: 2 }),
    )
    .unwrap();
    let end = execution.run(|i, _| Ok(sims[i].take().unwrap()), &mut []);
    let message = end.error.expect("no fixed point").to_string();
    assert_eq!(message, "no fixed point within 2 sweeps at t = 0");
    assert_eq!(end.steps, 0);
    assert!(end
        .instances
        .iter()
        .all(|i| i.cleanup == "terminated and freed"));
}
