//! The `controller` FMU: the only place the fmi2 symbols of `controller::Controller` are
//! defined, so that the model crate links into any Rust program as a plain
//! library.

fmu_export::export_fmu!(model::Controller);
