//! The compliant stage on leaf springs L1-L4: eq. 18, written in the
//! moving frame of the pneumatic slide it rides on,
//!
//! ```text
//! m·(ẍ + a_base) + c·ẋ + k·x = F_a + F_stop(x, ẋ)
//! ```
//!
//! x is the stage displacement relative to the slide; `a_base` is the
//! slide's acceleration, so braking the slide shakes the stage (a
//! d'Alembert force `-m·a_base`). `m` is everything that moves with the
//! stage: its plate and the payload on it. The stack's own stiffness β
//! comes in through F_a, so the small-signal resonance is
//! `√((k + β)/m)/(2π)`: a payload lowers it and, with c unchanged, lowers
//! the damping ratio `c/(2√((k + β)·m))` too.
//!
//! The flexure's travel ends at two stops (see [`Stops`]): braking the
//! slide under a payload of a few kilograms throws the stage into them
//! (a 0.3 m/s velocity step is ±1.4 mm of free ringing at 3 kg, twice
//! the stroke).

use serde::{Deserialize, Serialize};

/// The stage's mechanical travel limits: stiff, damped contacts, so the
/// force stays finite and the ODE smooth between the contact instants
/// (which the event indicators mark).
///
/// Inside the stop the contact pushes back with `k_stop·p + c_stop·ṗ`
/// (p the penetration), never pulls: when the stage leaves faster than
/// the spring relaxes, the contact just opens (force 0).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stops {
    /// Lower and upper end of the travel, relative to the slide [m].
    pub x_min: f64,
    pub x_max: f64,
    /// Contact stiffness [N/m] and damping [N·s/m].
    pub k_stop: f64,
    pub c_stop: f64,
}

impl Stops {
    /// The contact force on the stage [N] (> 0 pushes towards +x).
    pub fn force(&self, x: f64, x_dot: f64) -> f64 {
        if x > self.x_max {
            -(self.k_stop * (x - self.x_max) + self.c_stop * x_dot).max(0.0)
        } else if x < self.x_min {
            (self.k_stop * (self.x_min - x) - self.c_stop * x_dot).max(0.0)
        } else {
            0.0
        }
    }

    /// (∂force/∂x, ∂force/∂ẋ) of [`Self::force`].
    pub fn force_partials(&self, x: f64, x_dot: f64) -> (f64, f64) {
        let pushing = (x > self.x_max
            && self.k_stop * (x - self.x_max) + self.c_stop * x_dot > 0.0)
            || (x < self.x_min && self.k_stop * (self.x_min - x) - self.c_stop * x_dot > 0.0);
        if pushing {
            (-self.k_stop, -self.c_stop)
        } else {
            (0.0, 0.0)
        }
    }

