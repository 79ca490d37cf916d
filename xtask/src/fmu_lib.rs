//! Asking a built FMU library for its own modelDescription.xml.
//!
//! The export layer generates the XML (GUID included) inside the library,
//! and exports it as `fmu_export_model_description`. Packaging takes the XML
//! from the very binary that goes into the FMU, so the two cannot disagree.

use anyhow::{bail, Context, Result};
use std::ffi::CStr;
use std::os::raw::c_char;
use std::path::Path;

/// The C symbol every FMU library exports for packaging.
const SYMBOL: &str = "fmu_export_model_description";

/// `unsafe extern "C" fn() -> *const c_char`: returns a NUL-terminated UTF-8
/// string with static lifetime, which the caller must not free.
type DescribeFn = unsafe extern "C" fn() -> *const c_char;

/// Loads the library at `path`, calls its `fmu_export_model_description`
/// and returns a copy of the XML.
pub fn model_description(path: &Path) -> Result<String> {
    if !path.is_file() {
        bail!("built library {} does not exist", path.display());
    }
    let library = open(path)?;
    // SAFETY: the export layer defines this symbol with exactly the
    // signature of `DescribeFn`; it is the contract of this symbol name.
    let describe = unsafe { library.get::<DescribeFn>(SYMBOL.as_bytes()) }.with_context(|| {
        format!(
            "{} does not export `{SYMBOL}`: is the crate built on the fmu-export layer?",
            path.display()
        )
    })?;
    // SAFETY: see above; the function takes no arguments and returns a
    // pointer to static data (or null, which we check).
    let ptr = unsafe { describe() };
    if ptr.is_null() {
        bail!("`{SYMBOL}` of {} returned a null pointer", path.display());
    }
    // SAFETY: non-null, NUL-terminated and static by the symbol's contract;
    // we copy it out before the library is unloaded at the end of scope.
    let xml = unsafe { CStr::from_ptr(ptr) }
        .to_str()
        .with_context(|| format!("`{SYMBOL}` of {} returned invalid UTF-8", path.display()))?
        .to_owned();
    Ok(xml)
}

/// Refuses a library that lacks any of the 44 fmi2 functions (34 common and
/// co-simulation, 10 model exchange: `export_fmu!` defines them all): a shell crate
/// that forgot `export_fmu!`, or a linker that dropped a symbol, would
/// otherwise ship an FMU that every host rejects.
pub fn check_fmi2_exports(path: &Path) -> Result<()> {
    let library = open(path)?;
    let missing: Vec<&str> = fmi2::c_api::COSIMULATION_FUNCTIONS
        .iter()
        .chain(&fmi2::c_api::MODEL_EXCHANGE_FUNCTIONS)
        .copied()
        // SAFETY: only looks the symbol up; the pointer (typed as an
        // opaque data address) is neither called nor dereferenced.
        .filter(|name| unsafe { library.get::<*const ()>(name.as_bytes()) }.is_err())
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} does not export {} of the 44 fmi2 functions: {}",
            path.display(),
            missing.len(),
            missing.join(", ")
        );
    }
    Ok(())
}

/// Opens with `RTLD_NOW`, not libloading's default `RTLD_LAZY`, so that a
/// library with an unresolvable symbol fails here, at packaging time, and
/// not in an importer halfway through a simulation.
#[cfg(unix)]
fn open(path: &Path) -> Result<libloading::Library> {
    use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
    // SAFETY: loading runs the library's initialisers; it is our own FMU,
    // just built from this workspace.
    let library = unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
        .with_context(|| format!("could not load {}", path.display()))?;
    Ok(library.into())
}

#[cfg(not(unix))]
fn open(_path: &Path) -> Result<libloading::Library> {
    bail!("packaging FMUs is supported on Linux only (binaries/linux64)")
}
