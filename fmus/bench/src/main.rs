//! `cargo run --release -p fmu-bench [-- REPEATS [H]]`: one run of the table
//! of µs per doStep, each FMU driven and at rest, with the restarted
//! diffsol BDF (the integrator before the persistent one) and with the
//! models' own method (ROS34PW2), in the same process on the same code.
//! Each figure is the median of REPEATS (default 5) fresh runs of 2000
//! timed steps after 500 steps into the regime, each step H seconds
//! (default 1 ms; 0.0001 shows the fixed cost of a doStep).

use fmu_bench::{time_case, Case, CylinderCase, LagCase, PiezoCase, ValveCase};
use fmu_export::ode::{override_method, Integrator, Method};

const WARM: u64 = 500;
const STEPS: u64 = 2000;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// µs per doStep of the case `make(driven)` builds, median of `repeats`.
fn cost(repeats: usize, driven: bool, name: &str) -> f64 {
    median(
        (0..repeats)
            .map(|_| match name {
                // The cylinder's drive steps a valve too: count only the
                // cylinder's own doStep.
                "cylinder" => {
                    let mut c = CylinderCase::new(driven);
                    for k in 0..WARM {
                        c.step(k);
                    }
                    c.busy = 0.0;
                    for k in WARM..WARM + STEPS {
                        c.step(k);
                    }
                    c.busy * 1e6 / STEPS as f64
                }
                "valve" => time_case(&mut ValveCase::new(driven), WARM, STEPS),
                "piezo" => time_case(&mut PiezoCase::new(driven), WARM, STEPS),
                _ => time_case(&mut LagCase::new(driven), WARM, STEPS),
            })
            .collect(),
    )
}

/// Per doStep of the models' own method over `STEPS` driven steps after
/// `WARM`: accepted and rejected internal steps, Jacobians, events, and the
/// share of doSteps skipped at rest.
fn print_stats() {
    println!("\nper driven doStep, models' own method (ROS34PW2)");
    println!(
        "{:<10} {:>8} {:>9} {:>10} {:>8} {:>8}",
        "FMU", "steps", "rejected", "jacobians", "events", "quiet"
    );
    let row = |name: &str, before: &Integrator, after: &Integrator| {
        let per = |a: u64, b: u64| (a - b) as f64 / STEPS as f64;
        println!(
            "{:<10} {:>8.2} {:>9.3} {:>10.3} {:>8.3} {:>7.0}%",
            name,
            per(after.steps, before.steps),
            per(after.rejected, before.rejected),
            per(after.jacobians, before.jacobians),
            per(after.events, before.events),
            100.0 * per(after.quiet_steps, before.quiet_steps)
        );
    };
    let mut v = ValveCase::new(true);
    (0..WARM).for_each(|k| v.step(k));
    let before = v.i.model().physics().integrator.clone();
    (WARM..WARM + STEPS).for_each(|k| v.step(k));
    row("valve", &before, &v.i.model().physics().integrator);
    let mut c = CylinderCase::new(true);
    (0..WARM).for_each(|k| c.step(k));
    let before = c.i.model().integrator_stats().clone();
    (WARM..WARM + STEPS).for_each(|k| c.step(k));
    row("cylinder", &before, c.i.model().integrator_stats());
    let mut p = PiezoCase::new(true);
    (0..WARM).for_each(|k| p.step(k));
    let before = p.i.model().integrator_stats().clone();
    (WARM..WARM + STEPS).for_each(|k| p.step(k));
    row("piezo", &before, p.i.model().integrator_stats());
}

fn main() {
    let repeats = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("REPEATS must be a count"))
        .unwrap_or(5);
    if let Some(h) = std::env::args().nth(2) {
        fmu_bench::set_step_size(h.parse().expect("H must be a step size in seconds"));
    }
    println!(
        "µs per doStep, h = {} ms, median of {repeats}",
        fmu_bench::step_size() * 1e3
    );
    println!(
        "{:<10} {:>12} {:>12} {:>8} {:>12} {:>12} {:>8}",
        "FMU", "driven old", "driven new", "gain", "rest old", "rest new", "gain"
    );
    for name in ["valve", "cylinder", "piezo", "lag"] {
        let mut row = [0.0; 4];
        for (j, (driven, method)) in [
            (true, Some(Method::DiffsolBdfRestart)),
            (true, None),
            (false, Some(Method::DiffsolBdfRestart)),
            (false, None),
        ]
        .into_iter()
        .enumerate()
        {
            override_method(method);
            row[j] = cost(repeats, driven, name);
        }
        override_method(None);
        println!(
            "{:<10} {:>12.3} {:>12.3} {:>7.1}x {:>12.3} {:>12.3} {:>7.1}x",
            name,
            row[0],
            row[1],
            row[0] / row[1],
            row[2],
            row[3],
            row[2] / row[3]
        );
    }
    print_stats();
}
