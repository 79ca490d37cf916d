//! `cargo xtask run [-- ARGS]`: the main job in one command on a fresh
//! machine: package the FMUs, run the monolithic reference and its
//! comparison with the co-simulation (`pneutronic-reference`, writing
//! `reference.json` into the output folder), then the paper's experiment
//! with the master (`pneutronic run ARGS`; no ARGS: the default scenario,
//! results in `out/`), whose report.md then includes that comparison.

use anyhow::Result;
use std::ffi::OsString;
use std::path::PathBuf;

use crate::cmd;
use crate::dist::{self, Profile};
use crate::workspace::Workspace;

/// The folder `pneutronic run ARGS` writes to: its `--output-dir`, or `out`.
fn output_dir(master_args: &[OsString]) -> PathBuf {
    let mut args = master_args.iter();
    while let Some(a) = args.next() {
        if a == "--output-dir" {
            if let Some(dir) = args.next() {
                return PathBuf::from(dir);
            }
        } else if let Some(dir) = a.to_str().and_then(|s| s.strip_prefix("--output-dir=")) {
            return PathBuf::from(dir);
        }
    }
    PathBuf::from("out")
}

pub fn run(master_args: &[OsString]) -> Result<()> {
    let ws = Workspace::load()?;
    dist::run(&ws, Profile::Release)?;
    let out = ws.root.join(output_dir(master_args));
    std::fs::create_dir_all(&out)?;
    cmd::run(
        cmd::cargo()
            .args(["run", "--release", "--quiet", "-p", "pneutronic-reference", "--"])
            .arg(out.join("reference.json"))
            .current_dir(&ws.root),
    )?;
    cmd::run(
        cmd::cargo()
            .args(["run", "--release", "--quiet", "-p", "pneutronic-cli", "--", "run"])
            .args(master_args)
            .current_dir(&ws.root),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<OsString> {
        a.iter().map(OsString::from).collect()
    }

    #[test]
    fn output_dir_follows_the_master_arguments() {
        assert_eq!(output_dir(&args(&[])), PathBuf::from("out"));
        assert_eq!(output_dir(&args(&["--scenario", "paper-simulation", "--output-dir", "o2"])), PathBuf::from("o2"));
        assert_eq!(output_dir(&args(&["--output-dir=o3"])), PathBuf::from("o3"));
    }
}
