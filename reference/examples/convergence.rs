//! `cargo run --release -p pneutronic-reference --example convergence`:
//! the first trial of the paper experiment, co-simulation at h = 1 ms down
//! to 25 µs against the monolithic reference (the figures behind the test
//! `cosim_converges_to_the_reference_over_the_first_trial`), and the
//! reference's own sensitivity to its solver tolerance over the whole run.

use pneutronic_reference::compare::first_trial;
use pneutronic_reference::cosim;
use pneutronic_reference::reference::{run, Config};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = Config {
        stop_time: 0.7,
        ..Config::default()
    };
    let r = run(&config)?;
    let t1 = &r.trials_detail[0];
    println!(
        "reference: AL from {} s, trial 1 stops at {:.4} mm (true)",
        t1.t_brake_s,
        t1.y_stop_true_m * 1e3
    );
    println!(
        "{:>10} {:>22} {:>16} {:>12}",
        "h [ms]", "max |Δy| to AL [µm]", "|Δ stop| [µm]", "same switch"
    );
    for h in [1e-3, 5e-4, 2.5e-4, 1.25e-4, 1e-4, 5e-5, 2.5e-5] {
        let c = cosim::run(&config, h)?;
        let f = first_trial(&c.run, &r, h).ok_or("no first trial")?;
        println!(
            "{:>10} {:>22.2} {:>16.2} {:>12}",
            h * 1e3,
            f.trajectory_gap_m * 1e6,
            f.stop_gap_m * 1e6,
            f.same_switch_sample
        );
    }
    println!("\nreference over the whole run, by solver tolerance:");
    for tolerance in [1e-7, 1e-8, 1e-9] {
        let r = run(&Config {
            tolerance,
            ..Config::default()
        })?;
        println!(
            "  rtol {tolerance:e}: final {:.4} mm, {} trials, done {}, stops [mm] {}",
            r.final_m * 1e3,
            r.trials,
            r.done,
            r.stops_mm()
        );
    }
    Ok(())
}
