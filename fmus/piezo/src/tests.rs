//! The piezo's physics against the paper and closed forms, on the model itself (no FFI):
//! static gain, hysteresis loop, resonance, slew limit; plus base
//! excitation, creep and parameter checks.

use fmu_export::{Logger, Model, ModelVariables, StepContext};

use crate::physics::hysteresis::{BoucWen, PrandtlIshlinskii};
use crate::Piezo;

const TOL: f64 = 1e-6;

/// A model at the defaults with `edit` applied, initialized at t = 0.
fn model(edit: impl FnOnce(&mut Piezo)) -> Piezo {
    let mut p = Piezo::start();
    edit(&mut p);
    p.validate().expect("valid parameters");
    let logger = Logger::silent();
    p.initialize(&StepContext::new(TOL, &logger), 0.0)
        .expect("initialized");
    p
}

/// Step from `t` by `h` with the inputs as they are.
fn step(p: &mut Piezo, t: f64, h: f64) {
    let logger = Logger::silent();
    let outcome = p
        .do_step(&StepContext::new(TOL, &logger), t, h)
        .expect("step");
    assert_eq!(outcome, fmu_export::StepOutcome::Completed);
}

/// Run with `u(t)` (held over each step) for `n` steps of `h`; returns
/// (u held, state after the step) pairs.
fn run(p: &mut Piezo, n: usize, h: f64, u: impl Fn(f64) -> f64) -> Vec<(f64, Piezo)> {
    let mut rows = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 * h;
        p.u = u(t);
        step(p, t, h);
        rows.push((p.u, p.clone()));
    }
    rows
}

const NOMINAL: f64 = 700e-6;

#[test]
fn static_full_scale_is_700_um_at_rest() {
    // Split: leaf springs k = 1.3 N/mm against β = 130 N/mm (k = β/100):
    // the stage keeps β/(β+k) = 99.0 % of the 700 µm free stroke.
    for hysteresis in [0, 1, 2] {
        let mut p = model(|p| p.hysteresis = hysteresis);
        run(&mut p, 400, 1e-3, |_| 10.0);
        let closed = p.stroke * p.beta / (p.beta + p.k);
        assert!(
            (p.x - NOMINAL).abs() < 0.02 * NOMINAL,
            "hysteresis {hysteresis}: x = {} m",
            p.x
        );
        assert!(
            (p.x - closed).abs() < 1e-4 * closed,
            "hysteresis {hysteresis}: x = {} vs {closed}",
            p.x
        );
        assert!((p.v_amp - 1000.0).abs() < 1e-6);
        assert!(p.k < p.beta / 10.0);
        assert!((p.x_static - closed).abs() < 1e-15);
    }
}

/// Widest gap between the falling and the rising branch of a slow
/// 0 -> 10 -> 0 V triangle, over the travel; and the smallest gap.
fn triangle_loop(hysteresis: i32) -> (f64, f64, f64) {
    let mut p = model(|p| p.hysteresis = hysteresis);
    let half = 1000;
    let tri = move |t: f64| {
        let k = (t / 1e-3).round() as i64;
        10.0 * (if k <= half { k } else { 2 * half - k }) as f64 / half as f64
    };
    let rows = run(&mut p, 2 * half as usize + 1, 1e-3, tri);
    let rising: Vec<(f64, f64)> = rows[..half as usize]
        .iter()
        .map(|(u, s)| (*u, s.x))
        .collect();
    let mut falling: Vec<(f64, f64)> = rows[half as usize..]
        .iter()
        .map(|(u, s)| (*u, s.x))
        .collect();
    falling.reverse(); // ascending in u
    let travel = rising.last().unwrap().1 - 0.0;
    let at = |branch: &[(f64, f64)], u: f64| -> f64 {
        let i = branch
            .partition_point(|(b, _)| *b < u)
            .clamp(1, branch.len() - 1);
        let ((u0, x0), (u1, x1)) = (branch[i - 1], branch[i]);
        x0 + (x1 - x0) * (u - u0) / (u1 - u0)
    };
    let mut widest = f64::MIN;
    let mut narrowest = f64::MAX;
    for (u, x) in &rising[1..rising.len() - 1] {
        let gap = at(&falling, *u) - x;
        widest = widest.max(gap);
        narrowest = narrowest.min(gap);
    }
    let remanence = rows.last().unwrap().1.x;
    (widest / travel, narrowest / travel, remanence / travel)
}

