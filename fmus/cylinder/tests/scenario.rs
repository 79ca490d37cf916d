//! The paper's positioning cycle with an ideal valve, in plain Rust: AR
//! from rest at the blind end, AL (pressure centre) from 220 mm, brake at
//! standstill (parameters.md: ~0.8 m/s, stop near 246 mm).

mod common;
use common::*;

#[test]
fn ideal_valve_cycle_reaches_a_plateau_and_stops_near_the_target() {
    let (r, cy) = ideal_cycle(cylinder(|_| {}), 1e-3, 0.220, None, None);
    println!(
        "plateau {:.4} m/s (v at AL {:.4}), AL at t = {:.3} s y = {:.5} m, standstill at t = {:.3} s, stop y = {:.5} m, solver steps/events {:?}",
        cy.plateau,
        cy.v_al,
        cy.t_al,
        cy.y_al,
        cy.t_stop,
        cy.y_end,
        r.c.integrator_steps()
    );
    assert!(
        cy.plateau > 0.7 && cy.plateau < 0.95,
        "plateau {} m/s",
        cy.plateau
    );
    // A plateau: at the end of AR the speed is within 10 % of its peak.
    assert!(
        cy.v_al > 0.9 * cy.plateau,
        "{} vs peak {}",
        cy.v_al,
        cy.plateau
    );
    assert!(
        cy.y_end > 0.235 && cy.y_end < 0.265,
        "stop at {} m",
        cy.y_end
    );
    // Braked and at rest at the end, pressures back at supply.
    assert!(r.c.brake_engaged);
    assert_eq!(r.c.v, 0.0);
    assert!(
        (r.c.p1 - 7e5).abs() < 10.0 && (r.c.p2 - 7e5).abs() < 10.0,
        "{} {}",
        r.c.p1,
        r.c.p2
    );
}

#[test]
fn a_millisecond_step_stops_where_a_tenth_of_it_does() {
    // Same switching times for both (multiples of 1 ms), so only the
    // communication step differs.
    let (_, coarse) = ideal_cycle(cylinder(|_| {}), 1e-3, 0.220, None, None);
    let (_, fine) = ideal_cycle(
        cylinder(|_| {}),
        1e-4,
        0.220,
        Some(coarse.t_al),
        Some(coarse.t_stop),
    );
    let d = (fine.y_end - coarse.y_end).abs();
    println!(
        "stop at {:.7} m (h = 1 ms) vs {:.7} m (h = 0.1 ms): difference {:.3e} m",
        coarse.y_end, fine.y_end, d
    );
    // Far below the transducer's 25 µm resolution.
    assert!(d < 1e-6, "difference {d} m");
}

#[test]
fn without_dry_friction_the_slide_runs_further() {
    let (_, on) = ideal_cycle(cylinder(|_| {}), 1e-3, 0.220, None, None);
    let (_, off) = ideal_cycle(cylinder(|c| c.friction_on = false), 1e-3, 0.220, None, None);
    println!(
        "friction on: plateau {:.4} m/s, stop {:.5} m; off (paper's idealised model): plateau {:.4} m/s, stop {:.5} m",
        on.plateau, on.y_end, off.plateau, off.y_end
    );
    assert!(off.plateau > on.plateau);
    assert!(off.y_end > on.y_end);
}

#[test]
fn the_upper_end_stop_is_hard() {
    let mut r = Run::new(cylinder(|_| {}));
    r.c.section_supply_1 = S_NOMINAL;
    r.c.section_2_exhaust = S_NOMINAL;
    r.c.brake_opening = 1.0;
    r.steps(1500, 1e-3);
    assert_eq!(r.c.y, r.c.stroke);
    assert_eq!(r.c.v, 0.0);
    assert_eq!(r.c.motion_mode, 3);
    // and stays there with chamber 2 exhausted, chamber 1 at supply
    r.steps(100, 1e-3);
    assert_eq!(r.c.y, r.c.stroke);
    assert!(r.c.p1 > 6.99e5 && r.c.p2 < 1.02e5, "{} {}", r.c.p1, r.c.p2);
}
