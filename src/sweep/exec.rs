//! The sweep's executor over the bench's real tasks: feeding-2d (a fresh
//! hand-drawn demonstration per seed, the geometric oracle) and rice-serving
//! (the bundled demonstration, the pile of the seed, the scale oracle).

use psps::{DistanceConfig, Feedback, Schedule, SearchConfig, SearchOutcome, Trajectory};
use std::collections::BTreeMap;

use psps_oracles::measurements::Measurement;

use super::grid::{FeedbackKind, RunSpec, ScheduleKind};
use super::store::RunOutcome;
use super::Executor;
use crate::scene::{self, Scene};
use crate::task::{Overrides, RiceTask, Task};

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

/// The schedule a run asks for (the library's built-in of that name).
pub fn schedule_for(
    spec: &RunSpec,
    delta0: f64,
    demo: &Trajectory,
    cfg: &SearchConfig,
) -> Result<Box<dyn Schedule + Send>, String> {
    builtin(spec.schedule)
        .build(delta0, spec.growth, spec.split, &cfg.factory(), demo)
        .map_err(|e| e.to_string())
}

/// The library's built-in schedule of a sweep's schedule name.
pub fn builtin(kind: ScheduleKind) -> psps::BuiltinSchedule {
    match kind {
        ScheduleKind::Paper => psps::BuiltinSchedule::Paper,
        ScheduleKind::Pbisect => psps::BuiltinSchedule::Pbisect,
        ScheduleKind::Majority => psps::BuiltinSchedule::Majority,
    }
}

/// The feeding-2d task of a headless job (a sweep run, a scan's
/// judgement): the scene with a fresh hand-drawn demonstration from `seed`,
/// the geometric oracle of its world, candidates by `factory`.
pub fn feeding2d_task(
    scene: &psps_sim::feeding2d::Scene2d,
    seed: u64,
    factory: psps::CandidateFactory,
) -> Result<crate::task::Feeding2dTask, String> {
    let name = std::path::Path::new(&scene.source).file_stem().map_or_else(
        || scene.source.clone(),
        |s| s.to_string_lossy().into_owned(),
    );
    let o = Overrides {
        demo_seed: Some(seed),
        ..Overrides::default()
    };
    match Task::from_scene(
        &name,
        Scene::Feeding2d(Box::new(scene.clone())),
        &o,
        factory,
    )
    .map_err(|e| e.to_string())?
    {
        Task::Feeding2d(t) => Ok(*t),
        Task::RiceServing(_) => Err("internal: a feeding-2d scene gave another task".into()),
    }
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
        demo_mass_g: None,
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
                let task = feeding2d_task(&scene, spec.seed, cfg.factory())?;
                let (demo, mut oracle) = (task.demo(), task.oracle());
                let mut schedule = schedule_for(spec, delta0, demo, &cfg)?;
                let (outcome, truly) = super::teacher::judged_search(
                    spec,
                    demo,
                    &cfg,
                    schedule.as_mut(),
                    &mut oracle,
                )?;
                Ok(RunOutcome {
                    true_success: truly,
                    ..outcome_row(&outcome, None)
                })
            }
            Scene::RiceServing { .. } => {
                let task = rice_task(&loc, s, spec.food.as_deref(), cfg.factory())?
                    .with_seed(spec.seed)
                    .with_threshold(spec.threshold_or_default())
                    .map_err(|e| e.to_string())?;
                rice_run(&task, spec, &cfg, delta0)
            }
        }
    }
}

/// The rice-serving tasks of a sweep, by scene file and food: loaded once,
/// their pile settled once and shared by every run (each run takes its seed
/// with [`RiceTask::with_seed`]).
static RICE_TASKS: std::sync::OnceLock<std::sync::Mutex<BTreeMap<String, RiceTask>>> =
    std::sync::OnceLock::new();

fn rice_task(
    loc: &scene::Located,
    scene: Scene,
    food: Option<&str>,
    factory: psps::CandidateFactory,
) -> Result<RiceTask, String> {
    let key = format!("{}|{}", loc.path.display(), food.unwrap_or(""));
    let mut tasks = RICE_TASKS
        .get_or_init(Default::default)
        .lock()
        .map_err(|_| "internal: the sweep's task cache is poisoned".to_string())?;
    if let Some(t) = tasks.get(&key) {
        return Ok(t.clone());
    }
    let o = Overrides {
        food: food.map(str::to_string),
        ..Overrides::default()
    };
    let Task::RiceServing(task) =
        Task::from_scene(&loc.name, scene, &o, factory).map_err(|e| e.to_string())?
    else {
        return Err("internal: a rice-serving scene gave another task".into());
    };
    tasks.insert(key, (*task).clone());
    Ok(*task)
}

/// The provenance of the rice-serving task of the scene `loc` (its
/// `scene`, read), `food` and `threshold` (the pile seed 0): what a scan's
/// setup key is made of. No pile is settled.
pub fn rice_provenance(
    loc: &scene::Located,
    scene: Scene,
    food: Option<&str>,
    threshold: f64,
) -> Result<psps_oracles::provenance::Provenance, String> {
    let task = rice_task(loc, scene, food, psps::CandidateFactory::default())?
        .with_threshold(threshold)
        .map_err(|e| e.to_string())?;
    Ok(task.provenance().clone())
}

/// The demonstration and the scale oracle of a headless rice-serving job
/// (a scan's rollout) on the scene file `path`: the task's demo, its pile
/// of `seed` (0: the settled pile; each settled once per process), the
/// demo's mass on it already measured.
pub fn rice_oracle(
    path: &std::path::Path,
    food: Option<&str>,
    threshold: f64,
    seed: u64,
) -> Result<(Trajectory, psps_oracles::scale::ScaleOracle<'static>), String> {
    let loc = scene::locate(&path.display().to_string()).map_err(|e| format!("{e:#}"))?;
    let s = scene::load(&loc).map_err(|e| format!("{e:#}"))?;
    let task = rice_task(&loc, s, food, psps::CandidateFactory::default())?
        .with_seed(seed)
        .with_threshold(threshold)
        .map_err(|e| e.to_string())?;
    let mut oracle = task.oracle().map_err(|e| e.to_string())?;
    oracle
        .demo_mass_g(task.perturb_seed())
        .map_err(|e| e.to_string())?;
    Ok((task.demo().clone(), oracle))
}

/// One sweep run on a rice-serving task (its demonstration, the pile of its
/// seed, its scale oracle, the run's teacher over it).
fn rice_run(
    task: &RiceTask,
    spec: &RunSpec,
    cfg: &psps::SearchConfig,
    delta0: f64,
) -> Result<RunOutcome, String> {
    let demo = task.demo();
    let mut oracle = task.oracle().map_err(|e| e.to_string())?;
    let demo_g = oracle
        .demo_mass_g(task.perturb_seed())
        .map_err(|e| e.to_string())?;
    let mut schedule = schedule_for(spec, delta0, demo, cfg)?;
    let (outcome, truly) =
        super::teacher::judged_search(spec, demo, cfg, schedule.as_mut(), &mut oracle)?;
    let mass = outcome
        .best_record()
        .and_then(|r| Measurement::TargetMassG.of(&r.verdict.measurements))
        .or_else(|| oracle.attempts().first().map(|a| a.summary.target_mass_g));
    Ok(RunOutcome {
        true_success: truly,
        demo_mass_g: Some(demo_g),
        ..outcome_row(&outcome, mass)
    })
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
