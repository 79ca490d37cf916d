//! `cargo xtask run [-- ARGS]`: the main job in one command on a fresh
//! machine: package the FMUs, run the monolithic reference and its
//! comparison with the co-simulation (`pneutronic-reference`, writing
//! `reference.json` into the output folder), then the paper's experiment
//! with the master (`pneutronic run ARGS`; no ARGS: the default scenario,
//! results in `out/`), whose report.md then includes that comparison. A
//! `--scenario` among ARGS goes to the reference too, so that the report
//! compares runs of the same parameter set. Then, when that run wrote a
//! report, the operating range (`systems/range.toml`, 20 runs of the paper
//! experiment over load mass x supply; see [`crate::range`]) is swept into
//! `OUT/range` and its table appended to the report.

use anyhow::Result;
use std::ffi::OsString;
use std::path::PathBuf;

use crate::cmd;
use crate::dist::{self, Profile};
use crate::workspace::Workspace;

/// The value of option `--name` among `pneutronic run ARGS`, if given
/// (`--name VALUE` or `--name=VALUE`).
fn option(master_args: &[OsString], name: &str) -> Option<OsString> {
    let mut args = master_args.iter();
    let prefix = format!("{name}=");
    while let Some(a) = args.next() {
        if a == name {
            return args.next().cloned();
        } else if let Some(value) = a.to_str().and_then(|s| s.strip_prefix(&prefix)) {
            return Some(value.into());
        }
    }
    None
}

/// The folder `pneutronic run ARGS` writes to: its `--output-dir`, or `out`.
fn output_dir(master_args: &[OsString]) -> PathBuf {
    option(master_args, "--output-dir").map_or_else(|| PathBuf::from("out"), PathBuf::from)
}

pub fn run(master_args: &[OsString]) -> Result<()> {
    let ws = Workspace::load()?;
    dist::run(&ws, Profile::Release)?;
    let out = ws.root.join(output_dir(master_args));
    std::fs::create_dir_all(&out)?;
    let mut reference = cmd::cargo();
    reference
        .args([
            "run",
            "--release",
            "--quiet",
            "-p",
            "pneutronic-reference",
            "--",
        ])
        .arg(out.join("reference.json"));
    if let Some(s) = option(master_args, "--scenario") {
        reference.arg("--scenario").arg(s);
    }
    cmd::run(reference.current_dir(&ws.root))?;
    cmd::run(
        cmd::release_cli("run")
            .args(master_args)
            .current_dir(&ws.root),
    )?;
    if out.join("report.md").is_file() {
        crate::range::run(&ws.root, &out)
    } else {
        eprintln!(
            "xtask: no report.md in {}: the operating range is not run",
            out.display()
        );
        Ok(())
    }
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
        assert_eq!(
            output_dir(&args(&[
                "--scenario",
                "paper-simulation",
                "--output-dir",
                "o2"
            ])),
            PathBuf::from("o2")
        );
        assert_eq!(output_dir(&args(&["--output-dir=o3"])), PathBuf::from("o3"));
    }

    #[test]
    fn the_scenario_is_found_in_either_spelling() {
        assert_eq!(option(&args(&["--quiet"]), "--scenario"), None);
        assert_eq!(
            option(&args(&["--scenario", "paper-simulation"]), "--scenario"),
            Some("paper-simulation".into())
        );
        assert_eq!(
            option(&args(&["--scenario=paper-simulation"]), "--scenario"),
            Some("paper-simulation".into())
        );
    }
}
