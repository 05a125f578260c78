//! A schedule's aggregate over seeds, and its scores against the truth:
//! the plain data that `psps merge` ([`super::merge`]) computes and its
//! figures ([`super::plot`]) draw (a leaf, so the two form no cycle).

use super::grid::RunSpec;

/// One schedule's aggregate over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleSummary {
    /// Short label used in the figures (`S1`, `S2`, ...).
    pub label: String,
    /// The schedule key (all parameters but the seed).
    pub key: String,
    /// One run of the group (for its parameters).
    pub params: RunSpec,
    /// Runs (seeds) aggregated.
    pub runs: usize,
    /// Runs that ended in an error (excluded from the statistics).
    pub errors: usize,
    /// Mean of the cost ratio demo/learned.
    pub cost_ratio_mean: f64,
    /// Sample standard deviation of the cost ratio (0 for one run).
    pub cost_ratio_std: f64,
    /// Smallest cost ratio.
    pub cost_ratio_min: f64,
    /// Largest cost ratio.
    pub cost_ratio_max: f64,
    /// Mean failed attempts per run.
    pub failures_mean: f64,
    /// Failed attempts over all runs.
    pub failures_total: usize,
    /// Mean bracket width `hi - lo` over the runs that found a failure.
    pub bracket_width_mean: Option<f64>,
    /// Runs in which no attempt failed (no upper bracket).
    pub no_failure_runs: usize,
    /// Mean 1-based query of the first failure, over runs that had one.
    pub first_failure_mean: Option<f64>,
    /// Mean delivered mass of the returned trajectory (g), rice-serving.
    pub final_mass_g_mean: Option<f64>,
    /// Mean of the demonstration's delivered mass over the runs that
    /// recorded it (g; rice-serving).
    pub demo_mass_g_mean: Option<f64>,
    /// The runs scored against their setup's delta* (`None`: the folders
    /// hold no truth for this setup; see [`super::truth`]).
    pub scores: Option<GroupScores>,
}

/// A group's runs scored against the truth (over the runs without errors).
#[derive(Debug, Clone, PartialEq)]
pub struct GroupScores {
    /// The setup's delta* (rad or px).
    pub delta_star: f64,
    /// Runs scored.
    pub scored: usize,
    /// Mean of learned delta minus delta*.
    pub delta_error_mean: f64,
    /// 90% interval of that mean (normal: mean -+ 1.645 sd / sqrt(n)).
    pub delta_error_lo: f64,
    /// Upper bound.
    pub delta_error_hi: f64,
    /// Mean absolute error.
    pub abs_error_mean: f64,
    /// Fraction of runs whose learned delta lies above delta*.
    pub unsafe_rate: f64,
    /// Fraction whose learned trajectory truly succeeds (noise-free oracle).
    pub true_success_rate: f64,
    /// Its 90% Wilson interval.
    pub true_success_lo: f64,
    /// Upper bound.
    pub true_success_hi: f64,
    /// Runs whose bracket came to hold delta*.
    pub contained_runs: usize,
    /// Mean queries until it did, over those runs.
    pub queries_to_contain_mean: Option<f64>,
    /// Runs scored against their own pile's delta* as well (the truth scan
    /// holds the run's seed and the pile's crossing lies inside its range).
    pub pile_scored: usize,
    /// Mean of learned delta minus the run's own pile's delta*, over those.
    pub pile_delta_error_mean: Option<f64>,
    /// Fraction of those whose learned delta lies above their pile's delta*.
    pub pile_unsafe_rate: Option<f64>,
}
