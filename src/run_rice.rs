//! `psps run` on the rice-serving scene: the bench's main job. PSPS against
//! the scale oracle in rapier3d, with progress per iteration, the paper's
//! Fig. 5 (grams against delta) and Fig. 6 (each joint, demo and learned),
//! and every rollout in `run.rrd`.

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use psps::{IterationRecord, SearchOutcome, Teacher, Trajectory};
use psps_oracles::human::{Presenter, RolloutPresenter};
use psps_oracles::measurements::Measurement;
use psps_oracles::scale::{Attempt, RolloutHook, ScaleOracle};
use serde::Serialize;

use crate::exit::{bad_input, internal};
use crate::figures;
use crate::run::args::{flag_error, rerun_target, RunArgs, RunConfig};
pub use crate::run::args::{urdf_override, PhysicsArgs};
use crate::run::summary::{summarize, write_records, Summary};
use crate::scene::Located;
use crate::task::{Overrides, Pile, RiceTask};
use crate::teacher_cli::{self, TeacherChoice};

/// The rice-serving extras of a run that are not part of the task
/// (`--trials`, `--skip-precheck`; threshold and seed are the task's).
#[derive(Debug, Clone)]
pub struct RiceOptions {
    /// Judgements per candidate (repeated trials with different seeds).
    pub trials: usize,
    /// Do not run the safety pre-check of the delta0 candidate.
    pub skip_precheck: bool,
}

/// `summary.json` of a rice-serving run: the common keys and the masses.
#[derive(Debug, Clone, Serialize)]
pub struct RiceSummary {
    /// The keys every run writes.
    #[serde(flatten)]
    pub base: Summary,
    /// The robot description the rollouts used (`--urdf FILE`, else the scene's `urdf`).
    pub urdf: String,
    /// Mass the demonstration delivered to the target bowl (g).
    pub demo_mass_g: f64,
    /// Success threshold (g): `threshold` x `demo_mass_g`.
    pub threshold_g: f64,
    /// The threshold fraction.
    pub threshold: f64,
    /// Target-bowl mass of each attempt, in query order (g; with --trials K,
    /// the mean over the K rollouts).
    pub masses_g: Vec<f64>,
    /// Scale readings of each attempt (g).
    pub scale_readings_g: Vec<f64>,
    /// Mass the learned trajectory delivered (g; the demo's if no candidate succeeded).
    pub learned_mass_g: f64,
    /// Grains in the scene.
    pub particles: usize,
    /// Total grain mass (g).
    pub total_mass_g: f64,
    /// The pile seed (0: the scene's settled pile).
    pub seed: u64,
    /// Judgements per candidate.
    pub trials: usize,
    /// Every rollout the oracle ran, the demonstration's first.
    pub rollouts: Vec<Attempt>,
    /// The safety pre-check of the delta0 candidate (null with --skip-precheck).
    pub precheck: Option<PrecheckSummary>,
    /// Wall time of settling the pile (s).
    pub settle_wall_time_s: f64,
    /// Simulated seconds per wall second over all rollouts.
    pub realtime_factor: f64,
}

/// What the run's pre-check checked, in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct PrecheckSummary {
    /// The delta of the checked candidate (rad): the schedule's delta0.
    pub delta: f64,
    /// The checked candidate's id: the first iteration's `candidate_id` in
    /// `verdicts.jsonl` (the same trajectory, from the same factory).
    pub candidate_id: String,
    /// Whether every check passed (the run stops before any rollout if not).
    pub safe: bool,
}

/// The rice-serving task of a `--scene` value with `--urdf`, the physics
/// flags and a pile seed (for `eval` and `precheck`); a 2D scene is bad
/// input naming the command.
pub fn load_task(
    scene_arg: &str,
    urdf: &crate::bridge::UrdfArgs,
    physics: &PhysicsArgs,
    seed: u64,
    factory: psps::CandidateFactory,
    command: &str,
) -> Result<(Located, RiceTask)> {
    let (loc, config) = crate::task::rice::rice_scene(scene_arg, command)?;
    let o = Overrides {
        urdf: urdf_override(urdf)?,
        physics_rate_hz: physics.physics_rate,
        solver_iterations: physics.solver_iterations,
        seed: Some(seed),
        ..Overrides::default()
    };
    let task = RiceTask::from_config(&loc.name, &loc.path, config, &o, factory)?;
    Ok((loc, task))
}

