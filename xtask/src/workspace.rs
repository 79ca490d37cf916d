//! The workspace as `cargo metadata` describes it: where it is, where cargo
//! puts build output, and which members are FMUs.

use anyhow::{bail, Context, Result};
use serde::Deserialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::Stdio;

use crate::cmd;

/// The workspace, read once per `xtask` run.
#[derive(Debug)]
pub struct Workspace {
    /// The folder of the root Cargo.toml.
    pub root: PathBuf,
    /// Cargo's target dir, wherever `CARGO_TARGET_DIR` or config put it.
    pub target_dir: PathBuf,
    /// FMU crates, sorted by library name.
    pub fmus: Vec<FmuCrate>,
}

/// A workspace member that builds into an FMU.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FmuCrate {
    /// Package name, for `cargo build -p` and for messages.
    pub package: String,
    /// Library name as the linker writes it (`-` turned into `_`): the file
    /// is `lib<lib_name>.so`, and it must equal the FMU's modelIdentifier.
    pub lib_name: String,
    /// The crate's folder (where `resources/` and `documentation/` live).
    pub dir: PathBuf,
    pub kind: FmuKind,
}

/// Where an FMU goes once packaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmuKind {
    /// A product FMU: `<workspace>/dist/`.
    Product,
    /// A test model of the export layer (under `fmus/export/`): kept out of
    /// `dist/`, in `<target_dir>/test-fmus/`.
    Test,
}

impl Workspace {
    /// Runs `cargo metadata` on the workspace that holds this xtask crate,
    /// whatever the current directory is.
    pub fn load() -> Result<Self> {
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        let mut command = cmd::cargo();
        command
            .args([
                "metadata",
                "--format-version",
                "1",
                "--no-deps",
                "--manifest-path",
            ])
            .arg(&manifest)
            .stderr(Stdio::inherit());
        let output = command
            .output()
            .with_context(|| format!("could not start `{}`", cmd::describe(&command)))?;
        if !output.status.success() {
            bail!(
                "`{}` failed ({})",
                cmd::describe(&command),
                cmd::explain(output.status)
            );
        }
        Self::from_metadata_json(&output.stdout).context("reading the output of `cargo metadata`")
    }

    /// Builds the workspace from `cargo metadata --format-version 1` output.
    pub fn from_metadata_json(json: &[u8]) -> Result<Self> {
        let metadata: Metadata = serde_json::from_slice(json)?;
        let fmus = select_fmus(&metadata)?;
        Ok(Workspace {
            root: metadata.workspace_root,
            target_dir: metadata.target_directory,
            fmus,
        })
    }
}

// The few fields of `cargo metadata` that we read; serde skips the rest.
#[derive(Deserialize)]
struct Metadata {
    workspace_root: PathBuf,
    target_directory: PathBuf,
    workspace_members: Vec<String>,
    packages: Vec<Package>,
}

#[derive(Deserialize)]
struct Package {
    id: String,
    name: String,
    manifest_path: PathBuf,
    targets: Vec<Target>,
}

#[derive(Deserialize)]
struct Target {
    name: String,
    /// For a library, its crate types (`["cdylib", "rlib"]`); for other
    /// targets `["bin"]`, `["example"]`, ... An example built as a cdylib
    /// has `crate_types: ["cdylib"]` but `kind: ["example"]`, which is why
    /// we read `kind`.
    kind: Vec<String>,
}

