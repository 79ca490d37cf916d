//! The physics of the piezoelectric compensator SEP (Fig. 7), plain Rust,
//! SI units throughout (µm and kV only in comments):
//!
//! - [`amplifier`]: E-472 HV amplifier (gain, rails, bandwidth, current limit);
//! - [`stack`]: P-287 actuator two-port, eqs. 16 (force) and 17 (charge);
//! - [`hysteresis`]: Bouc-Wen and Prandtl-Ishlinskii (Fig. 18);
//! - [`creep`]: optional logarithmic creep;
//! - [`stage`]: leaf-spring stage in the slide's frame, eq. 18;
//! - [`sep`]: all of it as one ODE system.

pub mod amplifier;
pub mod creep;
pub mod hysteresis;
pub mod sep;
pub mod stack;
pub mod stage;
