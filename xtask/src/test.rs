//! `cargo xtask test`: the whole test suite, stopping at the first failure.
//!
//! 1. `cargo fmt --check` and `cargo clippy --workspace --all-targets -- -D
//!    warnings` (skipped with `--python-only`): style and lints fail the
//!    suite like a test does, so they never drift
//! 2. `dist`: build and package every FMU (first, so that Rust integration
//!    tests of the master can load real FMUs)
//! 3. `cargo test --workspace` (skipped with `--python-only`), with
//!    `PNEUTRONIC_REQUIRE_FMUS=1`: a test that needs packaged FMUs fails
//!    here instead of skipping, as it does under a bare `cargo test`
//! 4. the venv `tests/.venv`, up to date with `tests/requirements.txt`,
//!    and the Python package `pneutronic` built (maturin) and installed in it
//! 5. pytest on `tests/`, told where the FMUs are by `PNEUTRONIC_FMU_DIRS`

use anyhow::{bail, Context, Result};
use std::env;
use std::ffi::OsString;
use std::process::Command;

use crate::dist::{self, Profile};
use crate::workspace::{FmuKind, Workspace};
use crate::{cmd, venv, wheel};

/// The environment variable that tells the Python tests where to look for
/// `.fmu` files: folders separated by `:`, like `PATH`.
pub const FMU_DIRS_VAR: &str = "PNEUTRONIC_FMU_DIRS";

/// Set for `cargo test`: tests that need packaged FMUs fail when they are
/// missing, instead of printing the hint and skipping (a bare `cargo test`
/// on a fresh clone, where nothing is packaged yet).
pub const REQUIRE_FMUS_VAR: &str = "PNEUTRONIC_REQUIRE_FMUS";

/// Set for pytest: the tests of the Python package fail when it is not
/// installed, instead of skipping (as they do in a venv without it).
pub const REQUIRE_PACKAGE_VAR: &str = "PNEUTRONIC_REQUIRE_PACKAGE";

/// pytest's exit code when it collected no tests.
const PYTEST_NO_TESTS: i32 = 5;

#[derive(Debug, Default, PartialEq)]
pub struct Options {
    /// Skip `cargo test --workspace`.
    pub python_only: bool,
    /// Profile the FMUs are built with.
    pub profile: Profile,
    /// Passed to pytest after its own arguments.
    pub pytest_args: Vec<OsString>,
}

pub fn run(options: &Options) -> Result<()> {
    // Read the workspace first, so a broken manifest fails in a second and
    // not after the whole of `cargo test`.
    let ws = Workspace::load()?;

    if !options.python_only {
        step("cargo fmt --check");
        cmd::run(
            cmd::cargo()
                .args(["fmt", "--all", "--check"])
                .current_dir(&ws.root),
        )?;
        step("cargo clippy");
        cmd::run(
            cmd::cargo()
                .args([
                    "clippy",
                    "--workspace",
                    "--all-targets",
                    "--",
                    "-D",
                    "warnings",
                ])
                .current_dir(&ws.root),
        )?;
    }

    step("dist");
    dist::run(&ws, options.profile)?;
    let fmu_dirs = env::join_paths([
        dist::output_dir(&ws, FmuKind::Product),
        dist::output_dir(&ws, FmuKind::Test),
    ])
    .with_context(|| format!("a folder name contains `:` and cannot go into {FMU_DIRS_VAR}"))?;

    if !options.python_only {
        step("cargo test --workspace");
        cmd::run(
            cmd::cargo()
                .args(["test", "--workspace"])
                .env(FMU_DIRS_VAR, &fmu_dirs)
                .env(REQUIRE_FMUS_VAR, "1")
                .current_dir(&ws.root),
        )?;
    }

    step("venv");
    let python = venv::ensure(&ws.root)?;

    step("the Python package (maturin)");
    let built = wheel::build_and_install(&ws, &python)?;
    eprintln!("xtask: installed {}", built.display());

    step("pytest");
    let mut pytest = Command::new(&python);
    pytest
        .args(["-m", "pytest", "tests", "-v"])
        .args(&options.pytest_args)
        .env(FMU_DIRS_VAR, &fmu_dirs)
        .env(REQUIRE_PACKAGE_VAR, "1")
        .current_dir(&ws.root);
    let status = cmd::status(&mut pytest)?;
    match status.code() {
        Some(0) => Ok(()),
        Some(PYTEST_NO_TESTS) => bail!(
            "pytest collected no tests (exit code {PYTEST_NO_TESTS}), which counts as a failure: \
             check that tests/ holds test_*.py files and that the arguments after `--` \
             (-k, paths) select something"
        ),
        _ => bail!(
            "`{}` failed ({})",
            cmd::describe(&pytest),
            cmd::explain(status)
        ),
    }
}

/// A heading between the steps, so a failure is easy to place in the log.
fn step(name: &str) {
    eprintln!("\n==> xtask test: {name}");
}
