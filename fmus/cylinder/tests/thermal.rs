//! The energy-equation chambers (`thermal_model = 1`) against the first
//! law and its closed forms: energy conserved under a scripted piston
//! motion and in a free gas spring, isentropic discharge, relaxation to
//! the wall temperature with τ = m·c_v/hA.

mod common;
use common::*;
use cylinder::physics::motion::Motion;
use cylinder::physics::system::{Inputs, Modes, Params, State};
use cylinder::physics::thermal::ThermalModel;
use cylinder::Cylinder;

const CHI: f64 = 1.4;
const R: f64 = 287.0;
const T_A: f64 = 293.0;
const CV: f64 = R / (CHI - 1.0);
const CP: f64 = CHI * CV;

fn volumes(c: &Cylinder) -> [f64; 2] {
    [c.v_p0 + c.s_p * c.y, c.v_p0 + c.s_p * (c.stroke - c.y)]
}

/// Internal energy of both chambers, P·V/(χ-1) [J].
fn internal_energy(c: &Cylinder) -> f64 {
    let v = volumes(c);
    (c.p1 * v[0] + c.p2 * v[1]) / (CHI - 1.0)
}

/// Scripted slide motion: y(t), v(t).
fn script(t: f64) -> (f64, f64) {
    let w = 2.0 * std::f64::consts::PI * 5.0;
    (0.25 + 0.1 * (w * t).sin(), 0.1 * w * (w * t).cos())
}

/// Integrates the chambers of `p` along the scripted motion with RK4 and
/// returns the largest |E(t) - E(0)| / E(0) of E = U1 + U2 + W - H, W the
/// work the air did on the piston, H the enthalpy the flows brought in
/// (each flow at the temperature of its upstream side: T_a in, the
/// chamber's T out) plus the wall heat hA·(T_wall - T) of the energy
/// equation, both integrated alongside.
fn scripted_energy_drift(p: &Params, u: &Inputs, p_start: [f64; 2]) -> f64 {
    let modes = Modes {
        motion: Motion::Free,
        ..Modes::default()
    };
    let vol0 = p.geometry.volumes(script(0.0).0);
    // x = [P1, P2, m1, m2, W, H]
    let mut x = [
        p_start[0],
        p_start[1],
        p_start[0] * vol0[0] / (R * T_A),
        p_start[1] * vol0[1] / (R * T_A),
        0.0,
        0.0,
    ];
    let rate = |t: f64, x: &[f64; 6]| -> [f64; 6] {
        let (y, v) = script(t);
        let s = State {
            y,
            v,
            p: [x[0], x[1]],
            m: [x[2], x[3]],
            brake: 1.0,
        };
        let d = p.derivatives(u, &modes, &s);
        let f = p.flows(u, &s);
        let temps = p.temperatures(&s);
        // The enthalpy flows written out here, not taken from the model.
        let mut h = 0.0;
        for (i, t_i) in temps.into_iter().enumerate() {
            let q_s = f.supply[i];
            let q_e = f.exhaust[i].mass_flow;
            h += CP * q_s * if q_s > 0.0 { T_A } else { t_i };
            h -= CP * q_e * if q_e > 0.0 { t_i } else { T_A };
            if p.thermal.model == ThermalModel::EnergyEquation {
                h += p.thermal.h_a * (p.thermal.t_wall - t_i);
            }
        }
        let work = (x[0] - x[1]) * p.geometry.area * v;
        [d.p[0], d.p[1], d.m[0], d.m[1], work, h]
    };
    let energy = |t: f64, x: &[f64; 6]| {
        let vol = p.geometry.volumes(script(t).0);
        (x[0] * vol[0] + x[1] * vol[1]) / (CHI - 1.0) + x[4] - x[5]
    };
    let e0 = energy(0.0, &x);
    let (dt, n) = (2e-6, 200_000);
    let mut worst: f64 = 0.0;
    for k in 0..n {
        let t = k as f64 * dt;
        let add = |x: &[f64; 6], k: &[f64; 6], c: f64| std::array::from_fn(|i| x[i] + c * k[i]);
        let k1 = rate(t, &x);
        let k2 = rate(t + 0.5 * dt, &add(&x, &k1, 0.5 * dt));
        let k3 = rate(t + 0.5 * dt, &add(&x, &k2, 0.5 * dt));
        let k4 = rate(t + dt, &add(&x, &k3, dt));
        x = std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        worst = worst.max((energy(t + dt, &x) - e0).abs() / e0);
    }
    worst
}

