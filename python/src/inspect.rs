//! `inspect`: what `pneutronic inspect` prints about an FMU, as data.

use std::path::PathBuf;

use pyo3::prelude::*;
use serde_json::{json, Value};

use pneutronic::{Error, Fmu};

/// An attribute value as modelDescription.xml spells it
/// (`calculatedParameter`): the enum's name with a lower-case first letter.
fn fmi_spelling(value: &impl std::fmt::Debug) -> String {
    let name = format!("{value:?}");
    let mut chars = name.chars();
    chars.next().map_or_else(String::new, |first| {
        first.to_lowercase().chain(chars).collect()
    })
}

/// The FMU's description, capabilities and variables.
pub fn describe(path: &std::path::Path) -> Result<Value, Error> {
    let fmu = Fmu::open(path)?;
    let md = &fmu.description;
    let cs = &fmu.co_simulation;
    let variables: Vec<Value> = fmu
        .variables()
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let (ty, unit, start, min, max) = if let Some(r) = &v.real {
                (
                    "Real",
                    r.unit.clone(),
                    r.start.map(Value::from),
                    r.min,
                    r.max,
                )
            } else if let Some(r) = &v.integer {
                ("Integer", None, r.start.map(Value::from), None, None)
            } else if let Some(r) = &v.boolean {
                ("Boolean", None, r.start.map(Value::from), None, None)
            } else if let Some(r) = &v.string {
                ("String", None, r.start.clone().map(Value::from), None, None)
            } else if let Some(r) = &v.enumeration {
                ("Enumeration", None, r.start.map(Value::from), None, None)
            } else {
                ("?", None, None, None, None)
            };
            let depends_on = fmu.direct_dependencies(i).map(|d| {
                d.iter()
                    .map(|&k| fmu.variables()[k].name.clone())
                    .collect::<Vec<_>>()
            });
            json!({
                "name": v.name,
                "value_reference": v.value_reference,
                "causality": fmi_spelling(&v.causality),
                "variability": fmi_spelling(&v.variability),
                "type": ty,
                "unit": unit,
                "start": start,
                "min": min,
                "max": max,
                "description": v.description,
                "depends_on": depends_on,
            })
        })
        .collect();
    let experiment = md.default_experiment.as_ref().map(|de| {
        json!({
            "start_time": de.start_time,
            "stop_time": de.stop_time,
            "step_size": de.step_size,
            "tolerance": de.tolerance,
        })
    });
    Ok(json!({
        "path": path.display().to_string(),
        "model_name": md.model_name,
        "fmi_version": md.fmi_version,
        "guid": md.guid,
        "generation_tool": md.generation_tool,
        "model_identifier": cs.model_identifier,
        "functions_resolved": pneutronic::import::SYMBOLS.len(),
        "cosimulation_functions": fmi2::c_api::COSIMULATION_FUNCTIONS.len(),
        "default_experiment": experiment,
        "capabilities": {
            "canHandleVariableCommunicationStepSize": cs.can_handle_variable_communication_step_size,
            "canInterpolateInputs": cs.can_interpolate_inputs,
            "canBeInstantiatedOnlyOncePerProcess": cs.can_be_instantiated_only_once_per_process,
            "canGetAndSetFMUstate": cs.can_get_and_set_fmu_state,
            "canSerializeFMUstate": cs.can_serialize_fmu_state,
            "providesDirectionalDerivative": cs.provides_directional_derivative,
            "needsExecutionTool": cs.needs_execution_tool,
            "maxOutputDerivativeOrder": cs.max_output_derivative_order,
        },
        "variables": variables,
    }))
}

/// The description as JSON text (the Python layer loads it).
#[pyfunction]
pub fn inspect(py: Python<'_>, fmu_path: PathBuf) -> PyResult<String> {
    let value = py.detach(|| describe(&fmu_path)).map_err(crate::to_py)?;
    Ok(value.to_string())
}
