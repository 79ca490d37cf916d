//! Writing SSP 1.0: a [`SystemDescription`] as `SystemStructure.ssd`, and
//! `.ssp` archives (the description plus the FMUs under `resources/`).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use super::ssd::ANNOTATION_TYPE;
use super::{SystemDescription, Value};
use crate::Error;

const NS: &str = r#"xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues""#;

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

fn bindings_xml(out: &mut String, indent: &str, values: &[(String, &Value)]) {
    if values.is_empty() {
        return;
    }
    let _ = writeln!(out, "{indent}<ssd:ParameterBindings>");
    let _ = writeln!(out, "{indent}  <ssd:ParameterBinding>");
    let _ = writeln!(out, "{indent}    <ssd:ParameterValues>");
    let _ = writeln!(
        out,
        r#"{indent}      <ssv:ParameterSet version="1.0" name="parameters">"#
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

/// The system as an SSP 1.0 `SystemStructure.ssd` (parameters inline).
pub fn to_ssd(system: &SystemDescription) -> String {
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
    bindings_xml(&mut s, "    ", &system_values);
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
        bindings_xml(&mut s, "        ", &values);
        if c.step_multiple != 1 {
            let _ = writeln!(
                s,
                r#"        <ssc:Annotations><ssc:Annotation type="{ANNOTATION_TYPE}"><Component stepMultiple="{}"/></ssc:Annotation></ssc:Annotations>"#,
                c.step_multiple
            );
        }
        let _ = writeln!(s, "      </ssd:Component>");
    }
    let _ = writeln!(s, "    </ssd:Elements>");
    if !system.connections.is_empty() {
        let _ = writeln!(s, "    <ssd:Connections>");
        for k in &system.connections {
            let _ = writeln!(
                s,
                r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
                esc(&k.start_element),
                esc(&k.start_connector),
                esc(&k.end_element),
                esc(&k.end_connector)
            );
        }
        let _ = writeln!(s, "    </ssd:Connections>");
    }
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
        let _ = writeln!(
            s,
            r#"    <ssc:Annotations><ssc:Annotation type="{ANNOTATION_TYPE}"><Master{master}/></ssc:Annotation></ssc:Annotations>"#
        );
        let _ = writeln!(s, "  </ssd:DefaultExperiment>");
    }
    s += "</ssd:SystemStructureDescription>\n";
    s
}

/// Write an `.ssp`: `SystemStructure.ssd` with the text `ssd`, and each
/// `(name in the archive, file)` of `files` (the FMUs, as
/// `resources/<name>.fmu`). Entries are stored in the given order with
/// fixed timestamps, so the same inputs give the same bytes.
pub fn write_ssp(out: &Path, ssd: &str, files: &[(String, &Path)]) -> Result<(), Error> {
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
