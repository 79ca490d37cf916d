//! The integrators side by side: cost per 1 ms communication step and
//! error against a reference, on a one-state lag and on a stiff system
//! shaped like the pneumatic cylinder (`cargo bench -p fmu-export`).
//!
//! Methods: today's diffsol BDF restarted at every step
//! (`Method::DiffsolBdfRestart`); a persistent diffsol BDF, one solver for
//! the whole run with the inputs read through a `Cell` (bench only: its
//! history is private to diffsol and not serialisable, so it could not
//! live in an FMU-state snapshot); the persistent Rosenbrock-W 2(3)
//! (`Method::Rosenbrock23`) and its order-3 sibling ROS34PW2
//! (`Method::Rosenbrock34`). The table at the end times whole runs
//! (median of 5) and gives the error at the communication points.

use std::cell::Cell;
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use fmu_export::ode::{integrate, EventAction, Integrator, Method, OdeModel};
use fmu_export::{Logger, StepContext};

const H: f64 = 1e-3;

/// `y' = (u - y)/τ` with an event where y crosses 0.5 (the export layer's
/// test FMU `lag`, tolerance 1e-8).
#[derive(Clone)]
struct Lag {
    u: Cell<f64>,
    y: f64,
    ig: Integrator,
}

const TAU: f64 = 0.1;

impl OdeModel for Lag {
    fn n_states(&self) -> usize {
        1
    }
    fn n_events(&self) -> usize {
        1
    }
    fn states(&self, x: &mut [f64]) {
        x[0] = self.y;
    }
    fn set_states(&mut self, x: &[f64]) {
        self.y = x[0];
    }
    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = (self.u.get() - x[0]) / TAU;
    }
    fn event_indicators(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] - 0.5;
    }
    fn on_event(
        &mut self,
        _cx: &StepContext,
        _t: f64,
        _x: &mut [f64],
        _index: usize,
    ) -> EventAction {
        EventAction::Continue
    }
    fn autonomous(&self) -> bool {
        true
    }
    fn integrator(&mut self) -> &mut Integrator {
        &mut self.ig
    }
}

/// A double-acting cylinder on a proportional valve: spool (position,
/// velocity; 150 Hz), chamber pressures A and B (isothermal-polytropic
/// filling through the spool's orifices, a leak between them), piston
/// position and velocity, and a LuGre bristle state for friction. The
/// chambers against the piston mass and the bristle stiffness make it
/// stiff (eigenvalues from about 1 /s to 1e5 /s).
#[derive(Clone)]
struct Cylinder {
    /// Spool command in [-1, 1].
    u: Cell<f64>,
    x: [f64; 7],
    ig: Integrator,
}

mod cyl {
    pub const PS: f64 = 6e5; // supply, Pa
    pub const PA: f64 = 1e5; // atmosphere, Pa
    pub const AREA: f64 = 4.9e-4; // piston area, m²
    pub const STROKE: f64 = 0.2; // m
    pub const DEAD: f64 = 0.01; // dead length, m
    pub const MASS: f64 = 2.0; // kg
    pub const KAPPA: f64 = 1.4;
    pub const RT: f64 = 287.0 * 293.0; // J/kg
    pub const CV: f64 = 2e-8; // valve conductance, kg/(s·√Pa)
    pub const LEAK: f64 = 1e-11; // kg/(s·Pa)
    pub const OMEGA: f64 = 2.0 * std::f64::consts::PI * 150.0;
    pub const ZETA: f64 = 0.7;
    pub const SIGMA0: f64 = 1e5; // bristle stiffness, N/m
    pub const SIGMA1: f64 = 300.0; // bristle damping, N·s/m
    pub const VISC: f64 = 20.0; // viscous friction, N·s/m
    pub const FC: f64 = 15.0; // Coulomb friction, N
    pub const LOAD: f64 = 30.0; // N
}

/// Mass flow through an orifice of opening `a` from `pu` to `pd`,
/// smoothed near zero pressure difference.
fn orifice(a: f64, pu: f64, pd: f64) -> f64 {
    let dp = pu - pd;
    a * cyl::CV * dp / (dp.abs() + 1e3).sqrt()
}

