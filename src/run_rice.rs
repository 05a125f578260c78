//! `psps run` on the rice-serving scene: the bench's main job. PSPS against
//! the scale oracle in rapier3d, with progress per iteration, the paper's
//! Fig. 5 (grams against delta) and Fig. 6 (each joint, demo and learned),
//! and every rollout in `run.rrd`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use psps::{IterationRecord, SearchOutcome, Teacher, Trajectory};
use psps_oracles::human::{Presenter, RolloutPresenter};
use psps_oracles::scale::{Attempt, ScaleConfig, ScaleOracle};
use psps_sim::rice::{RiceScene, SettledScene};
use serde::Serialize;

use crate::exit::{bad_input, internal};
use crate::figures;
use crate::run::{self, DemoSource, RunArgs, RunConfig, Summary};
use crate::scene::Located;
use crate::teacher_cli;

/// The rice-serving extras of a run (`--threshold`, `--trials`, `--seed`, ...).
#[derive(Debug, Clone)]
pub struct RiceOptions {
    /// Success iff target mass >= threshold x the demo's.
    pub threshold: f64,
    /// Judgements per candidate (repeated trials with different seeds).
    pub trials: usize,
    /// Seed: 0 = the settled pile as is; otherwise the pile is perturbed by it.
    pub seed: u64,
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
    /// Seed of the pile perturbation (0: none).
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

/// Loads the demonstration of a rice-serving run: `--demo` or the scene's.
fn load_demo(args: &RunArgs, scene: &RiceScene) -> Result<(Trajectory, DemoSource)> {
    if args.demo_seed.is_some() {
        return Err(bad_input(
            "--demo-seed: only feeding-2d draws demonstrations; give rice-serving a --demo FILE",
        ));
    }
    match &args.demo {
        Some(p) => Ok((
            Trajectory::read(p)?,
            DemoSource::File {
                path: p.display().to_string(),
            },
        )),
        None => {
            let d = scene.demo().cloned().ok_or_else(|| {
                bad_input(format!(
                    "{}: the scene has no `demo`; give one with --demo FILE",
                    scene.file().display()
                ))
            })?;
            Ok((
                d,
                DemoSource::File {
                    path: scene
                        .file()
                        .parent()
                        .unwrap_or(Path::new(""))
                        .join(&scene.config().demo)
                        .display()
                        .to_string(),
                },
            ))
        }
    }
}

/// `--physics-rate`, `--solver-iterations`: the scene's physics settings
/// overridden for one command (a convergence study without editing TOML).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct PhysicsArgs {
    /// rice-serving: physics steps per second (Hz) instead of the scene's `physics.rate_hz`.
    #[arg(long, value_name = "HZ")]
    pub physics_rate: Option<f64>,
    /// rice-serving: rapier solver iterations (substeps) per step instead of the scene's
    /// `physics.solver_iterations`.
    #[arg(long, value_name = "N")]
    pub solver_iterations: Option<usize>,
}

/// Loads a rice-serving scene with `--urdf` and the physics overrides
/// applied; every error is bad input naming the file, flag or field.
pub fn load_scene(
    path: &Path,
    urdf: &crate::bridge::UrdfArgs,
    physics: &PhysicsArgs,
) -> Result<RiceScene> {
    let model = urdf.robot_model()?;
    let mut c = psps_sim::rice::SceneConfig::from_file(path)?;
    if let Some(r) = physics.physics_rate {
        c.physics.rate_hz = r;
    }
    if let Some(n) = physics.solver_iterations {
        c.physics.solver_iterations = n;
    }
    let flagged = physics.physics_rate.is_some() || physics.solver_iterations.is_some();
    RiceScene::from_config_with_robot(c, path, model).map_err(|e| {
        if flagged {
            bad_input(format!(
                "{e} (with --physics-rate / --solver-iterations applied)"
            ))
        } else {
            bad_input(e.to_string())
        }
    })
}

