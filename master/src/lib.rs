//! pneutronic's co-simulation master: runs FMI 2.0 co-simulation FMUs
//! wired together by an SSP 1.0 system description.
//!
//! The way through the crate, in the order a run takes:
//! - [`import`]: an `.fmu` unzipped, its description read (leniently,
//!   through [`fmi2`]), its library loaded, its 34 functions resolved;
//!   [`import::Instance`] wraps one `fmi2Component`.
//! - [`system`]: the system description (SSP `.ssd` / `.ssp`, or the
//!   embedded paper system), read and written.
//! - [`wiring`]: the system resolved against the FMUs: every connection
//!   and parameter checked (names, types, causalities).
//! - [`order`]: the Gauss-Seidel order and the algebraic-loop check, from
//!   the FMUs' declared direct dependencies.
//! - [`run`]: instantiation, initialization, Gauss-Seidel / Jacobi steps
//!   with step multiples, and a clean end whatever happens.
//! - [`results`]: `results.csv` and `summary.json`.

pub mod archive;
pub mod error;
pub mod import;
pub mod order;
pub mod results;
pub mod run;
pub mod system;
pub mod wiring;

pub use error::Error;
pub use fmi2;
pub use import::{Fmu, Instance};
pub use run::{Algorithm, Outcome, RunOptions, Simulation, Trace};
pub use system::SystemDescription;
