//! `psps run`: the PSPS search on a scene with its oracle, writing a summary,
//! the iterations, the learned trajectory and a figure.
//!
//! Flags are parsed raw ([`RunArgs`], in [`args`]), then resolved against the
//! scene into one validated [`RunConfig`]; each task then has its own branch
//! ([`run_feeding2d_with`] for `feeding-2d`, `crate::run_rice` for
//! `rice-serving`); both write their records through [`summary`].

pub mod args;
pub mod summary;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use psps::{Feedback, IterationRecord, SearchOutcome, SmootherKind, Teacher, Trajectory};
use psps_oracles::provenance::Provenance;
use psps_sim::feeding2d::World2d;

pub use crate::recorder::{RerunTarget, DEFAULT_VIEWER_URL};
pub use crate::task::DemoSource;
pub use args::{
    flag_error, flag_of, rerun_target, urdf_override, CandidateArgs, FeedbackArg, PhysicsArgs,
    RunArgs, RunConfig, ScheduleArg, SmootherArg,
};
pub use summary::{summarize, write_records, IterationSummary, Summary};

use crate::exit::{self, bad_input, internal};
use crate::figures;
use crate::out_dir::OutDir;
use crate::scene::{self, Scene};
use crate::task::{Feeding2dTask, Overrides, Task};
use crate::teacher_cli::{make_teacher, teacher_choice, TeacherChoice};

/// The task's overrides from `psps run`'s flags (`--urdf` resolved only for a
/// rice-serving scene, so a 2D scene refuses it before reading meshes).
pub fn overrides(args: &RunArgs, scene: &Scene) -> Result<Overrides> {
    Ok(Overrides {
        demo: args.demo.clone(),
        demo_seed: args.demo_seed,
        urdf: match scene {
            Scene::RiceServing { .. } => urdf_override(&args.urdf)?,
            Scene::Feeding2d(_) => None,
        },
        physics: None,
        physics_rate_hz: args.physics.physics_rate,
        solver_iterations: args.physics.solver_iterations,
        food: None,
        threshold: args.threshold,
        seed: args.seed,
    })
}

/// The setup recorded in a replay file, filled into `o` where the flags
/// leave it open (`None`: the file records none).
fn replay_setup(
    file: &Path,
    args: &RunArgs,
    scene: &Scene,
    o: &mut Overrides,
) -> Result<Option<Provenance>> {
    let records = psps_oracles::verdicts::read_verdicts(file)
        .map_err(|e| bad_input(format!("--teacher replay:{}: {e}", file.display())))?;
    let Some(p) = crate::task::recreate::recorded(&records, file)
        .map_err(|e| bad_input(format!("--teacher replay:{}: {e}", file.display())))?
    else {
        return Ok(None);
    };
    // Before anything of the recorded setup is used: it must be this scene's kind.
    let kind = match scene {
        Scene::Feeding2d(_) => psps_sim::feeding2d::KIND,
        Scene::RiceServing { .. } => crate::scene::RICE_SERVING,
    };
    if p.kind != kind {
        return Err(bad_input(format!(
            "--teacher replay:{}: the recorded setup cannot be re-created: field `provenance.kind`: \
             the verdicts were judged on a `{}` scene ({}), this run is on a `{kind}` scene; \
             replay them with --scene {}",
            file.display(),
            p.kind,
            p.scene_file,
            p.scene_file
        )));
    }
    let r = crate::task::recreate::recreate(&p)
        .map_err(|e| bad_input(format!("--teacher replay:{}: {e}", file.display())))?;
    if args.demo.is_none() && args.demo_seed.is_none() {
        o.demo = r.overrides.demo;
        o.demo_seed = r.overrides.demo_seed;
    }
    if args.urdf.urdf.is_none() {
        if let Some(path) = r.urdf {
            o.urdf = urdf_override(&crate::bridge::UrdfArgs {
                urdf: Some(path),
                ..Default::default()
            })?;
        }
    }
    if args.physics.physics_rate.is_none() && args.physics.solver_iterations.is_none() {
        o.physics = r.overrides.physics;
    }
    o.food = r.overrides.food;
    o.threshold = o.threshold.or(r.overrides.threshold);
    o.seed = o.seed.or(r.overrides.seed);
    Ok(Some(p))
}