/// Runs PSPS on a rice-serving scene: the set-up and its pre-check, the
/// settled pile, the recording, the oracle and the teacher on it, the
/// search, then the records (moved into `--out` only when all went well).
pub fn execute(
    args: &RunArgs,
    task: &RiceTask,
    cfg: &RunConfig,
    out_dir: crate::out_dir::OutDir,
    opts: &RiceOptions,
) -> Result<u8> {
    let (demo, source) = (task.demo(), task.demo_source());
    out_dir.create()?;
    let out = out_dir.path().to_path_buf();

    print_setup(args, task, cfg, opts);

    let precheck = match precheck_delta0(args, task, cfg, opts)? {
        Ok(p) => p,
        Err(code) => return Ok(code),
    };

    let Pile {
        settled,
        wall_time_s: settle_wall,
    } = settle(task)?;

    let choice = teacher_cli::teacher_choice(&args.teacher)?;
    let human = choice == TeacherChoice::Human;
    if human && opts.trials > 1 {
        eprintln!(
            "note: --trials {} is for the oracle; a person answers each candidate once (one rollout shown)",
            opts.trials
        );
    }
    let target = rerun_target(args, &out, true)?;
    let rec = crate::recorder::open(&target, "psps_run")?;
    if rec.is_on() {
        println!("  rerun: every rollout logged to {}", target.describe());
    } else if human {
        eprintln!(
            "note: --rerun off: no rollout is shown to you, only each candidate as CSV under {}",
            out.join("candidates").display()
        );
    }

    let start = Instant::now();
    let hook = progress(cfg.iterations, human, start);
    let mut oracle = rec.rollouts(task.oracle_on(settled)?.with_hook(hook));
    let demo_mass = oracle
        .demo_mass_g(task.perturb_seed())
        .map_err(|e| bad_input(format!("{}: {e}", source.describe())))?;

    let mut schedule = cfg.schedule_for(demo)?;
    let simulated = matches!(choice, TeacherChoice::Model(_));
    let mut iter_log = |r: &IterationRecord| {
        rec.iteration(r);
        // The rollout lines are the oracle's; a simulated person may answer otherwise.
        if simulated {
            print_verdict(r, cfg.iterations);
        }
    };
    let shown_in = rec.is_on().then(|| target.describe());
    let mut teacher = RiceTeacher {
        choice: &choice,
        task,
        out: &out,
        trials: opts.trials,
        shown_in,
    }
    .build(&mut oracle)?;
    let teacher_name = teacher.name();
    let outcome: SearchOutcome = psps::search(
        demo,
        &cfg.search_config(),
        &mut schedule,
        teacher.as_mut(),
        &mut iter_log,
    )?;
    drop(teacher);
    let wall = start.elapsed().as_secs_f64();

    let base = summarize(
        task.name(),
        crate::scene::RICE_SERVING,
        task.scene_file(),
        demo,
        source,
        "rad",
        task.provenance(),
        &teacher_name,
        cfg,
        &outcome,
        wall + settle_wall,
    );
    let summary = rice_summary(
        task,
        base,
        oracle.attempts().to_vec(),
        &outcome,
        demo_mass,
        opts,
        precheck,
        settle_wall,
    );
    write_outputs(&out, &summary, &outcome, demo)?;
    drop(oracle);
    rec.close()?;

    print_result(&summary);
    let target = out_dir.target().to_path_buf();
    out_dir.commit()?;
    println!("  wrote {}", target.display());
    Ok(crate::exit::OK)
}

/// The task's settled pile (settled now, unless an earlier use did), with
/// how long it took.
fn settle(task: &RiceTask) -> Result<Pile> {
    let pile = task.pile()?;
    let report = &pile.settled.report;
    println!(
        "  settled the pile in {:.2} s wall ({:.2} s simulated{})",
        pile.wall_time_s,
        report.sim_time_s,
        if report.settled {
            ""
        } else {
            ", hit the cap before every grain slept"
        }
    );
    Ok(pile)
}

