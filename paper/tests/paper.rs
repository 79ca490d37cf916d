//! The paper's experiment end to end through the paper layer on the
//! master library: the two scenarios reach the paper's numbers, the
//! figures and the report are written; the layer stays off for a system
//! that does not opt in; the scenario files work through a plain SSP
//! system-level binding too.

#[path = "../../master/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};

use common::*;
use pneutronic::{RunOptions, Simulation, SystemDescription};
use pneutronic_paper::{figures, finish, PaperSystem, RunInfo, Scenario};

const FIGURES: [&str; 5] = [
    "fig15a_pneumatic.png",
    "fig15b_piezo.png",
    "fig17_trials.png",
    "fig18_piezo.png",
    "fig11_valve.png",
];

fn fmu_dir() -> PathBuf {
    fmu("controller").parent().unwrap().to_path_buf()
}

/// A run of `system` (default: the embedded positioning system) with
/// `scenario`, into `out`, the paper layer on if the system opts in: what
/// `pneutronic run` composes. The summary.json written, the paper layer.
fn run(
    out: &Path,
    system: Option<&Path>,
    scenario: Option<Scenario>,
    options: RunOptions,
) -> (serde_json::Value, Option<PaperSystem>) {
    let mut system = match system {
        Some(p) => SystemDescription::open(p).unwrap(),
        None => SystemDescription::positioning(&fmu_dir()).unwrap(),
    };
    if let Some(s) = scenario {
        s.apply(&mut system).unwrap();
    }
    let options = RunOptions {
        fmu_dir: Some(fmu_dir()),
        output_dir: Some(out.to_path_buf()),
        ..options
    };
    let mut sim = Simulation::new(&system, options).unwrap();
    let paper = PaperSystem::from_system(&sim, &system, &[]).unwrap();
    if let Some(p) = &paper {
        sim.trace(&p.trace_columns()).unwrap();
    }
    let mut outcome = sim.run();
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    if let Some(p) = &paper {
        let info = RunInfo {
            scenario,
            system: "systems/positioning.ssd".into(),
        };
        finish(p, &mut outcome, Some(out), &info).unwrap();
    }
    let summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (summary, paper)
}

/// The transducer resolution of both scenarios [m] (section 4: 0.025 mm).
const RESOLUTION: f64 = 0.025e-3;

/// Decode a PNG: (width, height, number of distinct colours).
fn decode(path: &Path) -> (u32, u32, usize) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let bytes = &buf[..info.buffer_size()];
    let px = info.color_type.samples();
    let mut colours: Vec<&[u8]> = bytes.chunks(px).collect();
    colours.sort();
    colours.dedup();
    (info.width, info.height, colours.len())
}

