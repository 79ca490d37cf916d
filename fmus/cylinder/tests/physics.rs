//! The physics of the whole model against conservation laws and closed
//! forms (mass and energy balances, choked filling, eq. 31, friction and
//! brake thresholds), through the model's
//! own `initialize` / `do_step`, without FFI.

mod common;
use common::*;
use cylinder::physics::motion::{eq31_as_printed, stopping_distance};
use cylinder::Cylinder;
use fmu_export::{Model, ModelVariables};

const P0: f64 = 1.013e5;
const CHI: f64 = 1.4;
const R: f64 = 287.0;
const T_A: f64 = 293.0;
const K: f64 = 0.04042;

fn volumes(c: &Cylinder) -> [f64; 2] {
    [c.v_p0 + c.s_p * c.y, c.v_p0 + c.s_p * (c.stroke - c.y)]
}

#[test]
fn sealed_braked_chambers_keep_their_air_for_10_s() {
    // All sections zero, brake engaged, a pressure difference and a load
    // the brake must hold: (7e5 - 1.5e5)·S - 200 N = 70 N... and 470 N
    // with F_r = -200 N.
    let mut r = Run::new(cylinder(|c| {
        c.y_start = 0.2;
        c.p1_start = 7e5;
        c.p2_start = 1.5e5;
        c.f_r = -200.0;
    }));
    let (m0, p0, y0) = ([r.c.m1, r.c.m2], [r.c.p1, r.c.p2], r.c.y);
    assert!(r.c.brake_engaged);
    r.steps(1000, 0.01);
    for (m, m_start) in [r.c.m1, r.c.m2].iter().zip(m0) {
        assert!(
            (m / m_start - 1.0).abs() < 1e-12,
            "air mass {m} vs {m_start}"
        );
    }
    assert!((r.c.p1 - p0[0]).abs() < 1e-6 && (r.c.p2 - p0[1]).abs() < 1e-6);
    assert_eq!(r.c.y, y0);
    assert_eq!(r.c.qm1, 0.0);
}

