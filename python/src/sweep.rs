//! `sweep`: the sweep library (`pneutronic_sweep`, the code of `pneutronic
//! sweep`) from Python. Locally its rayon pool runs every index; for Dask,
//! the spec's system and FMUs are packed as one `.ssp` that each worker
//! runs its chunk of indices from, needing nothing but this package.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::PyBytes;

use pneutronic::system::write::{to_ssd, write_ssp};
use pneutronic::Error;
use pneutronic_sweep::{run_indices, summarise, Row, Spec, Status, Table};

/// A row as Python sees it: `(index, status, reason, time_reached,
/// [(parameter, value)], [(figure, value or None)])`; plain values both
/// ways, so that every float crosses exactly.
pub type PyRow = (
    u64,
    String,
    Option<String>,
    Option<f64>,
    Vec<(String, f64)>,
    Vec<(String, Option<f64>)>,
);

fn to_py_row(r: Row) -> PyRow {
    (
        r.index,
        r.status.name().to_string(),
        r.reason,
        r.time_reached,
        r.parameters,
        r.figures,
    )
}

fn from_py_row(r: PyRow) -> Result<Row, Error> {
    let (index, status, reason, time_reached, parameters, figures) = r;
    let status = Status::parse(&status)
        .ok_or_else(|| Error::system(format!("sweep row {index}: unknown status '{status}'")))?;
    Ok(Row {
        index,
        status,
        reason,
        time_reached,
        parameters,
        figures,
    })
}

/// The spec, checked against the FMUs before anything runs (as the CLI
/// does).
fn checked_spec(text: &str, base_dir: &Path) -> Result<Spec, Error> {
    let spec = Spec::from_toml_str(text, base_dir)?;
    spec.check()?;
    Ok(spec)
}

/// The name of the packed system inside a worker's folder.
const PACKED_SYSTEM: &str = "system.ssp";

/// What every worker gets: the spec as TOML that names the packed system
/// (its scenario already bound in it, its FMUs inside), and the `.ssp`.
pub fn pack(spec_text: &str, base_dir: &Path) -> Result<(String, Vec<u8>, u64), Error> {
    let spec = checked_spec(spec_text, base_dir)?;
    let worker_spec = worker_toml(spec_text, &spec)?;
    // Each FMU once, as resources/<file name> (sources may be paths
    // outside the system's folder, which an archive cannot hold).
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    let mut sources: Vec<String> = Vec::new();
    for c in &spec.system.components {
        let path = spec.system.resolve_source(c, Some(&spec.fmu_dir))?;
        let name = match files.iter().find(|(_, p)| *p == path) {
            Some((name, _)) => name.clone(),
            None => {
                let file = path
                    .file_name()
                    .map_or("fmu.fmu".into(), |n| n.to_string_lossy().into_owned());
                let mut name = format!("resources/{file}");
                if files.iter().any(|(n, _)| *n == name) {
                    name = format!("resources/{}-{file}", files.len());
                }
                files.push((name.clone(), path));
                name
            }
        };
        sources.push(name);
    }
    let (samples, system) = (spec.samples, spec.system);
    // The spec was just read: nothing else holds its system.
    let mut system = std::sync::Arc::try_unwrap(system)
        .map_err(|_| Error::system("sweep: the spec's system is shared; cannot pack it"))?;
    for (component, source) in system.components.iter_mut().zip(sources) {
        component.source = source;
    }
    let dir = tempfile::tempdir()
        .map_err(|e| Error::system(format!("sweep: a temporary folder: {e}")))?;
    let ssp = dir.path().join(PACKED_SYSTEM);
    let refs: Vec<(String, &Path)> = files
        .iter()
        .map(|(n, p)| (n.clone(), p.as_path()))
        .collect();
    write_ssp(&ssp, &to_ssd(&system), &refs)?;
    let bytes = std::fs::read(&ssp).map_err(|e| Error::io(&ssp, e))?;
    Ok((worker_spec, bytes, samples))
}

