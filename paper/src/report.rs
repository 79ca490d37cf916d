//! `report.md`: the paper's headline numbers beside this run's, the
//! trials, the parameters used, the figures, and the co-simulation against
//! the monolithic reference when `reference.json` exists. Every number
//! comes from the run (or the files it reads); none is typed here except
//! the paper's own values, which are quoted with their section.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::{End, PaperSystem, Param, Positioning, RunInfo, Scenario};
use pneutronic::wiring::Typed;
use pneutronic::Error;
use pneutronic::Outcome;

/// The paper's value of a headline figure, as text, with where it is said.
struct PaperValue {
    /// Value in m, if the paper gives one.
    value_m: Option<f64>,
    text: &'static str,
}

fn mm(x: f64) -> String {
    format!("{:.4} mm", x * 1e3)
}

fn paper_gross() -> PaperValue {
    // Section 3 (simulation) and section 4 (experiment): "ε_p* = 0.2 mm".
    PaperValue {
        value_m: Some(0.2e-3),
        text: "0.2 mm (sections 3 and 4)",
    }
}

fn paper_final(s: Option<Scenario>) -> PaperValue {
    match s {
        Some(Scenario::PaperSimulation) => PaperValue {
            value_m: Some(0.02e-3),
            text: "0.02 mm (section 3, simulation)",
        },
        _ => PaperValue {
            value_m: Some(0.05e-3),
            text: "0.05 mm (section 4, experiment)",
        },
    }
}

fn verdict(ours: Option<f64>, paper: &PaperValue) -> &'static str {
    match (ours, paper.value_m) {
        (Some(o), Some(p)) if o <= p => "yes",
        (Some(_), Some(_)) => "**no**",
        _ => "-",
    }
}

fn typed(v: &Typed, unit: Option<&str>) -> String {
    match v {
        Typed::Real(x) => match unit {
            Some("m") => format!("{x} m ({} mm)", x * 1e3),
            Some(u) if u != "1" => format!("{x} {u}"),
            _ => format!("{x}"),
        },
        other => other.to_string(),
    }
}

/// The co-simulation vs reference table, from `reference.json`
/// (`{"reference_final_m", "cosim": [{"step_s","final_m","gap_m","trials"}]}`).
fn reference_table(path: &Path, out: &mut String) -> Result<(), Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        Error::io(
            path,
            std::io::Error::other(format!("not readable JSON: {e}")),
        )
    })?;
    let _ = writeln!(out, "## Co-simulation against the monolithic reference\n");
    let _ = writeln!(out, "From `{}`.", path.display());
    if let Some(r) = json["reference_final_m"].as_f64() {
        let _ = writeln!(
            out,
            "Monolithic reference (one solver, no FMI): final load position {} m.\n",
            r
        );
    }
    let _ = writeln!(
        out,
        "| communication step | final load position | gap to the reference | trials |"
    );
    let _ = writeln!(out, "|---|---|---|---|");
    for c in json["cosim"].as_array().into_iter().flatten() {
        let f = |k: &str| c[k].as_f64().map_or("-".to_string(), |x| format!("{x}"));
        let gap = c["gap_m"]
            .as_f64()
            .map_or("-".to_string(), |g| format!("{:.3} µm", g * 1e6));
        let _ = writeln!(
            out,
            "| {} s | {} m | {gap} | {} |",
            f("step_s"),
            f("final_m"),
            c["trials"]
        );
    }
    let _ = writeln!(out);
    convergence_section(path, &json, out)
}

