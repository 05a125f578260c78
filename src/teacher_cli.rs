//! `--teacher`: which teacher judges the candidates (the oracle, a person,
//! a replay, or a simulated person wrapping the oracle), and the wrapping
//! that records every verdict. Shared by `psps run` on both scenes; library
//! functions, so that sweeps and the Python package build the same teachers.

use std::path::{Path, PathBuf};

use anyhow::Result;
use psps::Teacher;
use psps_oracles::teachers::{fit_logistic, FittedModel, ModelSpec, ModelTeacher, MODEL_FORMS};
use psps_oracles::verdicts::{read_verdicts, VerdictRecord};

use crate::exit::{bad_input, internal};
use crate::scene::Scene;
use crate::task::TaskError;

/// Who judges the candidates (`--teacher`).
#[derive(Debug, Clone, PartialEq)]
pub enum TeacherChoice {
    /// The scene's automated oracle.
    Oracle,
    /// A person at the terminal.
    Human,
    /// Recorded verdicts.
    Replay(PathBuf),
    /// A simulated person judging through the oracle
    /// ([`psps_oracles::teachers`]: `noisy:sigma=S`, `flip:p=P`, ...).
    Model(ModelSpec),
}

/// Parses `--teacher`; a bad model parameter is bad input naming it.
pub fn teacher_choice(s: &str) -> Result<TeacherChoice> {
    match s {
        "oracle" => Ok(TeacherChoice::Oracle),
        "human" => Ok(TeacherChoice::Human),
        _ => match s.strip_prefix("replay:") {
            Some(f) if !f.is_empty() => Ok(TeacherChoice::Replay(PathBuf::from(f))),
            _ => match ModelSpec::parse(s) {
                Ok(Some(m)) => Ok(TeacherChoice::Model(m)),
                Ok(None) => Err(bad_input(format!(
                    "--teacher: expected `oracle`, `human`, `replay:FILE`, {MODEL_FORMS}, found `{s}`"
                ))),
                Err(e) => Err(bad_input(format!("--teacher {e}"))),
            },
        },
    }
}

/// Parses `--teacher` and checks it against the scene before any work: the
/// mass models need rice-serving's scale oracle, `strict` must be above
/// `--threshold` and `lenient` below it, and a `fitted:FILE` must be a
/// readable verdict file.
pub fn check_teacher(s: &str, scene: &Scene, threshold: f64) -> Result<TeacherChoice> {
    check_teacher_on(s, matches!(scene, Scene::RiceServing { .. }), threshold)
}

/// [`check_teacher`] for a scene known by its kind (`rice`: rice-serving).
fn check_teacher_on(s: &str, rice: bool, threshold: f64) -> Result<TeacherChoice> {
    let choice = teacher_choice(s)?;
    let TeacherChoice::Model(m) = &choice else {
        return Ok(choice);
    };
    if m.needs_mass() && !rice {
        return Err(bad_input(format!(
            "--teacher {s}: this teacher judges by the scale oracle's masses, which only a rice-serving scene has; on feeding-2d use `flip:p=P` (or oracle, human, replay:FILE)"
        )));
    }
    match *m {
        ModelSpec::Strict { f } if f <= threshold => Err(bad_input(format!(
            "--teacher {s}: f = {f} is not stricter than --threshold {threshold}: strict needs f above it (or use lenient:f={f})"
        ))),
        ModelSpec::Lenient { f } if f >= threshold => Err(bad_input(format!(
            "--teacher {s}: f = {f} is not more lenient than --threshold {threshold}: lenient needs f below it (or use strict:f={f})"
        ))),
        ModelSpec::Fitted(ref f) => {
            read_verdicts(f).map_err(|e| bad_input(format!("--teacher fitted: {e}")))?;
            Ok(choice)
        }
        _ => Ok(choice),
    }
}

/// `oracle` itself, or wrapped in the simulated person `--teacher` names
/// ([`ModelTeacher`], its draws seeded by `seed`: the run's `--seed`).
/// `fitted` fits a `fitted:FILE` model (see [`fit_verdict_file`]). Wrap the
/// result in [`psps::with_trials`], not the other way round, so that each
/// trial has its own draw.
pub fn model_teacher<'a>(
    choice: &TeacherChoice,
    oracle: Box<dyn Teacher + 'a>,
    seed: u64,
    fitted: impl FnOnce(&Path) -> Result<FittedModel>,
) -> Result<Box<dyn Teacher + 'a>> {
    let TeacherChoice::Model(spec) = choice else {
        return Ok(oracle);
    };
    let model = spec.clone().try_map_fitted(|f| fitted(&f))?;
    Ok(Box::new(ModelTeacher::new(oracle, model, seed)))
}

