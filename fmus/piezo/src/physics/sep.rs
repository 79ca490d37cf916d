//! The whole compensator SEP: amplifier -> stack (eqs. 16-17, hysteresis,
//! creep) -> stage (eq. 18), as one ODE system
//!
//! ```text
//! dV/dt   = amplifier(u, V)
//! dh/dt   = Bouc-Wen rate(h, dV/dt)         (0 for the other models)
//! dz_i/dt = (y_h - z_i)/τ_i                 (creep, 0 when off)
//! dx/dt   = v
//! dv/dt   = (F_a + F_stop - c·v - k·x)/m - a_base,   F_a = β·(y_h + creep - x)
//! ```
//!
//! plus the Prandtl-Ishlinskii memory committed between steps (in model
//! exchange: at events, see `fmu::model_exchange`).
//!
//! The state vector has the same eight entries whatever the parameters:
//! the creep states stay at rest (zero rate) when creep is off, so that
//! model exchange can declare one fixed list of states. (The persistent
//! Rosenbrock method of the co-simulation step factors its 8x8 matrix
//! only when it refreshes the Jacobian; the right-hand side costs the
//! same.)

use serde::{Deserialize, Serialize};

use super::amplifier::Amplifier;
use super::creep;
use super::hysteresis::{BoucWen, PrandtlIshlinskii};
use super::stack::Stack;
use super::stage::Stage;

/// Indices in the state vector.
pub const V: usize = 0;
pub const H: usize = 1;
pub const X: usize = 2;
pub const XDOT: usize = 3;
pub const Z0: usize = 4;
pub const N_STATES: usize = Z0 + creep::TIME_CONSTANTS.len();

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Hysteresis {
    BoucWen(BoucWen),
    PrandtlIshlinskii(PrandtlIshlinskii),
    /// Linear stack, d = stroke / V_nominal [m/V].
    Linear {
        d: f64,
    },
}

impl Default for Hysteresis {
    fn default() -> Self {
        Self::Linear { d: 0.0 }
    }
}

/// `Default`: all parameters zero, a placeholder until the FMU's
/// initialization builds the real one.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Sep {
    pub amplifier: Amplifier,
    pub stack: Stack,
    pub stage: Stage,
    pub hysteresis: Hysteresis,
    /// Creep per decade γ_c, or None when creep is off.
    pub creep: Option<f64>,
}

/// What the FMU reports besides the states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    pub v_amp: f64,
    pub x: f64,
    pub x_dot: f64,
    pub y_free: f64,
    pub f_a: f64,
    pub i_stack: f64,
}

impl Sep {
    /// Length of the state vector (fixed, see the module's docs).
    pub fn n_states(&self) -> usize {
        N_STATES
    }

    /// Number of event indicators: the clearances to the two stops.
    pub fn n_events(&self) -> usize {
        2
    }

    /// Event indicators: the stage's clearance to each stop.
    pub fn event_indicators(&self, s: &[f64], g: &mut [f64]) {
        g.copy_from_slice(&self.stage.stops.clearances(s[X]));
    }

    /// Hysteresis output y_h [m] (free displacement without creep).
    pub fn hysteresis_output(&self, s: &[f64], memory: &[f64]) -> f64 {
        match &self.hysteresis {
            Hysteresis::BoucWen(bw) => bw.output(s[V], s[H]),
            Hysteresis::PrandtlIshlinskii(pi) => pi.output(s[V], memory),
            Hysteresis::Linear { d } => d * s[V],
        }
    }

    /// Free displacement of the actuator [m]: hysteresis plus creep.
    pub fn free_displacement(&self, s: &[f64], memory: &[f64]) -> f64 {
        let y_h = self.hysteresis_output(s, memory);
        match self.creep {
            Some(per_decade) => y_h + creep::displacement(per_decade, &s[Z0..N_STATES]),
            None => y_h,
        }
    }

    pub fn derivatives(&self, s: &[f64], u: f64, a_base: f64, memory: &[f64], ds: &mut [f64]) {
        let v_dot = self.amplifier.rate(s[V], u);
        ds[V] = v_dot;
        ds[H] = match &self.hysteresis {
            Hysteresis::BoucWen(bw) => bw.rate(s[H], v_dot),
            _ => 0.0,
        };
        if self.creep.is_some() {
            let y_h = self.hysteresis_output(s, memory);
            for (i, tau) in creep::TIME_CONSTANTS.iter().enumerate() {
                ds[Z0 + i] = creep::rate(s[Z0 + i], y_h, *tau);
            }
        } else {
            ds[Z0..N_STATES].fill(0.0);
        }
        let f_a = self.stack.force(self.free_displacement(s, memory), s[X]);
        ds[X] = s[XDOT];
        ds[XDOT] = self.stage.acceleration(s[X], s[XDOT], f_a, a_base);
    }

