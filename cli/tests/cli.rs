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
    if !packaged(&["lag", "gain", "valve", "cylinder", "piezo", "controller"]) {
        return;
    }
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
    if !packaged(&["lag", "gain", "valve", "cylinder", "piezo", "controller"]) {
        return;
    }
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
    if !packaged(&["lag", "gain", "valve", "cylinder", "piezo", "controller"]) {
        return;
    }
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
    if !packaged(&["lag", "gain", "valve", "cylinder", "piezo", "controller"]) {
        return;
    }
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
    if !packaged(&["lag", "gain", "valve", "cylinder", "piezo", "controller"]) {
        return;
    }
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
    // 50 ms is not enough for a trial: the run completes, the positioning
    // does not, and the exit code says so.
    assert_eq!(done.status.code(), Some(4), "{stderr}");
    assert!(
        stderr.contains("positioning: not done by stop time after 1 trial(s)"),
        "{stderr}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("scenario `systems/paper-experiment.ssv`"),
        "{report}"
    );
    assert!(report.contains("status not done by stop time"), "{report}");
    assert!(
        report.contains("| outcome | positioned | not done by stop time | - |"),
        "{report}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "not done by stop time");
    assert_eq!(summary["positioning"]["end"], "not done by stop time");
}

/// An exported `.ssp` binds its scenario at the components (ecos reads
/// only those); a `--scenario` given when running it must still win, as it
/// does on the embedded system.
#[test]
fn a_scenario_on_the_command_line_wins_over_an_exported_archives_bindings() {
    if !packaged(&["valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let ssp = dir.path().join("positioning.ssp");
    let export = pneutronic()
        .args(["export-ssp", "--scenario", "paper-experiment", "--fmu-dir"])
        .arg(paper_fmu_dir())
        .arg("--output")
        .arg(&ssp)
        .output()
        .unwrap();
    assert!(
        export.status.success(),
        "{}",
        String::from_utf8_lossy(&export.stderr)
    );
    let out = dir.path().join("out");
    let done = pneutronic()
        .args(["run"])
        .arg(&ssp)
        .args([
            "--scenario",
            "paper-simulation",
            "--quiet",
            "--allow-unfinished",
        ])
        .args(["--stop-time", "0.01", "--output-dir"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    // The experiment turns friction on; the simulation, bound last, off.
    assert!(
        report.contains("| `mpl.friction_on` | false | systems/paper-simulation.ssv |"),
        "{report}"
    );
    assert!(
        report.contains("| `bec.eps_p` | 0.00025 m (0.25 mm) | systems/paper-simulation.ssv |"),
        "{report}"
    );
}

/// The exit codes of a positioning that did not end in Done: 4 not done
/// by the stop time, 3 Failed (here: y_r so close to y_p that the coast
/// after AL cannot fit), and 0 for both with --allow-unfinished.
#[test]
fn an_unfinished_positioning_exits_non_zero_unless_allowed() {
    if !packaged(&["lag", "gain", "valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    let cases: [(&[&str], i32, &str); 4] = [
        (&["--stop-time", "0.05"], 4, "not done by stop time"),
        (
            &["--stop-time", "0.05", "--allow-unfinished"],
            0,
            "not done by stop time",
        ),
        (
            &["--set", "bec.y_r=0.245", "--set", "mpl.y_start=0.245"],
            3,
            "positioning failed",
        ),
        (
            &[
                "--set",
                "bec.y_r=0.245",
                "--set",
                "mpl.y_start=0.245",
                "--allow-unfinished",
            ],
            0,
            "positioning failed",
        ),
    ];
    for (args, code, status) in cases {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let done = pneutronic()
            .args(["run", "--quiet", "--set", "bec.y_f0=0.247"])
            .args(args)
            .arg("--fmu-dir")
            .arg(paper_fmu_dir())
            .arg("--output-dir")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(code), "{args:?}: {stderr}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["status"], status, "{args:?}");
        if code == 3 || status == "positioning failed" {
            assert!(
                stderr.contains("infeasible") && stderr.contains("y_p - y_r = 5.000 mm"),
                "{args:?}: {stderr}"
            );
            let trials = summary["positioning"]["trials"].as_i64().unwrap();
            assert!(trials <= 3, "{args:?}: {trials} trials");
        }
    }
    let help = pneutronic().args(["run", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    for line in [
        "3  the positioning failed",
        "4  the positioning was not done by the stop time",
        "--allow-unfinished",
    ] {
        assert!(help.contains(line), "{help}");
    }
}

/// A paper run that fails before its first communication point (a value
/// an FMU refuses when it is set, or when initialization validates it):
/// the master's own error, exit code 1, neither a panic in the figures
/// (exit code 101) nor a report.
#[test]
fn a_paper_run_that_fails_at_its_start_prints_the_masters_error() {
    if !packaged(&["lag", "gain", "valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    for (set, why) in [
        ("bec.T_s=2", "fmi2SetReal: 'T_s' = 2 is above its max = 1"),
        (
            "dpa.d_n=0",
            "fmi2SetReal: 'd_n' = 0 is below its min = 0.0001",
        ),
        (
            "mpl.m_r=-1",
            "fmi2SetReal: 'm_r' = -1 is below its min = 0.001",
        ),
        (
            "sep.gain=0",
            "fmi2SetReal: 'gain' = 0 is below its min = 0.001",
        ),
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

#[test]
fn tolerance_is_global_or_per_instance_and_names_an_unknown_instance() {
    if !packaged(&["lag", "gain", "valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_system(dir.path(), 0.05);
    let run = |tolerances: &[&str]| {
        let mut cmd = pneutronic();
        cmd.args(["run"])
            .arg(&system)
            .arg("--output-dir")
            .arg(dir.path().join("out"));
        for t in tolerances {
            cmd.args(["--tolerance", t]);
        }
        cmd.output().unwrap()
    };
    let ok = run(&["1e-6", "lag1=1e-9"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );

    let unknown = run(&["nosuch=1e-6"]);
    assert_eq!(unknown.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&unknown.stderr);
    assert!(
        stderr.contains("tolerance of instance nosuch: no instance called 'nosuch'"),
        "{stderr}"
    );

    let bad = run(&["lag1=tight"]);
    assert_eq!(bad.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("--tolerance lag1=tight: 'tight' is not a number"),
        "{stderr}"
    );
}

#[test]
fn negative_times_are_accepted_without_an_equals_sign() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_system(dir.path(), 0.1);
    let done = pneutronic()
        .args(["run"])
        .arg(&system)
        .args([
            "--start-time",
            "-0.2",
            "--stop-time",
            "-0.1",
            "--output-dir",
        ])
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    let csv = std::fs::read_to_string(dir.path().join("out/results.csv")).unwrap();
    let first_time = csv.lines().nth(1).unwrap().split(',').next().unwrap();
    assert_eq!(first_time.parse::<f64>().unwrap(), -0.2, "{csv}");
}

#[test]
fn the_adaptive_error_control_is_set_from_the_command_line_and_checked() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_system(dir.path(), 0.1);
    let run = |extra: &[&str]| {
        let done = pneutronic()
            .args(["run"])
            .arg(&system)
            .args(extra)
            .arg("--output-dir")
            .arg(dir.path().join("out"))
            .output()
            .unwrap();
        (
            done.status.code(),
            String::from_utf8_lossy(&done.stderr).into_owned(),
        )
    };
    let (code, stderr) = run(&[
        "--algorithm",
        "adaptive",
        "--coupling-tolerance",
        "1e-6",
        "--min-substep",
        "0.001",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let (code, stderr) = run(&["--coupling-tolerance", "1e-6"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr
            .contains("set the error control of the algorithm adaptive; the run uses gauss-seidel"),
        "{stderr}"
    );
    let (code, stderr) = run(&["--algorithm", "adaptive", "--min-substep", "5"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("--min-substep 5 s: must be > 0 and at most the communication step"),
        "{stderr}"
    );
    let (code, stderr) = run(&["--algorithm", "adaptive", "--coupling-tolerance", "-1"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("--coupling-tolerance -1: must be a finite number > 0"),
        "{stderr}"
    );
}

#[test]
fn isolate_turns_a_segfaulting_fmu_into_exit_status_1_with_the_rows_before_it() {
    if !packaged(&["crash", "lag"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (crash, lag) = (fmu("crash"), fmu("lag"));
    let system = write(
        dir.path(),
        "s.ssd",
        &ssd(
            &[("c", &crash, &[]), ("lag1", &lag, &[])],
            &[("c.y", "lag1.u")],
            0.1,
            1e-3,
        ),
    );
    let out = dir.path().join("out");
    let done = pneutronic()
        .args(["run"])
        .arg(&system)
        .args(["--isolate", "--set", "c.crash_at_step=10", "--output-dir"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("instance c crashed in fmi2DoStep at t = 0.009"),
        "{stderr}"
    );
    assert!(stderr.contains("SIGSEGV"), "{stderr}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 10,
        "header, t = 0 and 9 completed steps: {csv}"
    );
    assert!(out.join("summary.json").is_file());
}

#[test]
fn sigint_and_sigterm_end_the_run_cleanly_with_whole_rows_and_a_summary() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    for (signal, name) in [(libc::SIGINT, "SIGINT"), (libc::SIGTERM, "SIGTERM")] {
        let dir = tempfile::tempdir().unwrap();
        // Long enough never to end by itself within the test.
        let system = gain_lag_system(dir.path(), 1e5);
        let tmp = dir.path().join("tmp");
        std::fs::create_dir(&tmp).unwrap();
        let out = dir.path().join("out");
        let child = spawn_running(&system, &out, &[], Some(&tmp));
        let csv = out.join("results.csv");
        // SAFETY: a signal to the child process we started and still own.
        assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
        let done = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains(&format!("interrupted by {name} at t = ")),
            "{stderr}"
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["status"], "interrupted", "{summary}");
        let text = std::fs::read_to_string(&csv).unwrap();
        assert!(text.ends_with('\n'), "the last row is whole");
        let fields = text.lines().next().unwrap().split(',').count();
        assert!(
            text.lines().all(|l| l.split(',').count() == fields),
            "every row is whole"
        );
        assert_eq!(
            std::fs::read_dir(&tmp).unwrap().count(),
            0,
            "the extracted FMU folders are removed"
        );
    }
}

#[test]
fn a_ctrl_c_to_the_process_group_ends_an_isolated_run_as_interrupted() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_system(dir.path(), 1e5);
    let out = dir.path().join("out");
    let child = spawn_running(&system, &out, &["--isolate"], None);
    // SAFETY: SIGINT to the process group of the child we started (its
    // own group, so the test runner is not in it), as a terminal's Ctrl-C.
    assert_eq!(
        unsafe { libc::kill(-(child.id() as libc::pid_t), libc::SIGINT) },
        0
    );
    let done = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(stderr.contains("interrupted by SIGINT"), "{stderr}");
    assert!(
        !stderr.contains("crashed"),
        "the workers outlive the Ctrl-C: {stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted", "{summary}");
}

/// `pneutronic run SYSTEM --quiet --output-dir OUT EXTRA..` started in its
/// own process group, once results.csv has rows (so the run is under way).
fn spawn_running(
    system: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
    tmp: Option<&std::path::Path>,
) -> std::process::Child {
    use std::os::unix::process::CommandExt;
    let mut cmd = pneutronic();
    cmd.args(["run"])
        .arg(system)
        .args(["--quiet", "--output-dir"])
        .arg(out)
        .args(extra)
        .process_group(0)
        .stderr(std::process::Stdio::piped());
    if let Some(tmp) = tmp {
        cmd.env("TMPDIR", tmp);
    }
    let child = cmd.spawn().unwrap();
    let csv = out.join("results.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < 3 {
        assert!(started.elapsed().as_secs() < 60, "the run never wrote rows");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child
}
