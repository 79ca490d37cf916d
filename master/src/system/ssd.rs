//! Reading SSP 1.0: `SystemStructure.ssd`, parameter values (`.ssv`, inline
//! or external) and `.ssp` archives.
//!
//! Lenient like our modelDescription reader: quick-xml's serde matches
//! local names, so any namespace prefix (or none) is accepted, and unknown
//! elements and attributes are skipped. Only one level of system is
//! supported (components directly in the top system); the master settings
//! that SSP 1.0 has no attribute for (step size, algorithm, output
//! interval, step multiples) live in annotations of type
//! [`ANNOTATION_TYPE`].

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{
    Component, Connection, Connector, Experiment, LinearTransformation, ParameterValue,
    SystemDescription, Value,
};
use crate::Error;

/// The `type` of our `<ssc:Annotation>` elements.
pub const ANNOTATION_TYPE: &str = "org.pneutronic.master";

#[derive(Debug, Deserialize)]
struct Ssd {
    #[serde(rename = "@name", default)]
    name: String,
    #[serde(rename = "@version", default)]
    version: String,
    #[serde(rename = "System")]
    system: System,
    #[serde(rename = "DefaultExperiment", default)]
    default_experiment: Option<DefaultExperiment>,
}

#[derive(Debug, Deserialize)]
struct System {
    #[serde(rename = "@name", default)]
    name: String,
    #[serde(rename = "Elements", default)]
    elements: Option<Elements>,
    #[serde(rename = "Connections", default)]
    connections: Option<Connections>,
    #[serde(rename = "ParameterBindings", default)]
    parameter_bindings: Option<ParameterBindings>,
}

#[derive(Debug, Deserialize, Default)]
struct Elements {
    #[serde(rename = "Component", default)]
    components: Vec<SsdComponent>,
    #[serde(rename = "System", default)]
    systems: Vec<serde::de::IgnoredAny>,
    #[serde(rename = "SignalDictionaryReference", default)]
    dictionaries: Vec<serde::de::IgnoredAny>,
}

#[derive(Debug, Deserialize)]
struct SsdComponent {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@source")]
    source: String,
    #[serde(rename = "@type", default)]
    type_: Option<String>,
    #[serde(rename = "Connectors", default)]
    connectors: Option<Connectors>,
    #[serde(rename = "ParameterBindings", default)]
    parameter_bindings: Option<ParameterBindings>,
    #[serde(rename = "Annotations", default)]
    annotations: Option<Annotations>,
}

#[derive(Debug, Deserialize, Default)]
struct Connectors {
    #[serde(rename = "Connector", default)]
    connectors: Vec<SsdConnector>,
}

#[derive(Debug, Deserialize)]
struct SsdConnector {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@kind", default)]
    kind: String,
    #[serde(rename = "Real", default)]
    real: Option<RealType>,
    #[serde(rename = "Integer", default)]
    integer: Option<serde::de::IgnoredAny>,
    #[serde(rename = "Boolean", default)]
    boolean: Option<serde::de::IgnoredAny>,
    #[serde(rename = "String", default)]
    string: Option<serde::de::IgnoredAny>,
    #[serde(rename = "Enumeration", default)]
    enumeration: Option<serde::de::IgnoredAny>,
}

/// `<ssc:Real unit="..."/>` of a connector.
#[derive(Debug, Deserialize)]
struct RealType {
    #[serde(rename = "@unit", default)]
    unit: Option<String>,
}

#[derive(Debug, Deserialize, Default)]
struct Connections {
    #[serde(rename = "Connection", default)]
    connections: Vec<SsdConnection>,
}

#[derive(Debug, Deserialize)]
struct SsdConnection {
    #[serde(rename = "@startElement", default)]
    start_element: Option<String>,
    #[serde(rename = "@startConnector")]
    start_connector: String,
    #[serde(rename = "@endElement", default)]
    end_element: Option<String>,
    #[serde(rename = "@endConnector")]
    end_connector: String,
    #[serde(rename = "@suppressUnitConversion", default)]
    suppress_unit_conversion: Option<String>,
    #[serde(rename = "LinearTransformation", default)]
    linear: Option<SsdLinear>,
    #[serde(rename = "BooleanMappingTransformation", default)]
    boolean_mapping: Option<serde::de::IgnoredAny>,
    #[serde(rename = "IntegerMappingTransformation", default)]
    integer_mapping: Option<serde::de::IgnoredAny>,
    #[serde(rename = "EnumerationMappingTransformation", default)]
    enumeration_mapping: Option<serde::de::IgnoredAny>,
}

