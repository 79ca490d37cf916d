//! The compliant stage on leaf springs L1-L4: eq. 18, written in the
//! moving frame of the pneumatic slide it rides on,
//!
//! ```text
//! m·(ẍ + a_base) + c·ẋ + k·x = F_a
//! ```
//!
//! x is the stage displacement relative to the slide; `a_base` is the
//! slide's acceleration, so braking the slide shakes the stage (a
//! d'Alembert force `-m·a_base`). The stack's own stiffness β comes in
//! through F_a, so the small-signal resonance is `√((k + β)/m)/(2π)`.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stage {
    /// Moving mass (stage plate and what it carries) [kg].
    pub m: f64,
    /// Structural damping of guide and return spring [N·s/m].
    pub c: f64,
    /// Stiffness of the leaf springs and return spring [N/m].
    pub k: f64,
}

impl Stage {
    /// ẍ from eq. 18 [m/s²].
    pub fn acceleration(&self, x: f64, x_dot: f64, f_a: f64, a_base: f64) -> f64 {
        (f_a - self.c * x_dot - self.k * x) / self.m - a_base
    }

    /// Undamped natural frequency with the actuator stiffness β in
    /// parallel, `√((k + β)/m)/(2π)` [Hz].
    pub fn natural_frequency(&self, beta: f64) -> f64 {
        ((self.k + beta) / self.m).sqrt() / (2.0 * std::f64::consts::PI)
    }

    /// Static displacement for a free stroke `y_free` under a constant base
    /// acceleration: k·x + m·a = β·(y_free - x).
    pub fn static_displacement(&self, beta: f64, y_free: f64, a_base: f64) -> f64 {
        (beta * y_free - self.m * a_base) / (beta + self.k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equilibrium_has_zero_acceleration() {
        let s = Stage {
            m: 0.5,
            c: 25.0,
            k: 1300.0,
        };
        let beta = 1.3e5;
        let x = s.static_displacement(beta, 700e-6, 9.81);
        let f_a = beta * (700e-6 - x);
        assert!(s.acceleration(x, 0.0, f_a, 9.81).abs() < 1e-9);
    }

    #[test]
    fn base_acceleration_is_a_dalembert_force() {
        let s = Stage {
            m: 0.5,
            c: 25.0,
            k: 1300.0,
        };
        assert_eq!(s.acceleration(0.0, 0.0, 0.0, 3.0), -3.0);
    }
}
