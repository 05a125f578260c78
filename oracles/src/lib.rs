//! Oracles.

pub mod agreement;
pub mod geometric;
pub mod human;
pub mod measurements;
pub mod precheck;
pub mod provenance;
pub mod replay;
pub mod scale;
pub mod teachers;
pub mod verdicts;
