//! The fuzzer's short budget, as CI runs it: every shipped FMU and the
//! export layer's test models, a few thousand sequences each, nothing
//! broken; and the `crash` FMU, whose crash the fuzzer must report with
//! the seed and the replayed calls instead of dying with it.

use std::path::{Path, PathBuf};
use std::process::Command;

/// `PNEUTRONIC_FMU_DIRS` (colon-separated), else `dist/` and
/// `target/test-fmus/` of the workspace, as the other tests find them.
fn fmu_dirs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    match std::env::var("PNEUTRONIC_FMU_DIRS") {
        Ok(v) if !v.trim().is_empty() => v
            .split(':')
            .filter(|s| !s.is_empty())
            .map(PathBuf::from)
            .collect(),
        _ => vec![root.join("dist"), root.join("target/test-fmus")],
    }
}

/// The FMUs by stem, or `None` (and a line saying so) when they are not
/// packaged and `PNEUTRONIC_REQUIRE_FMUS` is not 1 (a bare `cargo test`
/// on a fresh clone); with it, a missing FMU fails the test.
fn packaged(stems: &[&str]) -> Option<Vec<PathBuf>> {
    let dirs = fmu_dirs();
    let mut found = Vec::new();
    for stem in stems {
        match dirs
            .iter()
            .map(|d| d.join(format!("{stem}.fmu")))
            .find(|p| p.is_file())
        {
            Some(p) => found.push(p),
            None if std::env::var("PNEUTRONIC_REQUIRE_FMUS").is_ok_and(|v| v == "1") => {
                panic!("{stem}.fmu is not packaged in {dirs:?}: run `cargo xtask dist`")
            }
            None => {
                eprintln!("skipped: FMUs not packaged; run `cargo xtask test`");
                return None;
            }
        }
    }
    Some(found)
}

/// Sequences per FMU: `PNEUTRONIC_FUZZ_SEQUENCES`, else CI's budget.
fn sequences() -> String {
    std::env::var("PNEUTRONIC_FUZZ_SEQUENCES").unwrap_or_else(|_| "2000".into())
}

fn fuzz(args: &[&str], fmus: &[PathBuf]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fmu-fuzz"))
        .args(args)
        .args(fmus)
        .output()
        .expect("fmu-fuzz runs");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

#[test]
fn no_sequence_crashes_hangs_or_breaks_an_invariant_of_any_fmu() {
    let stems = ["valve", "cylinder", "piezo", "controller", "lag", "gain"];
    let Some(fmus) = packaged(&stems) else { return };
    let n = sequences();
    // `panic_at` makes lag panic on purpose (fmi2Fatal, by design).
    let (ok, text) = fuzz(
        &[
            "--sequences",
            &n,
            "--seed",
            "20261215",
            "--spare",
            "panic_at",
        ],
        &fmus,
    );
    println!("{text}");
    assert!(ok, "{text}");
    for stem in stems {
        let row = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(stem))
            .unwrap_or_else(|| panic!("no row for {stem}:\n{text}"));
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cells[1], n, "{stem} ran every sequence: {row}");
        let calls: u64 = cells[2].parse().unwrap();
        let errors: u64 = cells[3].parse().unwrap();
        // Invalid calls were made and refused, valid ones accepted.
        assert!(errors > 0 && errors < calls, "{row}");
        assert!(cells[5..].iter().all(|c| *c == "0"), "{row}");
    }
}

#[test]
fn a_crashing_fmu_is_reported_with_its_seed_and_its_calls() {
    let Some(fmus) = packaged(&["crash"]) else {
        return;
    };
    let (ok, text) = fuzz(
        &["--sequences", "500", "--seed", "1", "--timeout", "10"],
        &fmus,
    );
    assert!(!ok, "{text}");
    let failure = text
        .split("FAILED")
        .nth(1)
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        failure.contains("crash: the child") || failure.contains("hang:"),
        "{failure}"
    );
    assert!(
        failure.contains("seed ") && failure.contains(" replay "),
        "{failure}"
    );
    // The replayed sequence reaches the fatal doStep.
    assert!(
        failure.contains("fmi2Instantiate") && failure.contains("fmi2DoStep"),
        "{failure}"
    );
}
