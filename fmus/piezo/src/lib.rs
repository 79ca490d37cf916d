//! Piezoelectric compensator SEP of the pneutronic system (Fig. 7, eqs.
//! 16-18): a PI E-472 high-voltage amplifier drives a PI P-287
//! lever-amplified stack (700 µm at 1000 V) that moves the leaf-spring
//! stage carrying the load on the pneumatic slide.
//!
//! Where to find what:
//! - `physics/amplifier.rs`: gain, rails, bandwidth, current (slew) limit;
//! - `physics/stack.rs`: eq. 16 (force) and eq. 17 (charge, current);
//! - `physics/hysteresis/`: Bouc-Wen and Prandtl-Ishlinskii (Fig. 18);
//! - `physics/creep.rs`: optional creep;
//! - `physics/stage.rs`: eq. 18 in the moving frame of the slide;
//! - `physics/sep.rs`: the assembled ODE system;
//! - `fmu.rs`: FMI variables and parameter checks (thin glue);
//! - `fmu/`: the shell crate that exports it as the FMU (`export_fmu!`);
//!   this crate itself is a plain library, linkable next to the others.

pub mod fmu;
pub mod physics;

pub use fmu::Piezo;

#[cfg(test)]
mod tests;
