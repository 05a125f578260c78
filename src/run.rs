//! `psps run`: the PSPS search on a scene with its oracle, writing a summary,
//! the iterations, the learned trajectory and a figure.
//!
//! Flags are parsed raw ([`RunArgs`]), then resolved against the scene into
//! one validated [`RunConfig`]; each task then has its own branch
//! ([`run_feeding2d_with`] for `feeding-2d`, `crate::run_rice` for
//! `rice-serving`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use clap::{Args, ValueEnum};
use psps::{
    CandidateFactory, Feedback, IterationRecord, PaperSchedule, Schedule, SearchConfig,
    SearchOutcome, SmootherKind, Teacher, Trajectory,
};
use psps_oracles::provenance::Provenance;
use psps_sim::feeding2d::World2d;
use serde::Serialize;

use crate::exit::{self, bad_input, internal};
use crate::figures;
use crate::out_dir::OutDir;
use crate::scene::{self, Scene};
pub use crate::task::DemoSource;
use crate::task::{Feeding2dTask, Overrides, Task};
use crate::teacher_cli::{make_teacher, teacher_choice, TeacherChoice};

/// Which inner-step minimizer (`--smoother`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SmootherArg {
    /// Natural cubic smoothing spline (MATLAB `spaps`, the paper's).
    Spline,
    /// Whittaker smoother: exact minimizer of the finite-difference roughness.
    Discrete,
}

impl From<SmootherArg> for SmootherKind {
    fn from(s: SmootherArg) -> Self {
        match s {
            SmootherArg::Spline => SmootherKind::Spline,
            SmootherArg::Discrete => SmootherKind::Discrete,
        }
    }
}

/// Whether to use the teacher's failure times (`--feedback`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FeedbackArg {
    /// Ignore them (the paper's finding: not needed).
    None,
    /// Raise the distance weights near each failure time (see --feedback-window, --feedback-gain).
    Temporal,
}