    /// Event indicators: the distance to each stop, positive inside the
    /// travel, changing sign at contact and at release.
    pub fn clearances(&self, x: f64) -> [f64; 2] {
        [x - self.x_min, self.x_max - x]
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stage {
    /// Moving mass: stage plate and payload [kg].
    pub m: f64,
    /// Structural damping of guide and return spring [N·s/m].
    pub c: f64,
    /// Stiffness of the leaf springs and return spring [N/m].
    pub k: f64,
    pub stops: Stops,
}

impl Stage {
    /// ẍ from eq. 18 with the stops [m/s²].
    pub fn acceleration(&self, x: f64, x_dot: f64, f_a: f64, a_base: f64) -> f64 {
        (f_a + self.stops.force(x, x_dot) - self.c * x_dot - self.k * x) / self.m - a_base
    }

    /// Undamped natural frequency with the actuator stiffness β in
    /// parallel, `√((k + β)/m)/(2π)` [Hz].
    pub fn natural_frequency(&self, beta: f64) -> f64 {
        ((self.k + beta) / self.m).sqrt() / (2.0 * std::f64::consts::PI)
    }

    /// Damping ratio of that resonance, `c/(2√((k + β)·m))`.
    pub fn damping_ratio(&self, beta: f64) -> f64 {
        self.c / (2.0 * ((self.k + beta) * self.m).sqrt())
    }

    /// Static displacement for a free stroke `y_free` under a constant base
    /// acceleration: k·x + m·a = β·(y_free - x), and where that is beyond a
    /// stop, with the stop's spring in parallel.
    pub fn static_displacement(&self, beta: f64, y_free: f64, a_base: f64) -> f64 {
        let load = beta * y_free - self.m * a_base;
        let free = load / (beta + self.k);
        let s = &self.stops;
        if free > s.x_max {
            (load + s.k_stop * s.x_max) / (beta + self.k + s.k_stop)
        } else if free < s.x_min {
            (load + s.k_stop * s.x_min) / (beta + self.k + s.k_stop)
        } else {
            free
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The shipped stage's constants with moving mass `m` (also the
    /// stage of the SEP's own tests).
    pub(crate) fn stage(m: f64) -> Stage {
        Stage {
            m,
            c: 25.0,
            k: 1300.0,
            stops: Stops {
                x_min: -0.1e-3,
                x_max: 0.8e-3,
                k_stop: 1e7,
                c_stop: 2000.0,
            },
        }
    }

    #[test]
    fn equilibrium_has_zero_acceleration() {
        let s = stage(0.5);
        let beta = 1.3e5;
        let x = s.static_displacement(beta, 700e-6, 9.81);
        let f_a = beta * (700e-6 - x);
        assert!(s.acceleration(x, 0.0, f_a, 9.81).abs() < 1e-9);
    }

    #[test]
    fn equilibrium_against_a_stop_balances_its_spring() {
        // 3.5 kg at 500 m/s2 would sit 13 mm below the rest position; the
        // lower stop holds it a little past x_min.
        let s = stage(3.5);
        let beta = 1.3e5;
        let x = s.static_displacement(beta, 0.0, 500.0);
        assert!(x < s.stops.x_min && x > s.stops.x_min - 0.2e-3, "{x}");
        let f_a = beta * (0.0 - x);
        assert!(s.acceleration(x, 0.0, f_a, 500.0).abs() < 1e-9);
    }

    #[test]
    fn base_acceleration_is_a_dalembert_force() {
        assert_eq!(stage(0.5).acceleration(0.0, 0.0, 0.0, 3.0), -3.0);
    }

    #[test]
    fn stops_push_back_inside_and_never_pull() {
        let s = stage(3.5).stops;
        assert_eq!(s.force(0.5e-3, 1.0), 0.0, "free inside the travel");
        // 10 um into the upper stop at rest: -k_stop * 10 um.
        assert!((s.force(0.81e-3, 0.0) + 100.0).abs() < 1e-9);
        assert!((s.force(-0.11e-3, 0.0) - 100.0).abs() < 1e-9);
        // Moving in, the damping adds; leaving fast, the contact opens.
        assert!(s.force(0.81e-3, 0.1) < -100.0);
        assert_eq!(s.force(0.81e-3, -1.0), 0.0);
        assert_eq!(s.force(-0.11e-3, 1.0), 0.0);
        assert_eq!(s.clearances(0.8e-3)[1], 0.0);
        assert!(s.clearances(0.0).iter().all(|g| *g > 0.0));
    }

    #[test]
    fn payload_lowers_frequency_and_damping_ratio() {
        let beta = 1.3e5;
        let (empty, loaded) = (stage(0.5), stage(3.5));
        assert!((empty.natural_frequency(beta) - 81.55).abs() < 0.01);
        let ratio = loaded.natural_frequency(beta) / empty.natural_frequency(beta);
        assert!((ratio - (0.5f64 / 3.5).sqrt()).abs() < 1e-12);
        assert!((empty.damping_ratio(beta) - 0.0488).abs() < 1e-4);
        assert!(loaded.damping_ratio(beta) < 0.4 * empty.damping_ratio(beta));
    }
}
