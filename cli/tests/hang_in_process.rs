//! An FMU that hangs in its first doStep, in process (no --isolate): the
//! master can only be killed, and what it wrote before must be on disk
//! whole, the header and the row at t = 0.

#[path = "../../master/tests/common/mod.rs"]
mod common;

use common::*;
use std::time::{Duration, Instant};

#[test]
fn a_run_killed_while_an_fmu_hangs_keeps_the_header_and_the_start_row() {
    if !packaged(&["crash", "lag"]) {
        return;
    }
    let (crash, lag) = (fmu("crash"), fmu("lag"));
    let dir = tempfile::tempdir().unwrap();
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
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_pneutronic"))
        .args(["run"])
        .arg(&system)
        .args([
            "--quiet",
            "--set",
            "c.crash_at_step=1",
            "--set",
            "c.how=3",
            "--output-dir",
        ])
        .arg(&out)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Unpacking and loading come first; once the file is there, the hang
    // starts within milliseconds: a second more is plenty.
    let csv = out.join("results.csv");
    let started = Instant::now();
    while !csv.is_file() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no results.csv"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_secs(1));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the master is still in the hanging doStep"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    let csv = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 2, "the header and the row at t = 0: {csv:?}");
    assert!(lines[0].starts_with("time,"), "{csv:?}");
    let t0: f64 = lines[1].split(',').next().unwrap().parse().unwrap();
    assert_eq!(t0, 0.0, "{csv:?}");
    assert!(csv.ends_with('\n'), "the row is whole: {csv:?}");
    let fields = lines[0].split(',').count();
    assert_eq!(lines[1].split(',').count(), fields, "{csv:?}");
}