/// The spec text with the packed system instead of its own, no scenario
/// (bound in the archive already), and the figures as the spec resolved
/// them (the default depends on the system).
fn worker_toml(spec_text: &str, spec: &Spec) -> Result<String, Error> {
    let mut table: toml::Table = spec_text
        .parse()
        .map_err(|e| Error::system(format!("sweep spec: {e}")))?;
    for key in ["system", "scenario", "fmu_dir"] {
        table.remove(key);
    }
    table.insert("system".into(), PACKED_SYSTEM.into());
    let figures = table
        .entry("figures")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let Some(f) = figures.as_table_mut() {
        f.insert("positioning".into(), spec.figures.positioning.into());
    }
    Ok(table.to_string())
}

/// Run `indices` of a packed sweep (on a Dask worker) on one thread.
pub fn run_packed(worker_toml: &str, ssp: &[u8], indices: &[u64]) -> Result<Vec<Row>, Error> {
    let dir = tempfile::tempdir()
        .map_err(|e| Error::system(format!("sweep: a temporary folder: {e}")))?;
    let path = dir.path().join(PACKED_SYSTEM);
    std::fs::write(&path, ssp).map_err(|e| Error::io(&path, e))?;
    let spec = Spec::from_toml_str(worker_toml, dir.path())?;
    run_indices(&spec, indices, 1, |_| ControlFlow::Continue(()))
}

/// The whole sweep here, on `jobs` threads (0: one per core).
pub fn run_local(spec_text: &str, base_dir: &Path, jobs: usize) -> Result<Vec<Row>, Error> {
    let spec = checked_spec(spec_text, base_dir)?;
    let indices: Vec<u64> = (0..spec.samples).collect();
    run_indices(&spec, &indices, jobs, |_| ControlFlow::Continue(()))
}

/// sweep.csv, sweep.parquet and sweep.json in `dir`, as the CLI writes them.
pub fn write_outputs(
    spec_text: &str,
    base_dir: &Path,
    rows: Vec<Row>,
    dir: &Path,
) -> Result<(), Error> {
    let spec = Spec::from_toml_str(spec_text, base_dir)?;
    let table = Table::with_rows(&spec, rows);
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    table.write_csv(&dir.join("sweep.csv"))?;
    table.write_parquet(&dir.join("sweep.parquet"))?;
    summarise(&table.rows).write(&dir.join("sweep.json"))
}

fn rows_of(rows: Vec<PyRow>) -> Result<Vec<Row>, Error> {
    rows.into_iter().map(from_py_row).collect()
}

#[pyfunction]
pub fn sweep_local(
    py: Python<'_>,
    spec: String,
    base_dir: PathBuf,
    jobs: usize,
) -> PyResult<Vec<PyRow>> {
    let rows = py
        .detach(|| run_local(&spec, &base_dir, jobs))
        .map_err(crate::to_py)?;
    Ok(rows.into_iter().map(to_py_row).collect())
}

#[pyfunction]
pub fn sweep_pack(
    py: Python<'_>,
    spec: String,
    base_dir: PathBuf,
) -> PyResult<(String, Py<PyBytes>, u64)> {
    let (toml, ssp, samples) = py.detach(|| pack(&spec, &base_dir)).map_err(crate::to_py)?;
    Ok((toml, PyBytes::new(py, &ssp).unbind(), samples))
}

#[pyfunction]
pub fn sweep_chunk(
    py: Python<'_>,
    worker_spec: String,
    ssp: Vec<u8>,
    indices: Vec<u64>,
) -> PyResult<Vec<PyRow>> {
    let rows = py
        .detach(|| run_packed(&worker_spec, &ssp, &indices))
        .map_err(crate::to_py)?;
    Ok(rows.into_iter().map(to_py_row).collect())
}

#[pyfunction]
pub fn sweep_write(
    py: Python<'_>,
    spec: String,
    base_dir: PathBuf,
    rows: Vec<PyRow>,
    output_dir: PathBuf,
) -> PyResult<()> {
    let rows = rows_of(rows).map_err(crate::to_py)?;
    py.detach(|| write_outputs(&spec, &base_dir, rows, &output_dir))
        .map_err(crate::to_py)
}

#[pyfunction]
pub fn sweep_columns(
    py: Python<'_>,
    spec: String,
    base_dir: PathBuf,
) -> PyResult<(Vec<String>, Vec<String>)> {
    let spec = py
        .detach(|| Spec::from_toml_str(&spec, &base_dir))
        .map_err(crate::to_py)?;
    Ok((spec.parameter_names(), spec.figure_names()))
}