/// The oracle's hook that prints each rollout as it ends (the demo's and
/// each of the `iterations` candidates'): mass, scale, verdict, time since
/// `start`. With a person judging, only the demo's: their answer must be
/// their own, told neither mass nor verdict.
fn progress(iterations: usize, human: bool, start: Instant) -> RolloutHook<'static> {
    Box::new(move |a: &Attempt, _r: &psps_sim::rice::RolloutRecord| {
        let what = match a.iteration {
            None => "demo".to_string(),
            Some(i) => format!("iter {}/{}", i + 1, iterations),
        };
        if human && a.iteration.is_some() {
            return;
        }
        println!(
            "  {what:<10} delta = {:>8} rad  {:>7.2} g in the target (scale {:>7.2} g)  {:<7}  {:>7.1} s  {}",
            figures::fmt_delta(a.delta),
            a.summary.target_mass_g,
            a.summary.scale_target_g,
            if a.success { "success" } else { "FAILURE" },
            start.elapsed().as_secs_f64(),
            a.reason
        );
    })
}

/// Prints a simulated person's verdict on one iteration.
fn print_verdict(r: &IterationRecord, iterations: usize) {
    println!(
        "  iter {}/{}  the teacher says {}: {}",
        r.iteration + 1,
        iterations,
        if r.verdict.success {
            "success"
        } else {
            "FAILURE"
        },
        r.verdict.reason
    );
}

/// Who judges a rice-serving run, as `--teacher` asks, over the run's scale
/// oracle: the oracle itself (with `--trials`), a simulated person wrapping
/// it (`fitted:FILE` fitted first, re-judging on a copy of the pile), a
/// replay, or a person watching each candidate's rollout (one, whatever
/// `--trials`) where the recording goes; every verdict recorded to
/// `<out>/verdicts.jsonl` with the task's provenance.
struct RiceTeacher<'t> {
    choice: &'t TeacherChoice,
    task: &'t RiceTask,
    out: &'t Path,
    trials: usize,
    /// Where a person can watch the rollouts (`None`: not recorded).
    shown_in: Option<String>,
}

impl<'t> RiceTeacher<'t> {
    /// The teacher, judging through `oracle` (borrowed for as long as the
    /// teacher lives: the run reads the oracle's attempts afterwards).
    fn build<'a>(self, oracle: &'a mut ScaleOracle<'_>) -> Result<Box<dyn Teacher + 'a>>
    where
        't: 'a,
    {
        let task = self.task;
        let (judged, show): (Box<dyn Teacher + 'a>, Option<Box<dyn Presenter + 'a>>) =
            if *self.choice == TeacherChoice::Human {
                let show = self.shown_in.map(|shown_in| {
                    Box::new(RolloutPresenter::new(Box::new(oracle), shown_in))
                        as Box<dyn Presenter + 'a>
                });
                (Box::new(NoOracle), show)
            } else {
                // fitted:FILE re-judges on a copy of the run's pile, apart from the run's attempts
                let pile = teacher_cli::is_fitted(self.choice).then(|| oracle.settled().clone());
                let out = self.out;
                let fitted = |f: &Path| {
                    teacher_cli::fit_verdict_file(
                        f,
                        || teacher_cli::rice_rejudger(task, pile),
                        task.name(),
                        out,
                    )
                };
                let model =
                    teacher_cli::model_teacher(self.choice, Box::new(oracle), task.seed(), fitted)?;
                (
                    psps::with_trials(model, self.trials, task.seed()).map_err(flag_error)?,
                    None,
                )
            };
        teacher_cli::make_teacher(self.choice, judged, show, self.out, "rad", |t, p| {
            task.recorder(t, p)
        })
    }
}

