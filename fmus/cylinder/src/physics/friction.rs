//! Dry friction of the piston seals and slide guides: Coulomb plus
//! Stribeck, with a static (breakaway) level. The viscous part of eq. 15
//! (c_η·v) is in [`super::motion`], because the paper's idealised model,
//! which this switch reproduces when off, keeps it.
//!
//! ```text
//! sliding:  F = F_C + (F_S - F_C)·exp(-(v/v_S)²)   opposing the motion
//! at rest:  holds any net force up to F_S
//! ```
//!
//! The Stribeck curve meets the static level at v = 0, so a slide that
//! breaks away starts with the friction it broke, then accelerates as the
//! friction falls to F_C (the mechanism of stick-slip).
//! Defaults (20 N / 30 N, v_S = 0.01 m/s) are assumptions of the order
//! Ning & Bone (2005) measured on a 25 mm bore cylinder.

use serde::{Deserialize, Serialize};

/// Dry friction parameters; `enabled = false` removes all of it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Friction {
    pub enabled: bool,
    /// Coulomb (kinetic) level F_C [N].
    pub coulomb: f64,
    /// Static (breakaway) level F_S >= F_C [N].
    pub breakaway: f64,
    /// Stribeck velocity v_S [m/s].
    pub stribeck_velocity: f64,
}

impl Friction {
    /// The largest net force the friction holds at rest [N].
    pub fn static_limit(&self) -> f64 {
        if self.enabled {
            self.breakaway
        } else {
            0.0
        }
    }

    /// Magnitude of the friction while sliding at `speed` = |v| [N].
    pub fn sliding(&self, speed: f64) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        let r = speed / self.stribeck_velocity;
        self.coulomb + (self.breakaway - self.coulomb) * (-r * r).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: Friction = Friction {
        enabled: true,
        coulomb: 20.0,
        breakaway: 30.0,
        stribeck_velocity: 0.01,
    };

    #[test]
    fn stribeck_curve_joins_static_and_coulomb_levels() {
        assert_eq!(F.sliding(0.0), F.static_limit());
        assert!((F.sliding(1.0) - 20.0).abs() < 1e-9);
        assert!((F.sliding(0.01) - (20.0 + 10.0 / std::f64::consts::E)).abs() < 1e-12);
        let mut last = F.sliding(0.0);
        for i in 1..40 {
            let f = F.sliding(i as f64 * 1e-3);
            assert!(f < last, "not falling at {} m/s", i as f64 * 1e-3);
            last = f;
        }
    }

    #[test]
    fn switched_off_it_is_gone() {
        let off = Friction {
            enabled: false,
            ..F
        };
        assert_eq!(off.static_limit(), 0.0);
        assert_eq!(off.sliding(0.0), 0.0);
        assert_eq!(off.sliding(0.5), 0.0);
    }
}
