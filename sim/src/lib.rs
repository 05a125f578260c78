//! Simulation.

pub mod demo_rice;
pub mod feeding2d;
pub mod ik;
pub mod robot;
pub mod urdf_resolve;

pub mod convert;
#[cfg(feature = "rerun")]
pub mod rerun_log;
pub mod rice;
