//! The valve's physics, plain Rust (no FFI), SI units everywhere.
//!
//! - [`electromagnet`]: magnetic circuit (eq. 2 with the saturation zone of
//!   Fig. 8), electric circuit with eddy currents (eq. 3), pull force (first
//!   term of eq. 1), and the paper's closed forms (eqs. 19-30) they reduce to;
//! - [`spool`]: the spool's equation of motion (eq. 1): springs, friction,
//!   end stops, and the modes "moving" / "held";
//! - [`metering`]: flow sections of the metering edges as functions of the
//!   spool position (eqs. 4-9, generalised to four edges);
//! - [`valve`]: the whole valve as an ODE system with state events, for
//!   `fmu_export::ode::integrate`.

pub mod electromagnet;
pub mod metering;
pub mod spool;
pub mod valve;