/// `<ssc:LinearTransformation factor="1" offset="0"/>` (the schema's
/// defaults).
#[derive(Debug, Deserialize)]
struct SsdLinear {
    #[serde(rename = "@factor", default)]
    factor: Option<f64>,
    #[serde(rename = "@offset", default)]
    offset: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
struct ParameterBindings {
    #[serde(rename = "ParameterBinding", default)]
    bindings: Vec<ParameterBinding>,
}

#[derive(Debug, Deserialize)]
struct ParameterBinding {
    #[serde(rename = "@source", default)]
    source: Option<String>,
    #[serde(rename = "@prefix", default)]
    prefix: Option<String>,
    #[serde(rename = "ParameterValues", default)]
    values: Option<ParameterValues>,
    #[serde(rename = "ParameterMapping", default)]
    mapping: Option<serde::de::IgnoredAny>,
}

#[derive(Debug, Deserialize)]
struct ParameterValues {
    #[serde(rename = "ParameterSet")]
    set: ParameterSet,
}

/// The root of an `.ssv` file, also found inline.
#[derive(Debug, Deserialize)]
struct ParameterSet {
    #[serde(rename = "Parameters", default)]
    parameters: Option<Parameters>,
}

#[derive(Debug, Deserialize, Default)]
struct Parameters {
    #[serde(rename = "Parameter", default)]
    parameters: Vec<Parameter>,
}

#[derive(Debug, Deserialize)]
struct Parameter {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "Real", default)]
    real: Option<Valued<f64>>,
    #[serde(rename = "Integer", default)]
    integer: Option<Valued<i64>>,
    #[serde(rename = "Boolean", default)]
    boolean: Option<Valued<String>>,
    #[serde(rename = "String", default)]
    string: Option<Valued<String>>,
    #[serde(rename = "Enumeration", default)]
    enumeration: Option<Valued<String>>,
}

#[derive(Debug, Deserialize)]
struct Valued<T> {
    #[serde(rename = "@value")]
    value: T,
}

#[derive(Debug, Deserialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime", default)]
    start_time: Option<f64>,
    #[serde(rename = "@stopTime", default)]
    stop_time: Option<f64>,
    #[serde(rename = "Annotations", default)]
    annotations: Option<Annotations>,
}

#[derive(Debug, Deserialize, Default)]
struct Annotations {
    #[serde(rename = "Annotation", default)]
    annotations: Vec<Annotation>,
}

/// An `<ssc:Annotation>`; only ours is read, and of it the two elements
/// we write.
#[derive(Debug, Deserialize)]
struct Annotation {
    #[serde(rename = "@type", default)]
    type_: String,
    #[serde(rename = "Master", default)]
    master: Option<MasterSettings>,
    #[serde(rename = "Component", default)]
    component: Option<ComponentSettings>,
    /// libcosim's (`com.opensimulationplatform`): `<osp:Algorithm>`.
    #[serde(rename = "Algorithm", default)]
    osp_algorithm: Option<OspAlgorithm>,
}

/// `<osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="..."/>`: the
/// step libcosim takes for a system (its annotation, in
/// `OSPAnnotations.xsd`).
#[derive(Debug, Deserialize)]
struct OspAlgorithm {
    #[serde(rename = "FixedStepAlgorithm", default)]
    fixed_step: Option<OspFixedStep>,
}

#[derive(Debug, Deserialize)]
struct OspFixedStep {
    #[serde(rename = "@baseStepSize", default)]
    base_step_size: Option<f64>,
}

/// The type of libcosim's annotations.
const OSP_ANNOTATION_TYPE: &str = "com.opensimulationplatform";

#[derive(Debug, Deserialize)]
struct MasterSettings {
    #[serde(rename = "@stepSize", default)]
    step_size: Option<f64>,
    #[serde(rename = "@outputInterval", default)]
    output_interval: Option<f64>,
    #[serde(rename = "@algorithm", default)]
    algorithm: Option<String>,
}