    /// (∂y_h/∂V, ∂y_h/∂h) of the hysteresis output.
    fn hysteresis_partials(&self, s: &[f64], memory: &[f64]) -> (f64, f64) {
        match &self.hysteresis {
            Hysteresis::BoucWen(bw) => (bw.d, -1.0),
            Hysteresis::PrandtlIshlinskii(pi) => (pi.slope(s[V], memory), 0.0),
            Hysteresis::Linear { d } => (*d, 0.0),
        }
    }

    /// ∂(ds/dt)/∂s of [`Self::derivatives`], row-major. Exact except on
    /// the kinks of the laws (slew limit, |dV/dt| and |h| of Bouc-Wen, the
    /// play operators' band edges, contact), where it is one side's.
    pub fn jacobian(&self, s: &[f64], u: f64, memory: &[f64], jac: &mut [f64]) {
        let n = s.len();
        jac.fill(0.0);
        let mut at = |i: usize, j: usize, v: f64| jac[i * n + j] = v;
        let v_dot = self.amplifier.rate(s[V], u);
        let dv_dot_dv = self.amplifier.rate_slope(s[V], u);
        at(V, V, dv_dot_dv);
        if let Hysteresis::BoucWen(bw) = &self.hysteresis {
            let (d_h, d_vdot) = bw.rate_partials(s[H], v_dot);
            at(H, V, d_vdot * dv_dot_dv);
            at(H, H, d_h);
        }
        at(X, XDOT, 1.0);
        let (dy_dv, dy_dh) = self.hysteresis_partials(s, memory);
        let (m, beta) = (self.stage.m, self.stack.beta);
        let (df_dx, df_dxdot) = self.stage.stops.force_partials(s[X], s[XDOT]);
        at(XDOT, V, beta * dy_dv / m);
        at(XDOT, H, beta * dy_dh / m);
        at(XDOT, X, (df_dx - beta - self.stage.k) / m);
        at(XDOT, XDOT, (df_dxdot - self.stage.c) / m);
        if let Some(per_decade) = self.creep {
            for (i, tau) in creep::TIME_CONSTANTS.iter().enumerate() {
                at(XDOT, Z0 + i, beta * per_decade / m);
                at(Z0 + i, V, dy_dv / tau);
                at(Z0 + i, H, dy_dh / tau);
                at(Z0 + i, Z0 + i, -1.0 / tau);
            }
        }
    }

    /// Initial states and memory: the stack brought slowly from rest at
    /// 0 V to the amplifier's set point for `u`, creep not yet started,
    /// the stage in static equilibrium under `a_base`.
    pub fn initial(&self, u: f64, a_base: f64) -> (Vec<f64>, Vec<f64>) {
        let v0 = self.amplifier.set_point(u);
        let mut s = vec![0.0; self.n_states()];
        s[V] = v0;
        let memory = match &self.hysteresis {
            Hysteresis::BoucWen(bw) => {
                s[H] = bw.sweep(bw.h_ref, v0);
                Vec::new()
            }
            Hysteresis::PrandtlIshlinskii(pi) => pi.rest_memory(v0),
            Hysteresis::Linear { .. } => Vec::new(),
        };
        let y_free = self.free_displacement(&s, &memory);
        s[X] = self
            .stage
            .static_displacement(self.stack.beta, y_free, a_base);
        (s, memory)
    }

    /// End of a communication step: commit the play-operator memory.
    pub fn commit(&self, s: &[f64], memory: &mut [f64]) {
        if let Hysteresis::PrandtlIshlinskii(pi) = &self.hysteresis {
            pi.commit(s[V], memory);
        }
    }

    pub fn outputs(&self, s: &[f64], u: f64, memory: &[f64]) -> Outputs {
        let y_free = self.free_displacement(s, memory);
        Outputs {
            v_amp: s[V],
            x: s[X],
            x_dot: s[XDOT],
            y_free,
            f_a: self.stack.force(y_free, s[X]),
            i_stack: self.stack.current(self.amplifier.rate(s[V], u), s[XDOT]),
        }
    }

