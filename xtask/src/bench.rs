//! `cargo xtask bench [--repeats N]`: the speed figures in one run, side by
//! side with the implementation before the persistent integrators where
//! this machine has it: each FMU's µs per doStep, driven and at rest, with
//! the old integrator and the new one (`fmu-bench`, same process, same
//! code), then the paper system's simulation wall and real-time factor at
//! h = 1 ms and 0.1 ms, this master with `dist/` (the cylinder at the
//! baseline's tolerance, and at the system's own) against a baseline master
//! with its FMUs (`$PNEUTRONIC_BASELINE`, default `/work/baseline`:
//! `pneutronic` and `dist/` in it; skipped with a note when absent); last
//! the runs per second of `pneutronic sweep` with 1 and 2 jobs.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::cmd;
use crate::dist::{self, Profile};
use crate::workspace::Workspace;

/// The communication steps the paper system is timed at [s].
const STEPS: [&str; 2] = ["0.001", "0.0001"];

/// What one paper run's summary.json says about speed.
struct Timing {
    wall_s: f64,
    real_time_factor: f64,
    /// (instance, µs per doStep)
    per_instance: Vec<(String, f64)>,
}

fn run_paper(
    master: &Path,
    fmu_dir: &Path,
    extra: &[&str],
    step: &str,
    out: &Path,
) -> Result<Timing> {
    let mut command = Command::new(master);
    command
        .args(["run"])
        .args(extra)
        .args(["--fmu-dir"])
        .arg(fmu_dir)
        .args(["--step", step, "--output-dir"])
        .arg(out);
    let output = command
        .output()
        .with_context(|| format!("could not start {}", master.display()))?;
    if !output.status.success() {
        bail!(
            "`{}` failed: {}",
            cmd::describe(&command),
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let path = out.join("summary.json");
    let text = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    let s: serde_json::Value =
        serde_json::from_slice(&text).with_context(|| format!("parsing {}", path.display()))?;
    let number = |v: &serde_json::Value, key: &str| {
        v[key]
            .as_f64()
            .with_context(|| format!("{} has no number {key}", path.display()))
    };
    let mut per_instance = Vec::new();
    for i in s["instances"].as_array().into_iter().flatten() {
        let name = i["name"].as_str().unwrap_or("?").to_string();
        let calls = number(i, "do_step_calls")?.max(1.0);
        per_instance.push((name, number(i, "do_step_time_s")? * 1e6 / calls));
    }
    Ok(Timing {
        wall_s: number(&s, "wall_time_s")?,
        real_time_factor: number(&s, "real_time_factor")?,
        per_instance,
    })
}

/// label, master binary, FMU folder, extra `run` arguments.
type Side = (&'static str, PathBuf, PathBuf, Vec<&'static str>);

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The medians of `repeats` runs, the runs of both masters interleaved so
/// that a change in the machine's load hits both.
fn paper_table(sides: &[Side], step: &str, repeats: usize, scratch: &Path) -> Result<()> {
    let mut timings: Vec<Vec<Timing>> = sides.iter().map(|_| Vec::new()).collect();
    for _ in 0..repeats {
        for (k, (label, master, fmus, extra)) in sides.iter().enumerate() {
            let out = scratch.join(format!("{label}-{step}"));
            timings[k].push(run_paper(master, fmus, extra, step, &out)?);
        }
    }
    println!("\npaper system, h = {step} s, median of {repeats} (simulation only)");
    let mut header = format!("{:<10} {:>9} {:>9}", "", "wall [s]", "x RT");
    for (name, _) in &timings[0][0].per_instance {
        header += &format!(" {:>9}", format!("{name} µs"));
    }
    println!("{header}");
    let mut walls = Vec::new();
    for (k, (label, _, _, _)) in sides.iter().enumerate() {
        let t = &timings[k];
        let wall = median(t.iter().map(|x| x.wall_s).collect());
        walls.push(wall);
        let mut line = format!(
            "{:<10} {:>9.4} {:>9.1}",
            label,
            wall,
            median(t.iter().map(|x| x.real_time_factor).collect())
        );
        for j in 0..t[0].per_instance.len() {
            line += &format!(
                " {:>9.3}",
                median(t.iter().map(|x| x.per_instance[j].1).collect())
            );
        }
        println!("{line}");
    }
    // The first side is the baseline when there is one: each other side's
    // gain over it.
    if sides.len() > 1 && sides[0].0 == "baseline" {
        for (k, (label, ..)) in sides.iter().enumerate().skip(1) {
            println!("gain {label}: {:.1}x", walls[0] / walls[k]);
        }
    }
    Ok(())
}

pub fn run(repeats: usize) -> Result<()> {
    let ws = Workspace::load()?;
    dist::run(&ws, Profile::Release)?;
    cmd::run(
        cmd::cargo()
            .args(["build", "--release", "-p", "pneutronic-cli"])
            .current_dir(&ws.root),
    )?;
    cmd::run(
        cmd::cargo()
            .args(["run", "--release", "-p", "fmu-bench", "--"])
            .arg(repeats.to_string())
            .current_dir(&ws.root),
    )?;
    let master = ws.target_dir.join("release/pneutronic");
    let mut sides = Vec::new();
    let baseline = std::env::var_os("PNEUTRONIC_BASELINE")
        .map_or_else(|| PathBuf::from("/work/baseline"), PathBuf::from);
    let (old_master, old_fmus) = (baseline.join("pneutronic"), baseline.join("dist"));
    if old_master.is_file() && old_fmus.is_dir() {
        sides.push(("baseline", old_master, old_fmus, Vec::new()));
    } else {
        println!(
            "\nno baseline master and FMUs in {} (set PNEUTRONIC_BASELINE): the paper system is timed without the column before",
            baseline.display()
        );
    }
    // The baseline master knows only Gauss-Seidel: the same algorithm on
    // both sides (the paper system's own default is now adaptive), so
    // that the difference is the FMUs' and the master's cost. The same
    // tolerances too: `this` runs the cylinder at its own 1e-7 as the
    // baseline does; `this-1e-9` at the 1e-9 the system now sets for it
    // (systems/positioning.ssd: what the whole run's convergence needs).
    sides.push((
        "this",
        master.clone(),
        ws.root.join("dist"),
        vec!["--algorithm", "gauss-seidel", "--tolerance", "mpl=1e-7"],
    ));
    sides.push((
        "this-1e-9",
        master,
        ws.root.join("dist"),
        vec!["--algorithm", "gauss-seidel"],
    ));
    let scratch = ws.target_dir.join("bench");
    for step in STEPS {
        paper_table(&sides, step, repeats, &scratch)?;
    }
    let this = ws.target_dir.join("release/pneutronic");
    crate::sweep_bench::table(&ws.root, &this, repeats, &scratch)?;
    Ok(())
}
