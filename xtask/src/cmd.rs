//! Running child processes with their output passed straight through, and
//! errors that say which command failed and how.

use anyhow::{bail, Context, Result};
use std::ffi::OsString;
use std::path::Path;
use std::process::{Command, ExitStatus};

/// A `cargo` command, using the cargo that runs us (cargo sets `$CARGO` for
/// `cargo run`), so a `cargo +nightly xtask` stays on nightly throughout.
pub fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| OsString::from("cargo")))
}

/// `cargo run --release --quiet -p pneutronic-cli -- SUBCOMMAND`: the
/// release CLI, built if needed; its arguments follow.
pub fn release_cli(subcommand: &str) -> Command {
    let mut command = cargo();
    command.args([
        "run",
        "--release",
        "--quiet",
        "-p",
        "pneutronic-cli",
        "--",
        subcommand,
    ]);
    command
}

/// Runs `command` to completion, inheriting stdin/stdout/stderr, and
/// returns its exit status; fails only if it could not be started.
/// `python -m pip install`, quiet and without pip's version check; the
/// caller adds what to install.
pub fn pip_install(python: &Path) -> Command {
    let mut command = Command::new(python);
    command.args(["-m", "pip", "install", "--disable-pip-version-check", "-q"]);
    command
}

pub fn status(command: &mut Command) -> Result<ExitStatus> {
    command
        .status()
        .with_context(|| format!("could not start `{}`", describe(command)))
}

/// Runs `command` and fails unless it exits successfully.
pub fn run(command: &mut Command) -> Result<()> {
    let status = status(command)?;
    if !status.success() {
        bail!("`{}` failed ({})", describe(command), explain(status));
    }
    Ok(())
}

/// The command as a user would type it, for messages: the program by its
/// file name only, as `$CARGO` is a long toolchain path.
pub fn describe(command: &Command) -> String {
    let program = Path::new(command.get_program());
    let mut text = program
        .file_name()
        .unwrap_or(program.as_os_str())
        .to_string_lossy()
        .into_owned();
    for arg in command.get_args() {
        text.push(' ');
        text.push_str(&arg.to_string_lossy());
    }
    text
}

/// "exit code 1" or "killed by signal 9".
pub fn explain(status: ExitStatus) -> String {
    if let Some(code) = status.code() {
        return format!("exit code {code}");
    }
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(signal) = status.signal() {
            return format!("killed by signal {signal}");
        }
    }
    status.to_string()
}
