//! `psps_bench.run`: `psps run` itself (the same `run::execute`, from the same flags), so that its
//! records (summary.json, iterations.csv, learned.csv, verdicts.jsonl, run.rrd, the figures) are
//! the CLI's by construction.

use std::path::{Path, PathBuf};

use clap::Parser;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

use psps_bench::run::RunArgs;

use crate::errors;

/// `psps run`'s flags, parsed by clap as the binary parses them.
#[derive(Parser)]
#[command(name = "psps run", no_binary_name = true)]
struct RunCli {
    #[command(flatten)]
    args: RunArgs,
}

/// The command line of `psps run` for keyword arguments: `name=value` is `--name value` (`_` as
/// `-`), `name=True` is the bare flag, False and None leave it out.
fn argv(scene: &str, out: &Path, flags: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut v = vec![
        "--scene".to_string(),
        scene.to_string(),
        "--out".to_string(),
        out.display().to_string(),
    ];
    for (k, val) in flags.into_iter().flat_map(|d| d.iter()) {
        let flag = format!("--{}", k.extract::<String>()?.replace('_', "-"));
        if val.is_none() {
            continue;
        }
        if let Ok(b) = val.cast::<PyBool>() {
            if b.is_true() {
                v.push(flag);
            }
            continue;
        }
        v.push(flag);
        v.push(val.str()?.to_string());
    }
    Ok(v)
}

/// Runs `psps run --scene SCENE --out OUT` with the keyword arguments as its flags (see `psps run
/// --help`: `delta0`, `growth`, `split`, `iterations`, `feedback`, `smoother`, `endpoint_weight`,
/// `demo`, `threshold`, `trials`, `seed`, `teacher`, `rerun`, `skip_precheck`, `urdf`,
/// `physics_rate`, ...). Writes the CLI's records into `out` and returns the exit code (0). The
/// GIL is released while it runs; its progress goes to the process's stdout. Bad input raises
/// ValueError with the CLI's message.
#[pyfunction]
#[pyo3(signature = (scene = "rice-serving", out = None, **flags))]
pub fn run_cli(
    py: Python<'_>,
    scene: &str,
    out: Option<PathBuf>,
    flags: Option<&Bound<'_, PyDict>>,
) -> PyResult<u8> {
    let Some(out) = out else {
        return Err(errors::bad_input(
            "out: give the folder the run's records go to",
        ));
    };
    let cli = RunCli::try_parse_from(argv(scene, &out, flags)?).map_err(|e| {
        errors::bad_input(
            e.render()
                .to_string()
                .trim_start_matches("error: ")
                .lines()
                .next()
                .unwrap_or("")
                .to_string(),
        )
    })?;
    py.detach(|| psps_bench::run::execute(&cli.args))
        .map_err(errors::to_py)
}
