//! Reading a run's and a sweep's records back, with the CLI's readers (the same checks and
//! messages as `psps compare` and `psps merge`). The Python side (`psps_bench.records`) turns the
//! JSON into dicts and trajectories.

use std::path::PathBuf;

use pyo3::prelude::*;

use crate::errors;

/// The records of `verdicts.jsonl` at `path`, as a JSON array (one object per line).
#[pyfunction]
pub fn read_verdicts(path: PathBuf) -> PyResult<String> {
    let records = psps_oracles::verdicts::read_verdicts(&path)
        .map_err(|e| errors::bad_input(e.to_string()))?;
    serde_json::to_string(&records).map_err(|e| errors::to_py(e.into()))
}

/// The complete rows of the sweep folder `dir` (`runs.jsonl`; a half-written last line is left
/// out, as `psps merge` does) as a JSON array, and the `summary.csv` text `psps merge` would write
/// for them (one row per schedule).
#[pyfunction]
pub fn read_sweep(dir: PathBuf) -> PyResult<(String, String)> {
    let rows = psps_bench::sweep::merge::collect_rows(std::slice::from_ref(&dir))
        .map_err(|e| errors::bad_input(e.to_string()))?;
    let csv = psps_bench::sweep::merge::summary_csv(&psps_bench::sweep::merge::summarize(&rows));
    let json = serde_json::to_string(&rows).map_err(|e| errors::to_py(e.into()))?;
    Ok((json, csv))
}
