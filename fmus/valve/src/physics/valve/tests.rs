//! The valve ODE against the paper's closed forms (eqs. 23-30), and its
//! switching behaviour, integrated by `fmu_export::ode::integrate` (no FFI).

use super::*;
use fmu_export::ode::integrate;
use fmu_export::Logger;

const RTOL: f64 = 1e-8;

/// Advance `valve` by `h` with voltages `u`.
fn advance(valve: &mut Valve, u: [f64; 2], t: f64, h: f64) {
    let logger = Logger::silent();
    let cx = StepContext::new(RTOL, &logger);
    valve.u = u;
    valve.make_consistent();
    integrate(valve, &cx, t, h).expect("integration");
}

/// Sampled run: (t, valve) after each step of `h` from `t0` to `t_end`.
fn run(valve: &mut Valve, u: [f64; 2], t0: f64, t_end: f64, h: f64) -> Vec<(f64, Valve)> {
    let n = ((t_end - t0) / h).round() as usize;
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * h;
            advance(valve, u, t, h);
            (t + h, valve.clone())
        })
        .collect()
}

fn params() -> ValveParams {
    ValveParams::default()
}

fn three_two() -> ValveParams {
    let mut p = params();
    p.configuration = Configuration::ThreeTwo;
    p.spool.layout = Layout::SpringReturn;
    p
}

const U: f64 = 24.0;

#[test]
fn held_spool_current_and_flux_follow_eqs_23_24() {
    let p = params();
    let t1 = p.magnet.switching_delay(U, p.pull_in_flux()).unwrap();
    let mut valve = Valve::new(p);
    let mut worst: f64 = 0.0;
    for (t, v) in run(&mut valve, [U, 0.0], 0.0, 0.95 * t1, 1e-4) {
        assert_eq!(v.z, 0.0, "the spool is held until t_1");
        assert!(matches!(v.mode, Mode::Held(Place::Centre)));
        let i = v.currents()[0];
        let i_cf = p.magnet.step_current(U, t);
        let phi_cf = p.magnet.step_flux(U, t);
        worst = worst
            .max((i / i_cf - 1.0).abs())
            .max((v.phi[0] / phi_cf - 1.0).abs());
    }
    println!("held spool: worst relative deviation from eqs. 23/24 = {worst:e}");
    assert!(worst < 1e-5, "{worst}");
}

#[test]
fn flux_reaches_phi0_at_the_t1_of_eq_26() {
    let p = params();
    let phi0 = p.pull_in_flux();
    let t1 = p.magnet.switching_delay(U, phi0).unwrap();
    println!("t_1 (eq. 26) = {t1} s");
    assert!(
        (t1 - 8.0e-3).abs() < 0.5e-3,
        "design target t_1 ~ 8 ms: {t1}"
    );
    // 1 % before t_1 the spool still rests, 1 % after it moves.
    let mut valve = Valve::new(p);
    advance(&mut valve, [U, 0.0], 0.0, 0.99 * t1);
    assert!(
        matches!(valve.mode, Mode::Held(Place::Centre)),
        "{:?}",
        valve.mode
    );
    assert!(valve.phi[0] < phi0);
    advance(&mut valve, [U, 0.0], 0.99 * t1, 0.02 * t1);
    assert!(
        matches!(valve.mode, Mode::Moving { dir: 1, .. }),
        "{:?}",
        valve.mode
    );
    assert!(valve.z > 0.0);
    // And the flux at t_1 is phi0.
    let mut valve = Valve::new(p);
    advance(&mut valve, [U, 0.0], 0.0, t1);
    assert!(
        (valve.phi[0] / phi0 - 1.0).abs() < 1e-5,
        "phi(t_1)/phi0 = {}",
        valve.phi[0] / phi0
    );
}

