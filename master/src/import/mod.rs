//! Importing an FMU: unzip it to a private folder, read its description,
//! load its library and resolve the 34 functions, check that it is a
//! co-simulation FMU of FMI 2.0. One [`Fmu`] per file, shared (`Arc`) by
//! all its [`Instance`]s, so a library is loaded once however many
//! instances use it.

mod functions;
mod instance;
mod log;

use std::collections::HashMap;
use std::ffi::CStr;
use std::os::raw::c_char;
use std::path::{Path, PathBuf};

use fmi2::model_description::{
    Causality, CoSimulation, ModelDescription, ScalarVariable, VariableKind,
};

use crate::Error;

pub use functions::{Functions, SYMBOLS};
pub use instance::{Instance, InstanceOptions, Phase};
pub use log::{set_unrouted_sink, InstanceLog, LogLine, LogSink};

/// Folder and file suffix of this platform's binaries (FMI 2.0, 2.3).
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
pub const PLATFORM: (&str, &str) = ("linux64", ".so");
#[cfg(all(target_os = "macos", target_pointer_width = "64"))]
pub const PLATFORM: (&str, &str) = ("darwin64", ".dylib");
#[cfg(all(target_os = "windows", target_pointer_width = "64"))]
pub const PLATFORM: (&str, &str) = ("win64", ".dll");

/// An imported FMU file.
///
/// Field order matters: the library is unloaded before the folder holding
/// it is removed.
pub struct Fmu {
    pub path: PathBuf,
    pub description: ModelDescription,
    /// The `<CoSimulation>` element (checked present).
    pub co_simulation: CoSimulation,
    /// `file://` URI of the extracted `resources/` folder.
    pub resource_uri: String,
    functions: Functions,
    _library: libloading::Library,
    dir: crate::scratch::ScratchDir,
    by_name: HashMap<String, usize>,
    /// For each variable (by index): `None` if it is no output, else the
    /// indices of the inputs it depends on directly (`dependencies`).
    feedthrough: Vec<Option<Vec<usize>>>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .field("dir", &self.dir.path())
            .finish_non_exhaustive()
    }
}

impl Fmu {
    /// The number of continuous states the FMU declares: the entries of
    /// `<ModelStructure><Derivatives>`, or 0 for an FMU that also offers
    /// `<ModelExchange>` (which must list every state derivative there)
    /// and lists none; `None` for a co-simulation FMU that says nothing.
    pub fn continuous_states(&self) -> Option<usize> {
        match &self.description.model_structure.derivatives {
            Some(list) => Some(list.unknowns.len()),
            None if self.description.model_exchange.is_some() => Some(0),
            None => None,
        }
    }

    /// The highest order of `fmi2SetRealInputDerivatives` the FMU takes:
    /// 0 without `canInterpolateInputs`. FMI 2.0 declares no such order,
    /// and an FMU may refuse any order above 1 (with fmi2Error, which ends
    /// the run), so 1 unless the FMU is one of ours (`generationTool`
    /// "pneutronic ..."), whose export takes 2 (the quadratics of
    /// `gauss-seidel-interpolating`).
    pub fn max_input_derivative_order(&self) -> u32 {
        if !self.co_simulation.can_interpolate_inputs {
            return 0;
        }
        let ours = self
            .description
            .generation_tool
            .as_deref()
            .is_some_and(|tool| tool.starts_with("pneutronic "));
        if ours {
            2
        } else {
            1
        }
    }

    /// Import the FMU at `path` (see the module docs). The error names the
    /// file and what is wrong with it.
    pub fn open(path: &Path) -> Result<Self, Error> {
        let file = std::fs::File::open(path)
            .map_err(|e| Error::fmu(path, format!("cannot open the FMU: {e}")))?;
        let dir = crate::scratch::ScratchDir::new("pneutronic-fmu-").map_err(|e| {
            Error::fmu(
                path,
                format!("cannot create a temporary folder to unzip into: {e}"),
            )
        })?;
        crate::archive::unpack(file, dir.path(), &crate::archive::Limits::default())
            .map_err(|e| Error::fmu(path, format!("not a valid FMU: {e}")))?;

        let md_path = dir.path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md_path).map_err(|e| {
            Error::fmu(
                path,
                format!("no readable modelDescription.xml at the root of the archive ({e})"),
            )
        })?;
        let description = ModelDescription::from_xml(&xml)
            .map_err(|e| Error::fmu(path, format!("unreadable modelDescription.xml: {e}")))?;
        let Some(co_simulation) = description.co_simulation.clone() else {
            let why = if description.model_exchange.is_some() {
                "a Model Exchange FMU only (no <CoSimulation> element): the master runs co-simulation FMUs"
            } else {
                "modelDescription.xml has no <CoSimulation> element: not a co-simulation FMU"
            };
            return Err(Error::fmu(path, why));
        };
        for v in &description.model_variables.variables {
            if v.kind().is_none() {
                return Err(Error::fmu(
                    path,
                    format!(
                        "modelDescription.xml: variable {} has no type element",
                        v.name
                    ),
                ));
            }
        }

