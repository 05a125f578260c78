//! The sweep's executor over the bench's real tasks: feeding-2d (a fresh
//! hand-drawn demonstration per seed, the geometric oracle) and rice-serving
//! (the bundled demonstration, the pile perturbed by the seed, the scale
//! oracle).

use psps::{
    DistanceConfig, Feedback, PaperSchedule, ProbabilisticBisection, Schedule, SearchConfig,
    SearchOutcome, Trajectory,
};
use psps_oracles::geometric::GeometricOracle;
use psps_sim::feeding2d;

use super::grid::{FeedbackKind, RunSpec, ScheduleKind};
use super::store::RunOutcome;
use super::Executor;
use crate::scene::{self, Scene};

/// Probability that the teacher's verdict is right, assumed by the
/// probabilistic-bisection schedule in sweeps.
pub const PBISECT_P: f64 = 0.9;

/// Runs sweep runs on the scenes in `scenes/` (or given by path).
#[derive(Debug, Default)]
pub struct BenchExecutor;

fn load(spec: &RunSpec) -> Result<(scene::Located, Scene), String> {
    let loc = scene::locate(&spec.scene).map_err(|e| format!("{e:#}"))?;
    let s = scene::load(&loc).map_err(|e| format!("{e:#}"))?;
    Ok((loc, s))
}

fn search_config(spec: &RunSpec) -> SearchConfig {
    SearchConfig {
        iterations: spec.iterations,
        smoother: spec.smoother,
        distance: DistanceConfig::default(),
        feedback: match spec.feedback {
            FeedbackKind::Temporal => Feedback::temporal(),
            FeedbackKind::None => Feedback::None,
        },
    }
}

/// The schedule a run asks for.
pub fn schedule_for(
    spec: &RunSpec,
    delta0: f64,
    demo: &Trajectory,
    cfg: &SearchConfig,
) -> Result<Box<dyn Schedule>, String> {
    Ok(match spec.schedule {
        ScheduleKind::Pbisect => Box::new(pbisect(delta0, demo, cfg)?),
        ScheduleKind::Paper => Box::new(
            PaperSchedule::new(delta0, spec.growth, spec.split).map_err(|e| e.to_string())?,
        ),
        ScheduleKind::Majority => Box::new(
            psps::MajorityBisection::new(
                delta0,
                spec.growth,
                spec.split,
                psps::schedule::DEFAULT_MAJORITY_VOTES,
            )
            .map_err(|e| e.to_string())?,
        ),
    })
}

/// The probabilistic bisection of a run: over [0, the line's delta] (past it every candidate is
/// the straight line), first asking `delta0` (or half the range if smaller).
pub fn pbisect(
    delta0: f64,
    demo: &Trajectory,
    cfg: &SearchConfig,
) -> Result<ProbabilisticBisection, String> {
    let dmax = cfg.factory().line_delta(demo).map_err(|e| e.to_string())?;
    ProbabilisticBisection::new(dmax, PBISECT_P)
        .and_then(|s| s.with_first_query(delta0.min(dmax / 2.0)))
        .map_err(|e| e.to_string())
}

/// The demonstration and the oracle of a headless feeding-2d job (a sweep
/// run, a scan's judgement): a fresh hand-drawn demo from `seed`, the
/// geometric oracle of the scene's world.
pub fn feeding2d_setup(scene: &feeding2d::Scene2d, seed: u64) -> (Trajectory, GeometricOracle) {
    (
        feeding2d::generate_demo(scene, seed),
        GeometricOracle::new(scene.world.clone()),
    )
}