/// Prints what the run is about to do: the scene, robot, demo, food,
/// physics, schedule and threshold.
fn print_setup(args: &RunArgs, task: &RiceTask, cfg: &RunConfig, opts: &RiceOptions) {
    let (scene, demo, source) = (task.scene(), task.demo(), task.demo_source());
    let c = scene.config();
    println!(
        "psps run: scene {} ({}), {}, demo {} ({} waypoints, {:.2} s)",
        task.name(),
        task.scene_file().display(),
        args.urdf.describe(),
        source.describe(),
        demo.len(),
        demo.duration()
    );
    println!(
        "  {} grains of {} ({:.3} g each, {:.1} g in all); physics {} Hz, {} solver iterations; schedule delta0 = {} rad, growth {}, split {}; {} iterations; threshold {}% of the demo's mass{}",
        c.particles.count,
        c.food,
        scene.grain_mass_g(),
        scene.total_mass_g(),
        c.physics.rate_hz,
        c.physics.solver_iterations,
        figures::fmt_delta(cfg.delta0),
        cfg.growth,
        cfg.split,
        cfg.iterations,
        task.threshold() * 100.0,
        if opts.trials > 1 {
            format!("; {} trials per candidate", opts.trials)
        } else {
            String::new()
        }
    );
}

/// The safety pre-check of the delta0 candidate (the one the search executes
/// first, made by the task's one factory): `Ok(Some(summary))` when it is
/// safe, `Ok(None)` with --skip-precheck, `Err(exit code)` when it is unsafe
/// (the report on stderr; nothing is run).
fn precheck_delta0(
    args: &RunArgs,
    task: &RiceTask,
    cfg: &RunConfig,
    opts: &RiceOptions,
) -> Result<std::result::Result<Option<PrecheckSummary>, u8>> {
    if opts.skip_precheck {
        println!("  pre-check of delta0 skipped (--skip-precheck)");
        return Ok(Ok(None));
    }
    let t = Instant::now();
    // the robot the rollouts use (the scene's URDF or --urdf)
    let pc = task
        .prechecker(&psps_oracles::precheck::PrecheckLimits::default())
        .map_err(|e| bad_input(format!("pre-check: {e}")))?;
    // The task's one factory: the pre-checked candidate is the one executed first.
    let cand = task.candidate(cfg.delta0)?;
    let report = pc
        .check(&cand)
        .map_err(|e| bad_input(format!("pre-check: {e}")))?;
    let summary = PrecheckSummary {
        delta: cfg.delta0,
        candidate_id: report.candidate_id.clone(),
        safe: report.safe,
    };
    if !report.safe {
        eprintln!(
            "pre-check of the delta0 = {} rad candidate FAILED: not running it (use --skip-precheck to run anyway; `psps precheck --scene {} --delta {}{}` for the report):",
            cfg.delta0,
            task.name(),
            cfg.delta0,
            args.candidate.flags()
        );
        for l in report.lines() {
            eprintln!("  {l}");
        }
        return Ok(Err(crate::exit::FAILURE));
    }
    println!(
        "  pre-check of the delta0 = {} rad candidate: safe ({:.2} s)",
        figures::fmt_delta(cfg.delta0),
        t.elapsed().as_secs_f64()
    );
    Ok(Ok(Some(summary)))
}