        let (platform, suffix) = PLATFORM;
        let relative = format!(
            "binaries/{platform}/{}{suffix}",
            co_simulation.model_identifier
        );
        let library_path = dir.path().join(&relative);
        if !library_path.is_file() {
            let mut present: Vec<String> = std::fs::read_dir(dir.path().join("binaries"))
                .map(|entries| {
                    entries
                        .filter_map(|e| e.ok())
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default();
            present.sort();
            let present = if present.is_empty() {
                "none".to_string()
            } else {
                present.join(", ")
            };
            return Err(Error::fmu(
                path,
                format!("no binary for this platform: {relative} is not in the archive (platforms present: {present})"),
            ));
        }
        // SAFETY: loading a library runs its initialisers; that is what
        // importing an FMU means. The symbols are typed by the standard.
        let library = unsafe { libloading::Library::new(&library_path) }
            .map_err(|e| Error::fmu(path, format!("cannot load {relative}: {e}")))?;
        // SAFETY: an FMI 2.0 library by the FMU's own declaration; the
        // table keeps no pointer past the library (Fmu holds both).
        let functions = unsafe { Functions::resolve(&library, path, &relative) }?;

        // SAFETY: both return a static NUL-terminated string.
        let version = unsafe { c_text((functions.get_version)()) };
        if version != fmi2::c_api::VERSION {
            return Err(Error::fmu(
                path,
                format!("fmi2GetVersion returned '{version}', expected '2.0'"),
            ));
        }
        // SAFETY: as for fmi2GetVersion above.
        let platform_types = unsafe { c_text((functions.get_types_platform)()) };
        if platform_types != fmi2::c_api::TYPES_PLATFORM {
            return Err(Error::fmu(
                path,
                format!("fmi2GetTypesPlatform returned '{platform_types}', expected 'default'"),
            ));
        }

        let by_name = description
            .model_variables
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        let feedthrough = feedthrough_table(path, &description)?;
        let resource_uri = file_uri(&dir.path().join("resources"));
        Ok(Self {
            path: path.to_path_buf(),
            description,
            co_simulation,
            resource_uri,
            functions,
            _library: library,
            dir,
            by_name,
            feedthrough,
        })
    }

    pub fn functions(&self) -> &Functions {
        &self.functions
    }

    pub fn model_identifier(&self) -> &str {
        &self.co_simulation.model_identifier
    }

    /// The folder the FMU was unzipped into (removed when the Fmu drops).
    pub fn extracted_dir(&self) -> &Path {
        self.dir.path()
    }

    /// A variable and its index in ModelVariables.
    pub fn variable(&self, name: &str) -> Option<(usize, &ScalarVariable)> {
        self.by_name
            .get(name)
            .map(|&i| (i, &self.description.model_variables.variables[i]))
    }

    pub fn variables(&self) -> &[ScalarVariable] {
        &self.description.model_variables.variables
    }

    /// The inputs (variable indices) that output `index` depends on
    /// directly; empty for an output without feedthrough, `None` if the
    /// variable is no output.
    pub fn direct_dependencies(&self, index: usize) -> Option<&[usize]> {
        self.feedthrough.get(index).and_then(|d| d.as_deref())
    }

    /// Does input `index` reach some output directly?
    pub fn input_feeds_through(&self, index: usize) -> bool {
        self.feedthrough
            .iter()
            .flatten()
            .any(|deps| deps.contains(&index))
    }
}

/// Output -> direct input dependencies, from `<ModelStructure><Outputs>`.
/// The standard: `dependencies` absent = depends on all inputs (and
/// states); `dependencies=""` = depends on none. An output not listed in
/// ModelStructure (an invalid description) is treated as depending on all
/// inputs, the safe assumption.
fn feedthrough_table(path: &Path, md: &ModelDescription) -> Result<Vec<Option<Vec<usize>>>, Error> {
    let vars = &md.model_variables.variables;
    let inputs: Vec<usize> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Input)
        .collect();
    let mut table: Vec<Option<Vec<usize>>> = vars
        .iter()
        .map(|v| (v.causality == Causality::Output).then(|| inputs.clone()))
        .collect();
    if let Some(outputs) = &md.model_structure.outputs {
        for unknown in &outputs.unknowns {
            let i = unknown.index as usize;
            if i == 0 || i > vars.len() || vars[i - 1].causality != Causality::Output {
                return Err(Error::fmu(
                    path,
                    format!("modelDescription.xml: ModelStructure/Outputs lists index {i}, which is not an output"),
                ));
            }
            let deps = match unknown.dependency_indices() {
                None => inputs.clone(),
                Some(Err(e)) => {
                    return Err(Error::fmu(
                        path,
                        format!("modelDescription.xml: output {}: {e}", vars[i - 1].name),
                    ))
                }
                // Dependencies on states and other knowns do not matter to
                // the master: keep the inputs.
                Some(Ok(list)) => list
                    .into_iter()
                    .map(|d| d as usize - 1)
                    .filter(|d| {
                        vars.get(*d)
                            .is_some_and(|v| v.causality == Causality::Input)
                    })
                    .collect(),
            };
            table[i - 1] = Some(deps);
        }
    }
    Ok(table)
}

/// # Safety
/// `p` is NULL or a NUL-terminated string.
unsafe fn c_text(p: *const c_char) -> String {
    if p.is_null() {
        "(NULL)".to_string()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// `file:///...` with the characters outside RFC 3986's unreserved set and
/// `/` percent-encoded.
fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            uri.push(b as char);
        } else {
            uri += &format!("%{b:02X}");
        }
    }
    uri
}

/// The FMI type of a variable (checked present when the FMU was opened).
pub fn kind_of(v: &ScalarVariable) -> VariableKind {
    v.kind().expect("checked in Fmu::open")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_are_percent_encoded() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/résumé")),
            "file:///tmp/a%20b/r%C3%A9sum%C3%A9"
        );
    }
}
