//! The paper's experiment end to end through the `pneutronic` binary: the
//! two scenarios reach issue 8's Done-when numbers, the figures and the
//! report are written; the paper layer stays off for other systems; the
//! scenario files work through a plain SSP system-level binding too.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use pneutronic::paper::Scenario;
use pneutronic::SystemDescription;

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

/// `pneutronic run <args> --output-dir <out> --fmu-dir <dist>`; the summary.
fn run(out: &Path, args: &[&str]) -> serde_json::Value {
    let done = Command::new(env!("CARGO_BIN_EXE_pneutronic"))
        .arg("run")
        .args(args)
        .args(["--quiet", "--output-dir"])
        .arg(out)
        .arg("--fmu-dir")
        .arg(fmu_dir())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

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
fn the_paper_experiment_is_the_default_and_meets_issue_8() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let summary = run(&out, &[]);
    assert_eq!(summary["status"], "ok");
    let p = positioning(&summary);
    assert_eq!(p["done"], true, "{p}");
    let trials = p["trials"].as_i64().unwrap();
    assert!((1..=5).contains(&trials), "{p}");
    assert!(num(p, "gross_error_m") <= 1e-3, "{p}");
    assert!(num(p, "final_error_m") <= 0.05e-3, "{p}");
    assert!(num(p, "final_error_measured_m") <= 0.025e-3, "{p}");
    assert!(num(p, "time_to_done_s") > 0.0 && num(p, "time_to_done_s") < 5.0);
    // one row per trial ended, k = 1.., the last accepted, its |ε| the gross error
    let detail = p["trials_detail"].as_array().unwrap();
    assert_eq!(detail.len() as i64, trials);
    for (i, t) in detail.iter().enumerate() {
        assert_eq!(t["k"].as_i64().unwrap(), i as i64 + 1);
        // ε_k = y_p - y_stop,k as the controller measured it
        assert!(
            (num(t, "error_m") - (0.25 - num(t, "y_stop_m"))).abs() < 1e-12,
            "{t}"
        );
    }
    let last = detail.last().unwrap();
    assert_eq!(last["accepted"], true);
    assert_eq!(num(last, "error_m").abs(), num(p, "gross_error_m"));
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
fn the_paper_simulation_meets_issue_8() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let summary = run(&out, &["--scenario", "paper-simulation"]);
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
    // only one column in the CSV; the positioning is computed all the same
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let summary = run(&out, &["--record", "dpa.z", "--output-interval", "0.01"]);
    let header = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(header.lines().next().unwrap(), "time,dpa.z");
    let p = positioning(&summary);
    assert_eq!(p["done"], true, "{p}");
    assert!(num(p, "gross_error_m") <= 1e-3);
}

#[test]
fn the_paper_layer_is_off_for_a_system_without_the_controller() {
    let dir = tempfile::tempdir().unwrap();
    let system = gain_lag_system(dir.path(), 0.1);
    let out = dir.path().join("out");
    let summary = run(&out, &[system.to_str().unwrap()]);
    assert_eq!(summary["status"], "ok");
    assert!(summary.get("positioning").is_none(), "{summary}");
    assert!(!out.join("report.md").exists() && !out.join("fig15a_pneumatic.png").exists());
}

/// Another SSP tool gets the scenario by binding the `.ssv` file at system
/// level: our reader, given such a system, sets the very same values as
/// `--scenario`.
#[test]
fn a_scenario_file_bound_in_an_ssd_is_the_cli_scenario() {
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
        let bound = SystemDescription::open(&write(dir.path(), "bound.ssd", &text)).unwrap();
        let mut cli = SystemDescription::positioning(dir.path()).unwrap();
        s.apply(&mut cli).unwrap();
        let values = |d: &SystemDescription| {
            d.parameters
                .iter()
                .map(|p| (p.name.clone(), p.value.clone()))
                .collect::<Vec<_>>()
        };
        assert!(!bound.parameters.is_empty());
        assert_eq!(values(&bound), values(&cli), "{file}");
    }
}
