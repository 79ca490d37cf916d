//! `--isolate`: each FMU instance in a worker process of its own. An FMU
//! that segfaults, aborts, exits or hangs ends the run with an error that
//! names the instance and the function, while the master lives on: the
//! other instances end cleanly, results.csv keeps every row before the
//! crash and summary.json is written.

mod common;

use std::path::Path;
use std::time::Duration;

use common::*;
use pneutronic::simulator::isolated::IsolationOptions;
use pneutronic::{RunOptions, Simulation, SystemDescription};

fn isolation(timeout: Duration) -> IsolationOptions {
    IsolationOptions {
        worker: Some(env!("CARGO_BIN_EXE_pneutronic-fmu-worker").into()),
        worker_args: Vec::new(),
        timeout,
    }
}

/// `c` (the crash FMU) feeding a lag, 1 ms steps; `c` crashes `how` in its
/// 10th doStep.
fn run_crashing(dir: &Path, how: i32, timeout: Duration) -> (pneutronic::Outcome, String) {
    let (crash, lag) = (fmu("crash"), fmu("lag"));
    let ssd = write(
        dir,
        "s.ssd",
        &ssd(
            &[("c", &crash, &[]), ("lag1", &lag, &[])],
            &[("c.y", "lag1.u")],
            0.1,
            1e-3,
        ),
    );
    let system = SystemDescription::open(&ssd).unwrap();
    let out = dir.join("out");
    let options = RunOptions {
        sets: vec![
            ("c.crash_at_step".into(), "10".into()),
            ("c.how".into(), how.to_string()),
        ],
        output_dir: Some(out.clone()),
        isolate: Some(isolation(timeout)),
        ..RunOptions::default()
    };
    let outcome = Simulation::new(&system, options).unwrap().run();
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    (outcome, csv)
}

fn assert_rows_before_the_crash(csv: &str) {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let y = header.iter().position(|c| *c == "c.y").unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // t = 0 and after each of the 9 doSteps that completed.
    assert_eq!(rows.len(), 10, "{csv}");
    for (k, row) in rows.iter().enumerate() {
        assert!((row[0] - k as f64 * 1e-3).abs() < 1e-12, "{csv}");
        assert_eq!(row[y], k as f64, "c.y counts the completed steps: {csv}");
    }
}

#[test]
fn a_segfault_in_the_tenth_step_is_an_error_of_the_run_not_of_the_master() {
    if !packaged(&["crash", "lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (outcome, csv) = run_crashing(dir.path(), 0, Duration::from_secs(60));
    let message = outcome.error.expect("the crash ends the run").to_string();
    assert!(
        message.contains("instance c crashed in fmi2DoStep at t = 0.009"),
        "{message}"
    );
    assert!(message.contains("SIGSEGV"), "{message}");
    assert_rows_before_the_crash(&csv);
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["status"], "error", "{summary}");
    let lag = summary["instances"]
        .as_array()
        .unwrap()
        .iter()
        .find(|i| i["name"] == "lag1")
        .unwrap();
    assert!(
        lag.to_string().contains("terminated"),
        "the healthy instance ends cleanly: {lag}"
    );
}

#[test]
fn an_abort_and_an_exit_are_named_as_such() {
    if !packaged(&["crash", "lag"]) {
        return;
    }
    for (how, said) in [(1, "SIGABRT"), (2, "exited with status 3")] {
        let dir = tempfile::tempdir().unwrap();
        let (outcome, csv) = run_crashing(dir.path(), how, Duration::from_secs(60));
        let message = outcome.error.unwrap().to_string();
        assert!(
            message.contains("instance c crashed in fmi2DoStep"),
            "{message}"
        );
        assert!(message.contains(said), "{message}");
        assert_rows_before_the_crash(&csv);
    }
}

#[test]
fn a_hang_past_the_timeout_is_killed_and_named() {
    if !packaged(&["crash", "lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (outcome, csv) = run_crashing(dir.path(), 3, Duration::from_millis(500));
    let message = outcome.error.unwrap().to_string();
    assert!(
        message.contains("instance c crashed in fmi2DoStep at t = 0.009"),
        "{message}"
    );
    assert!(
        message.contains("did not answer within 0.5 s and was killed"),
        "{message}"
    );
    assert_rows_before_the_crash(&csv);
}

#[test]
fn an_isolated_run_gives_the_same_results_as_an_in_process_one() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let system = SystemDescription::open(&gain_lag_system(dir.path(), 0.2)).unwrap();
    let run = |isolate: Option<IsolationOptions>, out: &str| {
        let options = RunOptions {
            output_dir: Some(dir.path().join(out)),
            isolate,
            ..RunOptions::default()
        };
        let outcome = Simulation::new(&system, options).unwrap().run();
        assert!(outcome.error.is_none(), "{:?}", outcome.error);
        std::fs::read_to_string(dir.path().join(out).join("results.csv")).unwrap()
    };
    let here = run(None, "in-process");
    let there = run(Some(isolation(Duration::from_secs(60))), "isolated");
    assert_eq!(here, there);
    assert_eq!(here.lines().count(), 22, "header and 21 rows");
}
