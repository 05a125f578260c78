//! End-to-end tests of the `psps` binary: one integration-test binary
//! (`autotests = false`), a small harness in `util.rs`, one module per topic.

mod bridge;
mod compare;
mod util;

mod bad_input;
mod calibrate_cmd;
mod demo_2d;
mod eval;
mod provenance;
mod run_feeding2d;
mod run_rice;
mod scan;
mod scene_kind;
mod smooth_cmd;
mod sweep;
mod teachers;
mod viewer;