/// Resolves the flags against the scene's defaults and validates them; errors name the flag.
pub fn resolve(args: &RunArgs, scene: &Scene) -> Result<RunConfig> {
    let feedback = match args.feedback {
        FeedbackArg::None => Feedback::None,
        FeedbackArg::Temporal => Feedback::Temporal {
            window_s: args.feedback_window,
            gain: args.feedback_gain,
        },
    };
    let cfg = RunConfig {
        iterations: args.iterations,
        delta0: args.delta0.unwrap_or_else(|| scene.delta0()),
        growth: args.growth,
        split: args.split,
        feedback,
        smoother: args.candidate.smoother.into(),
        endpoint_weight: args.candidate.endpoint_weight,
        schedule: args.schedule.into(),
    };
    cfg.search_config().validate().map_err(flag_error)?;
    cfg.schedule()?;
    if let Some(t) = args.threshold.filter(|t| !(*t > 0.0 && *t <= 1.0)) {
        return Err(bad_input(format!(
            "--threshold: expected a fraction in (0, 1], found {t}"
        )));
    }
    crate::teacher_cli::check_teacher(
        &args.teacher,
        scene,
        args.threshold
            .unwrap_or(crate::task::rice::DEFAULT_THRESHOLD),
    )?;
    rerun_target(args, Path::new("."), true)?; // the syntax, before any work
    if args.trials == 0 {
        return Err(bad_input("--trials: expected a whole number >= 1, found 0"));
    }
    // Checked even when feedback is off, so a typo does not wait for --feedback temporal.
    Feedback::Temporal {
        window_s: args.feedback_window,
        gain: args.feedback_gain,
    }
    .validate()
    .map_err(flag_error)?;
    Ok(cfg)
}

/// `psps run`.
pub fn execute(args: &RunArgs) -> Result<u8> {
    let loc = scene::locate(&args.scene)?;
    // Before any work: a folder with results needs --overwrite.
    let out = OutDir::check(
        &args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(&loc.name)),
        args.overwrite,
    )?;
    let scene = scene::load(&loc)?;
    let cfg = resolve(args, &scene)?;
    if let Scene::Feeding2d(_) = &scene {
        if args.urdf.urdf.is_some() {
            return Err(bad_input(format!(
                "--urdf: the 2D scene {} has no robot; --urdf is for rice-serving",
                loc.name
            )));
        }
    }
    let mut o = overrides(args, &scene)?;
    // A replay re-creates the setup its verdicts were judged against (what
    // the flags leave open), and refuses a setup that differs from it.
    let recorded = match teacher_choice(&args.teacher)? {
        TeacherChoice::Replay(f) => replay_setup(&f, args, &scene, &mut o)?.map(|p| (f, p)),
        _ => None,
    };
    let task = Task::from_scene(&loc.name, scene, &o, cfg.factory())?;
    if let Some((f, p)) = &recorded {
        crate::task::recreate::check(p, task.provenance())
            .map_err(|e| bad_input(format!("--teacher replay:{}: {e}", f.display())))?;
    }
    match task {
        Task::Feeding2d(t) => execute_feeding2d(args, &t, &cfg, out),
        Task::RiceServing(t) => crate::run_rice::execute(
            args,
            &t,
            &cfg,
            out,
            &crate::run_rice::RiceOptions {
                trials: args.trials,
                skip_precheck: args.skip_precheck,
            },
        ),
    }
}

/// Runs the search on the 2D task with `teacher` (the geometric oracle, a
/// human, a replay); `observer` sees each iteration as it is judged.
pub fn run_feeding2d_with(
    demo: &Trajectory,
    cfg: &RunConfig,
    teacher: &mut dyn Teacher,
    observer: &mut dyn FnMut(&IterationRecord),
) -> Result<SearchOutcome> {
    let mut schedule = cfg.schedule_for(demo)?;
    let outcome = psps::search(demo, &cfg.search_config(), &mut schedule, teacher, observer)?;
    Ok(outcome)
}