impl OdeModel for Cylinder {
    fn n_states(&self) -> usize {
        7
    }
    fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x);
    }
    fn set_states(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }
    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        use cyl::*;
        let (s, sv, pa, pb, y, v, z) = (x[0], x[1], x[2], x[3], x[4], x[5], x[6]);
        dx[0] = sv;
        dx[1] = OMEGA * OMEGA * (self.u.get() - s) - 2.0 * ZETA * OMEGA * sv;
        let open = s.clamp(-1.0, 1.0);
        let (fill, vent) = (open.max(0.0), (-open).max(0.0));
        let leak = LEAK * (pa - pb);
        let qa = orifice(fill, PS, pa) - orifice(vent, pa, PA) - leak;
        let qb = orifice(vent, PS, pb) - orifice(fill, pb, PA) + leak;
        let va = AREA * (DEAD + y);
        let vb = AREA * (DEAD + STROKE - y);
        dx[2] = KAPPA / va * (RT * qa - pa * AREA * v);
        dx[3] = KAPPA / vb * (RT * qb + pb * AREA * v);
        dx[4] = v;
        let zdot = v - SIGMA0 * v.abs() / FC * z;
        let friction = SIGMA0 * z + SIGMA1 * zdot + VISC * v;
        dx[5] = ((pa - pb) * AREA - friction - LOAD) / MASS;
        dx[6] = zdot;
    }
    fn nominals(&self, nominal: &mut [f64]) {
        nominal.copy_from_slice(&[1.0, 100.0, 1e5, 1e5, 0.1, 0.1, 1e-4]);
    }
    fn autonomous(&self) -> bool {
        true
    }
    fn integrator(&mut self) -> &mut Integrator {
        &mut self.ig
    }
}

impl Cylinder {
    fn new(method: Method) -> Self {
        // Both chambers at the load equilibrium's mean, piston mid-stroke.
        let p0 = 0.5 * (cyl::PS + cyl::PA);
        Cylinder {
            u: Cell::new(0.0),
            x: [0.0, 0.0, p0, p0, 0.5 * cyl::STROKE, 0.0, 0.0],
            ig: Integrator::with_method(method),
        }
    }
}

/// The cylinder's command: a 2 Hz sine of amplitude 0.3 (smooth, so no
/// reset).
fn command(t: f64) -> f64 {
    0.3 * (2.0 * std::f64::consts::PI * 2.0 * t).sin()
}

/// A system under test: how to build it, drive it and read it.
trait System: OdeModel + Clone {
    const TOL: f64;
    const STEPS: usize;
    fn set_input(&self, t: f64);
    fn read(&self) -> Vec<f64>;
}

impl System for Lag {
    const TOL: f64 = 1e-8;
    const STEPS: usize = 1000;
    fn set_input(&self, _t: f64) {}
    fn read(&self) -> Vec<f64> {
        vec![self.y]
    }
}

impl System for Cylinder {
    const TOL: f64 = 1e-6;
    const STEPS: usize = 500;
    fn set_input(&self, t: f64) {
        self.u.set(command(t));
    }
    fn read(&self) -> Vec<f64> {
        self.x.to_vec()
    }
}

/// Run `steps` communication steps through `fmu_export::ode::integrate`,
/// returning the states at every communication point.
fn run_integrator<S: System>(m0: &S, steps: usize, tol: f64, record: bool) -> Vec<Vec<f64>> {
    let logger = Logger::silent();
    let cx = StepContext::new(tol, &logger);
    let mut m = m0.clone();
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * H;
        m.set_input(t);
        integrate(&mut m, &cx, t, H).expect("integration failed");
        if record || k + 1 == steps {
            out.push(m.read());
        }
    }
    out
}

