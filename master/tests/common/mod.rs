//! Shared helpers of the master's integration tests, and of the CLI's and
//! the paper crate's (which include this file by `#[path]`): finding the
//! test FMUs, building broken FMUs and small systems on the fly.
#![allow(dead_code)]

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// `PNEUTRONIC_FMU_DIRS` (colon-separated), else `dist/` and
/// `target/test-fmus/` of the workspace.
pub fn fmu_dirs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf();
    match std::env::var("PNEUTRONIC_FMU_DIRS") {
        Ok(v) if !v.trim().is_empty() => v
            .split(':')
            .filter(|s| !s.is_empty())
            .map(PathBuf::from)
            .collect(),
        _ => vec![root.join("dist"), root.join("target/test-fmus")],
    }
}

/// Set to 1 (as `cargo xtask test` does) to make missing FMUs fail the
/// tests instead of skipping them, so that CI can never skip.
pub const REQUIRE_FMUS: &str = "PNEUTRONIC_REQUIRE_FMUS";

const SKIPPED: &str = "skipped: FMUs not packaged; run `cargo xtask test`";

/// Are the test FMUs `stems` packaged? If not, the test should return at
/// once: this says so, once per test binary (a fresh clone has no
/// `dist/` and no `target/test-fmus/`), unless [`REQUIRE_FMUS`] is 1,
/// when it fails the test with the same message.
pub fn packaged(stems: &[&str]) -> bool {
    let dirs = fmu_dirs();
    let missing: Vec<&str> = stems
        .iter()
        .copied()
        .filter(|s| !dirs.iter().any(|d| d.join(format!("{s}.fmu")).is_file()))
        .collect();
    if missing.is_empty() {
        return true;
    }
    if std::env::var(REQUIRE_FMUS).is_ok_and(|v| v == "1") {
        panic!("{SKIPPED} (missing: {})", missing.join(", "));
    }
    static SAID: std::sync::Once = std::sync::Once::new();
    // Straight to the stream: the test harness captures eprintln! of
    // passing tests, and this line is for the person who ran them.
    SAID.call_once(|| {
        let _ = writeln!(std::io::stderr(), "{SKIPPED}");
    });
    false
}

/// A test FMU by stem; fails (never skips) when it is not built: call
/// [`packaged`] first.
pub fn fmu(stem: &str) -> PathBuf {
    let dirs = fmu_dirs();
    for d in &dirs {
        let p = d.join(format!("{stem}.fmu"));
        if p.is_file() {
            return p;
        }
    }
    panic!("{stem}.fmu not found in {dirs:?}: run `cargo xtask dist` (or `cargo xtask dist -p {stem}`) first");
}

/// The entries of a zip archive.
pub fn unzip(path: &Path) -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
    (0..z.len())
        .map(|i| {
            let mut f = z.by_index(i).unwrap();
            let mut bytes = Vec::new();
            f.read_to_end(&mut bytes).unwrap();
            (f.name().to_string(), bytes)
        })
        .filter(|(name, _)| !name.ends_with('/'))
        .collect()
}

pub fn zip_to(path: &Path, entries: &[(String, Vec<u8>)]) {
    let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, bytes) in entries {
        z.start_file(name.as_str(), zip::write::SimpleFileOptions::default())
            .unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
}

/// A copy of FMU `stem` in `dir` as `name.fmu`, with `edit` applied to its
/// entries (e.g. the description changed, the binary removed).
pub fn broken_fmu(
    dir: &Path,
    stem: &str,
    name: &str,
    edit: impl FnOnce(&mut Vec<(String, Vec<u8>)>),
) -> PathBuf {
    let mut entries = unzip(&fmu(stem));
    edit(&mut entries);
    let out = dir.join(format!("{name}.fmu"));
    zip_to(&out, &entries);
    out
}

/// Replace text in modelDescription.xml.
pub fn edit_description(entries: &mut [(String, Vec<u8>)], from: &str, to: &str) {
    let md = entries
        .iter_mut()
        .find(|(n, _)| n == "modelDescription.xml")
        .unwrap();
    let text = String::from_utf8(md.1.clone()).unwrap();
    assert!(text.contains(from), "modelDescription.xml has no {from:?}");
    md.1 = text.replacen(from, to, 1).into_bytes();
}

/// Replace text everywhere in modelDescription.xml (a capability flag is
/// in `<CoSimulation>` and in `<ModelExchange>` when the FMU offers both).
pub fn edit_description_everywhere(entries: &mut [(String, Vec<u8>)], from: &str, to: &str) {
    let md = entries
        .iter_mut()
        .find(|(n, _)| n == "modelDescription.xml")
        .unwrap();
    let text = String::from_utf8(md.1.clone()).unwrap();
    assert!(text.contains(from), "modelDescription.xml has no {from:?}");
    md.1 = text.replace(from, to).into_bytes();
}

