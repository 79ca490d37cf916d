//! `cargo xtask venv`: the Python virtual environment of the FMU tests, at
//! `tests/.venv`, kept in step with `tests/requirements.txt`.

use anyhow::{Context, Result};
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

use crate::cmd;

/// Records which requirements.txt the venv was last installed from (by its
/// modification time), so `pip install` runs only when the file changed.
const STAMP: &str = ".requirements-stamp";

/// Creates the venv if missing and installs the requirements if they
/// changed since the last install. Returns the venv's python.
pub fn ensure(ws_root: &Path) -> Result<PathBuf> {
    let tests = ws_root.join("tests");
    let venv = tests.join(".venv");
    let python = venv.join("bin").join("python");
    let requirements = tests.join("requirements.txt");

    // Read before creating anything: without it there is nothing to install.
    let requirements_mtime = fs::metadata(&requirements)
        .and_then(|meta| meta.modified())
        .with_context(|| format!("reading {}", requirements.display()))?;

    let stamp = venv.join(STAMP);
    if !python.exists() {
        create(&venv)?;
        // `python3 -m venv` can also be re-running over an old venv whose
        // python went away (a Python upgrade): its stamp says nothing about
        // the new interpreter's packages.
        let _ = fs::remove_file(&stamp);
    }

    let stamp_mtime = fs::metadata(&stamp).and_then(|meta| meta.modified()).ok();
    if needs_install(requirements_mtime, stamp_mtime) {
        eprintln!("xtask: installing {}", requirements.display());
        cmd::run(cmd::pip_install(&python).arg("-r").arg(&requirements))?;
        touch(&stamp, requirements_mtime)?;
    }
    Ok(python)
}

/// True when requirements.txt is newer than the stamp, or there is no stamp.
fn needs_install(requirements: SystemTime, stamp: Option<SystemTime>) -> bool {
    stamp.is_none_or(|stamp| requirements > stamp)
}

fn create(venv: &Path) -> Result<()> {
    eprintln!("xtask: creating {}", venv.display());
    let created = cmd::run(Command::new("python3").args(["-m", "venv"]).arg(venv));
    if created.is_err() {
        // A half-made venv (Debian without python3-venv makes one without
        // pip) would pass the `bin/python` check next time and then fail in
        // pip in a confusing way: remove it, so the next run starts over.
        let _ = fs::remove_dir_all(venv);
    }
    created.context(
        "could not create the test venv; python3 with its venv module is needed \
         (on Debian/Ubuntu: apt-get install python3-venv)",
    )
}

/// Writes the stamp and gives it the modification time of the requirements
/// it was installed from, rather than "now": an edit to requirements.txt
/// made while pip was running then still counts as newer next time.
fn touch(stamp: &Path, mtime: SystemTime) -> Result<()> {
    File::create(stamp)
        .and_then(|file| file.set_modified(mtime))
        .with_context(|| format!("writing {}", stamp.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn installs_when_there_is_no_stamp_or_requirements_are_newer() {
        let t = SystemTime::UNIX_EPOCH + Duration::from_secs(1_700_000_000);
        assert!(needs_install(t, None));
        assert!(needs_install(t + Duration::from_nanos(1), Some(t)));
        assert!(!needs_install(t, Some(t)));
        assert!(!needs_install(t, Some(t + Duration::from_secs(1))));
    }
}
