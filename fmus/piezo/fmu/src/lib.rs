//! The `piezo` FMU: the only place the fmi2 symbols of `piezo::Piezo` are
//! defined, so that the model crate links into any Rust program as a plain
//! library.

fmu_export::export_fmu!(model::Piezo);
