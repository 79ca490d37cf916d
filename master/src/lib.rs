//! The pneutronic co-simulation master. Not built yet: see the master issue.
//! It will reuse [`fmi2`]'s lenient modelDescription reader.
pub use fmi2;
