//! `cargo xtask dist`: build every FMU crate and package each into an FMU.
//!
//! Layout of an FMU (FMI 2.0, section 2.3):
//! ```text
//! modelDescription.xml            from the library itself (see fmu_lib.rs)
//!                                 (a shell crate, e.g. fmus/valve/fmu/)
//! binaries/linux64/<id>.so        the library, named after its modelIdentifier
//! resources/...                   the crate's resources/ folder, if any
//! documentation/...               the crate's documentation/ folder, if any
//! ```

use anyhow::{bail, Context, Result};
use std::fs;
use std::path::{Path, PathBuf};

use crate::archive::{self, Entry, Source};
use crate::workspace::{FmuCrate, FmuKind, Workspace};
use crate::{cmd, fmu_lib, model_description};

/// Which cargo profile to build and package.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Profile {
    #[default]
    Release,
    Debug,
}

impl Profile {
    /// The folder under the target dir where cargo puts this profile's output.
    fn dir_name(self) -> &'static str {
        match self {
            Profile::Release => "release",
            Profile::Debug => "debug",
        }
    }
}

/// Builds all FMU crates in one cargo invocation, then packages each one.
/// Returns the FMUs written.
pub fn run(ws: &Workspace, profile: Profile) -> Result<Vec<PathBuf>> {
    if ws.fmus.is_empty() {
        eprintln!("xtask dist: no FMU crates (cdylib crates under fmus/) found; nothing to do");
        return Ok(Vec::new());
    }
    build(ws, profile)?;
    let mut written = Vec::new();
    for fmu in &ws.fmus {
        let (path, size) = package(ws, fmu, profile)
            .with_context(|| format!("packaging the FMU of crate `{}`", fmu.package))?;
        println!("{} ({size} bytes)", path.display());
        written.push(path);
    }
    Ok(written)
}

/// The folder that FMUs of this kind are written to.
pub fn output_dir(ws: &Workspace, kind: FmuKind) -> PathBuf {
    match kind {
        FmuKind::Product => ws.root.join("dist"),
        FmuKind::Test => ws.target_dir.join("test-fmus"),
    }
}

/// One `cargo build` for all of them: cargo then shares the dependency
/// builds and schedules the two cores itself.
fn build(ws: &Workspace, profile: Profile) -> Result<()> {
    let mut command = cmd::cargo();
    command.arg("build").current_dir(&ws.root);
    if profile == Profile::Release {
        command.arg("--release");
    }
    for fmu in &ws.fmus {
        command.args(["-p", &fmu.package]);
    }
    cmd::run(&mut command)
}

fn package(ws: &Workspace, fmu: &FmuCrate, profile: Profile) -> Result<(PathBuf, u64)> {
    let library = ws
        .target_dir
        .join(profile.dir_name())
        .join(format!("lib{}.so", fmu.lib_name));
    fmu_lib::check_fmi2_exports(&library)?;
    let xml = fmu_lib::model_description(&library)?;
    let id = model_description::co_simulation_model_identifier(&xml)
        .with_context(|| format!("reading the modelDescription.xml of {}", library.display()))?;
    // The project's rule is one name throughout: crate library, .so inside
    // the FMU, FMU file. A different identifier means the XML was written
    // for another model (a copied model struct, a stale identifier), and
    // FMU file names would no longer be unique per crate.
    if id != fmu.lib_name {
        bail!(
            "modelIdentifier \"{id}\" in the modelDescription.xml of {} does not match the \
             library name `{}`; they must be equal (change the model's identifier or the \
             crate's [lib] name)",
            library.display(),
            fmu.lib_name
        );
    }

    let mut entries = vec![
        Entry {
            name: "modelDescription.xml".into(),
            source: Source::Bytes(xml.into_bytes()),
            mode: 0o644,
        },
        Entry {
            name: format!("binaries/linux64/{id}.so"),
            source: Source::File(library),
            mode: 0o755,
        },
    ];
    for folder in ["resources", "documentation"] {
        entries.extend(folder_entries(&fmu.dir.join(folder), folder)?);
    }

    let dest = output_dir(ws, fmu.kind).join(format!("{id}.fmu"));
    let size = archive::write_atomically(&dest, &entries)?;
    Ok((dest, size))
}

/// The files under `dir`, recursively and in sorted order (so the archive
/// is the same from one run to the next), named `<prefix>/<relative path>`.
/// A missing folder gives no entries: both folders are optional.
/// Dot files (`.gitkeep`, editor swap files) are left out.
fn folder_entries(dir: &Path, prefix: &str) -> Result<Vec<Entry>> {
    let mut entries = Vec::new();
    match fs::metadata(dir) {
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(entries),
        Err(err) => return Err(err).with_context(|| format!("reading {}", dir.display())),
        Ok(meta) if !meta.is_dir() => bail!("{} is not a folder", dir.display()),
        Ok(_) => {}
    }
    collect(dir, prefix, &mut entries)?;
    Ok(entries)
}

fn collect(dir: &Path, prefix: &str, entries: &mut Vec<Entry>) -> Result<()> {
    let mut children = fs::read_dir(dir)
        .and_then(|iter| iter.collect::<Result<Vec<_>, _>>())
        .with_context(|| format!("listing {}", dir.display()))?;
    children.sort_by_key(|child| child.file_name());
    for child in children {
        let path = child.path();
        let file_name = child.file_name();
        let Some(name) = file_name.to_str() else {
            bail!("{} has a name that is not UTF-8", path.display());
        };
        if name.starts_with('.') {
            continue;
        }
        let name = format!("{prefix}/{name}");
        // `fs::metadata` follows symlinks: a linked file is packaged as a file.
        let meta = fs::metadata(&path).with_context(|| format!("reading {}", path.display()))?;
        if meta.is_dir() {
            collect(&path, &name, entries)?;
        } else {
            entries.push(Entry {
                name,
                source: Source::File(path),
                mode: 0o644,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folder_entries_are_sorted_recursive_and_skip_dot_files() {
        let dir = std::env::temp_dir().join(format!("xtask-dist-test-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(dir.join("resources/tables")).unwrap();
        fs::write(dir.join("resources/b.txt"), "b").unwrap();
        fs::write(dir.join("resources/a.txt"), "a").unwrap();
        fs::write(dir.join("resources/.gitkeep"), "").unwrap();
        fs::write(dir.join("resources/tables/flow.csv"), "q").unwrap();

        let names: Vec<String> = folder_entries(&dir.join("resources"), "resources")
            .unwrap()
            .into_iter()
            .map(|entry| entry.name)
            .collect();
        assert_eq!(
            names,
            [
                "resources/a.txt",
                "resources/b.txt",
                "resources/tables/flow.csv"
            ]
        );
        assert!(folder_entries(&dir.join("documentation"), "documentation")
            .unwrap()
            .is_empty());
        // A file where a folder should be is an error, not silently skipped.
        assert!(folder_entries(&dir.join("resources/a.txt"), "resources").is_err());

        fs::remove_dir_all(&dir).unwrap();
    }
}