fn energy_cylinder(f: impl FnOnce(&mut Cylinder)) -> Cylinder {
    cylinder(|c| {
        c.thermal_model = 1;
        c.h_a_wall = 0.0;
        f(c);
    })
}

#[test]
fn sealed_adiabatic_chambers_conserve_energy_under_a_scripted_motion() {
    let c = energy_cylinder(|_| {});
    let drift = scripted_energy_drift(&c.params(), &c.inputs(), [5e5, 2e5]);
    println!("sealed, scripted 5 Hz motion, 0.4 s: energy drift {drift:e}");
    assert!(drift < 1e-10, "energy drift {drift:e}");
}

#[test]
fn open_adiabatic_chambers_balance_energy_with_the_enthalpy_of_their_flows() {
    // Chamber 1 filled from the supply, chamber 2 exhausting through its
    // edge and throttle, while the piston is moved: U + W - H constant
    // with the energy equation, where outflow carries T. The paper's form
    // (outflow at T_a) breaks this balance: the check can tell them apart.
    let open = |c: &mut Cylinder| {
        c.section_supply_1 = 5e-6;
        c.section_2_exhaust = 5e-6;
    };
    let c = energy_cylinder(open);
    let drift = scripted_energy_drift(&c.params(), &c.inputs(), [2e5, 6e5]);
    println!("open, scripted motion, energy equation: drift {drift:e}");
    assert!(drift < 1e-9, "energy drift {drift:e}");
    let paper = cylinder(|c| {
        open(c);
        c.thermal_model = 0;
    });
    let paper_drift = scripted_energy_drift(&paper.params(), &paper.inputs(), [2e5, 6e5]);
    println!("open, scripted motion, paper form: drift {paper_drift:e}");
    assert!(paper_drift > 1e-3, "paper form drift {paper_drift:e}");
}

#[test]
fn with_wall_heat_the_balance_closes_with_the_heat_the_wall_gave() {
    // The same open chambers in a 313 K wall with hA = 0.5 W/K: the
    // internal energy also changes by the heat, ∫ hA·(T_wall - T) dt.
    let c = cylinder(|c| {
        c.thermal_model = 1;
        c.h_a_wall = 0.5;
        c.t_wall = 313.0;
        c.section_supply_1 = 5e-6;
        c.section_2_exhaust = 5e-6;
    });
    let drift = scripted_energy_drift(&c.params(), &c.inputs(), [2e5, 6e5]);
    println!("open, scripted motion, wall heat: drift {drift:e}");
    assert!(drift < 1e-9, "energy drift {drift:e}");
}

#[test]
fn a_free_gas_spring_keeps_internal_plus_kinetic_energy() {
    // No friction, no damping, brake released, sealed and adiabatic: the
    // slide swings between the two air springs through the FMU's own
    // integrator; U1 + U2 + m v²/2 stays put to its tolerance.
    let mut r = Run::new(energy_cylinder(|c| {
        c.y_start = 0.2;
        c.p1_start = 4e5;
        c.p2_start = 2e5;
        c.friction_on = false;
        c.c_eta = 0.0;
        c.brake_opening = 1.0;
    }));
    let energy = |c: &Cylinder| internal_energy(c) + 0.5 * c.m_r * c.v * c.v;
    let e0 = energy(&r.c);
    let (mut worst, mut v_max): (f64, f64) = (0.0, 0.0);
    for _ in 0..1000 {
        r.step(1e-3);
        worst = worst.max((energy(&r.c) - e0).abs() / e0);
        v_max = v_max.max(r.c.v.abs());
        assert!(r.c.y > 0.0 && r.c.y < r.c.stroke, "hit a stop");
    }
    println!("gas spring, 1 s: energy drift {worst:e}, v_max {v_max} m/s");
    assert!(v_max > 0.5, "the slide swung ({v_max} m/s)");
    // rtol 1e-7 per internal step; the drift stays within ten of them
    assert!(worst < 1e-6, "energy drift {worst:e}");
}

