//! `pneutronic sweep`: the files it writes, a run that fails as a row,
//! `--resume` after rows were lost, SIGINT keeping the rows written.

#[path = "../../master/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn pneutronic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pneutronic"))
}

/// A spec of the gain-lag system in `dir`; every third run panics in the
/// lag at 0.15 s.
fn spec(dir: &Path, samples: u64, stop: f64) -> PathBuf {
    let system = common::gain_lag_system(dir, stop);
    common::write(
        dir,
        "spec.toml",
        &format!(
            "system = \"{}\"\nsamples = {samples}\nseed = 9\n\
             [[parameter]]\nname = \"src.offset\"\nuniform = [0.5, 2.0]\n\
             [[parameter]]\nname = \"lag1.panic_at\"\nvalues = [-1.0, -1.0, 0.15]\n\
             [figures]\nfinal = [\"lag1.y\"]\n",
            system.file_name().unwrap().to_string_lossy()
        ),
    )
}

fn sweep(spec: &Path, out: &Path, extra: &[&str]) -> Output {
    pneutronic()
        .arg("sweep")
        .arg(spec)
        .args(["--jobs", "2", "--output-dir"])
        .arg(out)
        .args(extra)
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap()
}

#[test]
fn a_sweep_writes_its_table_summary_and_figures_with_failures_as_rows() {
    if !common::packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let done = sweep(&spec(dir.path(), 6, 0.3), &out, &[]);
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    assert!(
        stderr.contains("6 of 6 runs in the table (done 4, failed 2, error 0)"),
        "{stderr}"
    );
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "index,status,reason,time_reached,src.offset,lag1.panic_at,final:lag1.y"
    );
    // Row 2 is the first with panic_at = 0.15: failed, with the FMU's
    // reason quoted (it spans lines), and no figure.
    assert!(
        csv.contains("\n2,failed,\"instance lag1: fmi2DoStep returned fmi2Fatal"),
        "{csv}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(json["runs"], 6);
    assert_eq!(json["status"]["failed"], 2);
    assert_eq!(json["figures"]["final:lag1.y"]["n"], 4);
    for f in [
        "sweep.parquet",
        "sweep-histogram-final-lag1.y.png",
        "sweep-by-src.offset.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn resume_runs_only_the_lost_rows_and_gives_the_same_table() {
    if !common::packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let spec = spec(dir.path(), 6, 0.3);
    let out = dir.path().join("out");
    assert!(sweep(&spec, &out, &[]).status.success());
    let whole = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    // Lose rows 1 and 4, and cut the last line short as a kill would.
    let kept: Vec<&str> = whole
        .lines()
        .filter(|l| !l.starts_with("1,") && !l.starts_with("4,"))
        .collect();
    let mut text = kept.join("\n") + "\n";
    text.truncate(text.len() - 6);
    let last = kept.last().unwrap();
    std::fs::write(out.join("sweep.csv"), &text).unwrap();
    let again = sweep(&spec, &out, &["--resume"]);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{stderr}");
    assert!(stderr.contains("6 of 6 runs in the table"), "{stderr}");
    // Rows 1 and 4 and the one cut short.
    assert!(stderr.contains("; 3 run now"), "{stderr} (cut: {last})");
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.csv")).unwrap(),
        whole
    );
}

#[test]
fn sigint_keeps_the_rows_written_and_resume_finishes() {
    if !common::packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // Long enough runs that the signal comes while the sweep is running.
    let spec = spec(dir.path(), 30, 2.0);
    let out = dir.path().join("out");
    let mut child = pneutronic()
        .arg("sweep")
        .arg(&spec)
        .args(["--jobs", "1", "--output-dir"])
        .arg(&out)
        .env("RUST_BACKTRACE", "0")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first rows, then interrupt.
    let csv = out.join("sweep.csv");
    // Rows, not lines: a failed row's reason spans lines.
    let rows = || {
        pneutronic_sweep::Table::read_csv(&csv)
            .map(|t| t.rows.len())
            .unwrap_or(0)
    };
    let start = std::time::Instant::now();
    while rows() < 2 && start.elapsed().as_secs() < 120 {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the sweep ended before it was interrupted: {status}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // SAFETY: kill(2) on the child's pid, which is alive (not yet waited).
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
    let interrupted = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&interrupted.stderr);
    assert!(!interrupted.status.success(), "{stderr}");
    assert!(stderr.contains("interrupted;"), "{stderr}");
    let kept = rows();
    assert!(
        (2..30).contains(&kept),
        "{kept} rows after the interrupt: {stderr}"
    );
    let resumed = sweep(&spec, &out, &["--resume"]);
    let stderr = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("; {} run now", 30 - kept)),
        "{stderr}"
    );
    assert_eq!(rows(), 30);
}
