//! Inputs that change over a step: the polynomial of
//! `fmi2SetRealInputDerivatives`.
//!
//! A host that knows how an input moves (the upstream FMU's output
//! derivatives, or an extrapolation) gives its first and second time
//! derivatives at the start of a step; inside the step from `t0` the model
//! then sees `u(t) = u0 + u1 (t - t0) + u2 (t - t0)^2 / 2` instead of a
//! held `u0`. The derivatives hold for one `fmi2DoStep` only: the export
//! layer clears them after the step, and a new value of the input (an
//! `fmi2SetReal`) clears that input's, so a host that sets values alone
//! gets the zero-order hold it asked for.
//!
//! A model that accepts them keeps one [`InputRamps`] among its fields,
//! hands it to the layer from [`crate::Model::input_ramps`] and reads every
//! continuous input through [`InputRamps::at`] wherever its right-hand side
//! uses it. With no derivative set, `at` returns the held value itself
//! (bit for bit), so a run without derivatives is the run of before.
//!
//! Fixed capacity, no allocation: a step must not allocate (see the
//! export layer's allocation test), and a model has a handful of inputs.

use serde::{Deserialize, Serialize};

/// The highest derivative order `fmi2SetRealInputDerivatives` accepts.
pub const MAX_ORDER: u32 = 2;

/// How many inputs of one model can ramp at once.
pub const CAPACITY: usize = 8;

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
struct Ramp {
    vr: u32,
    /// First and second time derivative at `t0`.
    derivatives: [f64; 2],
}

/// The input derivatives given for the coming step, and where it starts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct InputRamps {
    t0: f64,
    len: usize,
    ramps: [Ramp; CAPACITY],
}

impl InputRamps {
    /// True when no input ramps: every input is held over the step, and a
    /// right-hand side that reads inputs only through [`Self::at`] does not
    /// depend on `t` through them (an integrator may treat it as
    /// autonomous).
    #[inline]
    pub fn is_constant(&self) -> bool {
        self.ramps[..self.len]
            .iter()
            .all(|r| r.derivatives == [0.0, 0.0])
    }

    /// The input `vr` at time `t` of the step, from its held value `held`.
    #[inline]
    pub fn at(&self, vr: u32, held: f64, t: f64) -> f64 {
        match self.find(vr) {
            None => held,
            Some(r) => {
                let [d1, d2] = self.ramps[r].derivatives;
                let dt = t - self.t0;
                held + d1 * dt + 0.5 * d2 * dt * dt
            }
        }
    }

    /// The `order`-th (1 or 2) time derivative of input `vr` at time `t` of
    /// the step; 0 when none was given.
    pub fn derivative_at(&self, vr: u32, order: u32, t: f64) -> f64 {
        match self.find(vr) {
            None => 0.0,
            Some(r) => {
                let [d1, d2] = self.ramps[r].derivatives;
                match order {
                    1 => d1 + d2 * (t - self.t0),
                    2 => d2,
                    _ => 0.0,
                }
            }
        }
    }

    /// The `order`-th derivative of `vr` as the host gave it (at `t0`).
    pub fn given(&self, vr: u32, order: u32) -> f64 {
        self.derivative_at(vr, order, self.t0)
    }

    /// Where the step starts: the derivatives were given at `t0`.
    pub fn begin_step(&mut self, t0: f64) {
        self.t0 = t0;
    }

    /// The time the derivatives refer to.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    #[inline]
    fn find(&self, vr: u32) -> Option<usize> {
        // Most steps ramp nothing: no search at all then.
        if self.len == 0 {
            return None;
        }
        self.ramps[..self.len].iter().position(|r| r.vr == vr)
    }

    /// Record the `order`-th derivative (1 ..= [`MAX_ORDER`]) of input
    /// `vr`. The export layer has checked `vr`, `order` and the value; the
    /// error is a full table (more ramping inputs than [`CAPACITY`]).
    pub(crate) fn set(&mut self, vr: u32, order: u32, value: f64) -> Result<(), String> {
        let i = match self.find(vr) {
            Some(i) => i,
            None if self.len < CAPACITY => {
                self.ramps[self.len] = Ramp {
                    vr,
                    derivatives: [0.0, 0.0],
                };
                self.len += 1;
                self.len - 1
            }
            None => {
                return Err(format!(
                    "derivatives of more than {CAPACITY} inputs at once are not supported"
                ))
            }
        };
        self.ramps[i].derivatives[order as usize - 1] = value;
        Ok(())
    }

    /// Forget the derivatives of `vr` (its value was set anew).
    #[inline]
    pub(crate) fn clear_input(&mut self, vr: u32) {
        if let Some(i) = self.find(vr) {
            self.ramps.copy_within(i + 1..self.len, i);
            self.len -= 1;
        }
    }

    /// Forget every derivative (the step they were given for is over).
    #[inline]
    pub(crate) fn clear(&mut self) {
        self.len = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_value_is_returned_exactly_without_derivatives() {
        let mut r = InputRamps::default();
        r.begin_step(2.0);
        let held = 0.1 + 0.2; // not a round number
        assert_eq!(r.at(3, held, 2.7).to_bits(), held.to_bits());
        assert!(r.is_constant());
        assert_eq!(r.derivative_at(3, 1, 2.7), 0.0);
    }

    #[test]
    fn polynomial_is_the_taylor_expansion_at_t0() {
        let mut r = InputRamps::default();
        r.begin_step(1.0);
        r.set(4, 1, 2.0).unwrap();
        r.set(4, 2, -6.0).unwrap();
        // u(t) = 5 + 2 dt - 3 dt^2 at dt = 0.5: 5 + 1 - 0.75.
        assert!((r.at(4, 5.0, 1.5) - 5.25).abs() < 1e-15);
        // u'(t) = 2 - 6 dt, u'' = -6.
        assert!((r.derivative_at(4, 1, 1.5) + 1.0).abs() < 1e-15);
        assert_eq!(r.derivative_at(4, 2, 1.5), -6.0);
        // Other inputs stay held.
        assert_eq!(r.at(5, 7.0, 1.5), 7.0);
        assert!(!r.is_constant());
    }

    #[test]
    fn clearing_one_input_keeps_the_others() {
        let mut r = InputRamps::default();
        for vr in 0..3 {
            r.set(vr, 1, 1.0 + vr as f64).unwrap();
        }
        r.clear_input(1);
        assert_eq!(r.at(1, 0.0, 1.0), 0.0);
        assert_eq!(r.at(0, 0.0, 1.0), 1.0);
        assert_eq!(r.at(2, 0.0, 1.0), 3.0);
        r.clear();
        assert!(r.is_constant());
        assert_eq!(r.at(2, 0.0, 1.0), 0.0);
    }

    #[test]
    fn a_full_table_is_an_error_not_a_lost_derivative() {
        let mut r = InputRamps::default();
        for vr in 0..CAPACITY as u32 {
            r.set(vr, 1, 1.0).unwrap();
        }
        let e = r.set(99, 1, 1.0).unwrap_err();
        assert!(e.contains("more than 8 inputs"), "{e}");
        // Updating one already there still works.
        r.set(3, 2, 4.0).unwrap();
        assert_eq!(r.derivative_at(3, 2, 0.0), 4.0);
    }
}
