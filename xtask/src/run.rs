//! `cargo xtask run [-- ARGS]`: the main job in one command on a fresh
//! machine: package the FMUs, then run the paper's experiment with the
//! master (`pneutronic run ARGS`; no ARGS: the default scenario, results in
//! `out/`).

use anyhow::Result;
use std::ffi::OsString;

use crate::cmd;
use crate::dist::{self, Profile};
use crate::workspace::Workspace;

pub fn run(master_args: &[OsString]) -> Result<()> {
    let ws = Workspace::load()?;
    dist::run(&ws, Profile::Release)?;
    cmd::run(
        cmd::cargo()
            .args([
                "run",
                "--release",
                "--quiet",
                "-p",
                "pneutronic",
                "--",
                "run",
            ])
            .args(master_args)
            .current_dir(&ws.root),
    )
}
