//! A minimal model-exchange host, for tests and benchmarks: it drives an
//! [`Instance`] through the calls a host's solver makes (time, states,
//! derivatives, indicators, the event iteration), with a classical
//! fourth-order Runge-Kutta step and the indicators' sign changes located
//! by bisection of the step. It proves the model-exchange interface of a
//! model from Rust, against the model's own co-simulation run, with no
//! host outside; it is not meant as a production solver (no error
//! control, no stiff method).

use fmi2::c_api::fmi2Status::{self, OK};

use crate::instance::Instance;
use crate::model::Model;

/// What [`run`] saw.
#[derive(Debug, Clone, Default)]
pub struct Run {
    /// The states at the end.
    pub x: Vec<f64>,
    /// The times of the state events, in order.
    pub events: Vec<f64>,
    /// The time events handled (`nextEventTime` reached).
    pub time_events: Vec<f64>,
}

fn ok(s: fmi2Status, what: &str) -> Result<(), String> {
    if s == OK {
        Ok(())
    } else {
        Err(format!("{what} returned {s:?}"))
    }
}

struct Host<'a, M: Model> {
    inst: &'a mut Instance<M>,
    n: usize,
    ni: usize,
}

impl<M: Model> Host<'_, M> {
    fn derivatives(&mut self, t: f64, x: &[f64]) -> Result<Vec<f64>, String> {
        ok(self.inst.set_time(t), "fmi2SetTime")?;
        ok(
            self.inst.set_continuous_states(x),
            "fmi2SetContinuousStates",
        )?;
        let mut dx = vec![0.0; self.n];
        ok(self.inst.get_derivatives(&mut dx), "fmi2GetDerivatives")?;
        Ok(dx)
    }

    fn indicators(&mut self, t: f64, x: &[f64]) -> Result<Vec<f64>, String> {
        ok(self.inst.set_time(t), "fmi2SetTime")?;
        ok(
            self.inst.set_continuous_states(x),
            "fmi2SetContinuousStates",
        )?;
        let mut g = vec![0.0; self.ni];
        ok(
            self.inst.get_event_indicators(&mut g),
            "fmi2GetEventIndicators",
        )?;
        Ok(g)
    }

    fn rk4(&mut self, t: f64, x: &[f64], h: f64) -> Result<Vec<f64>, String> {
        let add = |x: &[f64], k: &[f64], a: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(x, k)| x + a * k).collect()
        };
        let k1 = self.derivatives(t, x)?;
        let k2 = self.derivatives(t + h / 2.0, &add(x, &k1, h / 2.0))?;
        let k3 = self.derivatives(t + h / 2.0, &add(x, &k2, h / 2.0))?;
        let k4 = self.derivatives(t + h, &add(x, &k3, h))?;
        Ok((0..x.len())
            .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect())
    }

    /// The event iteration; returns the next time event.
    fn event_iteration(&mut self) -> Result<Option<f64>, String> {
        loop {
            let info = self
                .inst
                .new_discrete_states()
                .map_err(|s| format!("fmi2NewDiscreteStates returned {s:?}"))?;
            if info.terminate_simulation {
                return Err("the model asked to terminate".into());
            }
            if !info.new_discrete_states_needed {
                ok(
                    self.inst.enter_continuous_time_mode(),
                    "fmi2EnterContinuousTimeMode",
                )?;
                return Ok(info.next_event_time);
            }
        }
    }
}

/// Whether an indicator crossed, by the rule the FMU applies.
fn changed(a: &[f64], b: &[f64]) -> bool {
    a.iter()
        .zip(b)
        .any(|(a, b)| *a != 0.0 && (*b == 0.0 || a.signum() != b.signum()))
}

/// Integrate an instance that has just left initialization (event mode)
/// from `t0` to `t_end` with steps of at most `h`; each state event is
/// located to `event_tol` seconds. `output` runs at every output point
/// `t0 + k * output_interval` (k = 1, 2, ...), which the steps meet
/// exactly.
pub fn run<M: Model>(
    inst: &mut Instance<M>,
    t0: f64,
    t_end: f64,
    h: f64,
    event_tol: f64,
    output_interval: f64,
    mut output: impl FnMut(&mut Instance<M>, f64),
) -> Result<Run, String> {
    let mut x = vec![0.0; Instance::<M>::number_of_states()];
    let n = x.len();
    let ni = Instance::<M>::number_of_event_indicators();
    let mut host = Host { inst, n, ni };
    let mut result = Run::default();
    let mut next_time_event = host.event_iteration()?;
    ok(
        host.inst.get_continuous_states(&mut x),
        "fmi2GetContinuousStates",
    )?;
    let mut t = t0;
    let mut k = 1u64;
    let mut next_output = t0 + output_interval;
    while t < t_end - 1e-12 * t_end.abs().max(1.0) {
        let mut step = h.min(t_end - t).min(next_output - t);
        let at_time_event = next_time_event.is_some_and(|te| te <= t + step);
        if let Some(te) = next_time_event.filter(|_| at_time_event) {
            step = te - t;
        }
        let g0 = host.indicators(t, &x)?;
        let x1 = host.rk4(t, &x, step)?;
        let g1 = host.indicators(t + step, &x1)?;
        let (t_new, x_new, state_event) = if changed(&g0, &g1) {
            let (mut lo, mut hi) = (0.0, step);
            while hi - lo > event_tol {
                let mid = 0.5 * (lo + hi);
                let xm = host.rk4(t, &x, mid)?;
                if changed(&g0, &host.indicators(t + mid, &xm)?) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            (t + hi, host.rk4(t, &x, hi)?, true)
        } else {
            (t + step, x1, false)
        };
        t = t_new;
        x = x_new;
        ok(host.inst.set_time(t), "fmi2SetTime")?;
        ok(
            host.inst.set_continuous_states(&x),
            "fmi2SetContinuousStates",
        )?;
        host.inst
            .completed_integrator_step()
            .map_err(|s| format!("fmi2CompletedIntegratorStep returned {s:?}"))?;
        let time_event = at_time_event && !state_event;
        if state_event || time_event {
            ok(host.inst.enter_event_mode(), "fmi2EnterEventMode")?;
            next_time_event = host.event_iteration()?;
            ok(
                host.inst.get_continuous_states(&mut x),
                "fmi2GetContinuousStates",
            )?;
            if state_event {
                result.events.push(t);
            } else {
                result.time_events.push(t);
            }
        }
        if t >= next_output - 1e-12 * next_output.abs().max(1.0) {
            output(host.inst, t);
            k += 1;
            next_output = t0 + k as f64 * output_interval;
        }
    }
    result.x = x;
    Ok(result)
}
