//! What a scan is made of and finds: one rollout ([`ScanJob`]), what it
//! found ([`ScanOutcome`]), the finished scan ([`ScanResult`]). Plain data,
//! below the scan's set-up and its figure.

use serde::{Deserialize, Serialize};

use super::stats::ScanStats;
use crate::sweep::grid::fnv1a;
use crate::sweep::store::{Job, Row};

/// One rollout of a scan: a candidate (at `delta`) on one seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScanJob {
    /// The scene as given.
    pub scene: String,
    /// The setup's key ([`super::Setup::key`], [`super::setup_key`]): the
    /// task's provenance and the candidate factory. A folder of another setup
    /// is refused.
    pub setup: String,
    /// The candidate's delta (rad or px).
    pub delta: f64,
    /// Pile (rice-serving) or demonstration (feeding-2d) seed.
    pub seed: u64,
}

impl Job for ScanJob {
    fn id(&self) -> String {
        format!("{:016x}", fnv1a(self.canonical().as_bytes()))
    }
    fn canonical(&self) -> String {
        format!(
            "scan;scene={};setup={};delta={};seed={}",
            self.scene, self.setup, self.delta, self.seed
        )
    }
}

/// What one rollout of a scan found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScanOutcome {
    /// Grams in the target bowl (rice-serving).
    pub target_g: Option<f64>,
    /// Grams the demonstration delivered on the same pile (rice-serving).
    pub demo_g: Option<f64>,
    /// Whether the rollout is a result (no blow-up, no grain flying off, no
    /// joint past its limit); always true on feeding-2d.
    pub valid: bool,
    /// The noise-free oracle's verdict.
    pub success: bool,
    /// Smallest clearance to a wall or the table (px, feeding-2d).
    pub clearance_px: Option<f64>,
    /// The value the statistics use: the grams if valid, else 0
    /// (rice-serving); the verdict as 1/0 (feeding-2d).
    pub value: f64,
    /// What the threshold is a fraction of on this seed: the demo's grams
    /// (rice-serving), the demo's verdict as 1/0 (feeding-2d).
    pub reference: f64,
    /// The oracle's reason.
    pub reason: String,
    /// Set when the rollout could not run.
    pub error: Option<String>,
}

impl ScanOutcome {
    /// The row of a rollout that could not run.
    pub(super) fn failed(error: String) -> Self {
        Self {
            target_g: None,
            demo_g: None,
            valid: false,
            success: false,
            clearance_px: None,
            value: f64::NAN,
            reference: f64::NAN,
            reason: String::new(),
            error: Some(error),
        }
    }
}

/// A finished scan: its rows (sorted by delta, then seed) and statistics.
#[derive(Debug, Clone)]
pub struct ScanResult {
    /// One row per (delta, seed).
    pub rows: Vec<Row<ScanJob, ScanOutcome>>,
    /// The statistics.
    pub stats: ScanStats,
}