/// The same figure from the hysteresis laws alone (quasi-static, exact).
fn quasi_static_width(hysteresis: i32) -> f64 {
    let p = Piezo::start();
    let n = 2000;
    let mut widest: f64 = 0.0;
    match hysteresis {
        0 => {
            let bw = BoucWen::calibrated(p.bw_alpha, p.bw_beta, p.bw_gamma, p.stroke, p.v_nominal);
            for i in 0..=n {
                let v = 1000.0 * i as f64 / n as f64;
                let gap = bw.output(v, bw.sweep(-bw.h_ref, v - 1000.0))
                    - bw.output(v, bw.sweep(bw.h_ref, v));
                widest = widest.max(gap);
            }
        }
        _ => {
            let pi = PrandtlIshlinskii::calibrated(
                10,
                p.pi_threshold_step,
                p.pi_weight_ratio,
                p.stroke,
                p.v_nominal,
            );
            let top = pi.rest_memory(1000.0);
            for i in 0..=n {
                let v = 1000.0 * i as f64 / n as f64;
                let mut down = top.clone();
                pi.commit(v, &mut down);
                widest = widest.max(pi.output(v, &down) - pi.output(v, &pi.rest_memory(v)));
            }
        }
    }
    widest / p.stroke
}

#[test]
fn triangle_gives_a_clockwise_loop_of_10_to_15_percent() {
    for hysteresis in [0, 1] {
        let (widest, narrowest, remanence) = triangle_loop(hysteresis);
        let expected = quasi_static_width(hysteresis);
        println!("hysteresis {hysteresis}: widest gap {widest:.4} (quasi-static {expected:.4}), narrowest {narrowest:.2e}, remanence {remanence:.2e}");
        assert!(
            (0.10..=0.15).contains(&widest),
            "hysteresis {hysteresis}: widest gap {widest}"
        );
        assert!(
            (widest - expected).abs() < 0.003,
            "hysteresis {hysteresis}: {widest} vs quasi-static {expected}"
        );
        assert!(
            narrowest > -1e-3,
            "hysteresis {hysteresis}: falling branch below rising by {narrowest}"
        );
        assert!(
            remanence.abs() < 2e-3,
            "hysteresis {hysteresis}: loop open at 0 V by {remanence}"
        );
    }
    // Without hysteresis the two branches coincide: the loop above is the
    // stack's, not a lag of amplifier or stage.
    // What is left is the stage ringing after the velocity jump of the
    // triangle's turning point, amplitude Δv/ω_n with Δv = 2·travel/T_half:
    // bound it by that (plus 25 %) over the travel.
    let p = Piezo::start();
    let omega_n = ((p.k + p.beta) / p.m).sqrt();
    let ring = 1.25 * 2.0 / (1.0 * omega_n); // T_half = 1 s
    let (widest, _, _) = triangle_loop(2);
    println!("linear stack: gap {widest:.2e}, ringing bound {ring:.2e}");
    assert!(widest.abs() < ring, "linear stack: gap {widest}");
}

/// The instants where samples `v` (one every `h` from t = 0) cross zero
/// upwards, each interpolated linearly between its two samples.
fn upward_crossings(v: &[f64], h: f64) -> Vec<f64> {
    (1..v.len())
        .filter(|&i| v[i - 1] < 0.0 && v[i] >= 0.0)
        .map(|i| h * (i as f64 + v[i - 1] / (v[i - 1] - v[i])))
        .collect()
}

#[test]
fn small_signal_resonance_is_sqrt_k_total_over_m() {
    // From 5 V, a 0.05 V step (5 V at the stack: below the slew limit)
    // rings the stage; the period from upward zero crossings of x_dot.
    let mut p = model(|p| p.u = 5.0);
    let h = 1e-4;
    let rows = run(&mut p, 1000, h, |_| 5.05);
    let v: Vec<f64> = rows.iter().map(|(_, s)| s.x_dot).collect();
    let crossings = upward_crossings(&v, h);
    assert!(crossings.len() >= 6, "{} crossings", crossings.len());
    let periods = (crossings.len() - 1) as f64;
    let f_measured = periods / (crossings.last().unwrap() - crossings[0]);
    let f_expected = ((p.k + p.beta) / p.m).sqrt() / (2.0 * std::f64::consts::PI);
    println!("resonance {f_measured:.2} Hz vs {f_expected:.2} Hz");
    assert!(
        (f_measured / f_expected - 1.0).abs() < 0.02,
        "{f_measured} vs {f_expected}"
    );
    assert!((p.f_stage - f_expected).abs() < 1e-12);
}