/// Runs PSPS on a rice-serving scene.
pub fn execute(args: &RunArgs, loc: &Located, cfg: &RunConfig, opts: &RiceOptions) -> Result<u8> {
    let scene = load_scene(&loc.path, &args.urdf, &args.physics)?;
    let (demo, source) = load_demo(args, &scene)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&loc.name));
    run::create_out_dir(&out)?;

    let c = scene.config();
    println!(
        "psps run: scene {} ({}), {}, demo {} ({} waypoints, {:.2} s)",
        loc.name,
        loc.path.display(),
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
        opts.threshold * 100.0,
        if opts.trials > 1 {
            format!("; {} trials per candidate", opts.trials)
        } else {
            String::new()
        }
    );

    let mut precheck = None;
    if opts.skip_precheck {
        println!("  pre-check of delta0 skipped (--skip-precheck)");
    } else {
        let t = Instant::now();
        // the model the rollouts use (the scene's URDF or --urdf)
        let model = scene
            .robot_model()
            .ok_or_else(|| internal("pre-check", anyhow::anyhow!("the scene has no robot")))?;
        let pc = psps_oracles::precheck::Prechecker::new(
            model,
            scene.geometry(),
            &demo,
            &psps_oracles::precheck::PrecheckLimits::default(),
        )
        .map_err(|e| bad_input(format!("pre-check: {e}")))?;
        // The run's own factory: the pre-checked candidate is the one executed first.
        let cand = cfg
            .factory()
            .candidate(&demo, cfg.delta0)
            .map_err(|e| internal("pre-check: computing the delta0 candidate", e))?;
        let report = pc
            .check(&cand)
            .map_err(|e| bad_input(format!("pre-check: {e}")))?;
        precheck = Some(PrecheckSummary {
            delta: cfg.delta0,
            candidate_id: report.candidate_id.clone(),
            safe: report.safe,
        });
        if !report.safe {
            eprintln!(
                "pre-check of the delta0 = {} rad candidate FAILED: not running it (use --skip-precheck to run anyway; `psps precheck --scene {} --delta {}{}` for the report):",
                cfg.delta0,
                loc.name,
                cfg.delta0,
                args.candidate.flags()
            );
            for l in report.lines() {
                eprintln!("  {l}");
            }
            return Ok(crate::exit::FAILURE);
        }
        println!(
            "  pre-check of the delta0 = {} rad candidate: safe ({:.2} s)",
            figures::fmt_delta(cfg.delta0),
            t.elapsed().as_secs_f64()
        );
    }

    let t_settle = Instant::now();
    let settled: SettledScene = scene.settle(0);
    let settle_wall = t_settle.elapsed().as_secs_f64();
    println!(
        "  settled the pile in {:.2} s wall ({:.2} s simulated{})",
        settle_wall,
        settled.report.sim_time_s,
        if settled.report.settled {
            ""
        } else {
            ", hit the cap before every grain slept"
        }
    );

    let choice = teacher_cli::teacher_choice(&args.teacher)?;
    let human = choice == teacher_cli::TeacherChoice::Human;
    if human && opts.trials > 1 {
        eprintln!(
            "note: --trials {} is for the oracle; a person answers each candidate once (one rollout shown)",
            opts.trials
        );
    }
    let target = run::rerun_target(args, &out, true)?;
    #[cfg(feature = "rerun")]
    let rec = crate::rrd::open_target(&target, "psps_run")?;
    if target != run::RerunTarget::Off {
        println!("  rerun: every rollout logged to {}", target.describe());
    } else if human {
        eprintln!(
            "note: --rerun off: no rollout is shown to you, only each candidate as CSV under {}",
            out.join("candidates").display()
        );
    }

    let start = Instant::now();
    let progress = move |a: &Attempt, _r: &psps_sim::rice::RolloutRecord| {
        let what = match a.iteration {
            None => "demo".to_string(),
            Some(i) => format!("iter {}/{}", i + 1, cfg.iterations),
        };
        if human && a.iteration.is_some() {
            // the person's answer must be their own: no mass, no verdict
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
    };
    let perturb = (opts.seed != 0).then_some(opts.seed);
    let oracle = ScaleOracle::with_settled(
        settled,
        demo.clone(),
        ScaleConfig {
            threshold: opts.threshold,
            pile_seed: 0,
            perturb_seed: perturb,
        },
    )
    .map_err(|e| bad_input(e.to_string()))?
    .with_hook(Box::new(progress));
    #[cfg(feature = "rerun")]
    let oracle = match &rec {
        Some(r) => oracle.with_rerun(r),
        None => oracle,
    };
    let mut oracle = oracle;
    let demo_mass = oracle
        .demo_mass_g(perturb)
        .map_err(|e| bad_input(format!("{}: {e}", source.describe())))?;

    let mut schedule = cfg.schedule()?;
    let simulated = matches!(choice, teacher_cli::TeacherChoice::Model(_));
    let mut iter_log = |r: &IterationRecord| {
        #[cfg(feature = "rerun")]
        if let Some(rec) = &rec {
            crate::rrd::log_iteration(rec, r);
        }
        // The lines above are the oracle's; a simulated person may answer otherwise.
        if simulated {
            println!(
                "  iter {}/{}  the teacher says {}: {}",
                r.iteration + 1,
                cfg.iterations,
                if r.verdict.success {
                    "success"
                } else {
                    "FAILURE"
                },
                r.verdict.reason
            );
        }
    };
    // A person watches each candidate's rollout (one, whatever --trials) in
    // the recording; the oracle judges with --trials rollouts.
    let (judged, show): (Box<dyn Teacher + '_>, Option<Box<dyn Presenter + '_>>) = if human {
        let show = (target != run::RerunTarget::Off).then(|| {
            Box::new(RolloutPresenter::new(
                Box::new(&mut oracle),
                target.describe(),
            )) as Box<dyn Presenter + '_>
        });
        (Box::new(NoOracle), show)
    } else {
        // fitted:FILE re-judges on a copy of the run's pile, apart from the run's attempts
        let pile = teacher_cli::is_fitted(&choice).then(|| oracle.settled().clone());
        let config = *oracle.config();
        let fitted = |f: &Path| {
            teacher_cli::fit_verdict_file(
                f,
                || teacher_cli::rice_rejudger(pile, &demo, config),
                &loc.name,
                &out,
            )
        };
        let model = teacher_cli::model_teacher(&choice, Box::new(&mut oracle), opts.seed, fitted)?;
        (
            psps::with_trials(model, opts.trials, opts.seed).map_err(run::flag_error)?,
            None,
        )
    };
    let mut teacher = teacher_cli::make_teacher(&choice, judged, show, &out, &loc.name, "rad")?;
    let teacher_name = teacher.name();
    let outcome: SearchOutcome = psps::search(
        &demo,
        &cfg.search_config(),
        &mut schedule,
        teacher.as_mut(),
        &mut iter_log,
    )?;
    drop(teacher);
    let wall = start.elapsed().as_secs_f64();

    let base = run::summarize(
        &loc.name,
        crate::scene::RICE_SERVING,
        &loc.path,
        &demo,
        source,
        "rad",
        &teacher_name,
        cfg,
        &outcome,
        wall + settle_wall,
    );
    let attempts = oracle.attempts().to_vec();
    // A human's verdicts carry no masses: take them from the rollout the
    // person watched (same candidate, same iteration), if there was one.
    let watched = |r: &IterationRecord, key: &str| {
        let id = r.candidate.content_hash();
        attempts
            .iter()
            .rev()
            .find(|a| a.iteration == Some(r.iteration) && a.candidate_id == id)
            .map(|a| match key {
                "scale_reading_g" => a.summary.scale_target_g,
                _ => a.summary.target_mass_g,
            })
    };
    let mass_of = |r: &IterationRecord, key: &str| {
        measured(r, key)
            .or_else(|| watched(r, key))
            .unwrap_or(f64::NAN)
    };
    let masses: Vec<f64> = outcome
        .history
        .iter()
        .map(|r| mass_of(r, "target_mass_g"))
        .collect();
    let readings: Vec<f64> = outcome
        .history
        .iter()
        .map(|r| mass_of(r, "scale_reading_g"))
        .collect();
    let learned_mass = outcome
        .best_record()
        .map_or(demo_mass, |r| mass_of(r, "target_mass_g"));
    let (sim_s, wall_s) = attempts.iter().fold((0.0, 0.0), |(a, b), x| {
        (a + x.summary.sim_time_s, b + x.summary.wall_time_s)
    });
    let summary = RiceSummary {
        base,
        urdf: match &args.urdf.urdf {
            Some(p) => p.display().to_string(),
            None => scene
                .file()
                .parent()
                .unwrap_or(Path::new(""))
                .join(&scene.config().urdf)
                .display()
                .to_string(),
        },
        demo_mass_g: demo_mass,
        threshold_g: opts.threshold * demo_mass,
        threshold: opts.threshold,
        masses_g: masses.clone(),
        scale_readings_g: readings,
        learned_mass_g: learned_mass,
        particles: scene.config().particles.count,
        total_mass_g: scene.total_mass_g(),
        seed: opts.seed,
        trials: opts.trials,
        rollouts: attempts,
        precheck,
        settle_wall_time_s: settle_wall,
        realtime_factor: if wall_s > 0.0 { sim_s / wall_s } else { 0.0 },
    };
    write_outputs(&out, &summary, &outcome, &demo)?;
    drop(oracle);
    #[cfg(feature = "rerun")]
    if let Some(r) = rec {
        crate::rrd::close_target(r, &target)?;
    }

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
    println!("  wrote {}", out.display());
    Ok(crate::exit::OK)
}