/// An FMU crate is a workspace member under `fmus/` whose library is a
/// `cdylib`: the thin shell of a model (`fmus/<model>/fmu/`, the one place
/// `export_fmu!` is called). The model crates themselves, the export layer
/// and placeholders are plain libraries and are skipped, so a model
/// becomes an FMU by adding a shell crate.
fn select_fmus(metadata: &Metadata) -> Result<Vec<FmuCrate>> {
    let fmus_dir = metadata.workspace_root.join("fmus");
    let test_dir = fmus_dir.join("export");
    let members: HashSet<&str> = metadata
        .workspace_members
        .iter()
        .map(String::as_str)
        .collect();

    let mut fmus = Vec::new();
    for package in &metadata.packages {
        if !members.contains(package.id.as_str()) {
            continue;
        }
        let Some(dir) = package.manifest_path.parent() else {
            continue;
        };
        // `Path::starts_with` compares whole components: `fmus-old/` is not
        // under `fmus/`.
        if !dir.starts_with(&fmus_dir) {
            continue;
        }
        let Some(lib) = package
            .targets
            .iter()
            .find(|target| target.kind.iter().any(|k| k == "cdylib"))
        else {
            continue;
        };
        fmus.push(FmuCrate {
            package: package.name.clone(),
            lib_name: lib.name.replace('-', "_"),
            dir: dir.to_path_buf(),
            kind: if dir.starts_with(&test_dir) {
                FmuKind::Test
            } else {
                FmuKind::Product
            },
        });
    }
    fmus.sort_by(|a, b| a.lib_name.cmp(&b.lib_name));

    // Two crates with one library name would write the same `<id>.fmu`, and
    // the second would silently replace the first.
    for pair in fmus.windows(2) {
        if pair[0].lib_name == pair[1].lib_name {
            bail!(
                "crates `{}` and `{}` both build library `{}`: their FMUs would collide",
                pair[0].package,
                pair[1].package,
                pair[0].lib_name
            );
        }
    }
    Ok(fmus)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Trimmed from real `cargo metadata --no-deps` output of this workspace,
    /// plus a product FMU with a hyphenated name, a crate whose only cdylib
    /// is an example, and a cdylib outside `fmus/`.
    const SAMPLE: &str = r#"{
      "packages": [
        {"name": "fmi2", "id": "path+file:///ws/fmi2#0.1.0",
         "manifest_path": "/ws/fmi2/Cargo.toml",
         "targets": [{"kind": ["lib"], "crate_types": ["lib"], "name": "fmi2"}]},
        {"name": "fmu-export", "id": "path+file:///ws/fmus/export#fmu-export@0.1.0",
         "manifest_path": "/ws/fmus/export/Cargo.toml",
         "targets": [{"kind": ["lib"], "crate_types": ["lib"], "name": "fmu_export"}]},
        {"name": "fmu-export-derive", "id": "path+file:///ws/fmus/export/derive#fmu-export-derive@0.1.0",
         "manifest_path": "/ws/fmus/export/derive/Cargo.toml",
         "targets": [{"kind": ["proc-macro"], "crate_types": ["proc-macro"], "name": "fmu_export_derive"}]},
        {"name": "lag", "id": "path+file:///ws/fmus/export/test-model#lag@0.1.0",
         "manifest_path": "/ws/fmus/export/test-model/Cargo.toml",
         "targets": [{"kind": ["lib"], "crate_types": ["lib"], "name": "lag"}]},
        {"name": "lag-fmu", "id": "path+file:///ws/fmus/export/test-model/fmu#lag-fmu@0.1.0",
         "manifest_path": "/ws/fmus/export/test-model/fmu/Cargo.toml",
         "targets": [{"kind": ["cdylib"], "crate_types": ["cdylib"], "name": "lag"}]},
        {"name": "valve", "id": "path+file:///ws/fmus/valve#0.1.0",
         "manifest_path": "/ws/fmus/valve/Cargo.toml",
         "targets": [{"kind": ["lib"], "crate_types": ["lib"], "name": "valve"}]},
        {"name": "piezo-stack", "id": "path+file:///ws/fmus/piezo#piezo-stack@0.1.0",
         "manifest_path": "/ws/fmus/piezo/Cargo.toml",
         "targets": [
           {"kind": ["cdylib"], "crate_types": ["cdylib"], "name": "piezo-stack"},
           {"kind": ["test"], "crate_types": ["bin"], "name": "integration"}]},
        {"name": "controller", "id": "path+file:///ws/fmus/controller#0.1.0",
         "manifest_path": "/ws/fmus/controller/Cargo.toml",
         "targets": [
           {"kind": ["lib"], "crate_types": ["lib"], "name": "controller"},
           {"kind": ["example"], "crate_types": ["cdylib"], "name": "plugin-example"}]},
        {"name": "plugin", "id": "path+file:///ws/master/plugin#0.1.0",
         "manifest_path": "/ws/master/plugin/Cargo.toml",
         "targets": [{"kind": ["cdylib"], "crate_types": ["cdylib"], "name": "plugin"}]}
      ],
      "workspace_members": [
        "path+file:///ws/fmi2#0.1.0",
        "path+file:///ws/fmus/export#fmu-export@0.1.0",
        "path+file:///ws/fmus/export/derive#fmu-export-derive@0.1.0",
        "path+file:///ws/fmus/export/test-model#lag@0.1.0",
        "path+file:///ws/fmus/export/test-model/fmu#lag-fmu@0.1.0",
        "path+file:///ws/fmus/valve#0.1.0",
        "path+file:///ws/fmus/piezo#piezo-stack@0.1.0",
        "path+file:///ws/fmus/controller#0.1.0",
        "path+file:///ws/master/plugin#0.1.0"
      ],
      "target_directory": "/ws/target",
      "version": 1,
      "workspace_root": "/ws",
      "metadata": null
    }"#;

    #[test]
    fn selects_cdylibs_under_fmus_and_sorts_test_models_apart() {
        let ws = Workspace::from_metadata_json(SAMPLE.as_bytes()).unwrap();
        assert_eq!(ws.root, Path::new("/ws"));
        assert_eq!(ws.target_dir, Path::new("/ws/target"));
        assert_eq!(
            ws.fmus,
            [
                FmuCrate {
                    package: "lag-fmu".into(),
                    lib_name: "lag".into(),
                    dir: "/ws/fmus/export/test-model/fmu".into(),
                    kind: FmuKind::Test,
                },
                FmuCrate {
                    package: "piezo-stack".into(),
                    lib_name: "piezo_stack".into(),
                    dir: "/ws/fmus/piezo".into(),
                    kind: FmuKind::Product,
                },
            ]
        );
    }

    #[test]
    fn duplicate_library_names_are_an_error() {
        let json = SAMPLE.replace(r#""name": "piezo-stack"}"#, r#""name": "lag"}"#);
        let err = Workspace::from_metadata_json(json.as_bytes()).unwrap_err();
        assert!(
            format!("{err:#}").contains("both build library `lag`"),
            "{err:#}"
        );
    }

    #[test]
    fn malformed_metadata_is_an_error() {
        assert!(Workspace::from_metadata_json(b"{}").is_err());
        assert!(Workspace::from_metadata_json(b"not json").is_err());
    }
}
