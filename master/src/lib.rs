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
//! - [`graph`]: the connection graph by value reference, which is all an
//!   execution needs to know of a system; [`experiment`]: start, stop,
//!   step, tolerances.
//! - [`simulator`]: what an algorithm may do with one instance (an FMU,
//!   or an in-process stand-in for tests); [`exchange`]: the values that
//!   travel along the connections.
//! - [`algorithm`]: the coupling algorithms (Gauss-Seidel, Jacobi, with
//!   step multiples), each one type implementing one trait.
//! - [`execution`]: initialization, the run loop, a clean end whatever
//!   happens; [`observer`]: results.csv, the trace, the summary.
//! - [`run`]: the facade that does all of the above from a system
//!   description; [`results`]: the CSV writer and `summary.json`.

pub mod algorithm;
pub mod archive;
pub(crate) mod clock;
pub mod error;
pub mod exchange;
pub mod execution;
pub mod experiment;
pub mod graph;
pub mod import;
pub mod input;
pub mod observer;
pub mod order;
pub mod results;
pub mod run;
pub mod scratch;
pub mod simulator;
pub mod system;
pub mod wiring;

pub use error::Error;
pub use fmi2;
pub use import::{Fmu, Instance};
pub use run::{Algorithm, Outcome, RunOptions, Simulation, Trace};
pub use simulator::Simulator;
pub use system::SystemDescription;
