//! The Python package `pneutronic` (python/): a wheel built with maturin
//! (a release build of one cdylib), the paper system's FMUs from dist/
//! inside it, installed into the test venv.

use anyhow::{bail, Context, Result};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::cmd;
use crate::dist;
use crate::workspace::{FmuKind, Workspace};

/// The FMUs of the embedded paper system, shipped as package data.
const PAPER_FMUS: [&str; 4] = ["controller", "valve", "cylinder", "piezo"];

/// Build the wheel with the venv's maturin (tests/requirements.txt pins
/// it) into `<target>/wheels/`, and install it there; returns the wheel.
pub fn build_and_install(ws: &Workspace, python: &Path) -> Result<PathBuf> {
    let package = ws.root.join("python");
    let fmus = package.join("pneutronic").join("fmus");
    fs::create_dir_all(&fmus).with_context(|| format!("creating {}", fmus.display()))?;
    let dist = dist::output_dir(ws, FmuKind::Product);
    for stem in PAPER_FMUS {
        let from = dist.join(format!("{stem}.fmu"));
        let to = fmus.join(format!("{stem}.fmu"));
        fs::copy(&from, &to).with_context(|| {
            format!(
                "copying {} into the package (run `cargo xtask dist` first)",
                from.display()
            )
        })?;
    }
    // A folder of its own, emptied first: exactly one wheel to install.
    let wheels = ws.target_dir.join("wheels").join("pneutronic");
    let _ = fs::remove_dir_all(&wheels);
    cmd::run(
        Command::new(python)
            .args(["-m", "maturin", "build", "--release", "--quiet", "-m"])
            .arg(package.join("Cargo.toml"))
            .arg("-o")
            .arg(&wheels)
            .current_dir(&ws.root),
    )?;
    let built: Vec<PathBuf> = fs::read_dir(&wheels)
        .with_context(|| format!("reading {}", wheels.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "whl"))
        .collect();
    let [wheel] = built.as_slice() else {
        bail!(
            "maturin left {} wheels in {} (expected one)",
            built.len(),
            wheels.display()
        );
    };
    cmd::run(
        cmd::pip_install(python)
            .args(["--force-reinstall", "--no-deps"])
            .arg(wheel),
    )?;
    Ok(wheel.clone())
}