/// The convergence study of `reference.json` (its `convergence` rows),
/// as a table and a log-log figure written beside it; nothing when the
/// study was not run.
fn convergence_section(
    path: &Path,
    json: &serde_json::Value,
    out: &mut String,
) -> Result<(), Error> {
    let Some(rows) = json["convergence"]["rows"].as_array() else {
        return Ok(());
    };
    let _ = writeln!(
        out,
        "## Convergence of the coupling algorithms
"
    );
    let _ = writeln!(
        out,
        "Every built-in algorithm at every communication step against the monolithic reference ({} trials). \
         Trajectory gap: largest |Δ y_load| over the whole run; trial 1: the same up to the first AR -> AL switch, \
         while the same commands drive both runs (the coupling error alone); stop gaps: the sampled stop \
         position of each trial against the reference's.\n",
        json["convergence"]["reference_trials"]
    );
    let _ = writeln!(
        out,
        "| algorithm | h | trials | trajectory gap | trial-1 gap | stop gap per trial | doSteps | wall |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    let um = |v: &serde_json::Value| {
        v.as_f64()
            .map_or("-".into(), |x| format!("{:.1} µm", x * 1e6))
    };
    let mut points = Vec::new();
    for r in rows {
        let stops: Vec<String> = r["stop_gaps_m"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|g| format!("{:.1}", g.as_f64().unwrap_or(f64::NAN) * 1e6))
            .collect();
        let step = r["step_s"].as_f64().unwrap_or(f64::NAN);
        let name = r["algorithm"].as_str().unwrap_or("?").to_string();
        let trials = match (&r["trials"], r["error"].as_str()) {
            (_, Some(e)) => format!("error: {e}"),
            (t, None) => t.to_string(),
        };
        let _ = writeln!(
            out,
            "| {name} | {} ms | {trials} | {} | {} | {} µm | {} | {:.2} s |",
            step * 1e3,
            um(&r["trajectory_gap_m"]),
            um(&r["first_trial_gap_m"]),
            stops.join(" / "),
            r["do_steps"],
            r["wall_time_s"].as_f64().unwrap_or(f64::NAN),
        );
        if let Some(g) = r["first_trial_gap_m"].as_f64() {
            points.push((name, step, g));
        }
    }
    let _ = writeln!(out);
    let dir = path.parent().unwrap_or(Path::new("."));
    let figure = dir.join("convergence.png");
    crate::figures::convergence::draw(&points, "trial 1, same commands", &figure)?;
    let caption = "Convergence: trial-1 gap to the reference against the communication step \
                   (algorithms that give the same run draw over each other)";
    let _ = writeln!(out, "### {caption}\n\n![{caption}](convergence.png)\n");
    Ok(())
}

/// `reference.json` of the output folder, if the reference was run into
/// it (`cargo xtask run` does). Only there: a file elsewhere may belong to
/// another run.
pub fn reference_json(output_dir: &Path) -> Option<PathBuf> {
    Some(output_dir.join("reference.json")).filter(|p| p.is_file())
}

pub fn render(
    paper: &PaperSystem,
    outcome: &Outcome,
    p: &Positioning,
    figures: &[PathBuf],
    info: &RunInfo,
    reference: Option<&Path>,
) -> Result<String, Error> {
    let s = &outcome.summary;
    let mut out = String::new();
    let title = match info.scenario {
        Some(Scenario::PaperExperiment) => "the paper's experiment (section 4)",
        Some(Scenario::PaperSimulation) => "the paper's simulation (section 3)",
        None => "a run of the positioning system",
    };
    let _ = writeln!(out, "# pneutronic: {title}\n");
    let _ = writeln!(
        out,
        "Generated by `pneutronic run` from this run: system `{}`{}, {} with a communication step of {} s, \
         t = {} s reached of {} s in {} steps (wall {:.3} s), status {}{}.\n",
        info.system,
        info.scenario.map_or(String::new(), |sc| format!(", scenario `{}`", sc.file())),
        s.algorithm,
        s.step_size,
        s.time_reached,
        s.stop_time,
        s.steps,
        s.wall_time_s,
        s.status,
        s.error.as_ref().map_or(String::new(), |e| format!(" ({e})")),
    );

    let _ = writeln!(out, "## The paper's numbers and ours\n");
    let _ = writeln!(out, "| figure | paper | this run | within the paper's |");
    let _ = writeln!(out, "|---|---|---|---|");
    let state = match p.end {
        End::Done => "Done",
        End::Failed => "Failed",
        End::NotDone => "not done by stop time",
    };
    let _ = writeln!(out, "| outcome | positioned | {state} | - |");
    let _ = writeln!(
        out,
        "| pneumatic trials | not stated (Fig. 17 shows the steps) | {} | - |",
        p.trials
    );
    let g = paper_gross();
    let _ = writeln!(
        out,
        "| gross pneumatic error ε_p* (accepted trial, transducer) | {} | {} (band ε_p = {}) | {} |",
        g.text,
        p.gross_error_m.map_or("-".into(), mm),
        mm(paper.eps_p),
        verdict(p.gross_error_m, &g)
    );
    let f = paper_final(info.scenario);
    let _ = writeln!(
        out,
        "| final error ε_p** (true load position) | {} | {} (band ε_piezo = {}) | {} |",
        f.text,
        mm(p.final_error_m),
        mm(paper.eps_piezo),
        verdict(Some(p.final_error_m), &f)
    );
    let _ = writeln!(
        out,
        "| final error as the transducer reports it | - (resolution 0.025 mm) | {} | - |",
        mm(p.final_error_measured_m)
    );
    let _ = writeln!(
        out,
        "| time to done | not stated | {} | - |",
        p.time_to_done_s.map_or("-".into(), |t| format!("{t:.3} s"))
    );
    let learned = p
        .trials_detail
        .iter()
        .find(|t| t.accepted)
        .or(p.trials_detail.last());
    let _ = writeln!(
        out,
        "| learned braking start y_f | not stated (y_f,0 = 220 mm) | {} | - |",
        learned.map_or("-".into(), |t| format!(
            "{:.3} mm (trial {})",
            t.y_f_m * 1e3,
            t.k
        ))
    );
    let _ = writeln!(out);

    let _ = writeln!(out, "## Trials\n");
    let _ = writeln!(out, "| k | braking start y_f,k | stop y_k (transducer) | ε_k = y_p - y_k | true load position | measured at | accepted |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    for t in &p.trials_detail {
        let _ = writeln!(
            out,
            "| {} | {:.3} mm | {:.3} mm | {:+.3} mm | {:.4} mm | {:.3} s | {} |",
            t.k,
            t.y_f_m * 1e3,
            t.y_stop_m * 1e3,
            t.error_m * 1e3,
            t.y_stop_true_m * 1e3,
            t.t_stop_s,
            if t.accepted { "yes" } else { "" }
        );
    }
    let _ = writeln!(out);

    let _ = writeln!(out, "## Parameters used\n");
    let _ = writeln!(out, "As set on the FMUs in this run (the scenario file, the system, `--set`), else the FMU's start value.\n");
    let _ = writeln!(out, "| parameter | value | from | meaning |");
    let _ = writeln!(out, "|---|---|---|---|");
    for Param {
        name,
        value,
        unit,
        origin,
        description,
    } in &paper.parameters
    {
        let _ = writeln!(
            out,
            "| `{name}` | {} | {origin} | {} |",
            typed(value, unit.as_deref()),
            description.as_deref().unwrap_or("").replace('|', "/")
        );
    }
    let _ = writeln!(out);

    let _ = writeln!(out, "## Figures\n");
    for fig in figures {
        let file = fig
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let caption = match file.as_str() {
            "fig15a_pneumatic.png" => {
                "Fig. 15 a: pneumatic positioning, phases marked, target and braking starts"
            }
            "fig15b_piezo.png" => "Fig. 15 b: the piezo correction",
            "fig17_trials.png" => "Fig. 17: trial-by-trial refinement",
            "fig18_piezo.png" => {
                "Fig. 18: piezo stage characteristic (bench run of the piezo FMU, 0 -> 10 -> 0 V)"
            }
            "fig11_valve.png" => {
                "Fig. 11: electromagnet step response (bench run of the valve FMU, 24 V step)"
            }
            _ => "",
        };
        let _ = writeln!(out, "### {caption}\n\n![{caption}]({file})\n");
    }

    if let Some(r) = reference {
        reference_table(r, &mut out)?;
    }
    Ok(out)
}

