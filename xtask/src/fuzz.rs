//! `cargo xtask fuzz [--sequences N] [--seed S]`: the long fuzzing run.
//! Packages every FMU (release), then runs `fmu-fuzz` (release) on each of
//! them but `crash`, which takes its host down on purpose; `panic_at`, the
//! test model lag's switch for a deliberate panic, is left alone.

use anyhow::{bail, Result};

use crate::cmd;
use crate::dist::{self, Profile};
use crate::workspace::Workspace;

#[derive(Debug, PartialEq)]
pub struct Options {
    pub sequences: u64,
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            sequences: 100_000,
            seed: 1,
        }
    }
}

/// FMUs that end their host on purpose: not fuzzed for invariants.
const CRASHING: &[&str] = &["crash"];

pub fn run(options: &Options) -> Result<()> {
    let ws = Workspace::load()?;
    let fmus: Vec<_> = dist::run(&ws, Profile::Release)?
        .into_iter()
        .filter(|p| {
            p.file_stem()
                .is_none_or(|s| !CRASHING.contains(&s.to_string_lossy().as_ref()))
        })
        .collect();
    if fmus.is_empty() {
        bail!("no FMU was packaged: nothing to fuzz");
    }
    cmd::run(
        cmd::cargo()
            .args(["run", "--release", "-q", "-p", "fmu-fuzz", "--"])
            .args(["--sequences", &options.sequences.to_string()])
            .args(["--seed", &options.seed.to_string()])
            .args(["--spare", "panic_at"])
            .args(&fmus)
            .current_dir(&ws.root),
    )
}
