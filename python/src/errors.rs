//! Rust errors as Python exceptions: bad input (what the CLI exits 2 for) is `ValueError`, with
//! the CLI's message; anything else (exit 3) is `RuntimeError`.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// An error of the library as the Python exception the CLI's exit code corresponds to; the
/// message is the CLI's `error: ...` line without the prefix.
pub fn to_py(e: anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    if psps_bench::exit::classify(&e) == psps_bench::exit::BAD_INPUT {
        PyValueError::new_err(message)
    } else {
        PyRuntimeError::new_err(message)
    }
}

/// A `psps::TrajectoryError` (a trajectory file or array that is not one): bad input.
pub fn trajectory(e: psps::TrajectoryError) -> PyErr {
    to_py(e.into())
}

/// A bad argument, named like the CLI's flag (`--smoother`, ...).
pub fn bad_input(message: impl Into<String>) -> PyErr {
    to_py(psps_bench::exit::bad_input(message))
}