pub fn write(
    path: &Path,
    paper: &PaperSystem,
    outcome: &Outcome,
    p: &Positioning,
    figures: &[PathBuf],
    info: &RunInfo,
) -> Result<(), Error> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let reference = reference_json(dir);
    let text = render(paper, outcome, p, figures, info, reference.as_deref())?;
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_convergence_study_becomes_a_table_and_a_log_log_figure() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("reference.json");
        let row = |a: &str, h: f64, g: f64| {
            serde_json::json!({
                "algorithm": a, "step_s": h, "trials": 4, "stop_gaps_m": [1e-5, 2e-5],
                "trajectory_gap_m": 3.0 * g, "first_trial_gap_m": g, "final_gap_m": 1e-7,
                "do_steps": 1000, "wall_time_s": 0.5, "error": null
            })
        };
        let json = serde_json::json!({"convergence": {"reference_trials": 4, "rows": [
            row("gauss-seidel", 1e-3, 3e-4), row("gauss-seidel", 5e-4, 8e-5),
            row("jacobi", 1e-3, 1e-3),
            {"algorithm": "jacobi", "step_s": 5e-4, "trials": null, "stop_gaps_m": [],
             "trajectory_gap_m": null, "first_trial_gap_m": null, "final_gap_m": null,
             "do_steps": 0, "wall_time_s": 0.0, "error": "it failed"}
        ]}});
        let mut out = String::new();
        convergence_section(&path, &json, &mut out).unwrap();
        assert!(
            out.contains("| gauss-seidel | 0.5 ms | 4 | 240.0 µm | 80.0 µm | 10.0 / 20.0 µm | 1000 | 0.50 s |"),
            "{out}"
        );
        assert!(
            out.contains("| jacobi | 0.5 ms | error: it failed |"),
            "{out}"
        );
        assert!(out.contains("![Convergence"), "{out}");
        let png = std::fs::File::open(dir.path().join("convergence.png")).unwrap();
        let info = png::Decoder::new(png).read_info().unwrap();
        assert_eq!(
            (info.info().width, info.info().height),
            crate::figures::SIZE
        );
        // No study, no section.
        let mut none = String::new();
        convergence_section(&path, &serde_json::json!({}), &mut none).unwrap();
        assert!(none.is_empty());
    }
}
