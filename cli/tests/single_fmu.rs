//! `pneutronic run X.fmu`: one FMU without a system written around it, as
//! `fmpy simulate` and fmusim run one.

#[path = "../../master/tests/common/mod.rs"]
mod common;

use common::*;
use std::process::Command;

fn lag_fmu() -> std::path::PathBuf {
    fmu_dirs()
        .into_iter()
        .map(|d| d.join("lag.fmu"))
        .find(|p| p.is_file())
        .expect("packaged")
}

/// The last row of results.csv, by column name.
fn last_row(csv: &std::path::Path) -> std::collections::HashMap<String, f64> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let last = lines.last().unwrap();
    header
        .iter()
        .zip(last.split(','))
        .map(|(h, v)| (h.to_string(), v.parse().unwrap()))
        .collect()
}

#[test]
fn a_single_fmu_runs_its_default_experiment_with_set_values() {
    if !packaged(&["lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // The lag, dy/dt = (k u - y) / tau, its input held at u = 1 by --set.
    let done = Command::new(env!("CARGO_BIN_EXE_pneutronic"))
        .arg("run")
        .arg(lag_fmu())
        .args([
            "--set",
            "lag.u=1",
            "--set",
            "lag.k=2",
            "--set",
            "lag.tau=0.5",
        ])
        .args(["--set", "lag.y0=0.5", "--quiet", "--output-dir"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    // Its DefaultExperiment: stop 1 s, step 1 ms.
    assert!(
        stderr.contains("lag: t = 1 s reached in 1000 steps"),
        "{stderr}"
    );
    let row = last_row(&out.join("results.csv"));
    assert_eq!(row["time"], 1.0);
    // y(1) = k u + (y0 - k u) exp(-1 / tau); to the FMU's own integration
    // error (a few 1e-7), far from what a wrong u (0: y = 0.068) or a
    // default k, tau or y0 would give.
    let exact = 2.0 + (0.5 - 2.0) * (-2.0f64).exp();
    assert!(
        (row["lag.y"] - exact).abs() < 1e-5 * exact,
        "y(1) = {}, closed form {exact}",
        row["lag.y"]
    );
}

#[test]
fn a_single_fmu_warns_that_its_input_keeps_its_start_value() {
    if !packaged(&["lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let done = Command::new(env!("CARGO_BIN_EXE_pneutronic"))
        .arg("run")
        .arg(lag_fmu())
        .args(["--stop-time", "0.01", "--quiet", "--output-dir"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning: input lag.u is not connected: its start value"),
        "{stderr}"
    );
}

#[test]
fn a_missing_fmu_is_an_error_naming_it() {
    let done = Command::new(env!("CARGO_BIN_EXE_pneutronic"))
        .args(["run", "no/such/thing.fmu"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(!done.status.success());
    assert!(stderr.contains("no/such/thing.fmu"), "{stderr}");
    assert!(stderr.contains("no such FMU"), "{stderr}");
}

#[test]
fn an_fmu_that_asks_to_end_is_a_normal_end_with_its_last_row() {
    if !packaged(&["lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // As Reference-FMUs' Stair does at its last stair: fmi2Discard with
    // fmi2Terminated = true, here in the step from 0.5 to 0.501.
    let done = Command::new(env!("CARGO_BIN_EXE_pneutronic"))
        .arg("run")
        .arg(lag_fmu())
        .args(["--set", "lag.discard_at=0.5005", "--set", "lag.u=1"])
        .args(["--quiet", "--output-dir"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    assert!(
        stderr.contains("lag: terminated by instance lag at t = 0.5005, before the stop time 1"),
        "{stderr}"
    );
    assert!(!stderr.contains("error"), "{stderr}");
    let row = last_row(&dir.path().join("results.csv"));
    assert_eq!(row["time"], 0.5005);
    // The lag from y = 0 with u = 1, tau = 0.1: 1 - exp(-t / tau), at the
    // last successful time, not at 0.5 (3e-5 less) or 0.501.
    let exact = 1.0 - (-5.005f64).exp();
    assert!(
        (row["lag.y"] - exact).abs() < 1e-7,
        "y(0.5005) = {}, closed form {exact}",
        row["lag.y"]
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(json["status"], "terminated");
    assert_eq!(
        json["terminated"],
        "terminated by instance lag at t = 0.5005"
    );
    assert_eq!(json["instances"][0]["cleanup"], "terminated and freed");
}
