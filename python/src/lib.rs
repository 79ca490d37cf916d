//! `pneutronic._native`: the Rust half of the Python package. Each
//! function takes plain values and hands back plain values (bytes of
//! native-endian numbers, JSON text); the Python layer (`pneutronic/`)
//! makes NumPy arrays and dicts of them. Every run releases the GIL.

mod inspect;
mod simulate;
pub mod sweep;

use pyo3::prelude::*;

pyo3::create_exception!(
    _native,
    Error,
    pyo3::exceptions::PyRuntimeError,
    "An error of the pneutronic master: its message says what was wrong."
);

/// The master's error as a Python exception.
pub(crate) fn to_py(e: impl std::fmt::Display) -> PyErr {
    Error::new_err(e.to_string())
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(inspect::inspect, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_local, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_pack, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_write, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_columns, m)?)?;
    Ok(())
}