#[derive(Debug, Deserialize)]
struct ComponentSettings {
    #[serde(rename = "@stepMultiple", default)]
    step_multiple: Option<u32>,
    /// Seconds, or the name of the FMU's Real parameter holding them.
    #[serde(rename = "@samplePeriod", default)]
    sample_period: Option<String>,
    /// The relative tolerance for fmi2SetupExperiment.
    #[serde(rename = "@tolerance", default)]
    tolerance: Option<f64>,
}

fn ours(annotations: &Option<Annotations>) -> impl Iterator<Item = &Annotation> {
    annotations
        .iter()
        .flat_map(|a| &a.annotations)
        .filter(|a| a.type_ == ANNOTATION_TYPE)
}

/// Read an `.ssd` document. `base` is the folder that component sources
/// and `.ssv` files are relative to; `origin` names the file in messages.
/// A local description may point anywhere on the user's disk (its FMUs in
/// another folder, by absolute path); see [`read_ssp`] for archives.
pub fn read_ssd(xml: &str, base: &Path, origin: &str) -> Result<SystemDescription, Error> {
    read_ssd_in(xml, base, origin, false)
}

/// [`read_ssd`], with `confined`: every path in it must stay inside `base`
/// (the description came out of an archive, which is untrusted input).
fn read_ssd_in(
    xml: &str,
    base: &Path,
    origin: &str,
    confined: bool,
) -> Result<SystemDescription, Error> {
    let ssd: Ssd = quick_xml::de::from_str(xml).map_err(|e| {
        Error::system(format!(
            "{origin}: not a readable SSP system structure description: {e}"
        ))
    })?;
    if !ssd.version.is_empty() && !ssd.version.starts_with("1.") {
        return Err(Error::system(format!(
            "{origin}: SSP version '{}' is not supported (only 1.x)",
            ssd.version
        )));
    }
    let elements = ssd.system.elements.unwrap_or_default();
    if !elements.systems.is_empty() {
        return Err(Error::system(format!("{origin}: nested systems are not supported (put the components directly in the top system)")));
    }
    if !elements.dictionaries.is_empty() {
        return Err(Error::system(format!(
            "{origin}: signal dictionaries are not supported"
        )));
    }

    let mut components = Vec::new();
    // (component, connector) -> declared unit, for the connection check.
    let mut units: std::collections::HashMap<(String, String), String> =
        std::collections::HashMap::new();
    for c in elements.components {
        if let Some(t) = &c.type_ {
            if t != "application/x-fmu-sharedlibrary" {
                return Err(Error::system(format!("{origin}: component {}: type '{t}' is not an FMU (application/x-fmu-sharedlibrary)", c.name)));
            }
        }
        if components.iter().any(|k: &Component| k.name == c.name) {
            return Err(Error::system(format!(
                "{origin}: two components are called {}",
                c.name
            )));
        }
        let connectors = c
            .connectors
            .unwrap_or_default()
            .connectors
            .into_iter()
            .map(|k| {
                if let Some(unit) = k.real.as_ref().and_then(|r| r.unit.clone()) {
                    units.insert((c.name.clone(), k.name.clone()), unit);
                }
                let type_name = [
                    (k.real.is_some(), "Real"),
                    (k.integer.is_some(), "Integer"),
                    (k.boolean.is_some(), "Boolean"),
                    (k.string.is_some(), "String"),
                    (k.enumeration.is_some(), "Enumeration"),
                ]
                .into_iter()
                .find(|(present, _)| *present)
                .map(|(_, n)| n.to_string());
                Connector {
                    name: k.name,
                    kind: k.kind,
                    type_name,
                }
            })
            .collect();
        let parameters = read_bindings(c.parameter_bindings, base, origin, confined)?;
        let step_multiple = ours(&c.annotations)
            .filter_map(|a| a.component.as_ref())
            .find_map(|s| s.step_multiple)
            .unwrap_or(1);
        if step_multiple == 0 {
            return Err(Error::system(format!(
                "{origin}: component {}: stepMultiple must be >= 1",
                c.name
            )));
        }
        let sample_period = ours(&c.annotations)
            .filter_map(|a| a.component.as_ref())
            .find_map(|s| s.sample_period.as_deref())
            .map(|p| p.trim().to_string());
        if sample_period.as_deref() == Some("") {
            return Err(Error::system(format!(
                "{origin}: component {}: samplePeriod is empty (seconds, or the name of a Real parameter)",
                c.name
            )));
        }
        let tolerance = ours(&c.annotations)
            .filter_map(|a| a.component.as_ref())
            .find_map(|s| s.tolerance);
        if let Some(tol) = tolerance.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(Error::system(format!(
                "{origin}: component {}: tolerance {tol}: must be a finite number > 0",
                c.name
            )));
        }
        components.push(Component {
            name: c.name,
            source: c.source,
            connectors,
            parameters,
            step_multiple,
            sample_period,
            tolerance,
        });
    }

    let mut connections = Vec::new();
    for k in ssd.system.connections.unwrap_or_default().connections {
        let (Some(start_element), Some(end_element)) = (k.start_element, k.end_element) else {
            return Err(Error::system(format!(
                "{origin}: connection {} -> {}: connections to the system's own connectors are not supported",
                k.start_connector, k.end_connector
            )));
        };
        let connection = Connection {
            start_element,
            start_connector: k.start_connector,
            end_element,
            end_connector: k.end_connector,
            linear: k.linear.map(|l| LinearTransformation {
                factor: l.factor.unwrap_or(1.0),
                offset: l.offset.unwrap_or(0.0),
            }),
        };
        if let Some(l) = connection.linear {
            if !(l.factor.is_finite() && l.offset.is_finite()) {
                return Err(Error::system(format!(
                    "{origin}: connection {connection}: LinearTransformation factor {} offset {}: both must be finite numbers",
                    l.factor, l.offset
                )));
            }
        }
        // A mapping changes the value on its way: passing it on unchanged
        // would be a silently wrong result.
        let transformation = [
            (k.boolean_mapping.is_some(), "BooleanMappingTransformation"),
            (k.integer_mapping.is_some(), "IntegerMappingTransformation"),
            (
                k.enumeration_mapping.is_some(),
                "EnumerationMappingTransformation",
            ),
        ]
        .into_iter()
        .find_map(|(present, name)| present.then_some(name));
        if let Some(name) = transformation {
            return Err(Error::system(format!(
                "{origin}: connection {connection}: {name} is not supported (the value would be passed on untransformed)"
            )));
        }
        // Connectors of different units need a conversion (SSP 1.0, 5.3.2.2)
        // unless the connection suppresses it; we convert none.
        let suppressed = matches!(
            k.suppress_unit_conversion.as_deref().map(str::trim),
            Some("true" | "1")
        );
        let unit_of = |e: &str, c: &str| units.get(&(e.to_string(), c.to_string()));
        if let (Some(a), Some(b), false) = (
            unit_of(&connection.start_element, &connection.start_connector),
            unit_of(&connection.end_element, &connection.end_connector),
            suppressed,
        ) {
            if a != b {
                return Err(Error::system(format!(
                    "{origin}: connection {connection}: the units differ ({a} -> {b}) and unit conversion is not supported (make them equal, or set suppressUnitConversion=\"true\" if the numbers already agree)"
                )));
            }
        }
        connections.push(connection);
    }

    let parameters = read_bindings(ssd.system.parameter_bindings, base, origin, confined)?;

    let mut experiment = Experiment::default();
    if let Some(de) = &ssd.default_experiment {
        experiment.start_time = de.start_time;
        experiment.stop_time = de.stop_time;
        if let Some(m) = ours(&de.annotations).find_map(|a| a.master.as_ref()) {
            experiment.step_size = m.step_size;
            experiment.output_interval = m.output_interval;
            experiment.algorithm = m.algorithm.clone();
        }
        // A system written for libcosim: its fixed step, unless ours
        // says otherwise.
        if experiment.step_size.is_none() {
            experiment.step_size = de
                .annotations
                .iter()
                .flat_map(|a| &a.annotations)
                .filter(|a| a.type_ == OSP_ANNOTATION_TYPE)
                .find_map(|a| {
                    a.osp_algorithm
                        .as_ref()?
                        .fixed_step
                        .as_ref()?
                        .base_step_size
                });
        }
    }
    let annotations = super::annotation::system_annotations(xml)
        .map_err(|e| Error::system(format!("{origin}: annotations: {e}")))?;
    let name = if ssd.system.name.is_empty() {
        ssd.name
    } else {
        ssd.system.name
    };
    Ok(SystemDescription {
        name,
        components,
        connections,
        parameters,
        experiment,
        annotations,
        base_dir: base.to_path_buf(),
        confined,
        _unpacked: None,
    })
}

