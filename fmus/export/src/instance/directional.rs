//! `fmi2GetDirectionalDerivative`: the derivatives of state derivatives
//! and outputs (the unknowns) along a direction in the states and Real
//! inputs (the knowns), in model exchange and co-simulation alike.
//!
//! One function, [`Instance::directional_derivative`], computes them: the
//! state-to-derivative part from the model's analytic Jacobian
//! ([`crate::ode::OdeModel::jacobian`]) when it gives one, everything
//! else by central differences of the same right-hand side and outputs,
//! along the whole direction at once (four evaluations however many
//! knowns: two steps, extrapolated). The modes are held: the derivative is that of the present
//! mode's equations, as a host's Newton iteration needs it.
//!
//! The difference step: a central difference has a truncation error of
//! order h² and a rounding error of order ε/h (relative to the scale of
//! each known), smallest together at h ≈ ε^(1/3) ≈ 6e-6 of that scale:
//! about ε^(2/3) ≈ 4e-11 relative for smooth laws whose third derivative
//! is of the size of the function; a law curved more sharply than that
//! needs the Richardson step below. The scale of a known
//! is max(|value|, nominal) (1 for inputs), so that a pressure of 7e5 Pa
//! and a position of 1e-3 m are each moved by their own measure.

use fmi2::c_api::fmi2Status;

use super::Instance;
use crate::model::Model;
use crate::state_machine::allowed;
use crate::variables::{Causality, Kind};

/// A known: state `i`, or a Real input.
#[derive(Clone, Copy)]
enum Known {
    State(usize),
    Input(u32),
}

/// An unknown: the derivative of state `i`, or a Real output (`state`:
/// the state it is, if it is one).
#[derive(Clone, Copy)]
enum Unknown {
    Derivative(usize),
    Output { vr: u32, state: Option<usize> },
}

fn state_of<M: Model>(vr: u32) -> Option<usize> {
    M::CONTINUOUS_STATES.iter().position(|s| s.state == vr)
}

impl<M: Model> Instance<M> {
    /// `providesDirectionalDerivative`: for every model that offers model
    /// exchange (its states and derivatives are variables).
    pub fn provides_directional_derivative() -> bool {
        Self::offers_model_exchange()
    }

    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> fmi2Status {
        const F: &str = "fmi2GetDirectionalDerivative";
        if let Err(s) = self.check(F, allowed::DIRECTIONAL_DERIVATIVE) {
            return s;
        }
        if !Self::provides_directional_derivative() {
            return self.fail(F, "not supported: providesDirectionalDerivative is false");
        }
        if self.run.state == crate::state_machine::State::InitializationMode {
            if let Err(s) = self.refresh_initial_values(F) {
                return s;
            }
        }
        let mut ks = Vec::with_capacity(knowns.len());
        for vr in knowns {
            let known = match (state_of::<M>(*vr), M::spec(*vr)) {
                (Some(i), _) => Known::State(i),
                (None, Some(s)) if s.causality == Causality::Input && s.kind == Kind::Real => {
                    Known::Input(*vr)
                }
                (None, _) => match Self::me_variable(*vr) {
                    Some((_, super::model_exchange::MeVariable::State(i))) => Known::State(i),
                    _ => {
                        return self.fail(
                            F,
                            format!("known value reference {vr} is neither a continuous state nor a Real input"),
                        )
                    }
                },
            };
            ks.push(known);
        }
        let mut us = Vec::with_capacity(unknowns.len());
        for vr in unknowns {
            let unknown = match (M::spec(*vr), Self::me_variable(*vr)) {
                (Some(s), _) if s.causality == Causality::Output && s.kind == Kind::Real => {
                    Unknown::Output {
                        vr: *vr,
                        state: state_of::<M>(*vr),
                    }
                }
                (None, Some((_, super::model_exchange::MeVariable::Derivative(i)))) => {
                    Unknown::Derivative(i)
                }
                _ => {
                    return self.fail(
                        F,
                        format!("unknown value reference {vr} is neither a state derivative nor a Real output"),
                    )
                }
            };
            us.push(unknown);
        }
        if let Some(v) = dv_known.iter().find(|v| !v.is_finite()) {
            return self.fail(F, format!("dvKnown holds {v}: the seed must be finite"));
        }
        self.directional_derivative(&ks, &us, dv_known, dv_unknown);
        match dv_unknown.iter().position(|v| !v.is_finite()) {
            None => fmi2Status::OK,
            Some(i) => self.fail(
                F,
                format!(
                    "the derivative of unknown {} is {}",
                    unknowns[i], dv_unknown[i]
                ),
            ),
        }
    }

    /// The unknowns' values at the present point moved by `e` along
    /// `seed` (a copy of the model: the instance itself is untouched).
    fn unknowns_at(
        &self,
        knowns: &[Known],
        unknowns: &[Unknown],
        seed: &[f64],
        e: f64,
        out: &mut [f64],
    ) {
        let t = self.run.time;
        let mut m = self.model.clone();
        let me = m.model_exchange().expect("checked by the caller");
        let n = me.continuous().n_states();
        let mut x = vec![0.0; n];
        me.continuous().states(&mut x);
        let mut inputs: Vec<(u32, f64)> = Vec::new();
        for (k, s) in knowns.iter().zip(seed) {
            match k {
                Known::State(i) => x[*i] += e * s,
                Known::Input(vr) => inputs.push((*vr, *s)),
            }
        }
        for (vr, s) in inputs {
            let u = m.get_real(vr).expect("an input of the model");
            m.set_real(vr, u + e * s);
        }
        let me = m.model_exchange().expect("checked by the caller");
        me.continuous().set_states(&x);
        let mut dx = vec![0.0; n];
        me.continuous().derivatives(t, &x, &mut dx);
        me.update_outputs(t);
        for (u, o) in unknowns.iter().zip(out.iter_mut()) {
            *o = match u {
                Unknown::Derivative(i) => dx[*i],
                Unknown::Output { state: Some(i), .. } => x[*i],
                Unknown::Output { vr, .. } => m.get_real(*vr).expect("an output of the model"),
            };
        }
    }