/// Fits the logistic psychometric model to a person's verdicts in `file`:
/// the masses come from the records themselves when every one carries
/// `target_mass_g` and `demo_mass_g` (an oracle's or a model's file), else
/// the stored candidates are re-judged as `psps compare` does, by the oracle
/// `rejudger` builds, into `<out>/fitted_rejudged.jsonl`. The fit is printed
/// and written to `<out>/fitted_model.json`. A file whose verdicts admit no
/// fit (separated, one answer, too few) is bad input saying why.
pub fn fit_verdict_file(
    file: &Path,
    rejudger: impl FnOnce() -> Result<crate::compare::Rejudge>,
    scene: &str,
    out: &Path,
) -> Result<FittedModel> {
    use psps_oracles::agreement::pair_records;
    use psps_oracles::measurements::Measurement;
    let shown = file.display().to_string();
    let bad = |e: String| bad_input(format!("--teacher fitted:{shown}: {e}"));
    let a = read_verdicts(file).map_err(|e| bad(e.to_string()))?;
    // A record's mass (its trials' mean when judged with --trials).
    let mass = |r: &VerdictRecord, m: Measurement| m.of(&r.measurements).filter(|x| x.is_finite());
    let own: Option<Vec<(f64, bool)>> = a
        .iter()
        .map(|r| {
            let x = mass(r, Measurement::TargetMassG)? / mass(r, Measurement::DemoMassG)?;
            Some((x, r.success))
        })
        .collect();
    let (samples, rejudged) = match own {
        Some(x) if !x.is_empty() => (x, None),
        _ => {
            let mut rj = rejudger()?;
            std::fs::create_dir_all(out)
                .map_err(|e| internal(format!("creating {}", out.display()), e))?;
            let path = out.join("fitted_rejudged.jsonl");
            eprintln!(
                "  fitted: re-judging the candidates stored in {shown} with the scale oracle"
            );
            let b = crate::compare::rejudge(&a, &mut rj, scene, &path)?;
            let demo = rj
                .demo_mass_g
                .or_else(|| b.iter().find_map(|r| mass(r, Measurement::DemoMassG)))
                .ok_or_else(|| bad("the oracle reported no demo mass".into()))?;
            let x = pair_records(&a, &b)
                .pairs
                .iter()
                .filter_map(|&(i, j)| {
                    mass(&b[j], Measurement::TargetMassG).map(|m| (m / demo, a[i].success))
                })
                .collect();
            (x, Some(path))
        }
    };
    let fit = fit_logistic(&samples).map_err(|e| bad(e.to_string()))?;
    println!(
        "  fitted teacher from {shown} ({} verdicts{}): {}",
        samples.len(),
        rejudged.map_or(String::new(), |p| format!(
            ", masses re-judged into {}",
            p.display()
        )),
        crate::teacher_fit::describe(&fit)
    );
    let json = out.join("fitted_model.json");
    let body = serde_json::json!({ "file": shown, "fit": fit });
    std::fs::create_dir_all(out)
        .and_then(|()| std::fs::write(&json, format!("{body:#}\n")))
        .map_err(|e| internal(format!("writing {}", json.display()), e))?;
    Ok(FittedModel { fit, source: shown })
}

/// Whether `--teacher` is `fitted:FILE`.
pub fn is_fitted(choice: &TeacherChoice) -> bool {
    matches!(choice, TeacherChoice::Model(ModelSpec::Fitted(_)))
}

/// The oracle that re-judges a fitted teacher's verdicts on rice-serving: a
/// scale oracle on `settled` (a copy of the run's pile, so the run's own
/// attempts stay its own) with the run's threshold and seed.
pub fn rice_rejudger(
    task: &crate::task::RiceTask,
    settled: Option<psps_sim::rice::SettledScene>,
) -> Result<crate::compare::Rejudge> {
    let settled = settled.ok_or_else(|| internal("fitted teacher", anyhow::anyhow!("no pile")))?;
    crate::compare::Rejudge::rice(task, task.oracle_on(settled)?, "fitted teacher")
}