#[test]
fn early_stroke_follows_alpha3_t_cubed_of_eqs_29_30() {
    let p = params();
    let phi0 = p.pull_in_flux();
    let t1 = p.magnet.switching_delay(U, phi0).unwrap();
    let a3 = p.magnet.alpha3(U, phi0, p.spool.mass);
    let (beta1, beta2) = p.magnet.flux_series(U, phi0);
    let zn = p.metering.nominal_opening();
    let mut valve = Valve::new(p);
    advance(&mut valve, [U, 0.0], 0.0, t1);
    let mut worst_z: f64 = 0.0;
    let mut worst_phi: f64 = 0.0;
    let mut samples = 0;
    for (t, v) in run(&mut valve, [U, 0.0], t1, t1 + 6e-3, 2e-5) {
        if v.z >= 0.2 * zn {
            break;
        }
        let dt = t - t1;
        let phi_cf = phi0 + beta1 * dt + beta2 * dt * dt;
        worst_phi = worst_phi.max((v.phi[0] / phi_cf - 1.0).abs());
        // Below 1 % of z_n the relative error says nothing (z ~ 1e-9 m).
        if v.z > 0.01 * zn {
            samples += 1;
            worst_z = worst_z.max((v.z / (a3 * dt.powi(3)) - 1.0).abs());
        }
    }
    println!("alpha3 = {a3} m/s3: worst |z/(alpha3 t^3) - 1| = {worst_z}, flux vs eq. 30: {worst_phi} ({samples} samples)");
    assert!(samples > 50);
    assert!(worst_z < 0.05, "{worst_z}");
    assert!(worst_phi < 0.01, "{worst_phi}");
}

#[test]
fn saturated_coil_stops_the_force_growth() {
    let p = params();
    let phi_s = p.magnet.saturation_flux();
    let mut valve = Valve::new(p);
    let rows = run(&mut valve, [U, 0.0], 0.0, 0.12, 1e-3);
    let held: Vec<_> = rows
        .iter()
        .filter(|(_, v)| matches!(v.mode, Mode::Held(Place::UpperStop)) && v.phi[0] > 1.01 * phi_s)
        .collect();
    let (first, last) = (&held.first().unwrap().1, &held.last().unwrap().1);
    let (i_a, i_b) = (first.currents()[0], last.currents()[0]);
    let (f_a, f_b) = (
        first.magnetic_force(first.phi),
        last.magnetic_force(last.phi),
    );
    let linear_growth = (i_b / i_a).powi(2) - 1.0; // F ~ i² at a fixed gap without saturation
    println!(
        "saturated at the stop: i {i_a} -> {i_b} A, F {f_a} -> {f_b} N; linear circuit: +{:.0} %",
        100.0 * linear_growth
    );
    assert!(i_b / i_a > 1.1, "the current still rises");
    assert!(
        f_b / f_a - 1.0 < 0.1 * linear_growth,
        "force +{:.1} %",
        100.0 * (f_b / f_a - 1.0)
    );
    assert!(
        (i_b - U / p.magnet.resistance).abs() < 1e-3 * i_b,
        "steady current u/R"
    );
}

/// Time at which `pred` first holds in `rows`.
fn first_time(rows: &[(f64, Valve)], pred: impl Fn(&Valve) -> bool) -> Option<f64> {
    rows.iter().find(|(_, v)| pred(v)).map(|(t, _)| *t)
}

#[test]
fn energised_path_opens_in_order_and_release_restores_everything() {
    let p = params();
    let a_n = p.metering.nominal_section();
    let mut valve = Valve::new(p);
    let on = run(&mut valve, [U, 0.0], 0.0, 0.05, 1e-4);
    let moved = first_time(&on, |v| v.z > 0.0).unwrap();
    let supply_2_closed = first_time(&on, |v| v.sections().supply_2 == 0.0).unwrap();
    let exhaust_2_opens = first_time(&on, |v| v.sections().exhaust_2 > 0.0).unwrap();
    let full = first_time(&on, |v| v.sections().exhaust_2 == a_n).unwrap();
    let stop = first_time(&on, |v| matches!(v.mode, Mode::Held(Place::UpperStop))).unwrap();
    println!("moves {moved}, supply->2 closed {supply_2_closed}, 2->exhaust opens {exhaust_2_opens}, fully open {full}, on stop {stop}");
    assert!(
        moved < supply_2_closed
            && supply_2_closed < exhaust_2_opens
            && exhaust_2_opens < full
            && full <= stop
    );
    assert!((7.5e-3..8.5e-3).contains(&moved), "delay {moved}");
    assert!((14e-3..16e-3).contains(&full), "full opening {full}");
    for (_, v) in &on {
        let s = v.sections();
        assert_eq!(
            (s.supply_1, s.exhaust_1),
            (a_n, 0.0),
            "port 1 stays on supply"
        );
    }
    let last = &on.last().unwrap().1;
    assert_eq!(last.z, p.spool.stroke);
    assert_eq!(last.v, 0.0, "velocity reset at the stop");

    let off = run(&mut valve, [0.0, 0.0], 0.05, 0.15, 1e-4);
    let leaves = first_time(&off, |v| v.z < p.spool.stroke).unwrap() - 0.05;
    let closed = first_time(&off, |v| v.sections().exhaust_2 == 0.0).unwrap() - 0.05;
    let back = first_time(&off, |v| matches!(v.mode, Mode::Held(Place::Centre))).unwrap() - 0.05;
    println!("release: leaves the stop after {leaves}, 2->exhaust closed after {closed}, centred after {back}");
    assert!(leaves > 5e-3 && back < 50e-3);
    let end = &off.last().unwrap().1;
    assert_eq!(end.z, 0.0);
    assert_eq!(end.sections(), p.metering.five_three(0.0));
    assert!(end.phi[0].abs() < 0.01 * p.pull_in_flux(), "flux decayed");
    assert!(
        valve.integrator.events < 20,
        "events: {}",
        valve.integrator.events
    );
}