/// A verdict's measurement `key`: the mean over trials (`<key>_mean`, set by
/// repeated trials) when present, else the single value.
fn measured(r: &IterationRecord, key: &str) -> Option<f64> {
    let m = &r.verdict.measurements;
    m.get(&format!("{key}_mean"))
        .or_else(|| m.get(key))
        .copied()
}

fn write_outputs(
    out: &Path,
    summary: &RiceSummary,
    outcome: &SearchOutcome,
    demo: &Trajectory,
) -> Result<()> {
    run::write_records(out, &summary.base, outcome)?;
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

/// Settled piles, by scene file and food, shared by the runs of a sweep
/// (settling is the expensive part; each rollout restores a clone).
static SETTLED: std::sync::OnceLock<
    std::sync::Mutex<std::collections::BTreeMap<String, SettledScene>>,
> = std::sync::OnceLock::new();

fn settled_for(path: &Path, food: Option<&str>) -> std::result::Result<SettledScene, String> {
    let key = format!("{}|{}", path.display(), food.unwrap_or(""));
    let cache = SETTLED.get_or_init(Default::default);
    if let Some(s) = cache
        .lock()
        .map_err(|_| "settled-pile cache poisoned".to_string())?
        .get(&key)
    {
        return Ok(s.clone());
    }
    let mut cfg = psps_sim::rice::SceneConfig::from_file(path).map_err(|e| e.to_string())?;
    if let Some(f) = food {
        cfg.food = f.to_string();
        cfg.validate(path).map_err(|e| e.to_string())?;
    }
    let scene = RiceScene::from_config(cfg, path).map_err(|e| e.to_string())?;
    let settled = scene.settle(0);
    cache
        .lock()
        .map_err(|_| "settled-pile cache poisoned".to_string())?
        .insert(key, settled.clone());
    Ok(settled)
}

/// The demonstration and the scale oracle of a headless rice-serving job (a
/// sweep run, a scan's rollout): the scene's demo, the pile settled once per
/// process and perturbed by `seed` (0: as settled), the demo's mass on it
/// already measured. The seam `psps scan` shares with the sweep until the
/// task object owns this.
pub fn sweep_oracle(
    path: &Path,
    food: Option<&str>,
    threshold: f64,
    seed: u64,
) -> std::result::Result<(Trajectory, ScaleOracle<'static>), String> {
    let settled = settled_for(path, food)?;
    let demo = settled
        .scene()
        .demo()
        .cloned()
        .ok_or_else(|| format!("{}: the scene has no `demo`", path.display()))?;
    let perturb = (seed != 0).then_some(seed);
    let mut oracle = ScaleOracle::with_settled(
        settled,
        demo.clone(),
        ScaleConfig {
            threshold,
            pile_seed: 0,
            perturb_seed: perturb,
        },
    )
    .map_err(|e| e.to_string())?;
    oracle.demo_mass_g(perturb).map_err(|e| e.to_string())?;
    Ok((demo, oracle))
}

/// One sweep run on a rice-serving scene: the scene's demonstration, the
/// pile perturbed by the run's seed (0: as settled), the scale oracle.
pub fn sweep_run(
    loc: &Located,
    spec: &crate::sweep::RunSpec,
    cfg: &psps::SearchConfig,
    delta0: f64,
) -> std::result::Result<crate::sweep::RunOutcome, String> {
    let (demo, mut oracle) = sweep_oracle(
        &loc.path,
        spec.food.as_deref(),
        spec.threshold_or_default(),
        spec.seed,
    )?;
    let mut schedule = crate::sweep::exec::schedule_for(spec, delta0, &demo, cfg)?;
    let (outcome, truly) =
        crate::sweep::teacher::judged_search(spec, &demo, cfg, schedule.as_mut(), &mut oracle)?;
    let mass = outcome
        .best_record()
        .and_then(|r| measured(r, "target_mass_g"))
        .or_else(|| oracle.attempts().first().map(|a| a.summary.target_mass_g));
    Ok(crate::sweep::RunOutcome {
        true_success: truly,
        ..crate::sweep::exec::outcome_row(&outcome, mass)
    })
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