/// The same through ONE diffsol BDF kept for the whole run.
fn run_persistent_bdf<S: System>(m0: &S, steps: usize, tol: f64, record: bool) -> Vec<Vec<f64>> {
    type M = NalgebraMat<f64>;
    let m = m0.clone();
    let n = m.n_states();
    let ne = m.n_events();
    let mut x0 = vec![0.0; n];
    m.states(&mut x0);
    let mut nominal = vec![1.0; n];
    m.nominals(&mut nominal);
    let atol: Vec<f64> = nominal.iter().map(|s| tol * s).collect();
    m.set_input(0.0);
    let mr = &m;
    let problem = OdeBuilder::<M>::new()
        .t0(0.0)
        .h0(H * 1e-3)
        .rtol(tol)
        .atol(atol)
        .rhs_implicit(
            |x: &[f64], _p: &[f64], t: f64, dx: &mut [f64]| mr.derivatives(t, x, dx),
            |x: &[f64], _p: &[f64], t: f64, v: &[f64], jv: &mut [f64]| {
                // Forward difference, as ode.rs does.
                let scale = x
                    .iter()
                    .zip(v)
                    .map(|(a, b)| b.abs() / a.abs().max(1e-300))
                    .fold(0.0, f64::max);
                if scale == 0.0 {
                    jv.fill(0.0);
                    return;
                }
                let sigma = f64::EPSILON.sqrt() / scale.max(1.0);
                let xp: Vec<f64> = x.iter().zip(v).map(|(a, b)| a + sigma * b).collect();
                let mut f0 = vec![0.0; x.len()];
                mr.derivatives(t, x, &mut f0);
                mr.derivatives(t, &xp, jv);
                for (j, f) in jv.iter_mut().zip(&f0) {
                    *j = (*j - f) / sigma;
                }
            },
        )
        .init(
            move |_p: &[f64], _t: f64, x: &mut [f64]| x.copy_from_slice(&x0),
            n,
        )
        .root(
            |x: &[f64], _p: &[f64], t: f64, g: &mut [f64]| {
                if ne == 0 {
                    g[0] = 1.0;
                } else {
                    mr.event_indicators(t, x, g);
                }
            },
            ne.max(1),
        )
        .build()
        .expect("problem");
    let mut solver = problem.bdf::<NalgebraLU<f64>>().expect("solver");
    // diffsol counts steps over the solver's life; this one lives long.
    solver.config_mut().maximum_number_timesteps = usize::MAX;
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * H;
        m.set_input(t);
        solver.set_stop_time(t + H).expect("stop time");
        loop {
            match solver.step().expect("step") {
                OdeSolverStopReason::TstopReached => break,
                // The lag's event changes nothing: step on.
                OdeSolverStopReason::RootFound(..) | OdeSolverStopReason::InternalTimestep => {}
            }
        }
        if record || k + 1 == steps {
            out.push(solver.state().y.clone_as_vec());
        }
    }
    out
}

#[derive(Clone, Copy)]
enum Runner {
    Restarted,
    PersistentBdf,
    Rosenbrock,
    Rosenbrock34,
}

impl Runner {
    const ALL: [Runner; 4] = [
        Runner::Restarted,
        Runner::PersistentBdf,
        Runner::Rosenbrock,
        Runner::Rosenbrock34,
    ];

    fn name(self) -> &'static str {
        match self {
            Runner::Restarted => "diffsol BDF, restarted per step (today)",
            Runner::PersistentBdf => "diffsol BDF, persistent",
            Runner::Rosenbrock => "Rosenbrock-W 2(3), persistent",
            Runner::Rosenbrock34 => "Rosenbrock-W ROS34PW2, persistent",
        }
    }

    fn run<S: System>(
        self,
        m0: &S,
        make: impl Fn(Method) -> S,
        steps: usize,
        record: bool,
    ) -> Vec<Vec<f64>> {
        match self {
            Runner::Restarted => {
                run_integrator(&make(Method::DiffsolBdfRestart), steps, S::TOL, record)
            }
            Runner::PersistentBdf => run_persistent_bdf(m0, steps, S::TOL, record),
            Runner::Rosenbrock => {
                run_integrator(&make(Method::Rosenbrock23), steps, S::TOL, record)
            }
            Runner::Rosenbrock34 => {
                run_integrator(&make(Method::Rosenbrock34), steps, S::TOL, record)
            }
        }
    }
}

fn lag(method: Method, y0: f64) -> Lag {
    Lag {
        u: Cell::new(1.0),
        y: y0,
        ig: Integrator::with_method(method),
    }
}

/// Largest error over the run, per component relative to `scale`.
fn max_error(run: &[Vec<f64>], reference: &[Vec<f64>], scale: &[f64]) -> f64 {
    run.iter()
        .zip(reference)
        .flat_map(|(a, b)| {
            a.iter()
                .zip(b)
                .zip(scale)
                .map(|((a, b), s)| (a - b).abs() / s)
        })
        .fold(0.0, f64::max)
}

