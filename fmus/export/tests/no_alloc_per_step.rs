//! The persistent integrator allocates nothing per communication step in
//! steady operation, events included: a counting global allocator.

use fmu_export::alloc_count::{allocations, Counting};

use fmu_export::ode::{integrate, EventAction, Integrator, Method, OdeModel};
use fmu_export::{Logger, StepContext, StepOutcome};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// A lag driven by a sine around its threshold (an event every half
/// period) coupled to a stiff pair: `y' = (u - y)/τ`, `p' = -k (p - y)`,
/// `q' = -k (q - p)` with k = 1e4.
struct Driven {
    u: f64,
    x: [f64; 3],
    crossings: u64,
    ig: Integrator,
}

impl OdeModel for Driven {
    fn n_states(&self) -> usize {
        3
    }
    fn n_events(&self) -> usize {
        1
    }
    fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x);
    }
    fn set_states(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }
    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = (self.u - x[0]) / 0.01;
        dx[1] = -1e4 * (x[1] - x[0]);
        dx[2] = -1e4 * (x[2] - x[1]);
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
        self.crossings += 1;
        EventAction::Continue
    }
    fn autonomous(&self) -> bool {
        true
    }
    fn integrator(&mut self) -> &mut Integrator {
        &mut self.ig
    }
}

#[test]
fn steady_stepping_with_events_allocates_nothing() {
    let logger = Logger::silent();
    let cx = StepContext::new(1e-6, &logger);
    for method in [Method::Rosenbrock23, Method::Rosenbrock34] {
        let mut m = Driven {
            u: 0.0,
            x: [0.0; 3],
            crossings: 0,
            ig: Integrator::with_method(method),
        };
        let h = 1e-3;
        let step = |m: &mut Driven, k: usize| {
            let t = k as f64 * h;
            m.u = 0.5 + 0.4 * (2.0 * std::f64::consts::PI * 5.0 * t).sin();
            assert_eq!(integrate(m, &cx, t, h).unwrap(), StepOutcome::Completed);
        };
        // The first step sizes the integrator's memory.
        for k in 0..10 {
            step(&mut m, k);
        }
        let before = allocations();
        for k in 10..2010 {
            step(&mut m, k);
        }
        let during = allocations() - before;
        // 2 s of a 5 Hz sine: two crossings per period.
        assert!(m.crossings >= 19, "{method:?}: {} crossings", m.crossings);
        assert_eq!(during, 0, "{method:?}: {during} allocations in 2000 steps");

        // The counter does count: the restarted diffsol BDF builds a solver
        // on the heap at every step.
        m.ig = Integrator::default();
        let before = allocations();
        step(&mut m, 2010);
        assert!(allocations() > before);
    }
}
