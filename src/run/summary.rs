//! The records of a finished run: `summary.json` ([`Summary`], built by
//! [`summarize`]), `iterations.csv` and `learned.csv` ([`write_records`]).

use std::path::Path;

use anyhow::Result;
use psps::Trajectory;
use psps::{Schedule, SearchOutcome};
use psps_oracles::provenance::Provenance;
use serde::Serialize;

use super::args::RunConfig;
use crate::exit::internal;
use crate::task::DemoSource;

/// One iteration in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct IterationSummary {
    /// 0-based iteration.
    pub iteration: usize,
    /// Delta asked (px or rad).
    pub delta: f64,
    /// The teacher's verdict.
    pub success: bool,
    /// Its reason.
    pub reason: String,
    /// Spline roughness of the candidate (unit²/s³).
    pub cost: f64,
    /// Finite-difference roughness (unit²/s⁴).
    pub fd_cost: f64,
    /// Distance D to the demo with the base weights (unit²).
    pub distance: f64,
    /// Budget delta² n (unit²).
    pub budget: f64,
    /// Smoothing multiplier (null = infinite: the straight line).
    pub lambda: f64,
    /// Failure times the teacher reported (s).
    pub failure_times: Vec<f64>,
    /// The teacher's measurements.
    pub measurements: std::collections::BTreeMap<String, f64>,
    /// The bracket after this verdict.
    pub bracket: (f64, Option<f64>),
    /// Set when the smoother missed its budget (absent when it met it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget_miss: Option<String>,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scene name (file stem).
    pub scene: String,
    /// Scene kind.
    pub kind: String,
    /// The scene file.
    pub scene_file: String,
    /// The demonstration's source.
    pub demo: DemoSource,
    /// Its content hash.
    pub demo_hash: String,
    /// Waypoints n.
    pub n: usize,
    /// Channel names.
    pub channels: Vec<String>,
    /// Unit of delta and the channels.
    pub unit: String,
    /// The teacher's name.
    pub teacher: String,
    /// The schedule's description.
    pub schedule: String,
    /// Deltas asked, in order.
    pub deltas: Vec<f64>,
    /// Verdicts, in order.
    pub successes: Vec<bool>,
    /// Final bracket [lo, hi] (hi null if no failure).
    pub bracket: (f64, Option<f64>),
    /// Delta of the learned trajectory (null: the demo).
    pub best_delta: Option<f64>,
    /// Demo finite-difference roughness (unit²/s⁴; the paper's measure).
    pub demo_cost: f64,
    /// Learned finite-difference roughness (unit²/s⁴).
    pub learned_cost: f64,
    /// demo_cost / learned_cost (null if learned_cost is 0).
    pub cost_ratio: Option<f64>,
    /// Demo spline roughness (unit²/s³).
    pub demo_spline_cost: f64,
    /// Learned spline roughness (unit²/s³).
    pub learned_spline_cost: f64,
    /// demo_spline_cost / learned_spline_cost (null if 0).
    pub spline_cost_ratio: Option<f64>,
    /// Content hash of the learned trajectory.
    pub learned_hash: String,
    /// `Some(reason)` if the teacher stopped early.
    pub stopped: Option<String>,
    /// Per iteration.
    pub iterations: Vec<IterationSummary>,
    /// The resolved configuration.
    pub config: RunConfig,
    /// What the run was judged against: scene, demo, URDF, physics, food,
    /// threshold and pile seed, with content hashes (as in every verdict record).
    pub provenance: Provenance,
    /// Wall time of the search (s; the only field that varies between identical runs).
    pub wall_time_s: f64,
}

fn ratio(a: f64, b: f64) -> Option<f64> {
    (b > 0.0 && (a / b).is_finite()).then(|| a / b)
}

