//! The lever-amplified stack actuator (PI P-287) as an electromechanical
//! two-port: eqs. 16 and 17 of the paper.
//!
//! Eq. 16, `F_a = β·y - γ·u`, is the actuator's force law: stiffness β,
//! force factor γ (γ/β = the free displacement per volt). We write it as the
//! force the actuator puts on the stage (the sign eq. 18 needs):
//!
//! ```text
//! F_a = β · (y_free - x)
//! ```
//!
//! where `y_free` is the free (unloaded) displacement the stack would reach
//! at its present voltage and history: `γ/β · V` without hysteresis, the
//! output of a hysteresis model otherwise (`super::hysteresis`), plus creep.
//! Putting the hysteresis into `y_free` keeps β, hence the stage's
//! resonance, independent of the hysteresis state.
//!
//! Eq. 17, `y = [∫i dt - (C_s - ·)·u]/γ`, is the charge law `q = C_b·V +
//! γ·x`: the stack current is a capacitive part plus the motional part.
//! `C_b` is the blocked capacitance. The catalogue capacitance C_s is
//! measured on a free actuator (`x = γ/β·V`), so `C_s = C_b + γ²/β`, the
//! term the printed eq. 17 subtracts from C_s (its "β" is this γ²/β).
//! Assumption: the charge has no hysteresis of its own (the hysteresis is
//! put on the mechanical side only).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stack {
    /// Actuator stiffness β [N/m] (paper: 0.13 N/µm at u = 0).
    pub beta: f64,
    /// Force factor γ = β · (mean free displacement per volt) [N/V].
    pub gamma: f64,
    /// Catalogue (free) capacitance C_s [F].
    pub c_s: f64,
}

impl Stack {
    /// From the stiffness, the free stroke at the nominal voltage and the
    /// catalogue capacitance.
    pub fn new(beta: f64, stroke: f64, v_nominal: f64, c_s: f64) -> Self {
        Self {
            beta,
            gamma: beta * stroke / v_nominal,
            c_s,
        }
    }

    /// Blocked capacitance C_b = C_s - γ²/β [F]; must stay > 0.
    pub fn blocked_capacitance(&self) -> f64 {
        self.c_s - self.gamma * self.gamma / self.beta
    }

    /// Eq. 16: force on the stage [N] for free displacement `y_free` and
    /// stage displacement `x` [m].
    pub fn force(&self, y_free: f64, x: f64) -> f64 {
        self.beta * (y_free - x)
    }

    /// Eq. 17 differentiated: stack current [A] for dV/dt [V/s] and dx/dt [m/s].
    pub fn current(&self, v_dot: f64, x_dot: f64) -> f64 {
        self.blocked_capacitance() * v_dot + self.gamma * x_dot
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p287() -> Stack {
        Stack::new(1.3e5, 700e-6, 1000.0, 0.3e-6)
    }

    #[test]
    fn free_actuator_draws_the_catalogue_capacitance_current() {
        // Free: x follows y_free = γ/β·V, so dx/dt = γ/β·dV/dt and i = C_s·dV/dt.
        let s = p287();
        let v_dot = 1.0e4;
        let i = s.current(v_dot, s.gamma / s.beta * v_dot);
        assert!((i - s.c_s * v_dot).abs() < 1e-12 * s.c_s * v_dot);
    }

    #[test]
    fn blocking_force_is_beta_times_free_stroke() {
        // 0.13 N/µm · 700 µm = 91 N at x = 0.
        let s = p287();
        assert!((s.force(700e-6, 0.0) - 91.0).abs() < 1e-9);
        assert_eq!(s.force(700e-6, 700e-6), 0.0);
    }

    #[test]
    fn blocked_capacitance_is_below_the_free_one() {
        let s = p287();
        let cb = s.blocked_capacitance();
        assert!(cb > 0.0 && cb < s.c_s);
        assert!((s.c_s - cb - 1.3e5 * (0.7e-6f64).powi(2)).abs() < 1e-18);
    }
}
