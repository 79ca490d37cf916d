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
use crate::model::{InitialDependencies, Model};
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

/// The variables of `M` in `<ModelVariables>` order (by value reference):
/// its own, and for model exchange the states it does not declare and
/// the derivatives, with for each derivative the state it belongs to.
fn all_variables<M: Model>() -> Vec<(&'static VariableSpec, Option<u32>)> {
    let mut vars: Vec<(&'static VariableSpec, Option<u32>)> =
        M::VARIABLES.iter().map(|v| (v, None)).collect();
    for s in M::CONTINUOUS_STATES {
        if let Some(added) = &s.added {
            vars.push((added, None));
        }
        vars.push((&s.derivative, Some(s.state)));
    }
    vars.sort_by_key(|(v, _)| v.value_reference);
    vars
}

/// `dependencies` from value references (1-based indices into `vars`).
fn index_list(vars: &[(&VariableSpec, Option<u32>)], vrs: &[u32]) -> String {
    let mut indices: Vec<usize> = vrs
        .iter()
        .filter_map(|vr| vars.iter().position(|(v, _)| v.value_reference == *vr))
        .map(|i| i + 1)
        .collect();
    indices.sort_unstable();
    indices.dedup();
    indices
        .iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// One `<Unknown>` at `index`: `deps` (value references) as its
/// `dependencies`, or none written (depends on all knowns). Each
/// dependency is "dependent", the kind that holds for any law; a stronger
/// one ("constant", "fixed", ...) would need a proof per model.
fn unknown(index: u32, deps: Option<&[u32]>, vars: &[(&VariableSpec, Option<u32>)]) -> md::Unknown {
    let dependencies = deps.map(|d| index_list(vars, d));
    let dependencies_kind = dependencies
        .as_deref()
        .filter(|d| !d.is_empty())
        .map(|d| vec!["dependent"; d.split(' ').count()].join(" "));
    md::Unknown {
        index,
        dependencies,
        dependencies_kind,
    }
}

/// The description of `M`, without its GUID yet.
fn build<M: Model>() -> Result<md::ModelDescription, String> {
    let model_exchange = Instance::<M>::offers_model_exchange();
    let n_states = Instance::<M>::number_of_states();
    if n_states != M::CONTINUOUS_STATES.len() {
        return Err(format!(
            "{} has {n_states} continuous states for model exchange but CONTINUOUS_STATES names {}",
            M::MODEL_IDENTIFIER,
            M::CONTINUOUS_STATES.len()
        ));
    }
    let vars = all_variables::<M>();
    // The derive sorts the table and refuses duplicates; a hand-written
    // table, or an added variable, must keep that too, or lookups by value
    // reference would miss.
    for pair in vars.windows(2) {
        if pair[0].0.value_reference >= pair[1].0.value_reference {
            return Err(format!(
                "variables '{}' (value reference {}) and '{}' ({}) are not in increasing value-reference order",
                pair[0].0.name, pair[0].0.value_reference, pair[1].0.name, pair[1].0.value_reference
            ));
        }
    }
    let mut units: Vec<md::Unit> = Vec::new();
    for u in vars.iter().filter_map(|(v, _)| v.unit) {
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
    let index = |vr: u32| {
        vars.iter()
            .position(|(v, _)| v.value_reference == vr)
            .map_or(0, |i| i as u32 + 1)
    };
    let state_vrs: Vec<u32> = M::CONTINUOUS_STATES.iter().map(|s| s.state).collect();
    // An output depends on the inputs it names, and (for a host that
    // integrates the states) on the states: on itself if it is one, else
    // on all of them, the safe assumption. A discrete output changes only
    // at events, so between them it depends on no state.
    let outputs: Vec<md::Unknown> = vars
        .iter()
        .filter(|(v, _)| v.causality == md::Causality::Output)
        .map(|(v, _)| {
            let mut deps: Vec<u32> = v.depends_on.to_vec();
            if v.kind == Kind::Real {
                if state_vrs.contains(&v.value_reference) {
                    deps.push(v.value_reference);
                } else {
                    deps.extend(&state_vrs);
                }
            }
            unknown(index(v.value_reference), Some(&deps), &vars)
        })
        .collect();
    let derivatives: Vec<md::Unknown> = M::CONTINUOUS_STATES
        .iter()
        .map(|s| unknown(index(s.derivative.value_reference), s.depends_on, &vars))
        .collect();
    // The knowns of initialization that `ParametersAnd` stands for.
    let exact_parameters: Vec<u32> = vars
        .iter()
        .filter(|(v, _)| {
            v.causality == md::Causality::Parameter
                && matches!(v.initial, None | Some(md::Initial::Exact))
        })
        .map(|(v, _)| v.value_reference)
        .collect();
    // Outputs, calculated parameters, states and derivatives computed
    // during initialization.
    let initial_unknowns: Vec<md::Unknown> = vars
        .iter()
        .filter(|(v, _)| {
            matches!(
                v.causality,
                md::Causality::Output | md::Causality::CalculatedParameter | md::Causality::Local
            ) && matches!(
                v.initial,
                Some(md::Initial::Approx) | Some(md::Initial::Calculated)
            ) && (v.causality != md::Causality::Local
                || Instance::<M>::me_variable(v.value_reference).is_some()
                || state_vrs.contains(&v.value_reference))
        })
        .map(|(v, _)| {
            let deps = M::initial_dependencies(v.value_reference).map(|d| match d {
                InitialDependencies::ParametersAnd(others) => exact_parameters
                    .iter()
                    .chain(others)
                    .copied()
                    .collect::<Vec<u32>>(),
                InitialDependencies::Only(knowns) => knowns.to_vec(),
            });
            unknown(index(v.value_reference), deps.as_deref(), &vars)
        })
        .collect();
    let scalar = |(v, derivative_of): &(&VariableSpec, Option<u32>)| {
        let mut sv = scalar_variable(v);
        if let (Some(real), Some(state)) = (sv.real.as_mut(), derivative_of) {
            real.derivative = Some(index(*state));
        }
        sv
    };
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
            provides_directional_derivative: Instance::<M>::provides_directional_derivative(),
        }),
        model_exchange: model_exchange.then(|| md::ModelExchange {
            model_identifier: M::MODEL_IDENTIFIER.into(),
            needs_execution_tool: false,
            // fmi2CompletedIntegratorStep does nothing: no step events.
            completed_integrator_step_not_needed: true,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: Instance::<M>::provides_directional_derivative(),
        }),
        number_of_event_indicators: model_exchange
            .then(|| Instance::<M>::number_of_event_indicators() as u32),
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
            variables: vars.iter().map(scalar).collect(),
        },
        model_structure: md::ModelStructure {
            outputs: (!outputs.is_empty()).then_some(md::UnknownList { unknowns: outputs }),
            derivatives: (!derivatives.is_empty()).then_some(md::UnknownList {
                unknowns: derivatives,
            }),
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

/// The XML of `description` (its GUID set), from `unsigned`, the same
/// description written with an empty GUID: the GUID put into its one
/// empty `guid` attribute instead of serializing it all again. Every FMU
/// instance pays this once per process, at its first fmi2Instantiate,
/// and the serializer is most of it. A GUID is hex digits, dashes and
/// braces: nothing to escape.
fn signed(unsigned: &str, description: &md::ModelDescription) -> Result<String, String> {
    const EMPTY: &str = " guid=\"\"";
    if unsigned.matches(EMPTY).count() == 1 {
        Ok(unsigned.replacen(EMPTY, &format!(" guid=\"{}\"", description.guid), 1))
    } else {
        // Another attribute left empty with the same name cannot be told
        // apart: serialize again.
        description.to_xml().map_err(|e| e.to_string())
    }
}

/// The complete description of `M`, with its GUID.
pub fn describe<M: Model>() -> Result<Described, String> {
    let mut description = build::<M>()?;
    let unsigned = description.to_xml().map_err(|e| e.to_string())?;
    description.guid = guid_of(&unsigned);
    let xml = signed(&unsigned, &description)?;
    let xml_c = CString::new(xml.clone()).map_err(|_| "description contains NUL".to_string())?;
    let guid = description.guid.clone();
    Ok(Described {
        description,
        xml,
        xml_c,
        guid,
    })
}
