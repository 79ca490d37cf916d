//! The sample grid under `adaptive`: a sampled instance that declares its
//! period gets a communication point at each of its sample instants, so
//! it samples its input at the instant and not at an earlier point.
//!
//! The system: lag (input held at 1, exact: y(t) = 1 - exp(-t/tau)) ->
//! sampler, the sampler stepping first. The sampler holds the value of its input at each instant
//! k·period it passes, like a controller's sample-and-hold, and declares
//! no continuous states, so the error control never checks its input:
//! without the grid nothing but the communication points would end its
//! steps. The period (20 ms) does not divide the step (50 ms).

use pneutronic::algorithm::Builtin;
use pneutronic::execution::{End, Execution};
use pneutronic::fmi2::model_description::VariableKind;
use pneutronic::graph::{Graph, SamplePeriod};
use pneutronic::observer::sampler::Sampler;
use pneutronic::observer::trace::TraceObserver;
use pneutronic::simulator::in_process::{InProcess, Probe};

const TAU: f64 = 0.1;
const H: f64 = 0.05;
const PERIOD: f64 = 0.02;
const STOP: f64 = 0.5;

/// Variables: 0 = `u` (input), 1 = `held` (the input at the last sample),
/// 2 = `t_held` (that sample's instant), 3 = the period, 4 = the index of
/// the next sample.
fn sampler(period: f64) -> InProcess {
    InProcess::new(
        "sampler",
        vec![0.0, 0.0, 0.0, period, 0.0],
        Box::new(|t, h, v| {
            let period = v[3];
            loop {
                let at = v[4] * period;
                // Instants before the step's end (1 ns slack: the step's
                // end is a sum of floating-point times).
                if at >= t + h - 1e-9 {
                    return Ok(());
                }
                if at < t - 1e-9 {
                    return Err(format!("sample at {at} skipped before the step at {t}"));
                }
                v[1] = v[0];
                v[2] = at;
                v[4] += 1.0;
            }
        }),
    )
    .with_continuous_states(0)
}

/// The run, and at each communication point the sampler's held value and
/// its instant.
fn run(sampler: InProcess, period: Option<SamplePeriod>) -> (End, Probe, Vec<(f64, f64)>) {
    let mut g = Graph::chain(&["lag", "sampler"]);
    g.connect_real(0, 1, 1, 0);
    // The sampler first, as a controller in a feedback: it sees the lag's
    // output at the start of its step (Gauss-Seidel would give it the
    // lag's newer value, at the step's end, if the lag stepped first).
    g.order = vec![1, 0];
    g.nodes[1].sample_period = period;
    let probe = sampler.probe();
    let mut sims = [Some(InProcess::lag("lag", TAU, 1.0, 0.0)), Some(sampler)];
    let mut s = Sampler::new(2);
    s.add(1, VariableKind::Real, 1);
    s.add(1, VariableKind::Real, 2);
    let mut trace = TraceObserver::new(vec!["held".into(), "t_held".into()], s);
    let execution = Execution::new(g, 0.0, STOP, H, Builtin::Adaptive.build()).unwrap();
    let end = execution.run(|i, _| Ok(sims[i].take().unwrap()), &mut [&mut trace]);
    let t = &trace.trace;
    let rows = t
        .column("held")
        .unwrap()
        .iter()
        .copied()
        .zip(t.column("t_held").unwrap().iter().copied())
        .collect();
    (end, probe, rows)
}

fn grid_instants() -> impl Iterator<Item = f64> {
    (1..)
        .map(|k| k as f64 * PERIOD)
        .take_while(|&t| t < STOP - 1e-12)
}

#[test]
fn every_sample_instant_is_a_communication_point_of_adaptive() {
    let (end, probe, rows) = run(sampler(PERIOD), Some(SamplePeriod::Seconds(PERIOD)));
    assert!(end.error.is_none(), "{:?}", end.error);
    assert_eq!(end.steps, (STOP / H).round() as u64);
    let steps = probe.calls().steps;
    // No substep across an instant ...
    for &(t, hs) in &steps {
        for at in grid_instants() {
            assert!(
                !(t + 1e-12 < at && at < t + hs - 1e-12),
                "substep [{t}, {}] steps over the sample instant {at}",
                t + hs
            );
        }
    }
    // ... and a substep starts at every one of them.
    for at in grid_instants() {
        assert!(
            steps.iter().any(|&(t, _)| (t - at).abs() < 1e-12),
            "no substep starts at the sample instant {at}"
        );
    }
    // Each sample holds its input at its instant: the lag's exact value.
    for &(held, at) in rows.iter().skip(1) {
        let exact = 1.0 - (-at / TAU).exp();
        assert!(
            (held - exact).abs() < 1e-12,
            "sample at {at}: held {held}, the input was {exact}"
        );
    }
}

/// The same run without the declared period: the sampler's steps are the
/// communication steps, and a sample between two points holds the input
/// of the point before (what the grid is there to prevent).
#[test]
fn without_a_declared_period_a_step_crosses_sample_instants() {
    let (end, probe, rows) = run(sampler(PERIOD), None);
    assert!(end.error.is_none(), "{:?}", end.error);
    assert_eq!(probe.calls().steps.len(), end.steps as usize);
    let (held, at) = rows[1];
    assert_eq!(at, 0.04);
    assert_eq!(held, 0.0, "the sample at 40 ms held the input of t = 0");
}

/// The period read from the instance's own parameter after
/// initialization; a period that is not > 0 is refused by name.
#[test]
fn a_period_held_by_a_parameter_is_read_from_the_instance() {
    let parameter = || {
        Some(SamplePeriod::Parameter {
            vr: 3,
            label: "sampler.period".into(),
        })
    };
    let (end, probe, _) = run(sampler(PERIOD), parameter());
    assert!(end.error.is_none(), "{:?}", end.error);
    let starts: Vec<f64> = probe.calls().steps.iter().map(|&(t, _)| t).collect();
    for at in grid_instants() {
        assert!(
            starts.iter().any(|&t| (t - at).abs() < 1e-12),
            "no substep starts at {at}"
        );
    }

    let (end, _, _) = run(sampler(0.0), parameter());
    let message = end.error.expect("a zero period is refused").to_string();
    assert!(
        message.contains("instance sampler: sample period sampler.period = 0"),
        "{message}"
    );
    assert_eq!(end.steps, 0);
}