/// `psps run`'s flags, as typed.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// Scene: a name in scenes/ (rice-serving, feeding-2d) or a path to a scene file.
    #[arg(long, default_value = "rice-serving", value_name = "NAME|PATH")]
    pub scene: String,

    /// Demonstration file (CSV `t,<channels>` or .json) [default: the scene's bundled demo].
    #[arg(long, value_name = "FILE", conflicts_with = "demo_seed")]
    pub demo: Option<PathBuf>,

    /// Instead of a file, draw a fresh demonstration from the scene's generator with this seed
    /// (feeding-2d only).
    #[arg(long, value_name = "SEED")]
    pub demo_seed: Option<u64>,

    /// Number of teacher queries N (>= 1).
    #[arg(long, default_value_t = psps::search::DEFAULT_ITERATIONS, value_name = "N")]
    pub iterations: usize,

    /// Initial delta, the RMS deviation per waypoint of the first candidate (px for feeding-2d,
    /// rad for rice-serving; > 0) [default: the scene's `delta0`: 5 px for feeding-2d, 0.1 rad
    /// for rice-serving].
    #[arg(long, value_name = "DELTA")]
    pub delta0: Option<f64>,

    /// Factor delta grows by after each success while no failure is known (> 1).
    #[arg(long, default_value_t = psps::schedule::DEFAULT_GROWTH)]
    pub growth: f64,

    /// Where in the bracket [lo, hi] the next delta goes once a failure is known (in (0, 1); 0.5 =
    /// bisection).
    #[arg(long, default_value_t = psps::schedule::DEFAULT_SPLIT)]
    pub split: f64,

    /// Use the teacher's failure times to keep later candidates closer to the demo there.
    #[arg(long, value_enum, default_value_t = FeedbackArg::None)]
    pub feedback: FeedbackArg,

    /// Temporal feedback: half-width of the window around a failure time (s, >= 0).
    #[arg(long, default_value_t = psps::feedback::DEFAULT_WINDOW_S, value_name = "SECONDS")]
    pub feedback_window: f64,

    /// Temporal feedback: factor on the distance weights inside the window (>= 1).
    #[arg(long, default_value_t = psps::feedback::DEFAULT_GAIN, value_name = "GAIN")]
    pub feedback_gain: f64,

    /// How candidates are made (`--smoother`, `--endpoint-weight`).
    #[command(flatten)]
    pub candidate: CandidateArgs,

    /// Output folder [default: out/<scene name>/]. The run writes into a staging folder beside it
    /// and moves it into place only when it succeeds: a failed run leaves earlier results as they
    /// were. A folder that already holds results needs --overwrite.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    /// Replace the results in a non-empty --out (only once the new run has succeeded).
    #[arg(long)]
    pub overwrite: bool,

    /// rice-serving: success iff the target bowl holds at least this fraction of the demo's mass
    /// (in (0, 1]; the paper's 50%) [default: 0.5; with --teacher replay:FILE, the recorded one].
    #[arg(long, value_name = "FRACTION")]
    pub threshold: Option<f64>,

    /// Judge each candidate K times with different seeds (repeated trials; success by a 50%
    /// quorum, the success rate recorded).
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub trials: usize,

    /// rice-serving: seed of the pile perturbation (0 = the settled pile as is); with --trials,
    /// the base of the trial seeds Both scenes: the seed of a simulated teacher's draws
    /// [default: 0; with --teacher replay:FILE, the recorded one].
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,

    /// Where the rerun recording goes: `file` (the default: <out>/run.rrd; rice-serving logs every
    /// rollout, feeding-2d logs the candidates only with --teacher human), `FILE.rrd`, `connect`
    /// (live to a running viewer at rerun+http://127.0.0.1:9876/proxy: start one with `rerun`),
    /// `connect=URL`, or `off`.
    #[arg(
        long,
        default_value = "file",
        value_name = "file|FILE.rrd|connect[=URL]|off"
    )]
    pub rerun: String,

    /// The same as --rerun off.
    #[arg(long)]
    pub no_rerun: bool,

    /// Who judges: `oracle` (the scene's automated teacher), `human` (you, at the terminal: one
    /// line per candidate, `y`, `n` or `n 2.5 4.0` with failure times), or `replay:FILE` (the
    /// verdicts recorded in a verdicts.jsonl; fails loudly on a candidate it does not hold), or a
    /// simulated person judging through the oracle, seeded by --seed: `noisy:sigma=S` (threshold
    /// x (1 + N(0, S)) per query), `flip:p=P` (the answer flipped with probability P), `strict:f=F`
    /// / `lenient:f=F` (another threshold fraction), `myopic` (judges the mass scooped, not
    /// delivered), `fitted:FILE` (a logistic curve fitted to a person's verdicts.jsonl); all
    /// but flip need rice-serving. Every verdict is recorded to <out>/verdicts.jsonl.
    #[arg(
        long,
        default_value = "oracle",
        value_name = "oracle|human|replay:FILE|noisy:sigma=S|flip:p=P|strict:f=F|lenient:f=F|myopic|fitted:FILE"
    )]
    pub teacher: String,

    /// rice-serving: skip the safety pre-check of the delta0 candidate (see `psps precheck`)
    /// that otherwise runs before the first attempt and stops the run if it fails.
    #[arg(long)]
    pub skip_precheck: bool,

    /// rice-serving: bring your own URDF (instead of the scene's).
    #[command(flatten)]
    pub urdf: crate::bridge::UrdfArgs,

    #[command(flatten)]
    pub physics: crate::run_rice::PhysicsArgs,
}

/// `--smoother`, `--endpoint-weight`: how the candidates are made from the
/// demonstration (the task's one candidate factory, shared by the search and
/// the pre-check).
#[derive(Debug, Clone, Copy, Args)]
pub struct CandidateArgs {
    /// Inner-step minimizer.
    #[arg(long, value_enum, default_value_t = SmootherArg::Spline)]
    pub smoother: SmootherArg,

    /// Weight of the first and last waypoint in the distance D (> 0; the paper's 1000 pins start
    /// and end).
    #[arg(long, default_value_t = psps::distance::DEFAULT_ENDPOINT_WEIGHT, value_name = "W")]
    pub endpoint_weight: f64,
}

impl CandidateArgs {
    /// The candidate factory; a bad `--endpoint-weight` is bad input naming the flag.
    pub fn factory(&self) -> Result<CandidateFactory> {
        CandidateFactory::new(
            self.smoother.into(),
            psps::DistanceConfig {
                endpoint_weight: self.endpoint_weight,
                ..psps::DistanceConfig::default()
            },
        )
        .map_err(flag_error)
    }

    /// The flags that reproduce this factory, for messages (empty for the defaults).
    pub fn flags(&self) -> String {
        let mut f = String::new();
        if self.smoother != SmootherArg::Spline {
            f.push_str(" --smoother discrete");
        }
        if self.endpoint_weight != psps::distance::DEFAULT_ENDPOINT_WEIGHT {
            f.push_str(&format!(" --endpoint-weight {}", self.endpoint_weight));
        }
        f
    }
}

