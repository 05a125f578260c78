//! `psps_bench._native`: the PyO3 skin of psps-bench. It converts types and maps errors; every
//! computation is a call into the Rust library crates (`psps`, `psps_bench`), the same functions
//! the `psps` CLI calls. The Python package `psps_bench` re-exports these names.

use pyo3::prelude::*;

mod errors;
mod records;
mod run;
mod search;
mod smooth;
mod tasks;
mod teachers;
mod traj;

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<traj::PyTrajectory>()?;
    m.add_class::<smooth::Candidate>()?;
    m.add_class::<search::PyVerdict>()?;
    m.add_class::<search::PyQuery>()?;
    m.add_class::<search::Bracket>()?;
    m.add_class::<tasks::RiceServing>()?;
    m.add_class::<tasks::FeedingTwoD>()?;
    m.add_class::<teachers::PyTeacher>()?;
    m.add_function(wrap_pyfunction!(smooth::smooth, m)?)?;
    m.add_function(wrap_pyfunction!(search::search, m)?)?;
    m.add_function(wrap_pyfunction!(records::read_verdicts, m)?)?;
    m.add_function(wrap_pyfunction!(records::read_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(run::run_cli, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
