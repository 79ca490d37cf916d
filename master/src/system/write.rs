//! Writing SSP 1.0: a [`SystemDescription`] as `SystemStructure.ssd`, and
//! `.ssp` archives (the description plus the FMUs under `resources/`).
//!
//! What we write is valid against the SSP 1.0 schemas (the tests check it
//! with the official XSDs): every `Annotations` element in an `.ssd` is in
//! the `ssd` namespace (the schema declares it locally there), whatever
//! element holds it.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use super::ssd::ANNOTATION_TYPE;
use super::{SystemDescription, Value};
use crate::Error;

const NS: &str = r#"xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd" xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations""#;

/// The name of the inline parameter sets of [`to_ssd`].
pub const DEFAULT_SET_NAME: &str = "parameters";

/// XML attribute text.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Reals in the shortest form that reads back to the same bits.
use fmi2::model_description::format_real as real;

fn parameter_xml(out: &mut String, indent: &str, name: &str, value: &Value) {
    let (tag, text) = match value {
        Value::Real(x) => ("Real", real(*x)),
        Value::Integer(i) => ("Integer", i.to_string()),
        Value::Boolean(b) => ("Boolean", b.to_string()),
        Value::String(s) => ("String", s.clone()),
        // Text (from --set) has no type yet: written as what it looks like.
        Value::Text(s) => match s.parse::<f64>() {
            Ok(x) => ("Real", real(x)),
            Err(_) => ("String", s.clone()),
        },
    };
    let _ = writeln!(
        out,
        r#"{indent}<ssv:Parameter name="{}"><ssv:{tag} value="{}"/></ssv:Parameter>"#,
        esc(name),
        esc(&text)
    );
}

/// One binding with an inline set called `set_name`: every component's set
/// has the same name, because ecos applies only the sets of the one name
/// given with `--parameterSet` (a set per component name would need as
/// many runs); libcosim and we apply every binding anyway.
fn bindings_xml(out: &mut String, indent: &str, set_name: &str, values: &[(String, &Value)]) {
    if values.is_empty() {
        return;
    }
    let _ = writeln!(out, "{indent}<ssd:ParameterBindings>");
    let _ = writeln!(out, "{indent}  <ssd:ParameterBinding>");
    let _ = writeln!(out, "{indent}    <ssd:ParameterValues>");
    let _ = writeln!(
        out,
        r#"{indent}      <ssv:ParameterSet version="1.0" name="{}">"#,
        esc(set_name)
    );
    let _ = writeln!(out, "{indent}        <ssv:Parameters>");
    for (name, value) in values {
        parameter_xml(out, &format!("{indent}          "), name, value);
    }
    let _ = writeln!(out, "{indent}        </ssv:Parameters>");
    let _ = writeln!(out, "{indent}      </ssv:ParameterSet>");
    let _ = writeln!(out, "{indent}    </ssd:ParameterValues>");
    let _ = writeln!(out, "{indent}  </ssd:ParameterBinding>");
    let _ = writeln!(out, "{indent}</ssd:ParameterBindings>");
}

/// The system as an SSP 1.0 `SystemStructure.ssd` (parameters inline, in
/// sets named [`DEFAULT_SET_NAME`]).
pub fn to_ssd(system: &SystemDescription) -> String {
    to_ssd_with_set_name(system, DEFAULT_SET_NAME)
}

