//! Nothing but benchmarks: `cargo bench -p psps-solver-bench --bench smoother`.
//!
//! This crate is a workspace member outside `default-members`, so `cargo test --release` at the
//! root neither builds faer and criterion nor lets them switch on features of dependencies shared
//! with the bench's other crates (which would rebuild rapier and rerun a second time).