#[test]
fn coil_2_is_the_mirror_image_of_coil_1() {
    let p = params();
    let (mut a, mut b) = (Valve::new(p), Valve::new(p));
    let ra = run(&mut a, [U, 0.0], 0.0, 0.04, 5e-4);
    let rb = run(&mut b, [0.0, U], 0.0, 0.04, 5e-4);
    for ((_, x), (_, y)) in ra.iter().zip(&rb) {
        assert!(
            (x.z + y.z).abs() <= 1e-9 * p.spool.stroke,
            "{} vs {}",
            x.z,
            y.z
        );
        let (s, m) = (x.sections(), y.sections());
        assert!((s.supply_1 - m.supply_2).abs() < 1e-9 * s.supply_1.max(1e-6) + 1e-15);
        assert!((s.exhaust_2 - m.exhaust_1).abs() < 1e-9 * s.exhaust_2.max(1e-6) + 1e-15);
    }
    assert_eq!(rb.last().unwrap().1.z, -p.spool.stroke);
}

#[test]
fn direct_reversal_goes_through_the_centre_to_the_other_stop() {
    let p = params();
    let mut valve = Valve::new(p);
    run(&mut valve, [U, 0.0], 0.0, 0.05, 1e-3);
    assert_eq!(valve.z, p.spool.stroke);
    let rows = run(&mut valve, [0.0, U], 0.05, 0.15, 1e-3);
    assert_eq!(valve.z, -p.spool.stroke);
    assert!(rows
        .iter()
        .all(|(_, v)| v.z >= -p.spool.stroke && v.z <= p.spool.stroke));
    let s = valve.sections();
    assert_eq!(
        (s.supply_1, s.exhaust_1, s.supply_2, s.exhaust_2),
        (
            0.0,
            p.metering.nominal_section(),
            p.metering.nominal_section(),
            0.0
        )
    );
}

#[test]
fn three_two_valve_pressurises_and_vents_its_port() {
    let p = three_two();
    let a_n = p.metering.nominal_section();
    let mut valve = Valve::new(p);
    assert_eq!(valve.sections().exhaust_1, a_n);
    // u2 has no coil in the 3/2 valve.
    run(&mut valve, [0.0, U], 0.0, 0.03, 1e-3);
    assert_eq!(valve.z, 0.0);
    let on = run(&mut valve, [U, 0.0], 0.03, 0.08, 1e-4);
    let s = valve.sections();
    assert_eq!(
        (s.supply_1, s.exhaust_1, s.supply_2, s.exhaust_2),
        (a_n, 0.0, 0.0, 0.0)
    );
    let opened = first_time(&on, |v| v.sections().supply_1 == a_n).unwrap() - 0.03;
    println!("3/2: fully open {opened} s after the step");
    assert!((14e-3..16e-3).contains(&opened), "{opened}");
    let off = run(&mut valve, [0.0, 0.0], 0.08, 0.18, 1e-3);
    let s = valve.sections();
    assert_eq!((s.supply_1, s.exhaust_1), (0.0, a_n));
    assert_eq!(valve.z, 0.0);
    assert!(off.iter().all(|(_, v)| v.z >= 0.0 && v.phi[1] == 0.0));
}

