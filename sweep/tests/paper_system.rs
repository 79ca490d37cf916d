//! The shipped robustness spec on the paper's system: it passes the
//! check, and a short run of it gives a positioning row whose figures
//! agree with its own trace.

#[path = "../../master/tests/common/mod.rs"]
mod common;

use std::path::Path;

use pneutronic_sweep::{run_one, Spec, Status};

const FMUS: [&str; 4] = ["controller", "valve", "cylinder", "piezo"];

fn robustness() -> Spec {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut spec = Spec::from_file(&root.join("systems/robustness.toml")).unwrap();
    spec.set_fmu_dir(common::fmu("controller").parent().unwrap().to_path_buf())
        .unwrap();
    spec
}

#[test]
fn the_robustness_spec_passes_the_check_and_keeps_the_scenario_geometry() {
    if !common::packaged(&FMUS) {
        return;
    }
    let spec = robustness();
    spec.check().unwrap();
    assert_eq!(spec.samples, 200);
    for i in 0..spec.samples {
        let v = spec.sample(i);
        let get = |n: &str| v.iter().find(|(k, _)| k == n).unwrap().1;
        let y_p = get("bec.y_p");
        assert!((0.1..0.4).contains(&y_p));
        // paper-experiment.ssv's geometry (y_p 250, y_r 200, y_f0 220 mm)
        // moved with the target.
        assert!((get("bec.y_r") - (y_p - 0.05)).abs() < 1e-15);
        assert!((get("bec.y_f0") - (y_p - 0.03)).abs() < 1e-15);
        assert!(get("bec.y_r") < get("bec.y_f0") && get("bec.y_f0") < y_p);
        assert!((1.0..10.0).contains(&get("mpl.m_r")));
        assert!((4e5..8e5).contains(&get("mpl.P_a")));
        assert_eq!(get("mpl.P1_start"), get("mpl.P_a"));
        assert!((14.0..26.0).contains(&get("mpl.F_coulomb")));
        assert_eq!(get("mpl.F_static"), 1.5 * get("mpl.F_coulomb"));
    }
}

#[test]
fn a_short_run_of_the_paper_system_gives_its_positioning_figures() {
    if !common::packaged(&FMUS) {
        return;
    }
    let mut spec = robustness();
    spec.run.stop_time = Some(1.0);
    spec.figures.final_values = vec!["sep.y_load".into()];
    let row = run_one(&spec, 0);
    assert_eq!(row.status, Status::Done, "{row:?}");
    assert_eq!(row.time_reached, Some(1.0));
    let y_p = row.parameter("bec.y_p").unwrap();
    let y_load = row.figure("final:sep.y_load").unwrap();
    // The final error is the load's distance to this run's target.
    let final_error = row.figure("positioning:final_error_m").unwrap();
    assert!(
        (final_error - (y_load - y_p).abs()).abs() < 1e-12,
        "{row:?}"
    );
    // The load has left its start at y_p - 50 mm.
    assert!((y_load - (y_p - 0.05)).abs() > 1e-4, "{row:?}");
}