    /// Typical magnitudes of the states (absolute tolerance = rtol·nominal).
    pub fn nominals(&self, stroke: f64, v_nominal: f64, nominal: &mut [f64]) {
        nominal[V] = v_nominal;
        nominal[H] = stroke;
        nominal[X] = stroke;
        // Stroke over a quarter period of the stage resonance.
        nominal[XDOT] =
            stroke * 2.0 * std::f64::consts::PI * self.stage.natural_frequency(self.stack.beta);
        for z in &mut nominal[Z0..] {
            *z = stroke;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::amplifier::Amplifier;
    use fmu_export::seeded::uniform;

    fn sep(hysteresis: Hysteresis, creep: bool) -> Sep {
        Sep {
            amplifier: Amplifier::new(100.0, 0.0, 1000.0, 2000.0, 0.02, 0.3e-6),
            stack: Stack::new(1.3e5, 700e-6, 1000.0, 0.3e-6),
            stage: crate::physics::stage::tests::stage(3.5),
            hysteresis,
            creep: creep.then_some(0.015),
        }
    }

    #[test]
    fn jacobian_is_the_central_difference_of_the_derivatives() {
        let models = [
            Hysteresis::BoucWen(BoucWen::calibrated(0.35, 0.002, 0.002, 700e-6, 1000.0)),
            Hysteresis::PrandtlIshlinskii(PrandtlIshlinskii::calibrated(
                10, 50.0, 0.1, 700e-6, 1000.0,
            )),
            Hysteresis::Linear { d: 0.7e-6 },
        ];
        let scale = [1000.0, 1e-4, 1e-3, 0.1, 7e-4, 7e-4, 7e-4, 7e-4];
        let mut seed = 5;
        for hysteresis in models {
            for creep in [false, true] {
                let m = sep(hysteresis.clone(), creep);
                let n = N_STATES;
                let mut tested = 0;
                while tested < 200 {
                    let u = 10.0 * uniform(&mut seed);
                    // Memory from a sweep up to a random voltage.
                    let memory = match &m.hysteresis {
                        Hysteresis::PrandtlIshlinskii(pi) => {
                            pi.rest_memory(1000.0 * uniform(&mut seed))
                        }
                        _ => Vec::new(),
                    };
                    // x across the whole travel and into both stops.
                    let s: Vec<f64> = vec![
                        1000.0 * uniform(&mut seed),
                        1e-4 * (2.0 * uniform(&mut seed) - 1.0),
                        -0.3e-3 + 1.3e-3 * uniform(&mut seed),
                        0.2 * (2.0 * uniform(&mut seed) - 1.0),
                        7e-4 * uniform(&mut seed),
                        7e-4 * uniform(&mut seed),
                        7e-4 * uniform(&mut seed),
                        7e-4 * uniform(&mut seed),
                    ];
                    let mut jac = vec![0.0; n * n];
                    m.jacobian(&s, u, &memory, &mut jac);
                    let rate = |s: &[f64]| {
                        let mut ds = vec![0.0; n];
                        m.derivatives(s, u, 0.0, &memory, &mut ds);
                        ds
                    };
                    // Differences of 1e-5 of each scale: a point whose
                    // difference straddles a kink (the two one-sided
                    // quotients disagree) is skipped.
                    let mut columns = Vec::new();
                    let mut smooth = true;
                    for j in 0..n {
                        let e = 1e-5 * scale[j];
                        let (mut sp, mut sm) = (s.clone(), s.clone());
                        sp[j] += e;
                        sm[j] -= e;
                        let (fp, f0, fm) = (rate(&sp), rate(&s), rate(&sm));
                        for i in 0..n {
                            let (right, left) = ((fp[i] - f0[i]) / e, (f0[i] - fm[i]) / e);
                            if (right - left).abs() > 1e-6 * right.abs().max(left.abs()) + 1e-300 {
                                smooth = false;
                            }
                        }
                        columns.push(
                            (0..n)
                                .map(|i| (fp[i] - fm[i]) / (2.0 * e))
                                .collect::<Vec<_>>(),
                        );
                    }
                    if !smooth {
                        continue;
                    }
                    tested += 1;
                    // Each entry times its state's scale, within 1e-6 of
                    // the row's largest such effect, or of the roundoff
                    // of a difference of 1e-5 (1e-10 of |ds_i/dt|) where
                    // the row is all but 0.
                    let f0 = rate(&s);
                    for i in 0..n {
                        let row =
                            (0..n).fold(0.0f64, |a, j| a.max((columns[j][i] * scale[j]).abs()));
                        for (j, col) in columns.iter().enumerate() {
                            let analytic = jac[i * n + j];
                            assert!(
                                (analytic - col[i]).abs() * scale[j]
                                    <= 1e-6 * row + 1e-10 * f0[i].abs(),
                                "{:?} creep {creep}: d{i}/d{j} = {analytic} vs {}",
                                std::mem::discriminant(&m.hysteresis),
                                col[i]
                            );
                        }
                    }
                }
            }
        }
    }
}
