//! psps-bench as a library: the task layer between the algorithm (`psps`),
//! the simulations (`psps_sim`) and the teachers (`psps_oracles`), and the
//! commands of the `psps` binary built on it.
//!
//! The binary (`src/main.rs`) only parses the command line and dispatches to
//! the `execute` functions here; the Python package builds on the same
//! library. Exit codes and the error-to-code mapping: [`exit`].

pub mod bridge;
pub mod calibrate_cmd;
pub mod compare;
pub mod demo_cmd;
pub mod eval_cmd;
pub mod exit;
pub mod figures;
pub mod figures_rice;
pub mod judge_cmd;
pub mod out_dir;
pub mod precheck_cmd;
pub mod recorder;
#[cfg(feature = "rerun")]
pub mod rrd;
pub mod run;
pub mod run_rice;
pub mod scan;
pub mod scene;
pub mod smooth_cmd;
pub mod sweep;
pub mod task;
pub mod teacher_cli;
pub mod teacher_fit;