fn assert_figures_and_report(out: &Path, paper_final: &str) -> String {
    for f in FIGURES {
        let (w, h, colours) = decode(&out.join(f));
        assert_eq!((w, h), (1200, 800), "{f}");
        // lines, bands, text: far more than a blank or one-colour image
        assert!(colours > 50, "{f}: only {colours} colours");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for row in [
        "| pneumatic trials |",
        "| gross pneumatic error ε_p* (accepted trial, transducer) | 0.2 mm",
        paper_final,
        "| time to done |",
        "| learned braking start y_f |",
        "| `bec.y_p` | 0.25 m (250 mm) |",
        "| `mpl.friction_on` |",
    ] {
        assert!(
            report.contains(row),
            "report.md has no row {row:?}:\n{report}"
        );
    }
    for f in FIGURES {
        assert!(
            report.contains(&format!("]({f})")),
            "report.md does not embed {f}"
        );
    }
    report
}

fn positioning(summary: &serde_json::Value) -> &serde_json::Value {
    let p = &summary["positioning"];
    assert!(p.is_object(), "summary.json has no positioning: {summary}");
    p
}

fn num(p: &serde_json::Value, key: &str) -> f64 {
    p[key]
        .as_f64()
        .unwrap_or_else(|| panic!("positioning.{key} is not a number: {p}"))
}

#[test]
fn the_paper_experiment_meets_the_papers_numbers() {
    if !packaged(&["valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (summary, paper) = run(
        &out,
        None,
        Some(Scenario::PaperExperiment),
        RunOptions::default(),
    );
    let paper = paper.expect("the positioning system opts in");
    assert_eq!(summary["status"], "ok");
    let p = positioning(&summary);
    assert_eq!(p["done"], true, "{p}");
    let trials = p["trials"].as_i64().unwrap();
    // Done before the controller's limit of max_trials = 10 (the
    // monolithic reference needs 6; the reference crate's tests hold the
    // co-simulation to that count).
    assert!((1..10).contains(&trials), "{p}");
    assert!(num(p, "gross_error_m") <= 1e-3, "{p}");
    assert!(num(p, "final_error_m") <= 0.05e-3, "{p}");
    assert!(num(p, "final_error_measured_m") <= 0.025e-3, "{p}");
    assert!(num(p, "time_to_done_s") > 0.0 && num(p, "time_to_done_s") < 5.0);
    // one row per trial ended, k = 1.., the last accepted
    let detail = p["trials_detail"].as_array().unwrap();
    assert_eq!(detail.len() as i64, trials);
    for (i, t) in detail.iter().enumerate() {
        assert_eq!(t["k"].as_i64().unwrap(), i as i64 + 1);
        // The stop the controller measured is a whole transducer count ...
        let counts = num(t, "y_stop_m") / RESOLUTION;
        assert!((counts - counts.round()).abs() < 1e-6, "{t}");
        // ... within a count of where the load (the piezo FMU's output,
        // not the controller) really was: the brake holds the slide.
        assert!(
            (num(t, "y_stop_m") - num(t, "y_stop_true_m")).abs() <= RESOLUTION,
            "{t}"
        );
    }
    let last = detail.last().unwrap();
    assert_eq!(last["accepted"], true);
    // Fig. 4: the piezo takes over only where |ε_k| is inside the band
    // ε_p and the piezo's range; every trial before was refused, so it
    // ended outside one of them or (while trials remain) outside the
    // paper's gross error ε_gross.
    let band = paper
        .eps_p
        .min(paper.piezo_range.expect("the controller has one"));
    assert!(num(last, "error_m").abs() <= band, "{last}");
    let refused = band.min(paper.eps_gross.expect("the controller has one"));
    for t in &detail[..detail.len() - 1] {
        assert!(num(t, "error_m").abs() > refused, "{t}");
    }
    // the experiment's y_f,0 = 220 mm
    assert_eq!(num(&detail[0], "y_f_m"), 0.22);
    let report = assert_figures_and_report(
        &out,
        "| final error ε_p** (true load position) | 0.05 mm (section 4, experiment)",
    );
    assert!(report.contains("scenario `systems/paper-experiment.ssv`"));
    assert!(report.contains(&format!("| {trials} |")));
}

#[test]
fn the_paper_simulation_meets_the_papers_numbers() {
    if !packaged(&["valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (summary, _) = run(
        &out,
        None,
        Some(Scenario::PaperSimulation),
        RunOptions::default(),
    );
    let p = positioning(&summary);
    assert_eq!(p["done"], true, "{p}");
    assert!(num(p, "gross_error_m") <= 0.25e-3, "{p}");
    assert!(num(p, "final_error_m") <= 0.02e-3, "{p}");
    let report = assert_figures_and_report(
        &out,
        "| final error ε_p** (true load position) | 0.02 mm (section 3, simulation)",
    );
    assert!(
        report.contains("| `mpl.friction_on` | false | systems/paper-simulation.ssv |"),
        "{report}"
    );
    assert!(
        report.contains("| `bec.eps_piezo` | 0.0001 m (0.1 mm) | systems/paper-simulation.ssv |"),
        "{report}"
    );
}

#[test]
fn positioning_does_not_need_the_recorded_columns() {
    if !packaged(&["valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    // only one column in the CSV; the positioning is computed all the same
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let options = RunOptions {
        record: Some(vec!["dpa.z".into()]),
        output_interval: Some(0.01),
        ..RunOptions::default()
    };
    let (summary, _) = run(&out, None, Some(Scenario::PaperExperiment), options);
    let header = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(header.lines().next().unwrap(), "time,dpa.z");
    let p = positioning(&summary);
    assert_eq!(p["done"], true, "{p}");
    assert!(num(p, "gross_error_m") <= 1e-3);
}

#[test]
fn the_paper_layer_is_off_for_a_system_that_does_not_opt_in() {
    if !packaged(&["valve", "cylinder", "piezo", "controller", "lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_system(dir.path(), 0.1);
    let out = dir.path().join("out");
    let (summary, paper) = run(&out, Some(&system), None, RunOptions::default());
    assert!(paper.is_none());
    assert_eq!(summary["status"], "ok");
    assert!(summary.get("positioning").is_none(), "{summary}");
    assert!(!out.join("report.md").exists() && !out.join("fig15a_pneumatic.png").exists());
}

/// Another SSP tool gets the scenario by binding the `.ssv` file at system
/// level: our reader, given such a system, sets the very same values as
/// `--scenario`.
#[test]
fn a_scenario_file_bound_in_an_ssd_is_the_cli_scenario() {
    if !packaged(&["valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    for s in [Scenario::PaperExperiment, Scenario::PaperSimulation] {
        let file = format!("{}.ssv", s.name());
        std::fs::copy(root.join("systems").join(&file), dir.path().join(&file)).unwrap();
        let text = pneutronic::system::POSITIONING_SSD.replacen(
            "<ssd:Elements>",
            &format!("<ssd:ParameterBindings><ssd:ParameterBinding source=\"{file}\"/></ssd:ParameterBindings>\n    <ssd:Elements>"),
            1,
        );
        let mut bound = SystemDescription::open(&write(dir.path(), "bound.ssd", &text)).unwrap();
        assert!(!bound.parameters.is_empty());
        bound.bind_at_components().unwrap();
        let mut cli = SystemDescription::positioning(dir.path()).unwrap();
        s.apply(&mut cli).unwrap();
        // The value each component gets: the last binding of each name.
        let effective = |d: &SystemDescription| {
            let mut m = std::collections::BTreeMap::new();
            for c in &d.components {
                for p in &c.parameters {
                    m.insert((c.name.clone(), p.name.clone()), p.value.clone());
                }
            }
            m
        };
        assert!(effective(&cli).contains_key(&("mpl".into(), "friction_on".into())));
        assert_eq!(effective(&bound), effective(&cli), "{file}");
    }
}

/// The positioning system without its annotation: the very same FMUs,
/// connections and controller, but no opt-in, so no paper layer.
#[test]
fn the_controller_alone_does_not_switch_the_paper_layer_on() {
    if !packaged(&["valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let xml = pneutronic::system::POSITIONING_SSD;
    let start = xml
        .find("<ssc:Annotation type=\"org.pneutronic.paper\">")
        .unwrap();
    let end = start + xml[start..].find("</ssc:Annotation>").unwrap() + "</ssc:Annotation>".len();
    let text = format!("{}{}", &xml[..start], &xml[end..]);
    let system = SystemDescription::open(&write(dir.path(), "plain.ssd", &text)).unwrap();
    let options = RunOptions {
        fmu_dir: Some(fmu_dir()),
        stop_time: Some(0.01),
        ..RunOptions::default()
    };
    let sim = Simulation::new(&system, options).unwrap();
    assert!(PaperSystem::from_system(&sim, &system, &[])
        .unwrap()
        .is_none());
}

/// A run that failed before its first communication point leaves an empty
/// trace: the figures say so instead of indexing the first time.
#[test]
fn figures_of_an_empty_trace_are_an_error_not_a_panic() {
    if !packaged(&["valve", "cylinder", "piezo", "controller"]) {
        return;
    }
    let paper = PaperSystem {
        controller: "bec".into(),
        load: "sep.y_load".into(),
        slide: Some("mpl.y".into()),
        valve: None,
        piezo: None,
        y_p: 0.25,
        y_r: Some(0.2),
        eps_p: 1e-3,
        eps_piezo: 0.02e-3,
        piezo_range: None,
        eps_gross: None,
        resolution: Some(RESOLUTION),
        parameters: Vec::new(),
    };
    let trace = pneutronic::Trace {
        columns: paper.trace_columns(),
        values: vec![Vec::new(); paper.trace_columns().len()],
        time: Vec::new(),
    };
    let p = paper.positioning(&trace).unwrap();
    assert!(!p.done && p.trials == 0 && p.trials_detail.is_empty());
    let dir = tempfile::tempdir().unwrap();
    let e = figures::draw_all(&paper, &trace, &p, dir.path()).unwrap_err();
    assert!(
        e.to_string()
            .contains("the run reached 0 communication point(s), a time axis needs two"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no file written"
    );
}
