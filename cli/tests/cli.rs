//! The `pneutronic` binary: exit codes and what it prints.

#[path = "../../master/tests/common/mod.rs"]
mod common;

use common::*;
use std::process::Command;

fn pneutronic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pneutronic"))
}

#[test]
fn run_writes_results_and_exits_zero() {
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_system(dir.path(), 0.2);
    let out = dir.path().join("out");
    let done = pneutronic()
        .args(["run"])
        .arg(&system)
        .args(["--algorithm", "jacobi", "--set", "lag1.k=2", "--output-dir"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning: input src.u is not connected"),
        "{stderr}"
    );
    assert!(
        stderr.contains("t = 0.2 s reached in 20 steps (jacobi)"),
        "{stderr}"
    );
    assert!(out.join("results.csv").is_file() && out.join("summary.json").is_file());
}

#[test]
fn every_algorithm_is_a_choice_of_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_system(dir.path(), 0.1);
    for name in pneutronic::Algorithm::ALL.map(pneutronic::Algorithm::name) {
        let done = pneutronic()
            .args(["run"])
            .arg(&system)
            .args(["--algorithm", name, "--output-dir"])
            .arg(dir.path().join(name))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert!(done.status.success(), "{name}: {stderr}");
        assert!(
            stderr.contains(&format!("t = 0.1 s reached in 10 steps ({name})")),
            "{stderr}"
        );
    }
    let done = pneutronic()
        .args(["run"])
        .arg(&system)
        .args(["--algorithm", "newton"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(!done.status.success());
    assert!(stderr.contains("jacobi-feedthrough"), "{stderr}");
}

#[test]
fn an_fmu_failure_exits_non_zero_with_the_fmus_log() {
    let dir = tempfile::tempdir().unwrap();
    let lag = fmu("lag");
    let system = write(
        dir.path(),
        "s.ssd",
        &ssd(&[("lag1", &lag, &[])], &[], 1.0, 0.01),
    );
    let out = dir.path().join("out");
    let done = pneutronic()
        .args(["run"])
        .arg(&system)
        .args(["--set", "lag1.panic_at=0.25", "--output-dir"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "pneutronic: error: instance lag1: fmi2DoStep returned fmi2Fatal at t = 0.24"
        ),
        "{stderr}"
    );
    assert!(stderr.contains("last 1 line(s) logged by lag1"), "{stderr}");
    assert!(
        stderr.contains("the 25 result rows so far are in"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("results.csv"))
            .unwrap()
            .lines()
            .count(),
        26
    );
}

#[test]
fn a_system_error_exits_non_zero_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let done = pneutronic()
        .args(["run", "--fmu-dir"])
        .arg(dir.path())
        .arg("--output-dir")
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(1));
    assert!(
        stderr.contains("FMU of instance bec not found") && stderr.contains("cargo xtask dist"),
        "{stderr}"
    );
    assert!(
        !dir.path().join("out").exists(),
        "nothing written for a system that cannot run"
    );
    let done = pneutronic()
        .args(["run", "x.ssd", "--set", "novalue"])
        .output()
        .unwrap();
    assert_eq!(done.status.code(), Some(1));
}

#[test]
fn inspect_lists_variables_and_capabilities() {
    let done = pneutronic()
        .arg("inspect")
        .arg(fmu("lag"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(done.status.success());
    assert!(
        stdout.contains("lag (34 of 34 functions resolved)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("canHandleVariableCommunicationStepSize   true"),
        "{stdout}"
    );
    let tau = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("tau "))
        .expect("tau listed");
    for word in ["parameter", "fixed", "Real", "s", "0.1"] {
        assert!(tau.split_whitespace().any(|w| w == word), "{tau}");
    }
    let done = pneutronic()
        .args(["inspect", "/nonexistent.fmu"])
        .output()
        .unwrap();
    assert_eq!(done.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&done.stderr).contains("/nonexistent.fmu: cannot open the FMU"));
}

/// The paper system's FMUs (`cargo xtask dist`).
fn paper_fmu_dir() -> std::path::PathBuf {
    fmu("controller").parent().unwrap().to_path_buf()
}

/// Without a system: the embedded positioning system, which opts into the
/// paper layer, under the paper's experiment.
#[test]
fn the_default_run_is_the_papers_experiment_with_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let done = pneutronic()
        .args(["run", "--quiet", "--stop-time", "0.05", "--fmu-dir"])
        .arg(paper_fmu_dir())
        .arg("--output-dir")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    assert!(
        stderr.contains("positioning: not done after 1 trial(s)"),
        "{stderr}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("scenario `systems/paper-experiment.ssv`"),
        "{report}"
    );
}

/// A paper run that fails before its first communication point (a value
/// an FMU refuses when it is set, or when initialization validates it):
/// the master's own error, exit code 1, neither a panic in the figures
/// (exit code 101) nor a report.
#[test]
fn a_paper_run_that_fails_at_its_start_prints_the_masters_error() {
    for (set, why) in [
        ("bec.T_s=2", "fmi2SetReal: 'T_s' = 2 is above its max = 1"),
        ("dpa.d_n=0", "parameter d_n = 0: must be > 0"),
        ("mpl.m_r=-1", "parameter m_r = -1: must be > 0"),
        ("sep.gain=0", "parameter gain = 0: must be > 0"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let done = pneutronic()
            .args(["run", "--quiet", "--set", set, "--fmu-dir"])
            .arg(paper_fmu_dir())
            .arg("--output-dir")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(1), "--set {set}: {stderr}");
        let instance = set.split('.').next().unwrap();
        assert!(
            stderr.contains(&format!("pneutronic: error: instance {instance}: "))
                && stderr.contains(why),
            "--set {set}: {stderr}"
        );
        assert!(
            stderr.contains("the run stopped at t = 0 after 0 steps"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!out.join("report.md").exists() && !out.join("fig15a_pneumatic.png").exists());
    }
}