/// Wraps `oracle` as `--teacher` asks, recording every verdict to
/// `<out>/verdicts.jsonl` with the task's provenance (`record`, the task's
/// record writer). A human also gets each candidate as a CSV under
/// `<out>/candidates/`, and shown by `show` if given (e.g. its rollout
/// logged to rerun).
pub fn make_teacher<'a>(
    choice: &TeacherChoice,
    oracle: Box<dyn Teacher + 'a>,
    show: Option<Box<dyn psps_oracles::human::Presenter + 'a>>,
    out: &Path,
    unit: &str,
    record: impl FnOnce(Box<dyn Teacher + 'a>, &Path) -> Result<Box<dyn Teacher + 'a>, TaskError>,
) -> Result<Box<dyn Teacher + 'a>> {
    use psps_oracles::human::{CsvPresenter, HumanTeacher};
    use psps_oracles::replay::ReplayTeacher;
    let inner: Box<dyn Teacher + 'a> = match choice {
        TeacherChoice::Oracle | TeacherChoice::Model(_) => oracle,
        TeacherChoice::Human => {
            let mut h = HumanTeacher::terminal()
                .with_unit(unit)
                .with_presenter(CsvPresenter {
                    dir: out.join("candidates"),
                });
            if let Some(p) = show {
                h = h.with_boxed_presenter(p);
            }
            Box::new(h)
        }
        TeacherChoice::Replay(f) => Box::new(
            ReplayTeacher::from_path(f)
                .map_err(|e| bad_input(format!("--teacher replay:{}: {e}", f.display())))?,
        ),
    };
    Ok(record(inner, &out.join("verdicts.jsonl"))?)
}

/// The teacher of a task as `psps run --teacher SPEC --trials K --seed S`
/// makes it, for callers that hold the task themselves (the Python
/// package): the task's oracle, or a simulated person around it
/// ([`model_teacher`]), inside its repeated trials ([`psps::with_trials`]).
/// The same parsing and checks as the CLI's ([`check_teacher`]); a
/// `fitted:FILE` is fitted once, when made.
#[derive(Debug, Clone)]
pub struct TaskTeacher {
    spec: String,
    choice: TeacherChoice,
    fitted: Option<FittedModel>,
    trials: usize,
    seed: u64,
}

impl TaskTeacher {
    /// The teacher `spec` (`oracle` or a model) of a task (`rice`: the
    /// rice-serving task; `None`: a feeding-2d one) with `trials`
    /// judgements per candidate (rice-serving; feeding-2d's oracle is judged
    /// once, as by `psps run`) and `seed` for the model's draws and the
    /// trials (default: the task's `--seed` on rice-serving, 0 on
    /// feeding-2d, as `psps run`). A `fitted:FILE` is fitted here: from the
    /// file's masses, or its candidates re-judged on the task's pile, the fit
    /// written into `out` (`fitted_model.json`, `fitted_rejudged.jsonl`).
    /// Bad input names the flag (`--teacher`, `--trials`).
    pub fn new(
        spec: &str,
        rice: Option<&crate::task::RiceTask>,
        trials: usize,
        seed: Option<u64>,
        out: &Path,
    ) -> Result<Self> {
        let threshold = rice.map_or(crate::task::rice::DEFAULT_THRESHOLD, |t| t.threshold());
        let choice = check_teacher_on(spec, rice.is_some(), threshold)?;
        if matches!(choice, TeacherChoice::Human | TeacherChoice::Replay(_)) {
            return Err(bad_input(format!(
                "--teacher {spec}: here a teacher is `oracle` or a model ({MODEL_FORMS}); a person answering from code is a callable teacher, and `psps run --teacher {spec}` runs this one"
            )));
        }
        if trials == 0 {
            return Err(bad_input("--trials: expected a whole number >= 1, found 0"));
        }
        if trials > 1 && rice.is_none() {
            return Err(bad_input(format!(
                "--trials {trials}: feeding-2d's geometric oracle gives the same verdict every time; psps run judges each feeding-2d candidate once (use trials=1)"
            )));
        }
        let fitted = match (&choice, rice) {
            (TeacherChoice::Model(ModelSpec::Fitted(f)), Some(t)) => Some(fit_verdict_file(
                f,
                || rice_rejudger(t, Some(t.pile()?.settled)),
                t.name(),
                out,
            )?),
            _ => None,
        };
        Ok(Self {
            spec: spec.to_string(),
            choice,
            fitted,
            trials,
            seed: seed.unwrap_or_else(|| rice.map_or(0, |t| t.seed())),
        })
    }

    /// The teacher around `oracle` (the task's oracle, made on the thread
    /// that judges).
    pub fn wrap<'a>(&self, oracle: Box<dyn Teacher + 'a>) -> Result<Box<dyn Teacher + 'a>> {
        let model = model_teacher(&self.choice, oracle, self.seed, |_| {
            self.fitted
                .clone()
                .ok_or_else(|| internal("fitted teacher", anyhow::anyhow!("not fitted")))
        })?;
        psps::with_trials(model, self.trials, self.seed).map_err(crate::run::flag_error)
    }

    /// The `--teacher` text it was made from.
    pub fn spec(&self) -> &str {
        &self.spec
    }

    /// Judgements per candidate.
    pub fn trials(&self) -> usize {
        self.trials
    }

    /// The seed of the model's draws and of the trials.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The fitted curve of a `fitted:FILE` teacher.
    pub fn fit(&self) -> Option<&psps_oracles::teachers::LogisticFit> {
        self.fitted.as_ref().map(|f| &f.fit)
    }
}
