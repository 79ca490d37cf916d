//! The modelDescription.xml of a model, generated from its variable table.
//!
//! The GUID is a hash of the description written with an empty GUID: it
//! changes whenever anything a host can see changes, and two builds of the
//! same description agree.

use std::ffi::CString;

use fmi2::model_description as md;
use sha2::{Digest, Sha256};

use crate::instance::Instance;
use crate::logger::LOG_CATEGORIES;
use crate::model::Model;
use crate::variables::{Kind, Value, VariableSpec};

/// A generated description: the XML (also as a C string, for the symbol
/// `fmu_export_model_description`) and its GUID.
pub struct Described {
    pub description: md::ModelDescription,
    pub xml: String,
    pub xml_c: CString,
    pub guid: String,
}

fn scalar_variable(v: &VariableSpec) -> md::ScalarVariable {
    let mut sv = md::ScalarVariable {
        name: v.name.to_string(),
        value_reference: v.value_reference,
        description: (!v.description.is_empty()).then(|| v.description.to_string()),
        causality: v.causality,
        variability: v.variability,
        initial: v.initial,
        real: None,
        integer: None,
        boolean: None,
        string: None,
        enumeration: None,
    };
    match v.kind {
        Kind::Real => {
            sv.real = Some(md::RealType {
                unit: v.unit.map(str::to_string),
                min: v.min,
                max: v.max,
                start: match v.start {
                    Some(Value::Real(x)) => Some(x),
                    _ => None,
                },
                ..Default::default()
            })
        }
        Kind::Integer => {
            sv.integer = Some(md::IntegerType {
                min: v.min.map(|x| x as i32),
                max: v.max.map(|x| x as i32),
                start: match v.start {
                    Some(Value::Integer(x)) => Some(x),
                    _ => None,
                },
                ..Default::default()
            })
        }
        Kind::Boolean => {
            sv.boolean = Some(md::BooleanType {
                start: match v.start {
                    Some(Value::Boolean(x)) => Some(x),
                    _ => None,
                },
                ..Default::default()
            })
        }
    }
    sv
}

/// The description of `M`, without its GUID yet.
fn build<M: Model>() -> Result<md::ModelDescription, String> {
    let vars = M::VARIABLES;
    // The derive sorts the table and refuses duplicates; a hand-written
    // table must keep that too, or lookups by value reference would miss.
    for pair in vars.windows(2) {
        if pair[0].value_reference >= pair[1].value_reference {
            return Err(format!(
                "variables '{}' (value reference {}) and '{}' ({}) are not in increasing value-reference order",
                pair[0].name, pair[0].value_reference, pair[1].name, pair[1].value_reference
            ));
        }
    }
    let mut units: Vec<md::Unit> = Vec::new();
    for u in vars.iter().filter_map(|v| v.unit) {
        if units.iter().any(|x| x.name == u) {
            continue;
        }
        let base = fmi2::units::base_unit(u)
            .ok_or_else(|| format!("unit '{u}' is not in fmi2::units (interfaces are SI)"))?;
        units.push(md::Unit {
            name: u.to_string(),
            base_unit: Some(base),
        });
    }
    // <ModelStructure> names a variable by its 1-based position in
    // <ModelVariables>, not by its value reference.
    let index = |vr: u32| M::position(vr).map_or(0, |i| i as u32 + 1);
    let outputs: Vec<md::Unknown> = vars
        .iter()
        .filter(|v| v.causality == md::Causality::Output)
        .map(|v| md::Unknown {
            index: index(v.value_reference),
            dependencies: Some(
                v.depends_on
                    .iter()
                    .map(|d| index(*d).to_string())
                    .collect::<Vec<_>>()
                    .join(" "),
            ),
        })
        .collect();
    // Outputs and calculated parameters computed during initialization.
    let initial_unknowns: Vec<md::Unknown> = vars
        .iter()
        .filter(|v| {
            matches!(
                v.causality,
                md::Causality::Output | md::Causality::CalculatedParameter
            ) && matches!(
                v.initial,
                Some(md::Initial::Approx) | Some(md::Initial::Calculated)
            )
        })
        .map(|v| md::Unknown {
            index: index(v.value_reference),
            dependencies: None,
        })
        .collect();
    let de = M::DEFAULT_EXPERIMENT;
    Ok(md::ModelDescription {
        fmi_version: "2.0".into(),
        model_name: M::MODEL_NAME.into(),
        guid: String::new(),
        description: (!M::DESCRIPTION.is_empty()).then(|| M::DESCRIPTION.to_string()),
        version: Some(env!("CARGO_PKG_VERSION").into()),
        generation_tool: Some(concat!("pneutronic fmu-export ", env!("CARGO_PKG_VERSION")).into()),
        variable_naming_convention: Some("flat".into()),
        co_simulation: Some(md::CoSimulation {
            model_identifier: M::MODEL_IDENTIFIER.into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: Instance::<M>::can_interpolate_inputs(),
            max_output_derivative_order: M::MAX_OUTPUT_DERIVATIVE_ORDER,
            can_run_asynchronuously: false,
            // No globals: instances are independent.
            can_be_instantiated_only_once_per_process: false,
            // Rust's allocator is used, never the host's.
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }),
        unit_definitions: (!units.is_empty()).then_some(md::UnitDefinitions { units }),
        log_categories: Some(md::LogCategories {
            categories: LOG_CATEGORIES
                .iter()
                .map(|(n, d)| md::Category {
                    name: n.to_string(),
                    description: Some(d.to_string()),
                })
                .collect(),
        }),
        default_experiment: Some(md::DefaultExperiment {
            start_time: de.start_time,
            stop_time: de.stop_time,
            tolerance: de.tolerance,
            step_size: de.step_size,
        }),
        model_variables: md::ModelVariables {
            variables: vars.iter().map(scalar_variable).collect(),
        },
        model_structure: md::ModelStructure {
            outputs: (!outputs.is_empty()).then_some(md::UnknownList { unknowns: outputs }),
            derivatives: None,
            initial_unknowns: (!initial_unknowns.is_empty()).then_some(md::UnknownList {
                unknowns: initial_unknowns,
            }),
        },
        ..Default::default()
    })
}

/// `{8-4-4-4-12}` hex from the first 16 bytes of a SHA-256.
fn guid_of(xml: &str) -> String {
    let h = Sha256::digest(xml.as_bytes());
    let x: String = h[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

/// The complete description of `M`, with its GUID.
pub fn describe<M: Model>() -> Result<Described, String> {
    let mut description = build::<M>()?;
    let unsigned = description.to_xml().map_err(|e| e.to_string())?;
    description.guid = guid_of(&unsigned);
    let xml = description.to_xml().map_err(|e| e.to_string())?;
    let xml_c = CString::new(xml.clone()).map_err(|_| "description contains NUL".to_string())?;
    let guid = description.guid.clone();
    Ok(Described {
        description,
        xml,
        xml_c,
        guid,
    })
}