/// The sweep row of a finished search.
pub fn outcome_row(o: &SearchOutcome, final_mass_g: Option<f64>) -> RunOutcome {
    let successes: Vec<bool> = o.history.iter().map(|r| r.verdict.success).collect();
    let best = o.best_fd_cost();
    RunOutcome {
        deltas: o.history.iter().map(|r| r.delta).collect(),
        bracket_lo: o.bracket.0,
        bracket_hi: o.bracket.1,
        best_delta: o.best_delta,
        demo_cost: o.demo_fd_cost,
        best_cost: best,
        cost_ratio: o.cost_ratio(),
        failures: successes.iter().filter(|s| !**s).count(),
        queries_to_first_failure: successes.iter().position(|s| !*s).map(|i| i + 1),
        successes,
        final_mass_g,
        error: None,
        true_success: None,
        budget_misses: o
            .history
            .iter()
            .filter(|r| r.budget_miss.is_some())
            .map(|r| r.iteration + 1)
            .collect(),
    }
}

impl Executor for BenchExecutor {
    fn validate(&self, spec: &RunSpec) -> Result<(), String> {
        let (_, s) = load(spec)?;
        if matches!(s, Scene::Feeding2d(_)) && spec.food.is_some() {
            return Err("--food: only rice-serving scenes have food presets".into());
        }
        if matches!(s, Scene::Feeding2d(_)) && spec.threshold.is_some() {
            return Err(
                "--threshold: only rice-serving scenes have a scale oracle (feeding-2d's oracle is geometric)"
                    .into(),
            );
        }
        Ok(())
    }

    fn execute(&self, spec: &RunSpec) -> Result<RunOutcome, String> {
        let (loc, s) = load(spec)?;
        let cfg = search_config(spec);
        let delta0 = spec.delta0.unwrap_or_else(|| s.delta0());
        match s {
            Scene::Feeding2d(scene) => {
                let (demo, mut oracle) = feeding2d_setup(&scene, spec.seed);
                let mut schedule = schedule_for(spec, delta0, &demo, &cfg)?;
                let (outcome, truly) = super::teacher::judged_search(
                    spec,
                    &demo,
                    &cfg,
                    schedule.as_mut(),
                    &mut oracle,
                )?;
                Ok(RunOutcome {
                    true_success: truly,
                    ..outcome_row(&outcome, None)
                })
            }
            Scene::RiceServing { .. } => crate::run_rice::sweep_run(&loc, spec, &cfg, delta0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use psps::{IterationRecord, Verdict};

    /// Issue 12: a sweep row names the queries whose candidate missed the
    /// smoother's budget (and has no such field when none did); its cost
    /// ratio is null for a zero learned cost, as in `psps run`.
    #[test]
    fn rows_carry_budget_misses_and_a_null_ratio_for_a_zero_cost() {
        let t = Trajectory::from_columns(
            vec![0.0, 1.0, 2.0, 3.0],
            vec!["q".into()],
            vec![vec![0.0, 1.0, 0.0, 1.0]],
            "<test>",
        )
        .unwrap();
        let record = |iteration: usize, miss: Option<&str>, fd_cost: f64| IterationRecord {
            iteration,
            delta: 0.1,
            candidate: t.clone(),
            cost: 1.0,
            fd_cost,
            distance: 0.04,
            budget: 0.04,
            lambda: 1.0,
            budget_miss: miss.map(String::from),
            verdict: Verdict::success(),
            bracket: (0.1, None),
        };
        let mut o = SearchOutcome {
            best: t.clone(),
            best_delta: Some(0.1),
            bracket: (0.1, None),
            history: vec![record(0, None, 2.0), record(1, Some("D misses"), 2.0)],
            demo_cost: 4.0,
            demo_fd_cost: 8.0,
            stopped: None,
        };
        let row = outcome_row(&o, None);
        assert_eq!(row.budget_misses, vec![2]);
        assert_eq!(row.cost_ratio, Some(4.0));
        let json = serde_json::to_value(&row).unwrap();
        assert_eq!(json["budget_misses"], serde_json::json!([2]));
        o.history[1].budget_miss = None;
        o.history[1].fd_cost = 0.0;
        let row = outcome_row(&o, None);
        assert!(row.budget_misses.is_empty());
        assert_eq!(row.cost_ratio, None);
        let json = serde_json::to_value(&row).unwrap();
        assert!(json.get("budget_misses").is_none(), "{json}");
        assert!(json["cost_ratio"].is_null());
    }
}