/// Parameter values of a list of bindings, inline and from `.ssv` files,
/// in document order (a later value of the same name wins when applied).
fn read_bindings(
    bindings: Option<ParameterBindings>,
    base: &Path,
    origin: &str,
    confined: bool,
) -> Result<Vec<ParameterValue>, Error> {
    let mut out = Vec::new();
    for b in bindings.unwrap_or_default().bindings {
        // A mapping renames or transforms the values on their way: applied
        // without it, they would land on the wrong variables.
        if b.mapping.is_some() {
            return Err(Error::system(format!(
                "{origin}: a ParameterBinding{} has a ParameterMapping (.ssm), which is not supported: map the names in the parameter set itself",
                b.source.as_deref().map(|s| format!(" of {s}")).unwrap_or_default()
            )));
        }
        let (set, from) = match (b.values, b.source) {
            (Some(v), _) => (v.set, origin.to_string()),
            (None, Some(source)) => {
                let path = if confined {
                    crate::archive::resolve_inside(base, &source)
                        .map_err(|e| Error::system(format!("{origin}: parameter values {e}")))?
                } else {
                    base.join(&source)
                };
                let xml = std::fs::read_to_string(&path).map_err(|e| {
                    Error::system(format!(
                        "{origin}: parameter values {source}: {} ({e})",
                        path.display()
                    ))
                })?;
                let set: ParameterSet = quick_xml::de::from_str(&xml).map_err(|e| {
                    Error::system(format!(
                        "{}: not a readable SSP parameter set: {e}",
                        path.display()
                    ))
                })?;
                (set, source)
            }
            (None, None) => {
                return Err(Error::system(format!(
                    "{origin}: a ParameterBinding has neither a source nor inline ParameterValues"
                )))
            }
        };
        out.extend(parameter_values(set, b.prefix.as_deref(), &from)?);
    }
    Ok(out)
}