/// `summary.json` of a finished rice-serving run: the common keys and the
/// masses (a human's verdicts carry none: those of the rollout the person
/// watched are taken), the rollouts and the pre-check.
#[allow(clippy::too_many_arguments)]
fn rice_summary(
    task: &RiceTask,
    base: Summary,
    attempts: Vec<Attempt>,
    outcome: &SearchOutcome,
    demo_mass: f64,
    opts: &RiceOptions,
    precheck: Option<PrecheckSummary>,
    settle_wall: f64,
) -> RiceSummary {
    let scene = task.scene();
    // A human's verdicts carry no masses: take them from the rollout the
    // person watched (same candidate, same iteration), if there was one.
    let watched = |r: &IterationRecord, m: Measurement| {
        let id = r.candidate.content_hash();
        attempts
            .iter()
            .rev()
            .find(|a| a.iteration == Some(r.iteration) && a.candidate_id == id)
            .map(|a| match m {
                Measurement::ScaleReadingG => a.summary.scale_target_g,
                _ => a.summary.target_mass_g,
            })
    };
    let mass_of = |r: &IterationRecord, m: Measurement| {
        m.of(&r.verdict.measurements)
            .or_else(|| watched(r, m))
            .unwrap_or(f64::NAN)
    };
    let masses: Vec<f64> = outcome
        .history
        .iter()
        .map(|r| mass_of(r, Measurement::TargetMassG))
        .collect();
    let readings: Vec<f64> = outcome
        .history
        .iter()
        .map(|r| mass_of(r, Measurement::ScaleReadingG))
        .collect();
    let learned_mass = outcome
        .best_record()
        .map_or(demo_mass, |r| mass_of(r, Measurement::TargetMassG));
    let (sim_s, wall_s) = attempts.iter().fold((0.0, 0.0), |(a, b), x| {
        (a + x.summary.sim_time_s, b + x.summary.wall_time_s)
    });
    RiceSummary {
        base,
        urdf: task.urdf_file().display().to_string(),
        demo_mass_g: demo_mass,
        threshold_g: task.threshold() * demo_mass,
        threshold: task.threshold(),
        masses_g: masses.clone(),
        scale_readings_g: readings,
        learned_mass_g: learned_mass,
        particles: scene.config().particles.count,
        total_mass_g: scene.total_mass_g(),
        seed: task.seed(),
        trials: opts.trials,
        rollouts: attempts,
        precheck,
        settle_wall_time_s: settle_wall,
        realtime_factor: if wall_s > 0.0 { sim_s / wall_s } else { 0.0 },
    }
}

/// The run's result in one line: bracket, learned delta, roughness, masses, time.
fn print_result(summary: &RiceSummary) {
    let s = &summary.base;
    println!(
        "  bracket [{}, {}] rad; learned delta {}; roughness {:.4} -> {:.4} (x{:.1}); delivered {:.2} g (demo {:.2} g, threshold {:.2} g); {:.1} s",
        figures::fmt_delta(s.bracket.0),
        s.bracket.1.map_or("?".into(), figures::fmt_delta),
        s.best_delta.map_or("none (the demo)".into(), figures::fmt_delta),
        s.demo_cost,
        s.learned_cost,
        s.cost_ratio.unwrap_or(f64::NAN),
        summary.learned_mass_g,
        summary.demo_mass_g,
        summary.threshold_g,
        s.wall_time_s
    );
}

fn write_outputs(
    out: &Path,
    summary: &RiceSummary,
    outcome: &SearchOutcome,
    demo: &Trajectory,
) -> Result<()> {
    write_records(out, &summary.base, outcome)?;
    // summary.json again, with the rice keys (write_records wrote the common ones).
    let p = out.join("summary.json");
    let text = serde_json::to_string_pretty(summary)
        .map_err(|e| internal("serializing summary.json", e))?;
    std::fs::write(&p, text + "\n").map_err(|e| internal(format!("writing {}", p.display()), e))?;
    let points: Vec<crate::figures_rice::MassPoint> = outcome
        .history
        .iter()
        .zip(&summary.masses_g)
        .map(|(r, &m)| crate::figures_rice::MassPoint {
            delta: r.delta,
            grams: m,
            success: r.verdict.success,
        })
        .collect();
    crate::figures_rice::write_fig5(
        &points,
        summary.threshold_g,
        summary.demo_mass_g,
        outcome.best_delta,
        &out.join("fig5.png"),
        &out.join("fig5.svg"),
    )?;
    crate::figures_rice::write_fig6(
        demo,
        &outcome.best,
        &out.join("fig6.png"),
        &out.join("fig6.svg"),
    )?;
    Ok(())
}

/// The teacher slot of a human run: never asked (the person answers).
struct NoOracle;

impl Teacher for NoOracle {
    fn judge(&mut self, _query: &psps::Query<'_>) -> Result<psps::Verdict, psps::TeacherError> {
        Err(psps::TeacherError::Failed(
            "internal: the oracle slot of a human run was asked".into(),
        ))
    }

    fn name(&self) -> String {
        "none".into()
    }
}
