//! The monolithic reference against the co-simulation (issue 8).
//!
//! - `startup_is_each_fmus_initialize`: no FMUs needed, fast in debug too.
//! - `cosim_converges_to_the_reference_over_the_first_trial`: needs the
//!   packaged FMUs (`cargo xtask dist`; `PNEUTRONIC_FMU_DIRS`); runs 0.7 s
//!   of the experiment (≈ 3 s in a debug build, the FMUs are release
//!   builds either way).
//! - `done_when_of_issue_8`: the issue's criterion on the final load
//!   position, exactly as written.

use fmu_export::ode::OdeModel;
use pneutronic_reference::compare::{compare, first_trial, DEFAULT_STEP, GAP_BOUND};
use pneutronic_reference::cosim;
use pneutronic_reference::reference::{self, Config};

fn work_dir(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!(
        "pneutronic-reference-test-{}-{name}",
        std::process::id()
    ))
}

fn fmu_dir() -> std::path::PathBuf {
    cosim::fmu_dir().unwrap_or_else(|e| panic!("{e}"))
}

/// The plant and controller start exactly where each FMU's `initialize`
/// put it, and the couplings the plant computes from its own states
/// (sections, brake opening, acceleration, load position) are the values
/// the FMUs published as outputs at t0.
#[test]
fn startup_is_each_fmus_initialize() {
    let s = reference::start(&Config::default()).unwrap();
    let (f, p) = (&s.fmus, &s.plant);

    // States: valves (φ1 φ2 z v), cylinder, piezo.
    assert_eq!(
        [p.dpa.phi[0], p.dpa.phi[1], p.dpa.z, p.dpa.v],
        [f.dpa.phi1, f.dpa.phi2, f.dpa.z, f.dpa.v_spool]
    );
    assert_eq!(
        [p.dpf.phi[0], p.dpf.phi[1], p.dpf.z, p.dpf.v],
        [f.dpf.phi1, f.dpf.phi2, f.dpf.z, f.dpf.v_spool]
    );
    assert_eq!(p.mpl_state, f.mpl.state());
    assert_eq!(p.mpl_modes, f.mpl.modes());
    let mut sep = vec![0.0; f.sep.n_states()];
    f.sep.states(&mut sep);
    assert_eq!(p.sep_states, sep);
    assert_eq!(
        p.dpf.params.configuration,
        valve::physics::valve::Configuration::ThreeTwo
    );

    // Couplings, computed by the plant from its state vector.
    let u = p.cylinder_inputs_now();
    assert_eq!(u.supply, [f.dpa.section_supply_1, f.dpa.section_supply_2]);
    assert_eq!(
        u.exhaust,
        [f.dpa.section_1_exhaust, f.dpa.section_2_exhaust]
    );
    assert_eq!(u.brake_opening, f.dpf.opening);
    assert_eq!(p.acceleration(), f.mpl.a);
    assert_eq!(p.y_load(), f.sep.y_load);
    assert_eq!(p.u_a, f.bec.u_a);

    // The controller: the same program state as the FMU's.
    let sig = s.bec.signals();
    assert_eq!(
        [sig.u1, sig.u2, sig.u3, sig.u_a],
        [f.bec.u1, f.bec.u2, f.bec.u3, f.bec.u_a]
    );
    assert_eq!(s.bec.y_q(), f.bec.y_q);
    assert_eq!(s.bec.y_f(), f.bec.y_f);

    // Physical sense of that start: pressure centre (both supply edges
    // open, exhausts closed), brake valve vented, slide at rest where
    // positioning.ssd puts it (the retract position y_r, 0.2 m), the stage
    // at the 5 V mid-travel, 0.3 mm out.
    assert!(u.supply.iter().all(|&s| s > 1e-5) && u.exhaust == [0.0, 0.0]);
    assert_eq!(u.brake_opening, 0.0);
    assert_eq!((p.mpl_state.y, p.mpl_state.v), (0.2, 0.0));
    assert_eq!(f.mpl.y_start, f.bec.y_r, "trials start from y_r");
    assert!(
        (p.y_load() - 0.2 - 0.3e-3).abs() < 0.05e-3,
        "y_load(0) = {}",
        p.y_load()
    );
}

