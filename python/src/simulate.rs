//! `simulate`: one run through `pneutronic_paper::run`, the code path of
//! `pneutronic run`, with the recorded variables kept in memory.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyBytes;

use pneutronic::observer::records::{Column, Records};
use pneutronic::{Algorithm, Error, RunOptions};
use pneutronic_paper::run::RunRequest;
use pneutronic_paper::Scenario;

/// What a run gives Python: the records and summary.json as text, and
/// the master's error if the run stopped on one (the rows before it kept).
pub struct Simulated {
    pub records: Records,
    pub summary_json: String,
    pub error: Option<String>,
}

/// The options of `simulate` as `pneutronic run` has them.
#[derive(Debug, Clone, Default)]
pub struct Request {
    pub system: Option<PathBuf>,
    pub stop_time: Option<f64>,
    pub step: Option<f64>,
    /// `instance.variable` = value text, as `--set` takes them.
    pub sets: Vec<(String, String)>,
    pub algorithm: Option<String>,
    pub record: Vec<String>,
    pub scenario: Option<String>,
    pub fmu_dir: Option<PathBuf>,
    pub output_dir: Option<PathBuf>,
}

/// Run `request`. An error before the run is `Err`; a run that stops on
/// an error keeps its rows and summary, with the error beside them.
pub fn run(request: Request) -> Result<Simulated, Error> {
    let algorithm = request
        .algorithm
        .as_deref()
        .map(|name| {
            Algorithm::parse(name).ok_or_else(|| {
                Error::system(format!(
                    "algorithm '{name}': expected one of {}",
                    Algorithm::ALL.map(Algorithm::name).join(", ")
                ))
            })
        })
        .transpose()?;
    let scenario = request
        .scenario
        .as_deref()
        .map(|name| {
            Scenario::parse(name).ok_or_else(|| {
                Error::system(format!(
                    "scenario '{name}': expected one of {}",
                    Scenario::ALL.map(Scenario::name).join(", ")
                ))
            })
        })
        .transpose()?;
    let options = RunOptions {
        stop_time: request.stop_time,
        step_size: request.step,
        algorithm,
        sets: request.sets,
        record: (!request.record.is_empty()).then_some(request.record),
        fmu_dir: request.fmu_dir,
        output_dir: request.output_dir,
        ..Default::default()
    };
    let mut prepared = RunRequest {
        system: request.system,
        scenario,
        options,
    }
    .prepare()?;
    prepared.sim.keep_records();
    let finished = prepared.run();
    let outcome = finished.outcome;
    let error = match (&outcome.error, finished.paper) {
        (Some(e), _) => Some(e.to_string()),
        (None, Some(Err(e))) => Some(format!("the paper layer: {e}")),
        (None, _) => None,
    };
    let summary_json = serde_json::to_string(&outcome.summary)
        .map_err(|e| Error::system(format!("summary: {e}")))?;
    Ok(Simulated {
        records: outcome.records.unwrap_or_default(),
        summary_json,
        error,
    })
}

/// Native-endian bytes of a slice of plain numbers.
fn bytes_of<T: Copy>(values: &[T], to_ne: impl Fn(T) -> Vec<u8>) -> Vec<u8> {
    values.iter().flat_map(|&v| to_ne(v)).collect()
}

/// `(time, [(name, kind, data)], summary_json)`: `time` and each Real
/// column as float64 bytes, Integers as int32, Booleans as one byte each
/// (0 / 1, NumPy's bool), Strings as a list of str; the error the run
/// stopped on, if any.
type Native = (
    Py<PyAny>,
    Vec<(String, &'static str, Py<PyAny>)>,
    String,
    Option<String>,
);

#[pyfunction]
#[pyo3(signature = (system, stop_time, step, sets, algorithm, record, scenario, fmu_dir, output_dir))]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    system: Option<PathBuf>,
    stop_time: Option<f64>,
    step: Option<f64>,
    sets: Vec<(String, String)>,
    algorithm: Option<String>,
    record: Vec<String>,
    scenario: Option<String>,
    fmu_dir: Option<PathBuf>,
    output_dir: Option<PathBuf>,
) -> PyResult<Native> {
    let request = Request {
        system,
        stop_time,
        step,
        sets,
        algorithm,
        record,
        scenario,
        fmu_dir,
        output_dir,
    };
    let simulated = py.detach(|| run(request)).map_err(crate::to_py)?;
    let records = simulated.records;
    let time = PyBytes::new(
        py,
        &bytes_of(&records.time, |x: f64| x.to_ne_bytes().to_vec()),
    );
    let mut columns = Vec::with_capacity(records.columns.len());
    for (name, column) in records.columns.into_iter().zip(records.values) {
        let (kind, data): (&str, Py<PyAny>) = match column {
            Column::Real(v) => (
                "f8",
                PyBytes::new(py, &bytes_of(&v, |x: f64| x.to_ne_bytes().to_vec()))
                    .into_any()
                    .unbind(),
            ),
            Column::Integer(v) => (
                "i4",
                PyBytes::new(py, &bytes_of(&v, |x: i32| x.to_ne_bytes().to_vec()))
                    .into_any()
                    .unbind(),
            ),
            Column::Boolean(v) => (
                "?",
                PyBytes::new(py, &v.iter().map(|&b| b as u8).collect::<Vec<_>>())
                    .into_any()
                    .unbind(),
            ),
            Column::Text(v) => ("str", v.into_pyobject(py)?.into_any().unbind()),
        };
        columns.push((name, kind, data));
    }
    Ok((
        time.into_any().unbind(),
        columns,
        simulated.summary_json,
        simulated.error,
    ))
}