/// The values of one parameter set, names with `prefix` stripped.
fn parameter_values(
    set: ParameterSet,
    prefix: Option<&str>,
    from: &str,
) -> Result<Vec<ParameterValue>, Error> {
    let mut out = Vec::new();
    for p in set.parameters.unwrap_or_default().parameters {
        let name = match prefix {
            Some(prefix) => p.name.strip_prefix(prefix).unwrap_or(&p.name).to_string(),
            None => p.name.clone(),
        };
        let value = if let Some(v) = p.real {
            Value::Real(v.value)
        } else if let Some(v) = p.integer {
            Value::Integer(v.value)
        } else if let Some(v) = p.boolean {
            match v.value.trim() {
                "true" | "1" => Value::Boolean(true),
                "false" | "0" => Value::Boolean(false),
                other => {
                    return Err(Error::system(format!(
                        "{from}: parameter {}: '{other}' is not a Boolean",
                        p.name
                    )))
                }
            }
        } else if let Some(v) = p.string {
            Value::String(v.value)
        } else if let Some(v) = p.enumeration {
            Value::Text(v.value)
        } else {
            return Err(Error::system(format!(
                "{from}: parameter {} has no value element (Real, Integer, Boolean, String)",
                p.name
            )));
        };
        out.push(ParameterValue {
            name,
            value,
            origin: from.to_string(),
        });
    }
    Ok(out)
}

/// Read a standalone SSP parameter set (an `.ssv` document) given as text;
/// `origin` names it in messages and in [`ParameterValue::origin`]. Bound
/// at system level, its names are `instance.variable` (SSP 1.0, 5.6.1:
/// a binding without prefix at the top system addresses the connectors of
/// the elements by their qualified names).
pub fn read_ssv(xml: &str, origin: &str) -> Result<Vec<ParameterValue>, Error> {
    let set: ParameterSet = quick_xml::de::from_str(xml)
        .map_err(|e| Error::system(format!("{origin}: not a readable SSP parameter set: {e}")))?;
    parameter_values(set, None, origin)
}