    /// The directional derivative, see the module documentation. The
    /// analytic Jacobian of speed work plugs in here without the callers
    /// changing.
    fn directional_derivative(
        &mut self,
        knowns: &[Known],
        unknowns: &[Unknown],
        seed: &[f64],
        out: &mut [f64],
    ) {
        let t = self.run.time;
        let ode = self.ode();
        let n = ode.n_states();
        let mut x: Vec<f64> = vec![0.0; n];
        ode.states(&mut x);
        let mut nominal: Vec<f64> = vec![1.0; n];
        ode.nominals(&mut nominal);
        let mut jac = vec![0.0; n * n];
        let analytic = ode.jacobian(t, &x, &mut jac);
        // With an analytic Jacobian the state part of the derivatives is
        // exact; only what remains goes through differences.
        let (mut state_seed, mut rest) = (vec![0.0; n], seed.to_vec());
        if analytic {
            for ((k, s), r) in knowns.iter().zip(seed).zip(rest.iter_mut()) {
                if let Known::State(i) = k {
                    state_seed[*i] += s;
                    *r = 0.0;
                }
            }
        }
        let scale = |k: &Known| match k {
            Known::State(i) => x[*i].abs().max(nominal[*i].abs()),
            Known::Input(vr) => self.model.get_real(*vr).unwrap_or(0.0).abs().max(1.0),
        };
        let reach = knowns
            .iter()
            .zip(&rest)
            .map(|(k, s)| s.abs() / scale(k).max(f64::MIN_POSITIVE))
            .fold(0.0f64, f64::max);
        let mut fd = vec![0.0; unknowns.len()];
        if reach > 0.0 {
            self.extrapolated(
                knowns,
                unknowns,
                &rest,
                f64::EPSILON.cbrt() / reach,
                &mut fd,
            );
        }
        for ((u, o), d) in unknowns.iter().zip(out.iter_mut()).zip(&fd) {
            *o = *d;
            if analytic {
                match u {
                    Unknown::Derivative(i) => {
                        *o += (0..n).map(|j| jac[i * n + j] * state_seed[j]).sum::<f64>()
                    }
                    // An output that is a state moves with its own seed.
                    Unknown::Output { state: Some(i), .. } => *o += state_seed[*i],
                    Unknown::Output { .. } => {
                        // Outputs need the state part too: by differences.
                        let seed_x: Vec<f64> = knowns
                            .iter()
                            .zip(seed)
                            .map(|(k, s)| {
                                if matches!(k, Known::State(_)) {
                                    *s
                                } else {
                                    0.0
                                }
                            })
                            .collect();
                        *o += self.output_along(knowns, *u, &seed_x, &x, &nominal);
                    }
                }
            }
        }
    }

    /// One output's central difference along the states' part of the seed
    /// (the outputs have no analytic Jacobian).
    fn output_along(
        &self,
        knowns: &[Known],
        u: Unknown,
        seed: &[f64],
        x: &[f64],
        nominal: &[f64],
    ) -> f64 {
        let reach = knowns
            .iter()
            .zip(seed)
            .map(|(k, s)| match k {
                Known::State(i) => {
                    s.abs() / x[*i].abs().max(nominal[*i].abs()).max(f64::MIN_POSITIVE)
                }
                Known::Input(_) => 0.0,
            })
            .fold(0.0f64, f64::max);
        if reach == 0.0 {
            return 0.0;
        }
        let mut d = [0.0];
        self.extrapolated(knowns, &[u], seed, f64::EPSILON.cbrt() / reach, &mut d);
        d[0]
    }

    /// Central differences along `seed` with steps `h` and `h/2`,
    /// extrapolated (Richardson: (4 D(h/2) - D(h)) / 3) to a truncation
    /// error of order h^4. A plain central difference at this step is
    /// 1e-6 relative off where a law is strongly curved (the cylinder's
    /// supply flow near its critical pressure ratio); the extrapolation
    /// keeps the small step (no wider reach across a law's kink) and adds
    /// only rounding of order eps/h.
    fn extrapolated(
        &self,
        knowns: &[Known],
        unknowns: &[Unknown],
        seed: &[f64],
        h: f64,
        out: &mut [f64],
    ) {
        let n = unknowns.len();
        let central = |h: f64, d: &mut [f64]| {
            let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
            self.unknowns_at(knowns, unknowns, seed, h, &mut plus);
            self.unknowns_at(knowns, unknowns, seed, -h, &mut minus);
            for ((d, p), m) in d.iter_mut().zip(&plus).zip(&minus) {
                *d = (p - m) / (2.0 * h);
            }
        };
        let mut coarse = vec![0.0; n];
        central(h, &mut coarse);
        central(h / 2.0, out);
        for (o, c) in out.iter_mut().zip(&coarse) {
            *o = (4.0 * *o - c) / 3.0;
        }
    }
}
