//! The moving assembly (armature + spool): eq. 1 with springs, friction
//! and end stops, as modes of a hybrid system.
//!
//! ```text
//! m_r·z'' = F_mag - F_spring(z) - F_fe·sign(z') - c_fe·z'          (eq. 1)
//! ```
//!
//! Eq. 1 as printed writes the spring as -(F_0,arc - k_arc·z); eq. 27 has
//! the restoring +ω²·z, so the spring force grows with the travel:
//! F_spring = F_0,arc + k_arc·|z|, against the travel. The axial force F_a
//! of eq. 1 (flow forces) is left out (assumption A-SP1: the paper lumps it
//! into the constant F_0 and gives no value).
//!
//! Layouts:
//! - 5/3 spring-centred (DPa): two preloaded centring springs on retainer
//!   washers. At z = 0 both washers rest on the housing, so the spring
//!   force there is anything in [-F_0,arc, F_0,arc]: the spool leaves the
//!   centre only when |F_mag| > F_0,arc + F_fe.
//! - 3/2 spring return (DPf): z in [0, z_max], the preloaded spring holds
//!   the spool on its rest stop at z = 0.
//!
//! Modes: `Moving { dir }` (friction -F_fe·dir; the velocity reaching zero,
//! a stop or the centre are state events) and `Held { place }` (z' = 0; the
//! driving force leaving the holding range is a state event). Stops are
//! inelastic (assumption A-SP2: the velocity is reset to 0, no rebound).
//! A spool returning to the centre of the 5/3 valve is held there
//! (assumption A-SP3: the returning washer lands on the housing and the
//! opposite spring's preload takes over. With the defaults the spool comes
//! back at ~0.4 m/s, and a real one would overshoot by ~0.5 mm against that
//! preload, throttling the other port's supply edge for ~5 ms and ringing a
//! few times; that overshoot is neglected, because a frictionless model of
//! it rings for ever at the centre, an endless train of events), and leaves
//! again at once if the force says so. Static friction equals Coulomb friction (A-SP4: eqs. 26-30 take the
//! resisting force F_0 as constant).

use serde::{Deserialize, Serialize};

/// Which spring layout (follows the valve configuration).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Layout {
    /// 5/3, two centring springs, z in [-z_max, z_max].
    Centred,
    /// 3/2, one return spring, z in [0, z_max].
    SpringReturn,
}

/// Where a held spool rests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Place {
    /// z = 0 of the 5/3 valve, held by both spring preloads.
    Centre,
    /// Upper end stop z = z_max.
    UpperStop,
    /// Lower end stop: -z_max (5/3) or the rest position 0 (3/2).
    LowerStop,
    /// Anywhere else, held by friction.
    Friction,
}

/// Discrete mode of the spool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// Moving in direction `dir` (+1 or -1); `to_centre`: the centre of the
    /// 5/3 valve lies ahead.
    Moving {
        dir: i8,
        to_centre: bool,
    },
    Held(Place),
}

impl Mode {
    /// Side of the centre the moving spool is on (+1 / -1): where it heads
    /// unless the centre lies ahead. 0 for a held spool.
    pub fn side(&self) -> f64 {
        match *self {
            Mode::Moving { dir, to_centre } => f64::from(if to_centre { -dir } else { dir }),
            Mode::Held(_) => 0.0,
        }
    }
}

/// Mechanical data of the moving assembly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spool {
    pub layout: Layout,
    /// Mass of armature + spool m_r [kg].
    pub mass: f64,
    /// Spring preload F_0,arc [N].
    pub preload: f64,
    /// Spring rate k_arc [N/m].
    pub rate: f64,
    /// Coulomb (and static) friction F_fe [N].
    pub friction: f64,
    /// Viscous friction coefficient c_fe [N·s/m].
    pub viscous: f64,
    /// Stroke z_max [m].
    pub stroke: f64,
}

impl Spool {
    pub fn lower_stop(&self) -> f64 {
        match self.layout {
            Layout::Centred => -self.stroke,
            Layout::SpringReturn => 0.0,
        }
    }

    pub fn upper_stop(&self) -> f64 {
        self.stroke
    }

    /// Spring force on the spool (positive = towards +z) [N], with the
    /// spool on `side` of the centre (+1, -1; 0 = exactly centred, where the
    /// 5/3 valve's spring force is set-valued: 0 is returned and the preload
    /// enters the holding range instead). Linear in z on a given side, so
    /// the right-hand side stays smooth while the solver probes around z = 0.
    pub fn spring_force(&self, z: f64, side: f64) -> f64 {
        match self.layout {
            Layout::Centred => -(side * self.preload + self.rate * z),
            Layout::SpringReturn => -(self.preload + self.rate * z),
        }
    }

    /// Side of the centre a spool at rest at `z` is on.
    pub fn rest_side(&self, z: f64) -> f64 {
        match self.layout {
            Layout::Centred if z > 0.0 => 1.0,
            Layout::Centred if z < 0.0 => -1.0,
            Layout::Centred => 0.0,
            Layout::SpringReturn => 1.0,
        }
    }

    /// Magnetic plus spring force, without friction [N].
    pub fn driving_force(&self, f_mag: f64, z: f64, side: f64) -> f64 {
        f_mag + self.spring_force(z, side)
    }

    /// Driving force on a spool at rest at `z`.
    pub fn rest_force(&self, f_mag: f64, z: f64) -> f64 {
        self.driving_force(f_mag, z, self.rest_side(z))
    }

