//! `psps run`'s flags as typed ([`RunArgs`]) and the validated
//! configuration they resolve to ([`RunConfig`]), with the flag parsers the
//! other commands share (`--smoother`, `--endpoint-weight`, `--rerun`,
//! `--physics-rate`, `--urdf`). A leaf of the command modules: the commands
//! use it, it uses none of them.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Args, ValueEnum};
use psps::{
    CandidateFactory, Feedback, PaperSchedule, Schedule, SearchConfig, SmootherKind, Trajectory,
};
use serde::Serialize;

use crate::exit::bad_input;
use crate::recorder::{RerunTarget, DEFAULT_VIEWER_URL};
use crate::task::UrdfOverride;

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

/// Which schedule picks the deltas (`--schedule`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScheduleArg {
    /// The paper's Algorithm 1: delta0, times --growth until the first failure, then the bracket
    /// split at --split.
    Paper,
    /// Probabilistic bisection (Waeber, Frazier and Henderson 2013) for a teacher right 90% of
    /// the time, over [0, the straight line's delta], first asking delta0.
    Pbisect,
    /// The paper's, each delta asked until 2 of 3 answers agree (Feige et al. 1994); the search
    /// learns the last decided success.
    Majority,
}

impl From<ScheduleArg> for psps::BuiltinSchedule {
    fn from(s: ScheduleArg) -> Self {
        match s {
            ScheduleArg::Paper => psps::BuiltinSchedule::Paper,
            ScheduleArg::Pbisect => psps::BuiltinSchedule::Pbisect,
            ScheduleArg::Majority => psps::BuiltinSchedule::Majority,
        }
    }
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

    /// How the deltas are chosen.
    #[arg(long, value_enum, default_value_t = ScheduleArg::Paper)]
    pub schedule: ScheduleArg,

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

    /// rice-serving: the pile seed (0 = the scene's settled pile; K: pile K, poured from seed K
    /// or pile 0 perturbed, as the scene's `settle.seeds` says); with --trials, the base of the
    /// trial seeds. Both scenes: the seed of a simulated teacher's draws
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
    pub physics: PhysicsArgs,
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
    /// The schedule (recorded only when not the paper's, so a default run's summary is as before).
    #[serde(skip_serializing_if = "psps::BuiltinSchedule::is_paper")]
    pub schedule: psps::BuiltinSchedule,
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

    /// The schedule `--schedule` names, with these parameters, for `demo`.
    pub fn schedule_for(&self, demo: &Trajectory) -> Result<Box<dyn Schedule + Send>> {
        self.schedule
            .build(self.delta0, self.growth, self.split, &self.factory(), demo)
            .map_err(flag_error)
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

/// `--urdf` as a task override: the model with its meshes resolved and the
/// spoon mount added (warnings on stderr); `None` without `--urdf`.
pub fn urdf_override(urdf: &crate::bridge::UrdfArgs) -> Result<Option<UrdfOverride>> {
    Ok(urdf
        .urdf
        .clone()
        .zip(urdf.robot_model()?)
        .map(|(path, model)| UrdfOverride { path, model }))
}