/// [`to_ssd`] with the inline parameter sets called `set_name`. The top
/// system's annotations of every type are written back as they were read,
/// and an OMSimulator system-type annotation is added when the system has
/// none and a step size is known (OMSimulator loads no system without it).
pub fn to_ssd_with_set_name(system: &SystemDescription, set_name: &str) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let name = esc(&system.name);
    let _ = writeln!(
        s,
        r#"<ssd:SystemStructureDescription version="1.0" name="{name}" {NS}>"#
    );
    let _ = writeln!(s, r#"  <ssd:System name="{name}">"#);
    let system_values: Vec<_> = system
        .parameters
        .iter()
        .map(|p| (p.name.clone(), &p.value))
        .collect();
    bindings_xml(&mut s, "    ", set_name, &system_values);
    let _ = writeln!(s, "    <ssd:Elements>");
    for c in &system.components {
        let _ = writeln!(
            s,
            r#"      <ssd:Component name="{}" type="application/x-fmu-sharedlibrary" source="{}">"#,
            esc(&c.name),
            esc(&c.source)
        );
        if !c.connectors.is_empty() {
            let _ = writeln!(s, "        <ssd:Connectors>");
            for k in &c.connectors {
                let ty = k
                    .type_name
                    .as_deref()
                    .map(|t| format!("<ssc:{t}/>"))
                    .unwrap_or_default();
                let _ = writeln!(
                    s,
                    r#"          <ssd:Connector name="{}" kind="{}">{ty}</ssd:Connector>"#,
                    esc(&k.name),
                    esc(&k.kind)
                );
            }
            let _ = writeln!(s, "        </ssd:Connectors>");
        }
        let values: Vec<_> = c
            .parameters
            .iter()
            .map(|p| (p.name.clone(), &p.value))
            .collect();
        bindings_xml(&mut s, "        ", set_name, &values);
        let mut settings = String::new();
        if c.step_multiple != 1 {
            let _ = write!(settings, r#" stepMultiple="{}""#, c.step_multiple);
        }
        if let Some(period) = &c.sample_period {
            let _ = write!(settings, r#" samplePeriod="{}""#, esc(period));
        }
        if let Some(tol) = c.tolerance {
            let _ = write!(settings, r#" tolerance="{}""#, real(tol));
        }
        if !settings.is_empty() {
            let _ = writeln!(
                s,
                r#"        <ssd:Annotations><ssc:Annotation type="{ANNOTATION_TYPE}"><Component{settings}/></ssc:Annotation></ssd:Annotations>"#
            );
        }
        let _ = writeln!(s, "      </ssd:Component>");
    }
    let _ = writeln!(s, "    </ssd:Elements>");
    if !system.connections.is_empty() {
        let _ = writeln!(s, "    <ssd:Connections>");
        for k in &system.connections {
            let _ = write!(
                s,
                r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}""#,
                esc(&k.start_element),
                esc(&k.start_connector),
                esc(&k.end_element),
                esc(&k.end_connector)
            );
            match k.linear {
                None => {
                    let _ = writeln!(s, "/>");
                }
                Some(l) => {
                    let _ = writeln!(
                        s,
                        r#"><ssc:LinearTransformation factor="{}" offset="{}"/></ssd:Connection>"#,
                        fmi2::model_description::format_real(l.factor),
                        fmi2::model_description::format_real(l.offset)
                    );
                }
            }
        }
        let _ = writeln!(s, "    </ssd:Connections>");
    }
    system_annotations_xml(&mut s, system);
    let _ = writeln!(s, "  </ssd:System>");
    let e = &system.experiment;
    let mut attrs = String::new();
    if let Some(t) = e.start_time {
        let _ = write!(attrs, r#" startTime="{}""#, real(t));
    }
    if let Some(t) = e.stop_time {
        let _ = write!(attrs, r#" stopTime="{}""#, real(t));
    }
    let mut master = String::new();
    if let Some(h) = e.step_size {
        let _ = write!(master, r#" stepSize="{}""#, real(h));
    }
    if let Some(h) = e.output_interval {
        let _ = write!(master, r#" outputInterval="{}""#, real(h));
    }
    if let Some(a) = &e.algorithm {
        let _ = write!(master, r#" algorithm="{}""#, esc(a));
    }
    if master.is_empty() {
        let _ = writeln!(s, "  <ssd:DefaultExperiment{attrs}/>");
    } else {
        let _ = writeln!(s, "  <ssd:DefaultExperiment{attrs}>");
        let _ = writeln!(s, "    <ssd:Annotations>");
        let _ = writeln!(
            s,
            r#"      <ssc:Annotation type="{ANNOTATION_TYPE}"><Master{master}/></ssc:Annotation>"#
        );
        // libcosim's algorithm and step (it needs them given otherwise).
        if let Some(h) = e.step_size {
            let _ = writeln!(
                s,
                r#"      <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{}"/></osp:Algorithm></ssc:Annotation>"#,
                real(h)
            );
        }
        let _ = writeln!(s, "    </ssd:Annotations>");
        let _ = writeln!(s, "  </ssd:DefaultExperiment>");
    }
    s += "</ssd:SystemStructureDescription>\n";
    s
}

/// The type of OMSimulator's annotations.
const OMS_ANNOTATION_TYPE: &str = "org.openmodelica";

/// The top system's `<ssd:Annotations>`: those it was read with, then
/// OMSimulator's system type (a fixed-step co-simulation master) if it
/// had none.
fn system_annotations_xml(out: &mut String, system: &SystemDescription) {
    let oms = match system.experiment.step_size {
        Some(h)
            if !system
                .annotations
                .iter()
                .any(|a| a.type_name == OMS_ANNOTATION_TYPE) =>
        {
            Some(format!(
                r#"<oms:Annotations><oms:SimulationInformation><oms:FixedStepMaster description="oms-ma" stepSize="{}"/></oms:SimulationInformation></oms:Annotations>"#,
                real(h)
            ))
        }
        _ => None,
    };
    if system.annotations.is_empty() && oms.is_none() {
        return;
    }
    let _ = writeln!(out, "    <ssd:Annotations>");
    for a in &system.annotations {
        let _ = writeln!(
            out,
            r#"      <ssc:Annotation type="{}">{}</ssc:Annotation>"#,
            esc(&a.type_name),
            a.content
        );
    }
    if let Some(content) = oms {
        let _ = writeln!(
            out,
            r#"      <ssc:Annotation type="{OMS_ANNOTATION_TYPE}">{content}</ssc:Annotation>"#
        );
    }
    let _ = writeln!(out, "    </ssd:Annotations>");
}

/// Write an `.ssp`: `SystemStructure.ssd` with the text `ssd`, and each
/// `(name in the archive, file)` of `files` (the FMUs, as
/// `resources/<name>.fmu`). Entries are stored in the given order with
/// fixed timestamps, so the same inputs give the same bytes.
pub fn write_ssp(out: &Path, ssd: &str, files: &[(String, &Path)]) -> Result<(), Error> {
    write_ssp_with_texts(out, ssd, &[], files)
}

/// [`write_ssp`], with `texts` (`(name in the archive, content)`: parameter
/// sets, say) stored after the description and before the files.
pub fn write_ssp_with_texts(
    out: &Path,
    ssd: &str,
    texts: &[(String, &str)],
    files: &[(String, &Path)],
) -> Result<(), Error> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    let file = std::fs::File::create(out).map_err(|e| Error::io(out, e))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let zip_err = |e: zip::result::ZipError| Error::io(out, std::io::Error::other(e));
    zip.start_file("SystemStructure.ssd", options)
        .map_err(zip_err)?;
    zip.write_all(ssd.as_bytes())
        .map_err(|e| Error::io(out, e))?;
    for (name, text) in texts {
        zip.start_file(name.as_str(), options).map_err(zip_err)?;
        zip.write_all(text.as_bytes())
            .map_err(|e| Error::io(out, e))?;
    }
    for (name, path) in files {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        // An FMU is compressed already.
        zip.start_file(
            name.as_str(),
            options.compression_method(zip::CompressionMethod::Stored),
        )
        .map_err(zip_err)?;
        zip.write_all(&bytes).map_err(|e| Error::io(out, e))?;
    }
    zip.finish().map_err(zip_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::ssd::read_ssd;

    fn system(annotations: &str, step: &str) -> SystemDescription {
        let xml = format!(
            r#"<ssd:SystemStructureDescription version="1.0" name="s" {NS}>
  <ssd:System name="s">
    <ssd:Elements>
      <ssd:Component name="a" source="a.fmu"><ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
        <ssv:Parameter name="k"><ssv:Real value="2"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component>
    </ssd:Elements>
    <ssd:Annotations>{annotations}</ssd:Annotations>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"><ssd:Annotations><ssc:Annotation type="{ANNOTATION_TYPE}"><Master{step}/></ssc:Annotation></ssd:Annotations></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>"#
        );
        read_ssd(&xml, Path::new("."), "s.ssd").unwrap()
    }

    #[test]
    fn annotations_are_written_back_and_the_tools_own_added_with_the_step() {
        let s = system(
            r#"<ssc:Annotation type="x.roles"><Roles a="b"/></ssc:Annotation>"#,
            r#" stepSize="2.5e-3""#,
        );
        let text = to_ssd_with_set_name(&s, "scenario-1");
        let back = read_ssd(&text, Path::new("."), "written").unwrap();
        let types: Vec<&str> = back
            .annotations
            .iter()
            .map(|a| a.type_name.as_str())
            .collect();
        assert_eq!(types, ["x.roles", OMS_ANNOTATION_TYPE]);
        assert_eq!(back.annotations[0].content, r#"<Roles a="b"/>"#);
        assert!(back.annotations[1]
            .content
            .contains(r#"<oms:FixedStepMaster description="oms-ma" stepSize="0.0025"/>"#));
        assert!(text.contains(r#"<osp:FixedStepAlgorithm baseStepSize="0.0025"/>"#));
        assert_eq!(back.experiment.step_size, Some(2.5e-3));
        // Every inline set carries the given name.
        assert!(text.contains(r#"<ssv:ParameterSet version="1.0" name="scenario-1">"#));
        assert!(!text.contains(r#"name="parameters""#));
        // The schema's Annotations are the ssd namespace's, everywhere.
        assert!(!text.contains("ssc:Annotations"), "{text}");
    }

    #[test]
    fn an_existing_omsimulator_annotation_is_kept_not_doubled_and_no_step_adds_none() {
        let own = r#"<ssc:Annotation type="org.openmodelica"><oms:Annotations/></ssc:Annotation>"#;
        let text = to_ssd(&system(own, r#" stepSize="1e-3""#));
        assert_eq!(text.matches("type=\"org.openmodelica\"").count(), 1);
        assert!(!text.contains("FixedStepMaster"));
        let text = to_ssd(&system("", ""));
        assert!(!text.contains("org.openmodelica"));
        assert!(!text.contains("com.opensimulationplatform"));
    }
}