/// Free response after a small step from 5 V: (damped frequency [Hz],
/// damping ratio) measured from the upward zero crossings of x_dot and the
/// logarithmic decrement of its peaks.
fn free_response(payload: f64) -> (f64, f64, Piezo) {
    let mut p = model(|p| {
        p.u = 5.0;
        p.m_payload = payload;
    });
    let h = 1e-4;
    let rows = run(&mut p, 5000, h, |_| 5.05);
    let v: Vec<f64> = rows.iter().map(|(_, s)| s.x_dot).collect();
    let crossings = upward_crossings(&v, h);
    assert!(crossings.len() >= 6, "{} crossings", crossings.len());
    let f_d = (crossings.len() - 1) as f64 / (crossings.last().unwrap() - crossings[0]);
    // One positive peak per period between crossings; skip the first
    // period (the amplifier's 80 us lag shapes the start).
    let peaks: Vec<f64> = crossings
        .windows(2)
        .map(|w| {
            let (a, b) = ((w[0] / h) as usize, (w[1] / h) as usize);
            v[a..b].iter().cloned().fold(f64::MIN, f64::max)
        })
        .collect();
    let n = peaks.len() - 2;
    let delta = (peaks[1] / peaks[1 + n]).ln() / n as f64;
    let zeta = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    (f_d, zeta, p)
}

#[test]
fn loaded_resonance_follows_the_closed_form() {
    // sqrt(k_total/(m + m_payload)) and c/(2 sqrt(k_total (m + m_payload))),
    // damped: f_d = f_n sqrt(1 - zeta^2).
    for payload in [0.0, 1.0, 3.0, 10.0] {
        let (f_d, zeta, p) = free_response(payload);
        let mass = p.m + payload;
        let f_n = ((p.k + p.beta) / mass).sqrt() / (2.0 * std::f64::consts::PI);
        let zeta_closed = p.c / (2.0 * ((p.k + p.beta) * mass).sqrt());
        let f_closed = f_n * (1.0 - zeta_closed * zeta_closed).sqrt();
        println!(
            "payload {payload} kg: {f_d:.3} Hz (closed form {f_closed:.3}), zeta {zeta:.4} ({zeta_closed:.4})"
        );
        assert!((f_d / f_closed - 1.0).abs() < 2e-3, "{f_d} vs {f_closed}");
        assert!(
            (zeta / zeta_closed - 1.0).abs() < 0.03,
            "{zeta} vs {zeta_closed}"
        );
        assert!((p.f_stage - f_n).abs() < 1e-9 * f_n);
        assert!((p.zeta_stage - zeta_closed).abs() < 1e-12);
    }
}

#[test]
fn a_braking_slide_throws_a_loaded_stage_into_its_stops_and_no_further() {
    // 3 kg on the stage, the slide stopped from 0.3 m/s within 1 ms (the
    // brake's slam in the default run): free, the stage would swing
    // 0.3 m/s / omega_n = 1.5 mm beyond its rest position.
    let mut p = model(|p| {
        p.u = 5.0;
        p.m_payload = 3.0;
    });
    let omega_n = 2.0 * std::f64::consts::PI * p.f_stage;
    let x0 = p.x;
    assert!(0.3 / omega_n > 3.0 * (p.x_stop_max - x0));
    let h = 1e-4;
    let mut deepest: f64 = 0.0;
    let mut touched = [false, false];
    for i in 0..3000 {
        p.a_base = if i < 10 { -300.0 } else { 0.0 };
        step(&mut p, i as f64 * h, h);
        deepest = deepest.max(p.x - p.x_stop_max).max(p.x_stop_min - p.x);
        touched[0] |= p.x < p.x_stop_min;
        touched[1] |= p.x > p.x_stop_max;
    }
    // The contact (k_stop = 1e7 N/m) stops 3.5 kg at 0.3 m/s within
    // v sqrt(m/k_stop) = 0.18 mm, less with the damping.
    println!("deepest penetration {:.1} um", deepest * 1e6);
    assert!(touched[1], "the stage reached its upper stop");
    assert!(deepest < 0.3 * (3.5f64 / p.k_stop).sqrt(), "{deepest}");
    assert!(deepest > 0.0);
}