/// Read an `.ssp`: unzip it to a temporary folder (kept as long as the
/// description) and read its `SystemStructure.ssd`.
pub fn read_ssp(path: &Path) -> Result<SystemDescription, Error> {
    let dir = crate::scratch::ScratchDir::new("pneutronic-ssp-").map_err(|e| Error::io(path, e))?;
    crate::archive::unpack_file(path, dir.path(), &crate::archive::Limits::default())
        .map_err(|e| Error::system(format!("{}: not a valid SSP archive: {e}", path.display())))?;
    let ssd_path: PathBuf = dir.path().join("SystemStructure.ssd");
    let xml = std::fs::read_to_string(&ssd_path).map_err(|e| {
        Error::system(format!(
            "{}: no SystemStructure.ssd at the root of the archive ({e})",
            path.display()
        ))
    })?;
    let mut system = read_ssd_in(
        &xml,
        dir.path(),
        &format!("{}!SystemStructure.ssd", path.display()),
        true,
    )?;
    system._unpacked = Some(dir);
    Ok(system)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SET: &str = r#"<ssv:ParameterSet version="1.0" name="s" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"><ssv:Parameters>
        <ssv:Parameter name="a.x"><ssv:Real value="2.5e-5"/></ssv:Parameter>
        <ssv:Parameter name="a.on"><ssv:Boolean value="false"/></ssv:Parameter>
        <ssv:Parameter name="b.n"><ssv:Integer value="3"/></ssv:Parameter>
    </ssv:Parameters></ssv:ParameterSet>"#;

    #[test]
    fn a_standalone_parameter_set_reads_typed_values_in_order() {
        let values = read_ssv(SET, "s.ssv").unwrap();
        let got: Vec<_> = values
            .iter()
            .map(|p| (p.name.as_str(), p.value.clone()))
            .collect();
        assert_eq!(
            got,
            [
                ("a.x", Value::Real(2.5e-5)),
                ("a.on", Value::Boolean(false)),
                ("b.n", Value::Integer(3))
            ]
        );
        assert!(values.iter().all(|p| p.origin == "s.ssv"));
    }

    fn experiment_of(default_experiment: &str) -> Experiment {
        let xml = format!(
            r#"<ssd:SystemStructureDescription version="1.0" name="s" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
    <ssd:System name="s"/>{default_experiment}</ssd:SystemStructureDescription>"#
        );
        read_ssd(&xml, Path::new("."), "s.ssd").unwrap().experiment
    }

    #[test]
    fn libcosims_fixed_step_annotation_gives_the_step_unless_ours_does() {
        let osp = r#"<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="1e-4"/></osp:Algorithm></ssc:Annotation>"#;
        let theirs = experiment_of(&format!(
            r#"<ssd:DefaultExperiment stopTime="2"><ssd:Annotations>{osp}</ssd:Annotations></ssd:DefaultExperiment>"#
        ));
        assert_eq!(
            (theirs.step_size, theirs.stop_time),
            (Some(1e-4), Some(2.0))
        );
        let both = experiment_of(&format!(
            r#"<ssd:DefaultExperiment><ssd:Annotations>{osp}<ssc:Annotation type="{ANNOTATION_TYPE}"><Master stepSize="1e-3"/></ssc:Annotation></ssd:Annotations></ssd:DefaultExperiment>"#
        ));
        assert_eq!(both.step_size, Some(1e-3));
        // Another tool's annotation of the same shape is not libcosim's.
        let other = experiment_of(&format!(
            r#"<ssd:DefaultExperiment><ssd:Annotations>{}</ssd:Annotations></ssd:DefaultExperiment>"#,
            osp.replace("com.opensimulationplatform", "org.example")
        ));
        assert_eq!(other.step_size, None);
    }

    /// Two components `a` (output `y`, unit m) and `b` (input `u`, unit
    /// `unit`), connected with `extra` inside the connection; a binding
    /// `binding` on `b`.
    fn two(unit: &str, connection_attrs: &str, extra: &str, binding: &str) -> String {
        format!(
            r#"<ssd:SystemStructureDescription version="1.0" name="s" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">
  <ssd:System name="s"><ssd:Elements>
    <ssd:Component name="a" source="a.fmu"><ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector></ssd:Connectors></ssd:Component>
    <ssd:Component name="b" source="b.fmu"><ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real unit="{unit}"/></ssd:Connector></ssd:Connectors>{binding}</ssd:Component>
  </ssd:Elements><ssd:Connections>
    <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"{connection_attrs}>{extra}</ssd:Connection>
  </ssd:Connections></ssd:System>
</ssd:SystemStructureDescription>"#
        )
    }

    fn error(xml: &str) -> String {
        read_ssd(xml, Path::new("."), "s.ssd")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn equal_units_or_suppressed_conversion_connect() {
        assert_eq!(
            read_ssd(&two("m", "", "", ""), Path::new("."), "s.ssd")
                .unwrap()
                .connections
                .len(),
            1
        );
        let suppressed = two("mm", r#" suppressUnitConversion="true""#, "", "");
        assert!(read_ssd(&suppressed, Path::new("."), "s.ssd").is_ok());
    }

    #[test]
    fn connectors_of_different_units_are_refused_naming_the_connection() {
        let e = error(&two("mm", "", "", ""));
        assert!(
            e.contains("s.ssd: connection a.y -> b.u: the units differ (m -> mm)"),
            "{e}"
        );
    }

    #[test]
    fn mappings_on_connections_are_refused_naming_them() {
        for name in [
            "BooleanMappingTransformation",
            "IntegerMappingTransformation",
            "EnumerationMappingTransformation",
        ] {
            let e = error(&two(
                "m",
                "",
                &format!(r#"<ssc:{name} factor="1000"/>"#),
                "",
            ));
            assert!(
                e.contains(&format!(
                    "s.ssd: connection a.y -> b.u: {name} is not supported"
                )),
                "{e}"
            );
        }
    }

    #[test]
    fn a_linear_transformation_is_read_with_the_schemas_defaults() {
        let linear = |extra: &str| {
            read_ssd(&two("m", "", extra, ""), Path::new("."), "s.ssd")
                .unwrap()
                .connections[0]
                .linear
        };
        assert_eq!(
            linear(r#"<ssc:LinearTransformation factor="1000" offset="-2.5"/>"#),
            Some(LinearTransformation {
                factor: 1000.0,
                offset: -2.5
            })
        );
        assert_eq!(
            linear(r#"<ssc:LinearTransformation offset="3"/>"#),
            Some(LinearTransformation {
                factor: 1.0,
                offset: 3.0
            })
        );
        assert_eq!(linear(""), None);
        let e = error(&two(
            "m",
            "",
            r#"<ssc:LinearTransformation factor="INF"/>"#,
            "",
        ));
        assert!(
            e.contains("connection a.y -> b.u: LinearTransformation factor inf"),
            "{e}"
        );
    }

    #[test]
    fn a_parameter_mapping_is_refused_naming_its_binding() {
        let binding = r#"<ssd:ParameterBindings><ssd:ParameterBinding source="b.ssv"><ssd:ParameterMapping source="b.ssm"/></ssd:ParameterBinding></ssd:ParameterBindings>"#;
        let e = error(&two("m", "", "", binding));
        assert!(
            e.contains("s.ssd: a ParameterBinding of b.ssv has a ParameterMapping (.ssm), which is not supported"),
            "{e}"
        );
    }

    #[test]
    fn a_broken_parameter_set_is_refused_naming_it() {
        let bad = SET.replace(r#"Boolean value="false""#, r#"Boolean value="maybe""#);
        let e = read_ssv(&bad, "s.ssv").unwrap_err().to_string();
        assert!(
            e.contains("s.ssv: parameter a.on: 'maybe' is not a Boolean"),
            "{e}"
        );
        let e = read_ssv("<nope", "t.ssv").unwrap_err().to_string();
        assert!(
            e.starts_with("t.ssv: not a readable SSP parameter set"),
            "{e}"
        );
    }
}