/// A validated run configuration (units of delta: the scene's, px or rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunConfig {
    /// Teacher queries N.
    pub iterations: usize,
    /// Initial delta (px or rad).
    pub delta0: f64,
    /// Growth factor while no failure is known.
    pub growth: f64,
    /// Split ratio of the bracket once a failure is known.
    pub split: f64,
    /// Reaction to failure times.
    pub feedback: Feedback,
    /// Inner-step minimizer.
    pub smoother: SmootherKind,
    /// Weight of the first and last waypoint in D.
    pub endpoint_weight: f64,
}

impl RunConfig {
    /// The candidate factory: the smoother and the distance weights.
    pub fn factory(&self) -> CandidateFactory {
        CandidateFactory {
            smoother: self.smoother,
            distance: psps::DistanceConfig {
                endpoint_weight: self.endpoint_weight,
                ..psps::DistanceConfig::default()
            },
        }
    }

    /// The search configuration (its candidates from [`Self::factory`]).
    pub fn search_config(&self) -> SearchConfig {
        let f = self.factory();
        SearchConfig {
            iterations: self.iterations,
            smoother: f.smoother,
            distance: f.distance,
            feedback: self.feedback,
        }
    }

    /// The paper's schedule with these parameters.
    pub fn schedule(&self) -> Result<PaperSchedule> {
        PaperSchedule::new(self.delta0, self.growth, self.split).map_err(flag_error)
    }
}

/// The flag a psps configuration parameter comes from.
pub fn flag_of(parameter: &str) -> String {
    match parameter {
        "endpoint_weight" => "--endpoint-weight".into(),
        "window_s" => "--feedback-window".into(),
        "gain" => "--feedback-gain".into(),
        p => format!("--{}", p.replace('_', "-")),
    }
}

/// A psps `ConfigError` as bad input naming the flag.
pub fn flag_error(e: psps::ConfigError) -> anyhow::Error {
    bad_input(format!("{}: {}", flag_of(e.parameter), e.message))
}

pub use crate::recorder::{RerunTarget, DEFAULT_VIEWER_URL};

/// Parses `--rerun` (and `--no-rerun`); `file` means `<out>/run.rrd`, and only
/// if `file_by_default` (a plain `file` is otherwise `off`, so feeding-2d runs
/// by the oracle write no recording unless asked for a path or a viewer).
pub fn rerun_target(args: &RunArgs, out: &Path, file_by_default: bool) -> Result<RerunTarget> {
    let v = args.rerun.trim();
    if args.no_rerun {
        if v != "file" && v != "off" {
            return Err(bad_input(format!(
                "--no-rerun and --rerun {v} contradict each other: give one"
            )));
        }
        return Ok(RerunTarget::Off);
    }
    let t = match v {
        "off" | "none" => RerunTarget::Off,
        "file" if file_by_default => RerunTarget::File(out.join("run.rrd")),
        "file" => RerunTarget::Off,
        "connect" => RerunTarget::Connect(DEFAULT_VIEWER_URL.into()),
        _ => match v.strip_prefix("connect=") {
            Some(u) if !u.is_empty() => RerunTarget::Connect(u.to_string()),
            Some(_) => {
                return Err(bad_input(
                    "--rerun connect=: expected a URL after `=`, e.g. connect=rerun+http://127.0.0.1:9876/proxy",
                ))
            }
            None if v.ends_with(".rrd") => {
                crate::exit::check_output_file("--rerun", Path::new(v))?;
                RerunTarget::File(PathBuf::from(v))
            }
            None => {
                return Err(bad_input(format!(
                    "--rerun: expected `file`, a path ending in .rrd, `connect`, `connect=URL` or `off`, found `{v}`"
                )))
            }
        },
    };
    crate::recorder::available(t, v != "file")
}

/// The task's overrides from `psps run`'s flags (`--urdf` resolved only for a
/// rice-serving scene, so a 2D scene refuses it before reading meshes).
pub fn overrides(args: &RunArgs, scene: &Scene) -> Result<Overrides> {
    Ok(Overrides {
        demo: args.demo.clone(),
        demo_seed: args.demo_seed,
        urdf: match scene {
            Scene::RiceServing { .. } => crate::run_rice::urdf_override(&args.urdf)?,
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
            o.urdf = crate::run_rice::urdf_override(&crate::bridge::UrdfArgs {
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
    let mut schedule = cfg.schedule()?;
    let outcome = psps::search(demo, &cfg.search_config(), &mut schedule, teacher, observer)?;
    Ok(outcome)
}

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
    let schedule = cfg.schedule().map(|s| s.name()).unwrap_or_default();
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
