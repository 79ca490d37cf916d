//! The FMI 2.0 standard in Rust.
//!
//! - [`c_api`]: the C types, status codes and callback struct of
//!   `fmi2TypesPlatform.h` / `fmi2FunctionTypes.h`, shared by the FMU side
//!   (`fmus/export`) and the importing side (`master`).
//! - [`model_description`]: `modelDescription.xml` as serde types. Written
//!   exactly (element order of the XSD, only attributes we mean), read
//!   leniently: unknown attributes and elements, vendor annotations and
//!   `xmlns:xsi` are ignored, so third-party FMUs load.
//! - [`units`]: SI unit names and their base-unit exponents for
//!   `UnitDefinitions`.

pub mod c_api;
pub mod model_description;
pub mod units;

pub use model_description::ModelDescription;