/// Over the first trial both runs get the same commands until the braking
/// start, so the co-simulation's gap to the reference up to the earlier
/// switch is its error on the continuous dynamics: it must shrink at every
/// halving of the step, towards zero. At h = 1 ms that error (~0.3 mm) is
/// enough to cross y_f one sample earlier (the comparison of the whole
/// run, below, covers 1 ms); from h = 0.5 ms on both switch at the same
/// sample, and then the stop gap shrinks too (first order: the
/// Gauss-Seidel cylinder sees the valve's sections of the step's end, a
/// shift of about h/2, i.e. ≈ 0.4 mm at 0.8 m/s for h = 1 ms).
///
/// Also checks the multi-rate handling at h < T_s: at h = 0.5 ms the
/// controller FMU (step multiple 1) must sample only in the steps that
/// start at a sample instant, every other step.
#[test]
fn cosim_converges_to_the_reference_over_the_first_trial() {
    let dir = fmu_dir();
    let config = Config {
        stop_time: 0.7,
        ..Config::default()
    };
    let r = reference::run(&config).unwrap();
    let t1 = r
        .trials_detail
        .first()
        .expect("the reference measures trial 1 before 0.7 s");
    assert_eq!(t1.k, 1);
    assert_eq!(t1.y_f_m, 0.22);

    let work = work_dir("first-trial");
    let mut previous: Option<(f64, f64, f64, bool)> = None;
    // Quartering steps from h/2: the trajectory error is first order
    // overall, but not smoothly so at every single halving (measured:
    // 304, 79, 64, 30, 24, 13, 6.9 µm at 1, 1/2, 1/4, 1/8, 1/10, 1/20,
    // 1/40 ms), so each quartering must at least halve it.
    for h in [DEFAULT_STEP / 2.0, DEFAULT_STEP / 8.0, DEFAULT_STEP / 32.0] {
        let c = cosim::run(
            &dir,
            h,
            config.stop_time,
            &[],
            &work.join(format!("h{h:e}")),
        )
        .unwrap();
        let f =
            first_trial(&c.run, &r, h).expect("both runs have a first trial on the same time grid");
        eprintln!(
            "h = {h:e} s: trajectory gap {:.2} µm, stop gap {:.2} µm",
            f.trajectory_gap_m * 1e6,
            f.stop_gap_m * 1e6
        );
        {
            assert!(
                f.same_switch_sample,
                "h = {h}: AR -> AL at {} s, reference at {} s",
                c.run.trials_detail[0].t_al_s, t1.t_al_s
            );
        }
        if let Some((h0, traj0, stop0, same0)) = previous {
            assert!(
                f.trajectory_gap_m < 0.5 * traj0,
                "trajectory gap {} m at h = {h} is not half of {traj0} m at h = {h0}",
                f.trajectory_gap_m
            );
            if same0 {
                assert!(
                    f.stop_gap_m < stop0,
                    "stop gap {} m at h = {h} is not below {stop0} m at h = {h0}",
                    f.stop_gap_m
                );
            }
        }
        previous = Some((h, f.trajectory_gap_m, f.stop_gap_m, f.same_switch_sample));

        if h < DEFAULT_STEP {
            // Row i ends the step [t_{i-1}, t_i); the controller's outputs
            // may change there only if that step holds a sample instant.
            let ts = 1e-3;
            let rows = &c.rows;
            let mut changes = 0;
            for i in 1..rows.time.len() {
                if rows.observations[i].y_q != rows.observations[i - 1].y_q {
                    let k = rows.time[i - 1] / ts;
                    assert!(
                        (k - k.round()).abs() < 1e-6,
                        "bec.y_q changed in the step from {} s, which holds no sample",
                        rows.time[i - 1]
                    );
                    changes += 1;
                }
            }
            // The slide moves for ~0.5 s: hundreds of samples see a new count.
            assert!(changes > 300, "only {changes} samples saw a new count");
        }
    }
    let _ = std::fs::remove_dir_all(&work);
}

/// Issue 8, Done when: "The co-simulation's final load position is within
/// 5 µm of the monolithic reference at the default step, and the gap
/// shrinks when the step halves."
///
/// Measured (positioning.ssd as committed): reference 250.0108 mm, Done
/// after 4 trials; co-simulation 250.0103 mm at 1 ms (gap 0.53 µm) and
/// 250.0106 mm at 0.5 ms (0.17 µm). The final positions agree far better
/// than the trials' stops (0.5 mm apart at 1 ms): the piezo PI stops
/// integrating as soon as the quantised error is zero, approaching from
/// the same side, so it ends at nearly the same point of the count window
/// whatever the stops were. With the 2 mm2 throttles of the cylinder's own
/// default the learning is clamped at y_r and the criterion fails by 1 mm.
#[test]
fn done_when_of_issue_8() {
    let c = compare(
        &Config::default(),
        &fmu_dir(),
        &[DEFAULT_STEP, DEFAULT_STEP / 2.0],
        &work_dir("done-when"),
    )
    .unwrap();
    eprintln!("{}", c.table());
    let (full, half) = (&c.cosim[0], &c.cosim[1]);
    assert!(
        full.gap_m <= GAP_BOUND,
        "final load position: co-simulation {} m at h = {} s, reference {} m: gap {} m > {GAP_BOUND} m",
        full.final_m,
        full.step_s,
        c.reference_final_m,
        full.gap_m
    );
    assert!(
        half.gap_m < full.gap_m,
        "gap {} m at h = {} s does not shrink from {} m at {} s",
        half.gap_m,
        half.step_s,
        full.gap_m,
        full.step_s
    );
}
