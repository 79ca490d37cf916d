//! The physics of the cylinder, free of any FMI concern; SI units
//! throughout.
//!
//! | law | module | paper |
//! |---|---|---|
//! | orifice flow through one section | [`orifice`] | eqs. 10-12 |
//! | valve edge + meter-out throttle in series | [`series`] | (added) |
//! | chamber volumes and pressures | [`chamber`] | eqs. 13-14 (14 corrected) |
//! | seal/guide friction: Coulomb, Stribeck, static | [`friction`] | (added) |
//! | brake DF | [`brake`] | (added) |
//! | slide motion, sticking, end stops, eq. 31 | [`motion`] | eq. 15, 31 |
//! | energy balance: paper form or first law, wall heat | [`thermal`] | 13-14 or (added) |
//! | all of it as one hybrid ODE | [`system`] | |

pub mod brake;
pub mod chamber;
pub mod friction;
pub mod motion;
pub mod orifice;
pub mod series;
pub mod system;
pub mod thermal;
