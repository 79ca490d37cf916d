//! `profile_case CASE [rest] [dump] [STEPS [H]]`: nothing but STEPS doSteps
//! (default 200 000) of H seconds (default 1 ms) of one fmu-bench case,
//! driven unless `rest`, for an
//! instruction profile (`valgrind --tool=callgrind`) without the table's
//! other cases in it. CASE: valve, cylinder, piezo or lag.
//!
//! Prints a hash of the model value at the end (states, outputs and the
//! integrator's memory and statistics, through `Debug`, whose floats
//! round-trip exactly): two builds whose hashes agree computed the same
//! run bit for bit, which is how a pure speed change is checked. `dump`
//! prints that value instead, to compare two builds whose integrator
//! memory is laid out differently.

use std::collections::hash_map::DefaultHasher;
use std::fmt::Debug;
use std::hash::{Hash, Hasher};

use fmu_bench::{Case, CylinderCase, LagCase, PiezoCase, ValveCase};

fn run<C: Case>(mut case: C, steps: u64, dump: bool, model: impl Fn(&C) -> &dyn Debug) {
    for k in 0..steps {
        case.step(k);
    }
    if dump {
        println!("{:#?}", model(&case));
        return;
    }
    let mut hasher = DefaultHasher::new();
    format!("{:?}", model(&case)).hash(&mut hasher);
    println!(
        "model value hash after {steps} steps: {:016x}",
        hasher.finish()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map(String::as_str).unwrap_or("lag");
    let driven = !args.iter().any(|a| a == "rest");
    let dump = args.iter().any(|a| a == "dump");
    let mut numbers = args.iter().skip(1).filter_map(|a| a.parse::<f64>().ok());
    let steps = numbers.next().map_or(200_000, |s| s as u64);
    if let Some(h) = numbers.next() {
        fmu_bench::set_step_size(h);
    }
    match name {
        "valve" => run(ValveCase::new(driven), steps, dump, |c| c.i.model()),
        "cylinder" => run(CylinderCase::new(driven), steps, dump, |c| c.i.model()),
        "piezo" => run(PiezoCase::new(driven), steps, dump, |c| c.i.model()),
        "lag" => run(LagCase::new(driven), steps, dump, |c| c.i.model()),
        other => panic!("unknown case {other}: valve, cylinder, piezo or lag"),
    }
}