#[test]
fn full_range_step_is_slew_limited_by_the_current_limit() {
    let mut p = model(|_| {});
    let h = 1e-4;
    let slew = p.i_max / p.c_s; // 66.7 kV/s
    let t_slew = 1000.0 / slew; // 15 ms for the full range
    let rows = run(&mut p, 250, h, |_| 10.0);
    for (i, (_, s)) in rows.iter().enumerate() {
        let t = (i + 1) as f64 * h;
        // Until the set point is within slew·tau of V, V is the ramp.
        if t < 0.95 * t_slew {
            assert!(
                (s.v_amp - slew * t).abs() < 1e-3 * slew * t,
                "t = {t}: V = {} vs {}",
                s.v_amp,
                slew * t
            );
        }
        // Never faster than the current limit allows.
        let v_prev = if i == 0 { 0.0 } else { rows[i - 1].1.v_amp };
        assert!(p.c_s * (s.v_amp - v_prev) / h <= p.i_max * (1.0 + 1e-6));
    }
    // 99 % of the range 1/(2π f_bw)·ln(...) after the ramp: within 2 % of C_s·ΔV/I_max.
    let t99 = rows.iter().position(|(_, s)| s.v_amp >= 990.0).unwrap() as f64 * h + h;
    assert!(
        (t99 / (0.99 * t_slew) - 1.0).abs() < 0.02,
        "t99 = {t99}, predicted {}",
        0.99 * t_slew
    );
    // The stack draws I_max during the ramp (eq. 17 with the motional part):
    // mean current over the first 10 ms within 3 % of the limit.
    let n10 = (0.01 / h) as usize;
    let mean_i = rows[..n10].iter().map(|(_, s)| s.i_stack).sum::<f64>() / n10 as f64;
    assert!(
        (mean_i / p.i_max - 1.0).abs() < 0.03,
        "mean current {mean_i}"
    );
}

#[test]
fn base_acceleration_deflects_the_stage_by_m_a_over_k_total() {
    // 20 m/s2: -76 um, inside the travel (the lower stop is at -100 um).
    let mut p = model(|p| p.hysteresis = 2);
    p.a_base = 20.0;
    run(&mut p, 400, 1e-3, |_| 0.0);
    let closed = -p.m * 20.0 / (p.k + p.beta);
    assert!(closed > p.x_stop_min);
    assert!(
        (p.x - closed).abs() < 1e-3 * closed.abs(),
        "{} vs {closed}",
        p.x
    );
}

#[test]
fn load_position_is_base_plus_stage() {
    let mut p = model(|p| p.y_base = 0.25);
    run(&mut p, 50, 1e-3, |_| 5.0);
    assert_eq!(p.y_load, 0.25 + p.x);
    assert!(p.x > 300e-6);
}

#[test]
fn creep_adds_about_gamma_per_decade() {
    let mut p = model(|p| {
        p.creep = true;
        p.hysteresis = 2;
    });
    let h = 1e-2;
    let rows = run(&mut p, 1000, h, |_| 10.0);
    let x1 = rows[99].1.x; // t = 1 s
    let x10 = rows[999].1.x; // t = 10 s
    let x_static = p.x_static;
    let per_decade = (x10 - x1) / x_static;
    assert!(
        (per_decade / p.creep_per_decade - 1.0).abs() < 0.1,
        "{per_decade}"
    );
    // Off by default.
    assert!(!Piezo::start().creep);
}

#[test]
fn refuses_non_physical_parameters() {
    type Edit = Box<dyn Fn(&mut Piezo)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("m", Box::new(|p| p.m = 0.0)),
        ("c", Box::new(|p| p.c = -1.0)),
        ("C_s", Box::new(|p| p.c_s = 0.05e-6)),
        ("V_amp_max", Box::new(|p| p.v_amp_max = -1.0)),
        ("hysteresis", Box::new(|p| p.hysteresis = 5)),
        ("bw_gamma", Box::new(|p| p.bw_gamma = 0.01)),
        (
            "pi_threshold_step",
            Box::new(|p| {
                p.hysteresis = 1;
                p.pi_threshold_step = 0.0
            }),
        ),
        ("I_max", Box::new(|p| p.i_max = f64::NAN)),
    ];
    for (name, edit) in cases {
        let mut p = Piezo::start();
        edit(&mut p);
        let e = p.validate().expect_err(name);
        assert!(e.0.contains(&format!("parameter {name} ")), "{name}: {e}");
    }
}
