//! Parameter sweeps and Monte Carlo studies of one system on one machine:
//! the library under `pneutronic sweep` and the Python package's
//! `pneutronic.sweep`.
//!
//! The master knows nothing of the paper; the paper crate knows nothing of
//! sweeps; this crate is where both meet (a sweep of the paper system
//! collects its positioning result), so neither has to grow the other's
//! dependencies (TOML, rayon, parquet).
//!
//! One file per job:
//! - [`spec`]: the TOML specification, read with serde; [`check`]: what
//!   the FMUs must agree with before anything runs;
//! - [`sampling`]: the values of run `index`, a pure function of the spec;
//! - [`run`]: one run ([`run_one`]), many on a rayon pool ([`run_indices`]);
//! - [`row`]: a run as a row; [`table`]: `sweep.csv` (and appending to it),
//!   [`parquet_file`]: `sweep.parquet`;
//! - [`summary`], `sweep.json`; [`figures`]: its PNG figures.

pub mod check;
pub mod figures;
pub mod parquet_file;
pub mod row;
pub mod run;
pub mod sampling;
pub mod spec;
pub mod summary;
pub mod table;

pub use pneutronic::Error;
pub use row::{Row, Status};
pub use run::{missing_indices, run_indices, run_one};
pub use spec::{Figures, Law, Parameter, RunSettings, Spec};
pub use summary::{summarise, Summary};
pub use table::{CsvRows, Table};
