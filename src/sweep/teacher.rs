//! The teacher axis of a sweep: each run's teacher is the scene's oracle or
//! a simulated person wrapping it (`psps_oracles::teachers`, built by
//! [`crate::teacher_cli`] as `psps run --teacher` builds it), seeded by the
//! run's seed, inside the run's repeated trials. After the search, the
//! learned trajectory is judged once more by the noise-free oracle on the
//! run's own pile: whether the answer is truly a success.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Mutex, OnceLock};

use psps::{Query, Schedule, SearchConfig, SearchOutcome, Teacher, Trajectory};
use psps_oracles::teachers::FittedModel;

use super::grid::{Grid, RunSpec};
use crate::teacher_cli::{self, TeacherChoice};

/// Fitted teachers of this process, by their grid text (`fitted:FILE`):
/// fitted once by [`prepare`], before any run.
static FITTED: OnceLock<Mutex<BTreeMap<String, FittedModel>>> = OnceLock::new();

/// Checks every teacher of the grid against its run's scene and threshold
/// (as `psps run --teacher` does), and fits each `fitted:FILE` once (its
/// fit written to `<out>/teachers/<n>/fitted_model.json`). The verdict file
/// must carry the masses (`target_mass_g`, `demo_mass_g`): a sweep does
/// not re-judge stored candidates.
pub fn prepare(grid: &Grid, runs: &[RunSpec], out: &Path) -> Result<(), String> {
    let mut scenes: BTreeMap<String, crate::scene::Scene> = BTreeMap::new();
    for r in runs {
        let Some(t) = &r.teacher else { continue };
        if !scenes.contains_key(&r.scene) {
            let loc = crate::scene::locate(&r.scene).map_err(|e| format!("{e:#}"))?;
            let s = crate::scene::load(&loc).map_err(|e| format!("{e:#}"))?;
            scenes.insert(r.scene.clone(), s);
        }
        teacher_cli::check_teacher(t, &scenes[&r.scene], r.threshold_or_default())
            .map_err(|e| format!("teacher: {e:#}"))?;
    }
    let cache = FITTED.get_or_init(Default::default);
    for (i, t) in grid.teacher.iter().flatten().enumerate() {
        let Ok(TeacherChoice::Model(psps_oracles::teachers::ModelSpec::Fitted(file))) =
            teacher_cli::teacher_choice(t)
        else {
            continue;
        };
        if cache
            .lock()
            .map_err(|_| "fit cache poisoned")?
            .contains_key(t)
        {
            continue;
        }
        let dir = out.join("teachers").join(format!("{i}"));
        let fit = teacher_cli::fit_verdict_file(
            &file,
            || {
                Err(crate::exit::bad_input(format!(
                    "teacher {t}: a sweep fits from verdicts that carry target_mass_g and demo_mass_g (psps run writes them); this file's candidates would need re-judging (psps compare)"
                )))
            },
            crate::scene::RICE_SERVING,
            &dir,
        )
        .map_err(|e| format!("teacher {t}: {e:#}"))?;
        cache
            .lock()
            .map_err(|_| "fit cache poisoned")?
            .insert(t.clone(), fit);
    }
    Ok(())
}

/// The run's teacher around `oracle`, inside its repeated trials.
fn teacher_of<'a>(
    spec: &RunSpec,
    oracle: Box<dyn Teacher + 'a>,
) -> Result<Box<dyn Teacher + 'a>, String> {
    let inner = match &spec.teacher {
        None => oracle,
        Some(t) => {
            let choice = teacher_cli::teacher_choice(t).map_err(|e| format!("{e:#}"))?;
            teacher_cli::model_teacher(&choice, oracle, spec.seed, |_| {
                FITTED
                    .get_or_init(Default::default)
                    .lock()
                    .map_err(|_| anyhow::anyhow!("fit cache poisoned"))?
                    .get(t)
                    .cloned()
                    .ok_or_else(|| anyhow::anyhow!("teacher {t}: not fitted before the runs"))
            })
            .map_err(|e| format!("{e:#}"))?
        }
    };
    psps::with_trials(inner, spec.trials, spec.seed).map_err(|e| e.to_string())
}

/// Whether the run's verdicts are the noise-free oracle's own on the run's
/// pile (the oracle, one trial): then its learned trajectory is a true
/// success by construction and needs no second look.
pub fn judged_by_the_oracle(spec: &RunSpec) -> bool {
    spec.teacher.is_none() && spec.trials == 1
}

/// Runs the search of `spec` with its teacher around `oracle`; then, unless
/// [`judged_by_the_oracle`], judges the learned trajectory (the demo if no
/// candidate succeeded) with `oracle` itself: `Some(true)` when it truly
/// succeeds.
pub fn judged_search(
    spec: &RunSpec,
    demo: &Trajectory,
    cfg: &SearchConfig,
    schedule: &mut dyn Schedule,
    oracle: &mut dyn Teacher,
) -> Result<(SearchOutcome, Option<bool>), String> {
    let outcome = {
        let mut t = teacher_of(spec, Box::new(&mut *oracle))?;
        psps::search(demo, cfg, schedule, t.as_mut(), &mut |_| {}).map_err(|e| e.to_string())?
    };
    if judged_by_the_oracle(spec) {
        return Ok((outcome, None));
    }
    let v = oracle
        .judge(&Query {
            iteration: outcome.history.len(),
            delta: outcome.best_delta.unwrap_or(0.0),
            candidate: &outcome.best,
            demo,
        })
        .map_err(|e| format!("judging the learned trajectory with the oracle: {e}"))?;
    Ok((outcome, Some(v.success)))
}
