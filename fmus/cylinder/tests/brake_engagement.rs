//! The brake's force rise time and engagement travel through the model's
//! own steps, against closed forms: a heavy slide coasting at v_0 with no
//! friction and no air spring (1 m³ dead volumes at equal pressure) is
//! decelerated by the brake alone.

mod common;
use common::*;
use cylinder::Cylinder;

const P0: f64 = 1.013e5;
const V0: f64 = 0.3;
const MASS: f64 = 100.0;
const F_SLIP: f64 = 900.0;
/// The brake valve vents at this time; the brake engages t_brake_engage
/// (20 ms) later, on a step boundary.
const T_VENT: f64 = 0.01;
const T_ENGAGE: f64 = 0.02;

fn coasting(f: impl FnOnce(&mut Cylinder)) -> Run {
    Run::new(cylinder(|c| {
        c.y_start = 0.1;
        c.v_start = V0;
        c.v_p0 = 1.0;
        c.p1_start = P0;
        c.p2_start = P0;
        c.m_r = MASS;
        c.c_eta = 0.0;
        c.friction_on = false;
        c.brake_opening = 1.0;
        f(c);
    }))
}

/// Steps of `h` to `t_end`, the brake valve vented at T_VENT; returns the
/// (t, y, v) after every step.
fn brake_run(r: &mut Run, h: f64, t_end: f64) -> Vec<(f64, f64, f64)> {
    let mut trace = Vec::new();
    while r.t < t_end - 1e-12 {
        if r.t >= T_VENT - 1e-12 {
            r.c.brake_opening = 0.0;
        }
        r.step(h);
        trace.push((r.t, r.c.y, r.c.v));
    }
    trace
}

#[test]
fn by_default_the_full_force_acts_from_engagement() {
    let mut r = coasting(|_| {});
    let trace = brake_run(&mut r, 1e-4, 0.2);
    let t_e = T_VENT + T_ENGAGE;
    let (_, y_e, _) = *trace.iter().find(|p| p.0 >= t_e - 1e-9).unwrap();
    // constant deceleration F/m from t_e: stop after m v²/(2F)
    let expected = MASS * V0 * V0 / (2.0 * F_SLIP);
    let travel = r.c.y - y_e;
    println!("no rise, no travel: stop {travel:.6} m after engagement, closed form {expected:.6}");
    assert!(
        (travel / expected - 1.0).abs() < 1e-4,
        "{travel} vs {expected}"
    );
    assert_eq!(r.c.v, 0.0);
}

#[test]
fn the_slide_moves_the_engagement_travel_before_the_pads_bite() {
    let d_e = 2e-3;
    let mut r = coasting(|c| c.brake_travel = d_e);
    let trace = brake_run(&mut r, 1e-4, 0.2);
    let t_e = T_VENT + T_ENGAGE;
    let (_, y_e, v_e) = *trace.iter().find(|p| p.0 >= t_e - 1e-9).unwrap();
    // full speed over d_e (d_e/v_0 = 6.7 ms), then m v²/(2F)
    let before_bite = trace
        .iter()
        .rfind(|p| p.0 > t_e && p.1 < y_e + d_e - 1e-6)
        .unwrap();
    assert!(
        before_bite.0 > t_e + 0.9 * d_e / V0,
        "coasted {} s",
        before_bite.0 - t_e
    );
    // (the brake would take 9e-4 m/s off in one 0.1 ms step; the 1 m³
    // air springs take ~1e-7 m/s over the coast)
    assert!(
        (before_bite.2 - v_e).abs() < 1e-6,
        "no braking before the bite: v = {} after {v_e}",
        before_bite.2
    );
    let expected = d_e + MASS * V0 * V0 / (2.0 * F_SLIP);
    let travel = r.c.y - y_e;
    println!(
        "engagement travel {d_e} m: stop {travel:.6} m after engagement, closed form {expected:.6}"
    );
    assert!(
        (travel / expected - 1.0).abs() < 1e-4,
        "{travel} vs {expected}"
    );
    assert!(r.c.brake_engaged);
}

#[test]
fn the_brake_force_rises_over_its_rise_time() {
    // After pad contact the venting pressure p_b = 0.45·e^(-t/τ) (τ =
    // t_engage/ln(1/0.45)) sets the share of the force
    // f(t) = (1 - e^(-t/τ))/(1 - e^(-t_r/τ)) until t_r, then 1. So
    // v(t_e + t_r) = v_0 - F/m·∫f = v_0 - F/m·(t_r - τ(1 - e^(-t_r/τ)))/(1 - e^(-t_r/τ)).
    let t_r = 0.008;
    let mut r = coasting(|c| c.t_brake_rise = t_r);
    let trace = brake_run(&mut r, 1e-4, 0.2);
    let tau = T_ENGAGE / (1.0f64 / 0.45).ln();
    let e = (-t_r / tau).exp();
    let impulse = F_SLIP * (t_r - tau * (1.0 - e)) / (1.0 - e);
    let expected = V0 - impulse / MASS;
    let t_full = T_VENT + T_ENGAGE + t_r;
    let (_, _, v) = *trace.iter().find(|p| p.0 >= t_full - 1e-9).unwrap();
    println!(
        "rise {t_r} s: v at full force {v:.9} m/s, closed form {expected:.9} (a step: {:.9})",
        V0 - F_SLIP * t_r / MASS
    );
    assert!((v - expected).abs() < 1e-6, "{v} vs {expected}");
    // and from there on the full force: the step's own stop distance is shorter
    let mut step = coasting(|_| {});
    brake_run(&mut step, 1e-4, 0.2);
    assert!(r.c.y > step.c.y + 1e-4, "{} vs {}", r.c.y, step.c.y);
}