    /// Acceleration while moving in `mode` (which must be `Moving`) [m/s2] (eq. 1).
    pub fn acceleration(&self, f_mag: f64, z: f64, v: f64, mode: Mode) -> f64 {
        let Mode::Moving { dir, .. } = mode else {
            return 0.0;
        };
        (self.driving_force(f_mag, z, mode.side())
            - self.friction * f64::from(dir)
            - self.viscous * v)
            / self.mass
    }

    /// The place a spool at rest at `z` occupies.
    pub fn place_at(&self, z: f64) -> Place {
        if z >= self.upper_stop() {
            Place::UpperStop
        } else if z <= self.lower_stop() {
            Place::LowerStop
        } else if self.layout == Layout::Centred && z == 0.0 {
            Place::Centre
        } else {
            Place::Friction
        }
    }

    /// Range of driving force a held spool withstands, (low, high) [N];
    /// infinite towards a stop.
    pub fn holding_range(&self, place: Place) -> (f64, f64) {
        let f = self.friction;
        match place {
            Place::Centre => (-(self.preload + f), self.preload + f),
            Place::UpperStop => (-f, f64::INFINITY),
            Place::LowerStop => (f64::NEG_INFINITY, f),
            Place::Friction => (-f, f),
        }
    }

    /// Mode of a spool at rest at `z` under the magnetic force `f_mag`:
    /// held, or starting to move. `forbid` excludes one direction (the one
    /// the spool was moving in when its velocity reached zero, so that
    /// numerical noise cannot restart it against its deceleration).
    pub fn settle(&self, f_mag: f64, z: f64, forbid: Option<i8>) -> Mode {
        let place = self.place_at(z);
        let (lo, hi) = self.holding_range(place);
        let f = self.rest_force(f_mag, z);
        if f > hi && forbid != Some(1) {
            self.start(z, 1)
        } else if f < lo && forbid != Some(-1) {
            self.start(z, -1)
        } else {
            Mode::Held(place)
        }
    }

    /// Start moving in `dir` from rest at `z` (after a holding limit was crossed).
    pub fn start(&self, z: f64, dir: i8) -> Mode {
        Mode::Moving {
            dir,
            to_centre: self.layout == Layout::Centred && z * f64::from(dir) < 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::valve::ValveParams;

    fn spool(layout: Layout) -> Spool {
        Spool {
            layout,
            ..ValveParams::default().spool
        }
    }

    #[test]
    fn spring_restores_towards_rest() {
        let s = spool(Layout::Centred);
        assert!(s.rest_force(0.0, 1e-4) < -s.preload);
        assert!(s.rest_force(0.0, -1e-4) > s.preload);
        assert_eq!(s.rest_force(0.0, 0.5e-3), -s.rest_force(0.0, -0.5e-3));
        assert_eq!(s.rest_force(0.0, 0.0), 0.0, "centred: the preloads cancel");
        // Leaving the centre towards +z, the preload acts at once.
        let leaving = Mode::Moving {
            dir: 1,
            to_centre: false,
        };
        assert_eq!(s.spring_force(0.0, leaving.side()), -s.preload);
        let r = spool(Layout::SpringReturn);
        assert_eq!(r.rest_force(0.0, 0.0), -r.preload);
        assert!((r.rest_force(0.0, 1e-3) + r.preload + r.rate * 1e-3).abs() < 1e-12);
    }

    #[test]
    fn centre_needs_preload_plus_friction_to_leave() {
        let s = spool(Layout::Centred);
        let f0 = s.preload + s.friction;
        assert_eq!(s.settle(0.99 * f0, 0.0, None), Mode::Held(Place::Centre));
        assert_eq!(s.settle(-0.99 * f0, 0.0, None), Mode::Held(Place::Centre));
        assert_eq!(
            s.settle(1.01 * f0, 0.0, None),
            Mode::Moving {
                dir: 1,
                to_centre: false
            }
        );
        assert_eq!(
            s.settle(-1.01 * f0, 0.0, None),
            Mode::Moving {
                dir: -1,
                to_centre: false
            }
        );
    }

    #[test]
    fn stops_hold_against_any_push_into_them() {
        let s = spool(Layout::Centred);
        assert_eq!(s.settle(1e6, s.stroke, None), Mode::Held(Place::UpperStop));
        assert_eq!(
            s.settle(-1e6, -s.stroke, None),
            Mode::Held(Place::LowerStop)
        );
        // Released at the upper stop: the spring alone returns it.
        assert_eq!(
            s.settle(0.0, s.stroke, None),
            Mode::Moving {
                dir: -1,
                to_centre: true
            }
        );
        let r = spool(Layout::SpringReturn);
        assert_eq!(r.settle(0.0, 0.0, None), Mode::Held(Place::LowerStop));
        assert_eq!(
            r.settle(r.preload + 1.01 * r.friction, 0.0, None),
            Mode::Moving {
                dir: 1,
                to_centre: false
            }
        );
    }

    #[test]
    fn friction_holds_mid_stroke_and_forbid_blocks_restart() {
        let s = spool(Layout::Centred);
        let z = 0.5e-3;
        let balance = -s.rest_force(0.0, z); // magnetic force that cancels the spring
        assert_eq!(
            s.settle(balance + 0.5 * s.friction, z, None),
            Mode::Held(Place::Friction)
        );
        assert_eq!(
            s.settle(balance + 2.0 * s.friction, z, None),
            Mode::Moving {
                dir: 1,
                to_centre: false
            }
        );
        assert_eq!(
            s.settle(balance + 2.0 * s.friction, z, Some(1)),
            Mode::Held(Place::Friction)
        );
    }
}
