//! Pneumatic linear motor MPL with brake DF, as an FMI 2.0 co-simulation
//! FMU (modelIdentifier `cylinder`): eqs. 10-15 of Avram et al. plus the
//! friction their model lacked, the meter-out throttles, hard end stops and
//! the spring-applied brake.
//!
//! - [`physics`]: the laws, one module each, tested without FFI;
//! - [`fmu`]: the variable table and the glue to the export layer;
//! - `fmu/`: the shell crate that exports it as the FMU (`export_fmu!`);
//!   this crate itself is a plain library, linkable next to the others.

pub mod fmu;
pub mod physics;

pub use fmu::Cylinder;