/// Give variable `name` another type element (`element`, e.g.
/// `<String start=""/>`) in modelDescription.xml, whatever attributes its
/// `<Real .../>` had.
pub fn retype_variable(entries: &mut [(String, Vec<u8>)], name: &str, element: &str) {
    let md = entries
        .iter_mut()
        .find(|(n, _)| n == "modelDescription.xml")
        .unwrap();
    let text = String::from_utf8(md.1.clone()).unwrap();
    let at = text
        .find(&format!(r#"name="{name}""#))
        .unwrap_or_else(|| panic!("modelDescription.xml has no variable {name}"));
    let start = at + text[at..].find("<Real").expect("a Real variable");
    let end = start + text[start..].find("/>").expect("an empty Real element") + 2;
    md.1 = format!("{}{element}{}", &text[..start], &text[end..]).into_bytes();
}

pub fn description(entries: &[(String, Vec<u8>)]) -> String {
    String::from_utf8(
        entries
            .iter()
            .find(|(n, _)| n == "modelDescription.xml")
            .unwrap()
            .1
            .clone(),
    )
    .unwrap()
}

/// An `.ssd` with the given components (name, source, inline Real
/// parameters) and connections ("a.y", "b.u").
/// (instance name, FMU source, inline Real parameters)
pub type ComponentSpec<'a> = (&'a str, &'a Path, &'a [(&'a str, f64)]);

pub fn ssd(
    components: &[ComponentSpec],
    connections: &[(&str, &str)],
    stop: f64,
    step: f64,
) -> String {
    let mut s = String::from(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="test" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="test"><ssd:Elements>
"#,
    );
    for (name, source, params) in components {
        s += &format!(
            r#"<ssd:Component name="{name}" source="{}">"#,
            source.display()
        );
        if !params.is_empty() {
            s += r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>"#;
            for (p, v) in params.iter() {
                s += &format!(
                    r#"<ssv:Parameter name="{p}"><ssv:Real value="{v:e}"/></ssv:Parameter>"#
                );
            }
            s += "</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>";
        }
        s += "</ssd:Component>\n";
    }
    s += "</ssd:Elements><ssd:Connections>\n";
    for (a, b) in connections {
        let (ae, ac) = a.split_once('.').unwrap();
        let (be, bc) = b.split_once('.').unwrap();
        s += &format!(
            r#"<ssd:Connection startElement="{ae}" startConnector="{ac}" endElement="{be}" endConnector="{bc}"/>"#
        );
        s += "\n";
    }
    s += &format!(
        r#"</ssd:Connections></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="{stop}"><ssc:Annotations><ssc:Annotation type="org.pneutronic.master"><Master stepSize="{step}"/></ssc:Annotation></ssc:Annotations></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#
    );
    s
}

/// `s.ssd` in `dir`: a gain FMU `src` (offset 1) driving a lag `lag1`,
/// 0.01 s steps up to `stop` seconds: the smallest system with a
/// connection, for tests of the CLI's plumbing.
pub fn gain_lag_system(dir: &Path, stop: f64) -> PathBuf {
    let (lag, gain) = (fmu("lag"), fmu("gain"));
    write(
        dir,
        "s.ssd",
        &ssd(
            &[("src", &gain, &[("offset", 1.0)]), ("lag1", &lag, &[])],
            &[("src.y", "lag1.u")],
            stop,
            0.01,
        ),
    )
}

pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Run a system of in-process simulators (`graph`'s instances, in its
/// order) from 0 to `stop` by `h` with `algorithm`, recording Real `vr`
/// of instance `instance` as the column `column`: the end and the trace.
pub fn run_in_process(
    graph: pneutronic::graph::Graph,
    simulators: Vec<pneutronic::simulator::in_process::InProcess>,
    stop: f64,
    h: f64,
    algorithm: Box<
        dyn pneutronic::algorithm::Algorithm<pneutronic::simulator::in_process::InProcess>,
    >,
    (instance, vr, column): (usize, u32, &str),
) -> (
    pneutronic::execution::End,
    pneutronic::observer::trace::Trace,
) {
    use pneutronic::fmi2::model_description::VariableKind;
    use pneutronic::observer::sampler::Sampler;
    use pneutronic::observer::trace::TraceObserver;
    let mut simulators: Vec<_> = simulators.into_iter().map(Some).collect();
    let n = simulators.len();
    let execution = pneutronic::execution::Execution::new(graph, 0.0, stop, h, algorithm)
        .expect("a valid system");
    let mut sampler = Sampler::new(n);
    sampler.add(instance, VariableKind::Real, vr);
    let mut trace = TraceObserver::new(vec![column.to_string()], sampler);
    let end = execution.run(
        |i, _| Ok(simulators[i].take().expect("each instance once")),
        &mut [&mut trace],
    );
    (end, trace.trace)
}