/// Builds the summary of a finished run of a task (its name, kind, scene
/// file, demo and its source, unit and provenance).
#[allow(clippy::too_many_arguments)]
pub fn summarize(
    scene_name: &str,
    kind: &str,
    scene_file: &Path,
    demo: &Trajectory,
    source: &DemoSource,
    unit: &str,
    provenance: &Provenance,
    teacher: &str,
    cfg: &RunConfig,
    outcome: &SearchOutcome,
    wall_time_s: f64,
) -> Summary {
    let schedule = cfg.schedule_for(demo).map(|s| s.name()).unwrap_or_default();
    let h = &outcome.history;
    Summary {
        scene: scene_name.to_string(),
        kind: kind.to_string(),
        scene_file: scene_file.display().to_string(),
        demo: source.clone(),
        demo_hash: demo.content_hash(),
        n: demo.len(),
        channels: demo.names().to_vec(),
        unit: unit.to_string(),
        teacher: teacher.to_string(),
        schedule,
        deltas: h.iter().map(|r| r.delta).collect(),
        successes: h.iter().map(|r| r.verdict.success).collect(),
        bracket: outcome.bracket,
        best_delta: outcome.best_delta,
        demo_cost: outcome.demo_fd_cost,
        learned_cost: outcome.best_fd_cost(),
        cost_ratio: outcome.cost_ratio(),
        demo_spline_cost: outcome.demo_cost,
        learned_spline_cost: outcome.best_cost(),
        spline_cost_ratio: ratio(outcome.demo_cost, outcome.best_cost()),
        learned_hash: outcome.best.content_hash(),
        stopped: outcome.stopped.clone(),
        iterations: h
            .iter()
            .map(|r| IterationSummary {
                iteration: r.iteration,
                delta: r.delta,
                success: r.verdict.success,
                reason: r.verdict.reason.clone(),
                cost: r.cost,
                fd_cost: r.fd_cost,
                distance: r.distance,
                budget: r.budget,
                lambda: r.lambda,
                failure_times: r.verdict.failure_times.clone(),
                measurements: r.verdict.measurements.clone(),
                bracket: r.bracket,
                budget_miss: r.budget_miss.clone(),
            })
            .collect(),
        config: *cfg,
        provenance: provenance.clone(),
        wall_time_s,
    }
}

/// One row of `iterations.csv`.
#[derive(Serialize)]
struct CsvRow<'a> {
    iteration: usize,
    delta: f64,
    success: bool,
    cost: f64,
    fd_cost: f64,
    distance: f64,
    budget: f64,
    lambda: f64,
    first_failure_time_s: Option<f64>,
    reason: &'a str,
}

/// Writes `summary.json`, `iterations.csv` and `learned.csv` into `dir`.
pub fn write_records(dir: &Path, summary: &Summary, outcome: &SearchOutcome) -> Result<()> {
    for r in &outcome.history {
        if let Some(m) = &r.budget_miss {
            eprintln!(
                "psps run: warning: iteration {} (delta {}): {m}",
                r.iteration, r.delta
            );
        }
    }
    let p = dir.join("summary.json");
    let text = serde_json::to_string_pretty(summary)
        .map_err(|e| internal("serializing summary.json", e))?;
    std::fs::write(&p, text + "\n").map_err(|e| internal(format!("writing {}", p.display()), e))?;

    let p = dir.join("iterations.csv");
    let write_csv = || -> Result<()> {
        let mut w = csv::Writer::from_path(&p)?;
        for r in &outcome.history {
            w.serialize(CsvRow {
                iteration: r.iteration,
                delta: r.delta,
                success: r.verdict.success,
                cost: r.cost,
                fd_cost: r.fd_cost,
                distance: r.distance,
                budget: r.budget,
                lambda: r.lambda,
                first_failure_time_s: r.verdict.failure_times.first().copied(),
                reason: &r.verdict.reason,
            })?;
        }
        w.flush()?;
        Ok(())
    };
    write_csv().map_err(|e| internal(format!("writing {}", p.display()), e))?;

    let p = dir.join("learned.csv");
    outcome
        .best
        .write_csv(&p)
        .map_err(|e| internal(format!("writing {}", p.display()), e))?;
    Ok(())
}
