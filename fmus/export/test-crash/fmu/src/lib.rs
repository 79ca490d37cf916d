//! The `crash` FMU: the only place the fmi2 symbols of `crash::Crash` are
//! defined.

fmu_export::export_fmu!(model::Crash);
