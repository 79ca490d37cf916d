//! The monolithic reference of the paper system and its comparison with
//! the co-simulation.
//!
//! The same model crates' equations, without FMI in between: DPa and DPf
//! (`valve`, configurations 0 and 1), the cylinder MPL with its brake
//! (`cylinder`) and the piezo compensator SEP (`piezo`) in ONE state vector
//! integrated by ONE stiff BDF with the events of all parts
//! (`fmu_export::ode::integrate`), and the controller BEC (`controller`,
//! plain Rust) sampled every T_s with its commands held in between.
//!
//! The way through the crate:
//! - [`startup`]: `positioning.ssd` through the master's wiring, its
//!   instances as the model crates' structs, given the wiring's values and
//!   initialized by their own `initialize` in the master's order
//!   ([`part`]: the four model crates behind the calls that takes);
//! - [`plant`]: the four plant models as one ODE, with the couplings
//!   (sections, brake opening, y/a of the slide into the stage, y_load),
//!   checked against the system's connections;
//! - [`reference`]: the sampled loop controller <-> plant;
//! - [`cosim`]: the same system through the `pneutronic` master;
//! - [`run`]: what both are judged by (final position, and the trials as
//!   the paper crate extracts them);
//! - [`compare`]: the table and the JSON of the comparison;
//! - [`convergence`]: every coupling algorithm at every step of the study.
//!
//! Linking note: every model crate exports the 34 `fmi2*` functions
//! (`export_fmu!`), so four of them in one binary define each symbol four
//! times; `build.rs` lets the linker keep one. Nothing here calls them.

pub mod compare;
pub mod convergence;
pub mod cosim;
pub mod part;
pub mod plant;
pub mod reference;
pub mod run;
pub mod startup;

/// An error with its explanation.
#[derive(Debug, Clone, PartialEq)]
pub struct Error(pub String);

impl Error {
    pub fn new(message: impl Into<String>) -> Self {
        Self(message.into())
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}