#[test]
fn sealed_chambers_under_motion_keep_their_air_and_are_isentropic() {
    // Brake released, no dry friction: the slide swings on the two air
    // springs (P1 = 7 bar, P2 = 1 bar at the start) and settles. No air
    // crosses the walls, so each mass is constant and P·V^χ stays put;
    // a wrong sign in eq. 14 would break the second at once.
    let mut r = Run::new(cylinder(|c| {
        c.y_start = 0.1;
        c.p1_start = 7e5;
        c.p2_start = P0;
        c.friction_on = false;
        c.brake_opening = 1.0;
    }));
    let m0 = [r.c.m1, r.c.m2];
    let inv = |c: &Cylinder| {
        let v = volumes(c);
        [c.p1 * v[0].powf(CHI), c.p2 * v[1].powf(CHI)]
    };
    let i0 = inv(&r.c);
    let (mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for _ in 0..1000 {
        r.step(1e-3);
        y_min = y_min.min(r.c.y);
        y_max = y_max.max(r.c.y);
        let i = inv(&r.c);
        for k in 0..2 {
            assert!(
                (i[k] / i0[k] - 1.0).abs() < 1e-5,
                "t = {}: P V^chi of chamber {} off by {}",
                r.t,
                k + 1,
                i[k] / i0[k] - 1.0
            );
        }
    }
    assert!(y_max - y_min > 0.1, "the slide moved {} m", y_max - y_min);
    assert_eq!([r.c.m1, r.c.m2], m0);
    // Adiabatic compression heated chamber 2: T V^(chi-1) constant.
    let v = volumes(&r.c);
    let v_start = [1e-5 + r.c.s_p * 0.1, 1e-5 + r.c.s_p * 0.4];
    let t2 = T_A * (v_start[1] / v[1]).powf(CHI - 1.0);
    assert!((r.c.t2 / t2 - 1.0).abs() < 1e-5, "T2 = {} vs {t2}", r.c.t2);
    assert!(r.c.t2 > 350.0);
}

#[test]
fn choked_filling_time_matches_the_closed_form() {
    // Braked slide, chamber 1 filled from the supply through the nominal
    // section. While P1 < b·P_a the flow is choked and constant,
    // qm = K·S·P_a/√T_a, so dP1/dt = χ·R·T_a·qm/V1 and
    //   t(P) = (P - P_0)·V1 / (χ·R·√T_a·K·S·P_a).
    let y = 0.1;
    let mut r = Run::new(cylinder(|c| {
        c.y_start = y;
        c.p1_start = P0;
        c.p2_start = P0;
    }));
    let p_a = r.c.p_a;
    r.c.section_supply_1 = S_NOMINAL;
    let target = 0.5 * p_a; // below b·P_a = 3.7e5: choked all the way
    let v1 = r.c.v_p0 + r.c.s_p * y;
    let expected = (target - P0) * v1 / (CHI * R * T_A.sqrt() * K * S_NOMINAL * p_a);
    let h = 1e-4;
    let (mut t_prev, mut p_prev) = (0.0, r.c.p1);
    let measured = loop {
        r.step(h);
        if r.c.p1 >= target {
            // P1 is linear in t here: interpolation is exact.
            break t_prev + (target - p_prev) / (r.c.p1 - p_prev) * h;
        }
        (t_prev, p_prev) = (r.t, r.c.p1);
        assert!(r.t < 1.0, "never filled");
    };
    println!("choked filling to {target} Pa: {measured:.6} s, closed form {expected:.6} s");
    assert!(
        (measured / expected - 1.0).abs() < 0.01,
        "{measured} vs {expected}"
    );
    // mass balance of the adiabatic filling: ΔP·V = χ·R·T_a·Δm
    let dm = r.c.m1 - P0 * v1 / (R * T_A);
    let dp_v = (r.c.p1 - P0) * v1;
    assert!(
        (dp_v / (CHI * R * T_A * dm) - 1.0).abs() < 1e-6,
        "{dp_v} vs {}",
        CHI * R * T_A * dm
    );
    assert_eq!(r.c.y, y, "the brake held");
}

/// Coast-down from v_f with both chambers at (practically) equal pressure:
/// sealed chambers with 1 m³ of dead volume each, so that 20 mm of travel
/// changes the pressure force by about a milli-newton.
fn coast_down(friction: bool, f_r: f64, f_coulomb: f64) -> (Run, f64) {
    let mut r = Run::new(cylinder(|c| {
        c.y_start = 0.1;
        c.v_start = 0.8;
        c.v_p0 = 1.0;
        c.p1_start = P0;
        c.p2_start = P0;
        c.brake_opening = 1.0;
        c.friction_on = friction;
        c.f_coulomb = f_coulomb;
        c.f_static = f_coulomb;
        c.f_r = f_r;
    }));
    let mut y_max = r.c.y;
    for _ in 0..500 {
        r.step(1e-3);
        y_max = y_max.max(r.c.y);
    }
    (r, y_max - 0.1)
}

#[test]
fn stopping_distance_without_friction_matches_eq_31() {
    // F of eq. 31 = the resistant force F_r (no dry friction).
    let (m, c_eta, v_f, f) = (3.0, 60.0, 0.8, 20.0);
    let (_, d) = coast_down(false, f, 20.0);
    let expected = stopping_distance(m, c_eta, f, v_f);
    println!(
        "friction off, F_r = {f} N: stopping distance {d:.6} m, eq. 31 (solved) {expected:.6} m, eq. 31 as printed {:.6} m",
        eq31_as_printed(m, c_eta, f, v_f)
    );
    assert!((d / expected - 1.0).abs() < 0.01, "{d} vs {expected}");
}

#[test]
fn stopping_distance_with_coulomb_friction_matches_eq_31_and_sticks() {
    // F of eq. 31 = Coulomb friction (static = kinetic, so no Stribeck):
    // the stop is now a stick event, and the slide stays there.
    let (m, c_eta, v_f, f) = (3.0, 60.0, 0.8, 20.0);
    let (r, d) = coast_down(true, 0.0, f);
    let expected = stopping_distance(m, c_eta, f, v_f);
    println!("Coulomb {f} N: stopping distance {d:.6} m vs {expected:.6} m");
    assert!((d / expected - 1.0).abs() < 0.01, "{d} vs {expected}");
    assert_eq!(r.c.v, 0.0);
    assert_eq!(r.c.motion_mode, 1);
    assert!((r.c.y - 0.1 - d).abs() < 1e-12, "it stuck where it stopped");
}

/// Slide at rest mid-stroke, brake released, equal sealed pressures, and a
/// push of `drive` newtons in +y (F_r = -drive). Large dead volumes: no
/// air spring, which would otherwise catch a slide that breaks away with
/// 0.01 N to spare after a few micrometres (and stick it again, rightly).
fn pushed(drive: f64) -> Run {
    let mut r = Run::new(cylinder(|c| {
        c.y_start = 0.25;
        c.v_p0 = 1.0;
        c.p1_start = 3e5;
        c.p2_start = 3e5;
        c.brake_opening = 1.0;
        c.f_r = -drive;
    }));
    r.steps(200, 1e-3);
    r
}

#[test]
fn static_friction_holds_just_below_and_lets_go_just_above() {
    let f_s = 30.0;
    for sign in [1.0, -1.0] {
        let held = pushed(sign * (f_s - 0.01));
        assert_eq!(held.c.y, 0.25, "held at {} N", sign * (f_s - 0.01));
        assert_eq!(held.c.v, 0.0);
        assert!(
            (held.c.f_friction + sign * (f_s - 0.01)).abs() < 1e-9,
            "friction balances the push: {}",
            held.c.f_friction
        );
        // 0.01 N above breakaway the slide creeps (the viscous term
        // balances the excess at ~0.01/60 m/s until Stribeck lets go):
        // ~30 µm in 0.2 s, sliding all the while.
        let released = pushed(sign * (f_s + 0.01));
        assert!(
            sign * (released.c.y - 0.25) > 1e-5,
            "moved only {} m at {} N",
            released.c.y - 0.25,
            sign * (f_s + 0.01)
        );
        assert_eq!(released.c.motion_mode, if sign > 0.0 { 4 } else { 5 });
        assert!(sign * released.c.v > 0.0);
    }
}

#[test]
fn a_force_rising_within_a_step_breaks_away_where_it_crosses_static_friction() {
    // Chamber 1 filled slowly through a small section, chamber 2 sealed:
    // the pressure force passes F_S = 30 N inside some step, where the
    // breakaway must be located (not at the next communication point).
    let mut r = Run::new(cylinder(|c| {
        c.y_start = 0.25;
        c.p1_start = 3e5;
        c.p2_start = 3e5;
        c.brake_opening = 1.0;
        c.section_supply_1 = 2e-8;
    }));
    let breakaway_dp = 30.0 / r.c.s_p;
    let h = 1e-2;
    let mut dp_prev = 0.0;
    loop {
        r.step(h);
        let dp = r.c.p1 - r.c.p2;
        if r.c.y > 0.25 {
            // broke away during this step: the pressure difference then
            // was between the values at the two ends of the step
            assert!(
                dp_prev < breakaway_dp,
                "{dp_prev} >= {breakaway_dp}: it broke away late"
            );
            break;
        }
        assert!(
            dp < breakaway_dp + 1e-6,
            "still stuck at {dp} Pa > {breakaway_dp} Pa"
        );
        dp_prev = dp;
        assert!(r.t < 5.0);
    }
}

#[test]
fn the_engaged_brake_holds_below_its_force_and_slips_above() {
    let hold = 900.0 + 30.0; // brake + static friction
    let run = |drive: f64| {
        let mut r = Run::new(cylinder(|c| {
            c.y_start = 0.25;
            c.p1_start = 3e5;
            c.p2_start = 3e5;
            c.f_r = -drive;
        }));
        assert!(r.c.brake_engaged);
        r.steps(100, 1e-3);
        r
    };
    assert_eq!(run(hold - 0.1).c.y, 0.25);
    let slipped = run(hold + 0.5);
    assert!(slipped.c.y > 0.25 + 1e-4, "{}", slipped.c.y);
}

#[test]
fn the_brake_engages_after_its_response_time_and_stops_a_moving_slide() {
    // Friction off and no air springs, so that the brake alone stops the
    // slide: eq. 31's closed form with F = the kinetic brake force.
    let mut r = Run::new(cylinder(|c| {
        c.y_start = 0.1;
        c.v_start = 2.0;
        c.v_p0 = 1.0;
        c.p1_start = P0;
        c.p2_start = P0;
        c.friction_on = false;
        c.brake_opening = 1.0;
    }));
    assert!(!r.c.brake_engaged);
    r.c.brake_opening = 0.0; // vent the brake at t = 0
    let h = 1e-4;
    r.steps(199, h);
    assert!(!r.c.brake_engaged, "engaged early, t = {}", r.t);
    r.steps(2, h);
    assert!(r.c.brake_engaged, "not engaged at t = {}", r.t);
    // Back to where it engaged (t = 20 ms): the slide coasted viscously.
    let v_engaged = 2.0 * (-60.0 * 0.02 / 3.0f64).exp();
    let y_engaged = 0.1 + 3.0 / 60.0 * (2.0 - v_engaged);
    r.steps(100, 1e-3);
    assert_eq!(r.c.v, 0.0);
    assert_eq!(r.c.motion_mode, 1);
    let d = r.c.y - y_engaged;
    let expected = stopping_distance(3.0, 60.0, 900.0, v_engaged);
    println!("brake engaged at {v_engaged:.4} m/s: braking distance {d:.6} m vs {expected:.6} m");
    assert!((d / expected - 1.0).abs() < 0.01, "{d} vs {expected}");
}

#[test]
fn non_physical_parameters_are_refused_by_name() {
    type Change = fn(&mut Cylinder);
    let cases: [(&str, Change); 13] = [
        ("V_P0", |c| c.v_p0 = 0.0),
        ("m_r", |c| c.m_r = -1.0),
        ("F_static", |c| c.f_static = 10.0),
        ("F_brake_slip", |c| c.f_brake_slip = 1000.0),
        ("b_lam", |c| c.b_lam = 0.5),
        ("b", |c| c.b = 0.3),
        ("y_start", |c| c.y_start = 0.6),
        ("section_throttle_2", |c| c.section_throttle_2 = 0.0),
        ("thermal_model", |c| c.thermal_model = 2),
        ("b_throttle", |c| c.b_throttle = 0.3),
        ("hA_wall", |c| c.h_a_wall = -0.1),
        ("V_tube_1", |c| c.v_tube_1 = -1e-6),
        ("brake_travel", |c| c.brake_travel = -1e-3),
    ];
    for (name, f) in cases {
        let mut c = Cylinder::start();
        f(&mut c);
        let e = c.validate().expect_err(name);
        assert!(e.0.starts_with(&format!("parameter {name} =")), "{e}");
    }
    // b = 0.3 is fine with the ISO 6358 shape
    let mut c = Cylinder::start();
    c.b = 0.3;
    c.flow_law = 1;
    c.validate().unwrap();
    // and so is a throttle with a catalogue b of its own
    c.b_throttle = 0.25;
    c.validate().unwrap();
}

#[test]
fn tubing_volume_slows_the_choked_filling_by_its_share() {
    // The closed form of the choked filling above with the chamber's
    // volume V1 + V_tube: the time grows in proportion.
    let y = 0.1;
    let fill_time = |v_tube: f64| {
        let mut r = Run::new(cylinder(|c| {
            c.y_start = y;
            c.p1_start = P0;
            c.p2_start = P0;
            c.v_tube_1 = v_tube;
        }));
        r.c.section_supply_1 = S_NOMINAL;
        let target = 0.5 * r.c.p_a;
        let h = 1e-4;
        let (mut t_prev, mut p_prev) = (0.0, r.c.p1);
        loop {
            r.step(h);
            if r.c.p1 >= target {
                break t_prev + (target - p_prev) / (r.c.p1 - p_prev) * h;
            }
            (t_prev, p_prev) = (r.t, r.c.p1);
        }
    };
    let v1 = 1e-5 + 4.908738521234052e-4 * y;
    let v_tube = 1.26e-5; // 1 m of 4 mm bore tube
    let ratio = fill_time(v_tube) / fill_time(0.0);
    let expected = (v1 + v_tube) / v1;
    println!("tubing {v_tube} m3: filling {ratio:.6} times slower, closed form {expected:.6}");
    assert!(
        (ratio / expected - 1.0).abs() < 1e-4,
        "{ratio} vs {expected}"
    );
}