/// Median wall time of `f` over 5 runs, per communication step, in µs.
fn median_us_per_step(steps: usize, mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e6 / steps as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[2]
}

struct Row {
    system: &'static str,
    method: &'static str,
    us: f64,
    error: String,
}

fn table() -> Vec<Row> {
    let mut rows = Vec::new();
    // The lag driven from 0 towards u = 1: closed form y = 1 - exp(-t/τ).
    let exact: Vec<Vec<f64>> = (1..=Lag::STEPS)
        .map(|k| vec![1.0 - (-(k as f64) * H / TAU).exp()])
        .collect();
    for r in Runner::ALL {
        let m0 = lag(Method::DiffsolBdfRestart, 0.0);
        let out = r.run(&m0, |me| lag(me, 0.0), Lag::STEPS, true);
        let us = median_us_per_step(Lag::STEPS, || {
            black_box(r.run(&m0, |me| lag(me, 0.0), Lag::STEPS, false));
        });
        rows.push(Row {
            system: "lag, driven",
            method: r.name(),
            us,
            error: format!("{:.1e}", max_error(&out, &exact, &[1.0])),
        });
    }
    for r in Runner::ALL {
        let m0 = lag(Method::DiffsolBdfRestart, 1.0);
        let out = r.run(&m0, |me| lag(me, 1.0), Lag::STEPS, true);
        let us = median_us_per_step(Lag::STEPS, || {
            black_box(r.run(&m0, |me| lag(me, 1.0), Lag::STEPS, false));
        });
        let drift = out.iter().map(|y| (y[0] - 1.0).abs()).fold(0.0, f64::max);
        rows.push(Row {
            system: "lag, at rest",
            method: r.name(),
            us,
            error: format!("{drift:.1e}"),
        });
    }
    // The cylinder against the restarted BDF at a 1e4 times tighter
    // tolerance, errors relative to the nominals.
    let nominal = {
        let mut s = vec![0.0; 7];
        Cylinder::new(Method::DiffsolBdfRestart).nominals(&mut s);
        s
    };
    let reference = run_integrator(
        &Cylinder::new(Method::DiffsolBdfRestart),
        Cylinder::STEPS,
        Cylinder::TOL * 1e-4,
        true,
    );
    for r in Runner::ALL {
        let m0 = Cylinder::new(Method::DiffsolBdfRestart);
        let out = r.run(&m0, Cylinder::new, Cylinder::STEPS, true);
        let us = median_us_per_step(Cylinder::STEPS, || {
            black_box(r.run(&m0, Cylinder::new, Cylinder::STEPS, false));
        });
        rows.push(Row {
            system: "cylinder-like, driven",
            method: r.name(),
            us,
            error: format!("{:.1e}", max_error(&out, &reference, &nominal)),
        });
    }
    rows
}

fn criterion_runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("lag 1000 x 1 ms");
    g.sample_size(10);
    for r in Runner::ALL {
        let m0 = lag(Method::DiffsolBdfRestart, 0.0);
        g.bench_function(r.name(), |b| {
            b.iter(|| r.run(&m0, |me| lag(me, 0.0), Lag::STEPS, false))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("cylinder-like 500 x 1 ms");
    g.sample_size(10);
    for r in Runner::ALL {
        let m0 = Cylinder::new(Method::DiffsolBdfRestart);
        g.bench_function(r.name(), |b| {
            b.iter(|| r.run(&m0, Cylinder::new, Cylinder::STEPS, false))
        });
    }
    g.finish();
}

criterion_group!(benches, criterion_runs);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    let rows = table();
    println!(
        "\n{:<24} {:<42} {:>12} {:>10}",
        "system", "method", "µs / 1 ms step", "max error"
    );
    for r in rows {
        println!(
            "{:<24} {:<42} {:>12.3} {:>10}",
            r.system, r.method, r.us, r.error
        );
    }
    println!(
        "(lag: tolerance 1e-8, error against the closed form; at rest: largest drift from rest;"
    );
    println!(" cylinder-like: tolerance 1e-6, error against the restarted BDF at 1e-10, relative to the nominals)");
}
