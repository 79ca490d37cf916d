//! `cargo bench -p pneutronic`: what the master costs per FMU doStep.
//!
//! (a) the master's own overhead per doStep on a chain of trivial `gain`
//!     FMUs: the master's Gauss-Seidel step minus a bare loop that makes
//!     the same FMI calls (fmi2SetReal, fmi2DoStep, fmi2GetReal per
//!     instance) straight through the function pointers;
//! (b) FMPy's `FMU2Slave` doing the same calls on the same chain
//!     (benches/fmpy_loop.py, with tests/.venv), and the ratio;
//! (c) wall time against simulated time for the paper's system, when its
//!     FMUs are in `dist/` (or $PNEUTRONIC_FMU_DIRS).
//!
//! Criterion measures (a) as two benchmarks; the report at the end repeats
//! the figures in one table (best of several runs of many steps).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use criterion::{criterion_group, Criterion};
use pneutronic::simulator::isolated::IsolationOptions;
use pneutronic::{RunOptions, Simulation, SystemDescription};

const FMI_TRUE: i32 = 1;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn fmu_dirs() -> Vec<PathBuf> {
    match std::env::var("PNEUTRONIC_FMU_DIRS") {
        Ok(v) if !v.trim().is_empty() => v.split(':').map(PathBuf::from).collect(),
        _ => vec![root().join("dist"), root().join("target/test-fmus")],
    }
}

fn find(stem: &str) -> Option<PathBuf> {
    fmu_dirs()
        .into_iter()
        .map(|d| d.join(format!("{stem}.fmu")))
        .find(|p| p.is_file())
}

/// A chain src -> g1 -> ... of `n` gains, as an .ssd in `dir`.
fn chain(dir: &Path, n: usize) -> SystemDescription {
    let gain = find("gain").expect("gain.fmu not found: run `cargo xtask dist -p gain` first");
    let mut s = String::from(
        r#"<?xml version="1.0"?><ssd:SystemStructureDescription version="1.0" name="chain" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"><ssd:System name="chain"><ssd:Elements>"#,
    );
    for i in 0..n {
        s += &format!(
            r#"<ssd:Component name="g{i}" source="{}"/>"#,
            gain.display()
        );
    }
    s += "</ssd:Elements><ssd:Connections>";
    for i in 1..n {
        s += &format!(
            r#"<ssd:Connection startElement="g{}" startConnector="y" endElement="g{i}" endConnector="u"/>"#,
            i - 1
        );
    }
    s += "</ssd:Connections></ssd:System></ssd:SystemStructureDescription>";
    let path = dir.join(format!("chain{n}.ssd"));
    std::fs::write(&path, s).unwrap();
    SystemDescription::open(&path).unwrap()
}

/// A prepared simulation of the chain (no recording; a stop time far away).
fn prepared(dir: &Path, n: usize) -> Simulation {
    prepared_with(dir, n, None)
}

/// The same, each FMU in a worker process when `isolate` says so.
fn prepared_with(dir: &Path, n: usize, isolate: Option<IsolationOptions>) -> Simulation {
    let options = RunOptions {
        stop_time: Some(1e6),
        step_size: Some(1e-3),
        record: Some(vec![]),
        isolate,
        ..Default::default()
    };
    let mut sim = Simulation::new(&chain(dir, n), options).unwrap();
    sim.prepare().unwrap();
    sim
}

/// The same calls as the master, with nothing around them.
struct Bare {
    calls: Vec<(pneutronic::fmi2::c_api::fmi2Component, u32, u32)>,
}

fn bare_steps(sim: &mut Simulation, bare: &Bare, first: u64, count: u64) {
    let f = sim.instances_mut()[0]
        .instance_mut()
        .expect("the benchmark runs in process")
        .fmu()
        .clone();
    let f = f.functions();
    let mut value = 0.0f64;
    for n in first..first + count {
        let t = n as f64 * 1e-3;
        for &(c, u, y) in &bare.calls {
            // SAFETY: each component is a live, initialized instance of
            // `sim` (prepared, not freed while `sim` lives); the pointers
            // are to one value each, as the counts of 1 say.
            unsafe {
                (f.set_real)(c, &u, 1, &value);
                (f.do_step)(c, t, 1e-3, FMI_TRUE);
                (f.get_real)(c, &y, 1, &mut value);
            }
        }
    }
    std::hint::black_box(value);
}

fn bare_of(sim: &mut Simulation) -> Bare {
    let calls = sim
        .instances_mut()
        .iter_mut()
        .map(|s| {
            let i = s.instance_mut().expect("the benchmark runs in process");
            let vr = |name: &str| i.fmu().variable(name).unwrap().1.value_reference;
            (i.component(), vr("u"), vr("y"))
        })
        .collect();
    Bare { calls }
}

fn per_do_step(total: Duration, steps: u64, n: usize) -> f64 {
    total.as_secs_f64() * 1e6 / (steps as f64 * n as f64)
}