#[test]
fn an_adiabatic_rigid_chamber_discharges_isentropically() {
    // Braked slide, chamber 1 exhausting through its edge and throttle,
    // no wall heat. The air left behind expands isentropically:
    // P/m^χ constant, T = T_a·(P/P_start)^((χ-1)/χ). The paper's form
    // (outflow at T_a) gives the linear P - P_start = χ·R·T_a·Δm/V instead.
    let run = |model: i32| {
        let mut r = Run::new(cylinder(|c| {
            c.thermal_model = model;
            c.h_a_wall = 0.0;
            c.y_start = 0.1;
            c.p1_start = 7e5;
        }));
        r.c.section_1_exhaust = S_NOMINAL;
        let (p0, m0) = (r.c.p1, r.c.m1);
        r.steps(200, 1e-3);
        assert_eq!(r.c.y, 0.1, "the brake held");
        assert!(r.c.p1 < 0.5 * p0, "discharged: {}", r.c.p1);
        (r, p0, m0)
    };
    let (r, p0, m0) = run(1);
    let isentrope = (r.c.p1 / p0) / (r.c.m1 / m0).powf(CHI);
    let t_closed = T_A * (r.c.p1 / p0).powf((CHI - 1.0) / CHI);
    println!(
        "discharge to {:.0} Pa: P/m^chi ratio {isentrope}, T1 {} K vs {t_closed} K",
        r.c.p1, r.c.t1
    );
    assert!((isentrope - 1.0).abs() < 1e-6, "{isentrope}");
    assert!((r.c.t1 / t_closed - 1.0).abs() < 1e-6);
    assert!(r.c.t1 < 250.0, "the air cooled: {} K", r.c.t1);
    let (paper, p0, m0) = run(0);
    let v1 = volumes(&paper.c)[0];
    let linear = (paper.c.p1 - p0) / (CHI * R * T_A * (paper.c.m1 - m0) / v1);
    assert!((linear - 1.0).abs() < 1e-6, "{linear}");
}

#[test]
fn a_sealed_chamber_at_rest_relaxes_to_the_wall_with_tau_m_cv_over_ha() {
    // Braked, sealed, air at T_a = 293 K in a 313 K wall: constant m and V,
    // so m·c_v·dT/dt = hA·(T_wall - T): T = T_wall - 20 K·e^(-t/τ),
    // τ = m·c_v/hA. τ fitted from ln(T_wall - T) by least squares over 3 τ.
    let h_a = 0.5;
    let t_wall = 313.0;
    let mut r = Run::new(cylinder(|c| {
        c.thermal_model = 1;
        c.h_a_wall = h_a;
        c.t_wall = t_wall;
        c.y_start = 0.25;
        c.p1_start = 7e5;
        c.p2_start = 3e5;
    }));
    let tau = [r.c.m1, r.c.m2].map(|m| m * CV / h_a);
    let n = 500;
    let h = 3.0 * tau[0] / n as f64;
    let mut samples: [Vec<(f64, f64)>; 2] = [Vec::new(), Vec::new()];
    for _ in 0..n {
        r.step(h);
        for (i, t) in [r.c.t1, r.c.t2].into_iter().enumerate() {
            samples[i].push((r.t, (t_wall - t).ln()));
        }
    }
    for i in 0..2 {
        let pts = &samples[i];
        let k = pts.len() as f64;
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let (mx, my) = (sx / k, sy / k);
        let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |a, p| {
            (a.0 + (p.0 - mx) * (p.1 - my), a.1 + (p.0 - mx) * (p.0 - mx))
        });
        let slope = sxy / sxx;
        let intercept = my - slope * mx;
        let fitted = -1.0 / slope;
        println!(
            "chamber {}: tau fitted {fitted:.6} s, m c_v / hA {:.6} s (relative error {:e}), start offset {:.6} K",
            i + 1,
            tau[i],
            fitted / tau[i] - 1.0,
            intercept.exp()
        );
        assert!(
            (fitted / tau[i] - 1.0).abs() < 1e-5,
            "chamber {}: {fitted} vs {}",
            i + 1,
            tau[i]
        );
        assert!((intercept.exp() - 20.0).abs() < 1e-3);
    }
    // The pressure follows the temperature at constant volume and mass.
    let p_expected = 7e5 * r.c.t1 / T_A;
    assert!((r.c.p1 / p_expected - 1.0).abs() < 1e-9);
}