fn execute_feeding2d(
    args: &RunArgs,
    task: &Feeding2dTask,
    cfg: &RunConfig,
    out_dir: OutDir,
) -> Result<u8> {
    let (demo, source) = (task.demo(), task.demo_source());
    let world = task.world();
    out_dir.create()?;
    let out = out_dir.path().to_path_buf();

    let oracle = task.oracle();
    println!(
        "psps run: scene {} ({}), demo {} ({} waypoints, {:.2} s)",
        task.name(),
        task.scene_file().display(),
        source.describe(),
        demo.len(),
        demo.duration()
    );
    println!(
        "  schedule delta0 = {} px, growth {}, split {}; {} iterations; smoother {}; feedback {}; endpoint weight {}",
        figures::fmt_delta(cfg.delta0),
        cfg.growth,
        cfg.split,
        cfg.iterations,
        match cfg.smoother {
            SmootherKind::Spline => "spline",
            SmootherKind::Discrete => "discrete",
        },
        match cfg.feedback {
            Feedback::None => "none".to_string(),
            Feedback::Temporal { window_s, gain } => format!("temporal (window {window_s} s, gain {gain})"),
        },
        cfg.endpoint_weight
    );
    let demo_verdict = oracle
        .verdict(demo)
        .map_err(|e| bad_input(format!("{}: {e}", source.describe())))?;
    if demo_verdict.success {
        println!("  demo: success: {}", demo_verdict.reason);
    } else {
        eprintln!(
            "warning: the demonstration itself fails the task: {}",
            demo_verdict.reason
        );
    }

    let choice = teacher_choice(&args.teacher)?;
    let target = rerun_target(args, &out, choice == TeacherChoice::Human)?;
    let rec = crate::recorder::open(&target, "psps_run")?;
    if rec.is_on() {
        rec.world_2d(world);
        rec.path_2d("demo", demo, None, [40, 40, 40])?;
        println!("  rerun: candidates logged to {}", target.describe());
    }

    let start = Instant::now();
    let n = cfg.iterations;
    let mut observer = |r: &IterationRecord| {
        if rec.is_on() {
            rec.iteration(r);
            let rgb = if r.verdict.success {
                [40, 150, 40]
            } else {
                [200, 40, 40]
            };
            let _ = rec.path_2d(
                &format!("attempts/{}", r.iteration),
                &r.candidate,
                Some(r.iteration),
                rgb,
            );
        }
        println!(
            "  iter {}/{}  delta = {:>9} px  {:<7}  cost {:.4e}  fd {:.4e}  D = {:.4e}  {:>7.3} s  {}",
            r.iteration + 1,
            n,
            figures::fmt_delta(r.delta),
            if r.verdict.success { "success" } else { "FAILURE" },
            r.cost,
            r.fd_cost,
            r.distance,
            start.elapsed().as_secs_f64(),
            r.verdict.reason
        );
    };
    let show: Option<Box<dyn psps_oracles::human::Presenter + '_>> = rec.is_on().then(|| {
        let (rec, shown_in) = (rec.as_ref(), target.describe());
        Box::new(
            move |q: &psps::Query<'_>, _s: &psps_oracles::human::CandidateSummary| {
                rec.path_2d("candidate", q.candidate, Some(q.iteration), [30, 90, 220])
                    .map_err(|e| e.to_string())?;
                Ok(vec![format!(
                    "drawn as `candidate` (blue; the demo in black) in {shown_in}"
                )])
            },
        ) as Box<dyn psps_oracles::human::Presenter + '_>
    });
    let oracle = crate::teacher_cli::model_teacher(
        &choice,
        Box::new(oracle),
        args.seed.unwrap_or(0),
        |_| Err(bad_input("--teacher fitted: needs a rice-serving scene")),
    )?;
    let mut teacher = make_teacher(&choice, oracle, show, &out, "px", |t, p| {
        task.recorder(t, p)
    })?;
    let teacher_name = teacher.name();
    let outcome = run_feeding2d_with(demo, cfg, teacher.as_mut(), &mut observer)?;
    drop(teacher);
    let wall = start.elapsed().as_secs_f64();
    rec.close()?;

    let summary = summarize(
        task.name(),
        psps_sim::feeding2d::KIND,
        task.scene_file(),
        demo,
        source,
        "px",
        task.provenance(),
        &teacher_name,
        cfg,
        &outcome,
        wall,
    );
    write_records(&out, &summary, &outcome)?;

    let xy = |t: &Trajectory| World2d::xy(t).map_err(|e| internal("drawing the figure", e));
    let attempts = outcome
        .history
        .iter()
        .map(|r| {
            Ok(figures::Attempt {
                delta: r.delta,
                path: xy(&r.candidate)?,
                success: r.verdict.success,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let demo_xy = xy(demo)?;
    let learned_xy = xy(&outcome.best)?;
    let fig = figures::Fig3 {
        world,
        demo: &demo_xy,
        attempts: &attempts,
        learned: &learned_xy,
        learned_delta: outcome.best_delta.unwrap_or(0.0),
        title: format!(
            "PSPS on {}: {} attempts from δ₀ = {} px, bracket [{}, {}] px",
            task.name(),
            attempts.len(),
            figures::fmt_delta(cfg.delta0),
            figures::fmt_delta(outcome.bracket.0),
            outcome
                .bracket
                .1
                .map_or("?".to_string(), figures::fmt_delta)
        ),
    };
    let (png, svg) = (out.join("fig3.png"), out.join("fig3.svg"));
    figures::write_fig3(&fig, &png, &svg).map_err(|e| internal("writing the figure", e))?;

    match outcome.best_delta {
        Some(d) => println!(
            "learned: delta = {} px, bracket [{}, {}] px",
            figures::fmt_delta(d),
            figures::fmt_delta(outcome.bracket.0),
            outcome
                .bracket
                .1
                .map_or("unknown".to_string(), figures::fmt_delta)
        ),
        None => println!("learned: no candidate succeeded; the learned trajectory is the demo"),
    }
    println!(
        "  fd roughness {:.4e} -> {:.4e} px²/s⁴ (ratio {}), spline roughness {:.4e} -> {:.4e} px²/s³ (ratio {})",
        summary.demo_cost,
        summary.learned_cost,
        summary.cost_ratio.map_or("inf".into(), |r| format!("{r:.1}")),
        summary.demo_spline_cost,
        summary.learned_spline_cost,
        summary.spline_cost_ratio.map_or("inf".into(), |r| format!("{r:.1}")),
    );
    if let Some(s) = &outcome.stopped {
        println!("  stopped early: {s}");
    }
    let out = out_dir.target().to_path_buf();
    out_dir.commit()?;
    println!(
        "  wrote {}/{{summary.json, iterations.csv, learned.csv, fig3.png, fig3.svg}} in {:.2} s",
        out.display(),
        wall
    );
    Ok(exit::OK)
}