fn criterion_benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    for n in [2usize, 10] {
        let mut sim = prepared(dir.path(), n);
        let mut next = 0u64;
        c.bench_function(
            &format!("master gauss-seidel, chain of {n} gains, per communication step"),
            |b| {
                b.iter_custom(|iters| {
                    let t = Instant::now();
                    sim.advance(next, iters).unwrap();
                    next += iters;
                    t.elapsed()
                })
            },
        );
        let mut sim = prepared(dir.path(), n);
        let bare = bare_of(&mut sim);
        let mut next = 0u64;
        c.bench_function(
            &format!("bare FMI calls, chain of {n} gains, per communication step"),
            |b| {
                b.iter_custom(|iters| {
                    let t = Instant::now();
                    bare_steps(&mut sim, &bare, next, iters);
                    next += iters;
                    t.elapsed()
                })
            },
        );
    }
}

criterion_group!(benches, criterion_benches);

/// Best of `runs` timings of `steps` communication steps, in µs per doStep.
fn best(runs: usize, steps: u64, n: usize, mut f: impl FnMut(u64)) -> f64 {
    let mut first = 0;
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            f(first);
            first += steps;
            per_do_step(t.elapsed(), steps, n)
        })
        .fold(f64::INFINITY, f64::min)
}

fn fmpy(n: usize, steps: u64) -> Option<f64> {
    let python = root().join("tests/.venv/bin/python");
    let gain = find("gain")?;
    let out = std::process::Command::new(python)
        .arg(root().join("master/benches/fmpy_loop.py"))
        .arg(&gain)
        .args([n.to_string(), steps.to_string()])
        .output()
        .ok()?;
    if !out.status.success() {
        eprintln!(
            "fmpy_loop.py failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        return None;
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

fn report() {
    let dir = tempfile::tempdir().unwrap();
    println!("\n== pneutronic master overhead (best of 5 runs) ==");
    println!(
        "{:<12} {:>14} {:>14} {:>14} {:>14} {:>8}",
        "chain", "master [us]", "bare [us]", "overhead [us]", "FMPy [us]", "ratio"
    );
    for n in [2usize, 10] {
        let steps = 200_000 / n as u64;
        let mut sim = prepared(dir.path(), n);
        let master = best(5, steps, n, |first| sim.advance(first, steps).unwrap());
        let mut sim = prepared(dir.path(), n);
        let bare = bare_of(&mut sim);
        let raw = best(5, steps, n, |first| {
            bare_steps(&mut sim, &bare, first, steps)
        });
        let py = fmpy(n, 20_000 / n as u64);
        println!(
            "{:<12} {:>14.4} {:>14.4} {:>14.4} {:>14} {:>8}",
            format!("{n} gains"),
            master,
            raw,
            master - raw,
            py.map_or("-".into(), |p| format!("{p:.3}")),
            py.map_or("-".into(), |p| format!("{:.0}x", p / master))
        );
    }
    println!("(per FMU doStep, each with one fmi2SetReal and one fmi2GetReal; 'bare' = the same FMI calls with no master;");
    println!(" overhead = master - bare; ratio = FMPy FMU2Slave loop / master)");

    // --isolate: the same chain, each gain in a worker process, side by
    // side with the in-process run.
    let isolation = IsolationOptions {
        worker: Some(env!("CARGO_BIN_EXE_pneutronic-fmu-worker").into()),
        ..Default::default()
    };
    let steps = 20_000;
    let mut here = prepared(dir.path(), 2);
    let in_process = best(5, steps, 2, |first| here.advance(first, steps).unwrap());
    let mut there = prepared_with(dir.path(), 2, Some(isolation));
    let isolated = best(5, steps, 2, |first| there.advance(first, steps).unwrap());
    println!(
        "(b) --isolate, chain of 2 gains: {isolated:.2} us per FMU doStep (3 calls through the worker's pipe) against {in_process:.4} us in process ({:.0}x)",
        isolated / in_process
    );

    let paper: Vec<_> = ["controller", "valve", "cylinder", "piezo"]
        .iter()
        .map(|s| find(s))
        .collect();
    match paper.iter().all(|p| p.is_some()) {
        false => {
            println!("(c) paper system: skipped, its FMUs are not built yet (cargo xtask dist)")
        }
        true => {
            let fmu_dir = paper[0].as_ref().unwrap().parent().unwrap().to_path_buf();
            let system = SystemDescription::positioning(&fmu_dir).unwrap();
            let options = RunOptions {
                fmu_dir: Some(fmu_dir),
                ..Default::default()
            };
            match Simulation::new(&system, options) {
                Err(e) => println!("(c) paper system: cannot run: {e}"),
                Ok(sim) => {
                    let outcome = sim.run();
                    let s = &outcome.summary;
                    println!(
                        "(c) paper system: {} s simulated in {:.3} s wall = {:.1}x faster than real time ({}; status {})",
                        s.time_reached - s.start_time,
                        s.wall_time_s,
                        s.real_time_factor,
                        s.algorithm,
                        s.status
                    );
                    for i in &s.instances {
                        println!(
                            "    {:<4} {} doSteps, {:.3} s inside doStep",
                            i.name, i.do_step_calls, i.do_step_time_s
                        );
                    }
                }
            }
        }
    }
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    report();
}