#[test]
fn a_spool_stopped_by_friction_mid_stroke_stays_there() {
    // Friction larger than the spring's pull at the stop: once released,
    // the returning spool comes to rest where the spring can no longer
    // beat friction.
    let mut p = params();
    p.spool.preload = 0.0;
    p.spool.friction = 0.3;
    p.spool.rate = 300.0; // spring force at the stop 0.48 N > 0.3 N
    let mut valve = Valve::new(p);
    run(&mut valve, [U, 0.0], 0.0, 0.05, 1e-3);
    assert_eq!(valve.z, p.spool.stroke);
    run(&mut valve, [0.0, 0.0], 0.05, 0.3, 1e-3);
    assert!(
        matches!(valve.mode, Mode::Held(Place::Friction)),
        "{:?}",
        valve.mode
    );
    assert!(valve.z > 0.0 && valve.z < p.spool.stroke);
    assert!(
        p.spool.rate * valve.z <= p.spool.friction * (1.0 + 1e-9),
        "spring {} N vs friction",
        p.spool.rate * valve.z
    );
}

/// The valve, counting the evaluations of its right-hand side.
struct Counting {
    valve: Valve,
    rhs: std::cell::Cell<u64>,
}

impl OdeModel for Counting {
    fn n_states(&self) -> usize {
        self.valve.n_states()
    }
    fn n_events(&self) -> usize {
        self.valve.n_events()
    }
    fn states(&self, x: &mut [f64]) {
        self.valve.states(x)
    }
    fn set_states(&mut self, x: &[f64]) {
        self.valve.set_states(x)
    }
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.rhs.set(self.rhs.get() + 1);
        self.valve.derivatives(t, x, dx)
    }
    fn event_indicators(&self, t: f64, x: &[f64], g: &mut [f64]) {
        self.valve.event_indicators(t, x, g)
    }
    fn on_event(&mut self, cx: &StepContext, t: f64, x: &mut [f64], index: usize) -> EventAction {
        self.valve.on_event(cx, t, x, index)
    }
    fn nominals(&self, nominal: &mut [f64]) {
        self.valve.nominals(nominal)
    }
    fn autonomous(&self) -> bool {
        self.valve.autonomous()
    }
    fn integrator(&mut self) -> &mut Integrator {
        self.valve.integrator()
    }
}

/// Right-hand-side evaluations per step over `steps` steps of 1 ms.
fn rhs_per_step(m: &mut Counting, u: [f64; 2], steps: u32) -> f64 {
    let logger = Logger::silent();
    let cx = StepContext::new(RTOL, &logger);
    let h = 1e-3;
    m.rhs.set(0);
    for k in 0..steps {
        m.valve.u = u;
        m.valve.make_consistent();
        integrate(m, &cx, f64::from(k) * h, h).expect("integration");
    }
    m.rhs.get() as f64 / f64::from(steps)
}

#[test]
fn a_valve_at_rest_costs_one_evaluation_per_step() {
    let mut valve = Valve::new(params());
    // The rest shortcut is the Rosenbrock integrator's.
    valve.integrator = Integrator::with_method(Method::Rosenbrock34);
    let mut m = Counting {
        valve,
        rhs: Default::default(),
    };
    // De-energised at its rest position: every derivative is exactly zero
    // and no indicator is near zero, so a step is the one evaluation that
    // proves it.
    assert_eq!(rhs_per_step(&mut m, [0.0; 2], 1000), 1.0);
    assert_eq!(m.valve.integrator.quiet_steps, 1000);
    assert_eq!((m.valve.z, m.valve.phi), (0.0, [0.0; 2]));
    // Energised, the same count covers real integration steps (several
    // evaluations each): the count above is a skip, not a cheap model.
    let driven = rhs_per_step(&mut m, [24.0, 0.0], 50);
    assert!(driven > 4.0, "{driven} evaluations per driven step");
    assert!(
        m.valve.z > 0.0,
        "the energised spool moved: z = {}",
        m.valve.z
    );
}

#[test]
fn ramping_inputs_turn_the_rest_shortcut_off() {
    let mut valve = Valve::new(params());
    valve.integrator = Integrator::with_method(Method::Rosenbrock34);
    let mut m = Counting {
        valve,
        rhs: Default::default(),
    };
    m.valve.integrator.set_inputs_vary(true);
    assert!(!m.valve.autonomous());
    let per_step = rhs_per_step(&mut m, [0.0; 2], 100);
    assert!(per_step > 1.0, "{per_step} evaluations per step");
    assert_eq!(m.valve.integrator.quiet_steps, 0);
}
