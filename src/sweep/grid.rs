//! Sweep grids: the parameter lists a researcher wants to compare, their cross
//! product as runs with stable ids, and shards of it.
//!
//! A grid comes from a TOML file (`--grid FILE`) or from flags; a key given in
//! both is an error (it would be silently ambiguous otherwise). Every key takes
//! one value or a list; `seeds` also takes a half-open range `"A..B"`.
//!
//! ```toml
//! scene = "feeding-2d"            # or a list, or a path to a scene file
//! schedule = ["paper", "pbisect", "majority"] # the paper's doubling + bisection; probabilistic
//!                                 # bisection; the paper's with each delta decided by 2 of 3 votes
//! delta0 = [2.5, 5, 10]           # omit for the scene's default
//! growth = [2, 3]
//! split = 0.5
//! iterations = 6
//! feedback = ["none", "temporal"]
//! trials = 1
//! smoother = "spline"
//! food = "rice"                   # rice-serving only
//! threshold = [0.3, 0.5]          # rice-serving only: the scale oracle's fraction of the demo's mass
//! teacher = ["oracle", "noisy:sigma=0.1", "flip:p=0.1"]  # the oracle or simulated people
//! seeds = "0..16"                 # 16 seeds, 0 to 15
//! truth_deltas = "0.08..0.11:0.005"  # settings, not axes: score each run against the
//! truth_seeds = 4                    # scan of its setup (psps scan), cached in <out>/truth/
//! ```
//!
//! The text values are typed ([`ScheduleKind`], [`FeedbackKind`],
//! [`SmootherKind`]) when the grid is read: a typo is an error naming the key,
//! never a silent fallback to a default.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use psps::SmootherKind;
use serde::{Deserialize, Serialize};

/// The schedule of a sweep run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScheduleKind {
    /// The paper's Algorithm 1: doubling, then bisection.
    Paper,
    /// Probabilistic bisection.
    Pbisect,
    /// Majority bisection: the paper's, each delta asked until 2 of 3 answers agree.
    Majority,
}

/// The feedback of a sweep run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FeedbackKind {
    /// None: the weights stay as they are.
    None,
    /// Temporal feedback with its default window and gain.
    Temporal,
}

/// The grid's names of a typed value, for parsing and for the canonical text
/// (which the run ids hash: these names must never change).
pub trait Named: Copy + PartialEq + 'static {
    /// Each variant and its name.
    const NAMES: &'static [(&'static str, Self)];
    /// This variant's name.
    fn name(self) -> &'static str {
        Self::NAMES
            .iter()
            .find(|(_, v)| *v == self)
            .map(|(n, _)| *n)
            .expect("every variant is named")
    }
}

impl Named for ScheduleKind {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("paper", ScheduleKind::Paper),
        ("pbisect", ScheduleKind::Pbisect),
        ("majority", ScheduleKind::Majority),
    ];
}

impl Named for FeedbackKind {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("none", FeedbackKind::None),
        ("temporal", FeedbackKind::Temporal),
    ];
}

impl Named for SmootherKind {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("spline", SmootherKind::Spline),
        ("discrete", SmootherKind::Discrete),
    ];
}

impl fmt::Display for ScheduleKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for FeedbackKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The scale oracle's threshold when a run gives none (`psps run`'s default).
pub const DEFAULT_THRESHOLD: f64 = 0.5;

/// Why a grid or a shard spec is not usable. Each names the key or flag.
#[derive(Debug, thiserror::Error)]
pub enum GridError {
    /// A value that does not parse or is out of range.
    #[error("{key}: {message}")]
    Value {
        /// The grid key or flag (e.g. `--growth`, `grid.toml: growth`).
        key: String,
        /// What was expected.
        message: String,
    },
    /// The grid has no runs.
    #[error("the grid is empty: {0}")]
    Empty(String),
    /// The grid has more runs than [`MAX_RUNS`].
    #[error("{0}")]
    TooLarge(String),
    /// The TOML does not parse.
    #[error("{file}: {message}")]
    Toml {
        /// The grid file.
        file: String,
        /// toml's message, with line and column.
        message: String,
    },
}

fn value_err(key: &str, message: impl Into<String>) -> GridError {
    GridError::Value {
        key: key.to_string(),
        message: message.into(),
    }
}

/// One run of a sweep: every parameter fixed. `delta0 = None` means the
/// scene's default; `food = None` the scene's default food.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Scene name or path.
    pub scene: String,
    /// `paper` (doubling then bisection), `pbisect` (probabilistic bisection)
    /// or `majority` (majority bisection, for noisy teachers).
    pub schedule: ScheduleKind,
    /// First delta (rad or px), or the scene's default.
    pub delta0: Option<f64>,
    /// Growth factor while no failure is known.
    pub growth: f64,
    /// Split ratio of the bisection (0.5 = midpoint).
    pub split: f64,
    /// Learning steps (teacher queries).
    pub iterations: usize,
    /// `none` or `temporal`.
    pub feedback: FeedbackKind,
    /// Judgements per candidate (repeated trials); 1 = a single judgement.
    pub trials: usize,
    /// `spline` or `discrete`.
    pub smoother: SmootherKind,
    /// Food preset (rice-serving), or the scene's default.
    pub food: Option<String>,
    /// The scale oracle's threshold, a fraction of the demo's mass in (0, 1]
    /// (rice-serving), or [`DEFAULT_THRESHOLD`]. Absent from the JSON and the
    /// canonical text when not given, so the rows and ids of grids without
    /// it are those of the sweeps before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// The teacher: `None` for the scene's oracle, else a simulated person
    /// wrapping it (`noisy:sigma=S`, `flip:p=P`, `strict:f=F`, `lenient:f=F`,
    /// `myopic`, `fitted:FILE`; `psps_oracles::teachers`). Absent from the
    /// JSON and the canonical text for the oracle, so the oracle's runs keep
    /// the ids of grids without a teacher axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher: Option<String>,
    /// Seed: a fresh demonstration on feeding-2d, a pile of its own on rice-serving.
    pub seed: u64,
}

impl RunSpec {
    /// The canonical text of every parameter but the seed, in a fixed order:
    /// the schedule key that `psps merge` groups seeds by.
    pub fn schedule_key(&self) -> String {
        let d0 = self.delta0.map_or("default".to_string(), |d| d.to_string());
        let food = self.food.clone().unwrap_or_else(|| "default".into());
        let threshold = self
            .threshold
            .map_or(String::new(), |t| format!(";threshold={t}"));
        let teacher = self
            .teacher
            .as_ref()
            .map_or(String::new(), |t| format!(";teacher={t}"));
        format!(
            "scene={};schedule={};delta0={};growth={};split={};iterations={};feedback={};trials={};smoother={};food={}{}{}",
            self.scene,
            self.schedule,
            d0,
            self.growth,
            self.split,
            self.iterations,
            self.feedback,
            self.trials,
            self.smoother.name(),
            food,
            threshold,
            teacher
        )
    }

    /// The scale oracle's threshold of this run (fraction of the demo's mass).
    pub fn threshold_or_default(&self) -> f64 {
        self.threshold.unwrap_or(DEFAULT_THRESHOLD)
    }

    /// The canonical text of every parameter (the schedule key and the seed).
    pub fn canonical(&self) -> String {
        format!("{};seed={}", self.schedule_key(), self.seed)
    }

    /// The run's stable id: FNV-1a 64 of [`RunSpec::canonical`], 16 hex digits.
    /// It depends only on the parameters, never on the machine or the order.
    pub fn id(&self) -> String {
        format!("{:016x}", fnv1a(self.canonical().as_bytes()))
    }
}

/// FNV-1a, 64 bit: a fixed, documented hash (stable across machines and Rust
/// versions, unlike `std`'s `DefaultHasher`).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Parses `--deltas`: `A..B:STEP` (inclusive of B within a millionth of a
/// step) or a comma list; positive, sorted, no repeats. Values are rounded
/// to 12 significant decimals so `0.02 + 3 x 0.005` is `0.035`.
pub fn parse_deltas(text: &str) -> std::result::Result<Vec<f64>, String> {
    let num = |s: &str| -> std::result::Result<f64, String> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{s}` is not a finite number"))
    };
    let round = |x: f64| (x * 1e12).round() / 1e12;
    let mut d: Vec<f64> = if let Some((range, step)) = text.split_once(':') {
        let (a, b) = range
            .split_once("..")
            .ok_or_else(|| format!("`{text}`: expected A..B:STEP, e.g. 0.02..0.2:0.005"))?;
        let (a, b, step) = (num(a)?, num(b)?, num(step)?);
        if step <= 0.0 {
            return Err(format!("`{text}`: the step must be > 0"));
        }
        if b < a {
            return Err(format!("`{text}`: B must be at least A"));
        }
        let n = ((b - a) / step + 1e-6).floor();
        if n > 10_000.0 {
            return Err(format!(
                "`{text}` is {} deltas; at most 10000",
                n as u64 + 1
            ));
        }
        (0..=n as usize)
            .map(|i| round(a + step * i as f64))
            .collect()
    } else {
        text.split(',')
            .filter(|s| !s.trim().is_empty())
            .map(|s| num(s).map(round))
            .collect::<std::result::Result<_, _>>()?
    };
    if d.is_empty() {
        return Err("no deltas".into());
    }
    if let Some(x) = d.iter().find(|x| **x <= 0.0) {
        return Err(format!("{x}: every delta must be > 0"));
    }
    d.sort_by(f64::total_cmp);
    if let Some(w) = d.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!("{} is listed twice", w[0]));
    }
    Ok(d)
}

/// The fingerprint of a batch: FNV-1a of its sorted job ids, one a line.
pub fn fingerprint_of(ids: &std::collections::BTreeSet<String>) -> String {
    let joined: Vec<&str> = ids.iter().map(String::as_str).collect();
    format!("{:016x}", fnv1a(joined.join("\n").as_bytes()))
}

/// The parameter lists of a sweep. The runs are their cross product.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Scene names or paths.
    pub scene: Vec<String>,
    /// Schedules.
    pub schedule: Vec<ScheduleKind>,
    /// First deltas (`None` = the scene's default).
    pub delta0: Vec<Option<f64>>,
    /// Growth factors.
    pub growth: Vec<f64>,
    /// Split ratios.
    pub split: Vec<f64>,
    /// Iteration counts.
    pub iterations: Vec<usize>,
    /// Feedback modes.
    pub feedback: Vec<FeedbackKind>,
    /// Trials per candidate.
    pub trials: Vec<usize>,
    /// Smoothers.
    pub smoother: Vec<SmootherKind>,
    /// Food presets (`None` = the scene's default).
    pub food: Vec<Option<String>>,
    /// Scale-oracle thresholds (`None` = [`DEFAULT_THRESHOLD`]).
    #[serde(default = "no_threshold")]
    pub threshold: Vec<Option<f64>>,
    /// Teachers (`None` = the scene's oracle).
    #[serde(default = "oracle_only", skip_serializing_if = "is_oracle_only")]
    pub teacher: Vec<Option<String>>,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// The ground truth the runs are scored against (`truth_deltas`,
    /// `truth_seeds`): not an axis, a setting of the whole sweep.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<TruthSpec>,
}

/// How a sweep measures the ground truth of each setup (a `psps scan` per
/// setup, cached in `<out>/truth/`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthSpec {
    /// The scan's deltas (`A..B:STEP` or a list).
    pub deltas: String,
    /// The scan's seeds, 0 to K-1.
    pub seeds: u64,
}

fn no_threshold() -> Vec<Option<f64>> {
    vec![None]
}

fn oracle_only() -> Vec<Option<String>> {
    vec![None]
}

fn is_oracle_only(v: &[Option<String>]) -> bool {
    v == [None]
}

/// Parses a teacher of the grid: `oracle` is `None`; a simulated person
/// (`psps_oracles::teachers::ModelSpec`) is kept as written; a person at
/// the terminal or a replay has no place in a sweep.
pub fn parse_teacher(key: &str, v: &str) -> Result<Option<String>, GridError> {
    use psps_oracles::teachers::{ModelSpec, MODEL_FORMS};
    let v = v.trim();
    if v == "oracle" {
        return Ok(None);
    }
    match ModelSpec::parse(v) {
        Ok(Some(_)) => Ok(Some(v.to_string())),
        Ok(None) => Err(value_err(
            key,
            format!("`{v}`: expected `oracle` or a simulated teacher ({MODEL_FORMS}); a person or a replay cannot judge a sweep"),
        )),
        Err(e) => Err(value_err(key, format!("`{v}`: {e}"))),
    }
}

/// Raw grid values as strings, from flags or a TOML file, before parsing.
/// Keys: see [`KEYS`].
pub type RawGrid = BTreeMap<String, Vec<String>>;

/// The keys a grid may set.
pub const KEYS: [&str; 15] = [
    "scene",
    "schedule",
    "delta0",
    "growth",
    "split",
    "iterations",
    "feedback",
    "trials",
    "smoother",
    "food",
    "threshold",
    "teacher",
    "seeds",
    "truth_deltas",
    "truth_seeds",
];

/// Parses a grid TOML file's text into raw values.
pub fn raw_from_toml(text: &str, file: &str) -> Result<RawGrid, GridError> {
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| GridError::Toml {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    let mut raw = RawGrid::new();
    for (key, value) in table {
        let k = format!("{file}: {key}");
        if !KEYS.contains(&key.as_str()) {
            return Err(value_err(
                &k,
                format!("unknown key; expected one of {}", KEYS.join(", ")),
            ));
        }
        let scalar = |v: &toml::Value| -> Result<String, GridError> {
            match v {
                toml::Value::String(s) => Ok(s.clone()),
                toml::Value::Integer(i) => Ok(i.to_string()),
                toml::Value::Float(f) => Ok(f.to_string()),
                toml::Value::Boolean(b) => Ok(b.to_string()),
                other => Err(value_err(
                    &k,
                    format!("expected a number, a string or a list of them, found {other}"),
                )),
            }
        };
        let values = match &value {
            toml::Value::Array(items) => items.iter().map(scalar).collect::<Result<Vec<_>, _>>()?,
            v => vec![scalar(v)?],
        };
        raw.insert(key, values);
    }
    Ok(raw)
}

/// Splits a flag's comma-separated list (`0.05,0.1,0.2`).
pub fn split_list(text: &str) -> Vec<String> {
    text.split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

/// The most runs a grid may hold (each run's parameters are kept in memory,
/// and every id is hashed into the folder's fingerprint); a larger study is
/// several sweeps.
pub const MAX_RUNS: u64 = 1_000_000;

/// Parses a seed list: integers and half-open ranges `A..B` (`0..16` = 0 to
/// 15), at most [`MAX_RUNS`] seeds.
pub fn parse_seeds(key: &str, values: &[String]) -> Result<Vec<u64>, GridError> {
    let mut seeds = Vec::new();
    for v in values {
        if let Some((a, b)) = v.split_once("..") {
            let a: u64 = a.trim().parse().map_err(|_| {
                value_err(
                    key,
                    format!("`{v}`: expected a range A..B of whole numbers"),
                )
            })?;
            let b: u64 = b.trim().parse().map_err(|_| {
                value_err(
                    key,
                    format!("`{v}`: expected a range A..B of whole numbers"),
                )
            })?;
            if b <= a {
                return Err(value_err(
                    key,
                    format!("`{v}`: the range is empty (A..B is half-open: B must exceed A)"),
                ));
            }
            if b - a > MAX_RUNS - seeds.len() as u64 {
                return Err(value_err(
                    key,
                    format!(
                        "`{v}` is {} seeds; a sweep holds at most {MAX_RUNS} runs (split the study into several sweeps)",
                        b - a
                    ),
                ));
            }
            seeds.extend(a..b);
        } else {
            seeds.push(v.trim().parse().map_err(|_| {
                value_err(
                    key,
                    format!("`{v}`: expected a whole number or a range A..B"),
                )
            })?);
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    for s in &seeds {
        if !seen.insert(*s) {
            return Err(value_err(key, format!("seed {s} is listed twice")));
        }
    }
    Ok(seeds)
}

fn parse_f64s(
    key: &str,
    values: &[String],
    check: impl Fn(f64) -> Result<(), String>,
) -> Result<Vec<f64>, GridError> {
    values
        .iter()
        .map(|v| {
            let x: f64 = v
                .parse()
                .ok()
                .filter(|x: &f64| x.is_finite())
                .ok_or_else(|| value_err(key, format!("`{v}`: expected a finite number")))?;
            check(x).map_err(|m| value_err(key, format!("`{v}`: {m}")))?;
            Ok(x)
        })
        .collect()
}

fn parse_usizes(key: &str, values: &[String]) -> Result<Vec<usize>, GridError> {
    values
        .iter()
        .map(|v| {
            v.parse::<usize>()
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| value_err(key, format!("`{v}`: expected a whole number >= 1")))
        })
        .collect()
}

fn parse_choices<T: Named>(key: &str, values: &[String]) -> Result<Vec<T>, GridError> {
    values
        .iter()
        .map(|v| {
            T::NAMES
                .iter()
                .find(|(n, _)| n == v)
                .map(|(_, x)| *x)
                .ok_or_else(|| {
                    let names: Vec<&str> = T::NAMES.iter().map(|(n, _)| *n).collect();
                    value_err(key, format!("`{v}`: expected one of {}", names.join(", ")))
                })
        })
        .collect()
}

fn no_dupes<T: PartialEq + fmt::Debug>(key: &str, values: &[T]) -> Result<(), GridError> {
    for (i, v) in values.iter().enumerate() {
        if values[..i].contains(v) {
            return Err(value_err(key, format!("{v:?} is listed twice")));
        }
    }
    Ok(())
}

impl Grid {
    /// Resolves raw values into a grid; `label` prefixes keys in messages
    /// (e.g. `--` for flags). Missing keys take the defaults: scene
    /// `feeding-2d`, schedule `paper`, the scene's delta0, growth 2, split
    /// 0.5, 6 iterations, no feedback, 1 trial, the spline smoother, the
    /// scene's food, seed 0.
    pub fn from_raw(raw: &RawGrid, label: &dyn Fn(&str) -> String) -> Result<Self, GridError> {
        let get = |k: &str| raw.get(k).filter(|v| !v.is_empty());
        let one = |k: &str, d: &str| get(k).cloned().unwrap_or_else(|| vec![d.to_string()]);
        for (k, v) in raw {
            if v.is_empty() {
                return Err(GridError::Empty(format!("{} has no values", label(k))));
            }
        }
        let scene = one("scene", "feeding-2d");
        let schedule = parse_choices(&label("schedule"), &one("schedule", "paper"))?;
        let delta0 = match get("delta0") {
            None => vec![None],
            Some(v) => parse_f64s(&label("delta0"), v, |x| {
                if x > 0.0 {
                    Ok(())
                } else {
                    Err("delta0 must be > 0".into())
                }
            })?
            .into_iter()
            .map(Some)
            .collect(),
        };
        let growth = parse_f64s(&label("growth"), &one("growth", "2"), |x| {
            if x > 1.0 {
                Ok(())
            } else {
                Err("growth must be > 1".into())
            }
        })?;
        let split = parse_f64s(&label("split"), &one("split", "0.5"), |x| {
            if x > 0.0 && x < 1.0 {
                Ok(())
            } else {
                Err("split must be in (0, 1)".into())
            }
        })?;
        let iterations = parse_usizes(&label("iterations"), &one("iterations", "6"))?;
        let feedback = parse_choices(&label("feedback"), &one("feedback", "none"))?;
        let trials = parse_usizes(&label("trials"), &one("trials", "1"))?;
        let smoother = parse_choices(&label("smoother"), &one("smoother", "spline"))?;
        let food = match get("food") {
            None => vec![None],
            Some(v) => v.iter().cloned().map(Some).collect(),
        };
        let threshold = match get("threshold") {
            None => no_threshold(),
            Some(v) => parse_f64s(&label("threshold"), v, |x| {
                if x > 0.0 && x <= 1.0 {
                    Ok(())
                } else {
                    Err("threshold must be a fraction of the demo's mass in (0, 1]".into())
                }
            })?
            .into_iter()
            .map(Some)
            .collect(),
        };
        let teacher = match get("teacher") {
            None => oracle_only(),
            Some(v) => v
                .iter()
                .map(|t| parse_teacher(&label("teacher"), t))
                .collect::<Result<_, _>>()?,
        };
        let seeds = parse_seeds(&label("seeds"), &one("seeds", "0"))?;
        let truth = match (get("truth_deltas"), get("truth_seeds")) {
            (None, None) => None,
            (Some(d), Some(k)) => {
                let deltas = match d.as_slice() {
                    [one] => one.clone(),
                    many => many.join(","),
                };
                parse_deltas(&deltas)
                    .map_err(|m| value_err(&label("truth_deltas"), m))?;
                let seeds = match parse_usizes(&label("truth_seeds"), k)?.as_slice() {
                    [n] => *n as u64,
                    _ => return Err(value_err(&label("truth_seeds"), "expected one number K")),
                };
                Some(TruthSpec { deltas, seeds })
            }
            _ => {
                return Err(value_err(
                    &label("truth_deltas"),
                    "truth_deltas and truth_seeds go together (the ground-truth scan's deltas and seeds)",
                ))
            }
        };
        let grid = Self {
            scene,
            schedule,
            delta0,
            growth,
            split,
            iterations,
            feedback,
            trials,
            smoother,
            food,
            threshold,
            teacher,
            seeds,
            truth,
        };
        no_dupes(&label("scene"), &grid.scene)?;
        no_dupes(&label("schedule"), &grid.schedule)?;
        no_dupes(&label("delta0"), &grid.delta0)?;
        no_dupes(&label("growth"), &grid.growth)?;
        no_dupes(&label("split"), &grid.split)?;
        no_dupes(&label("iterations"), &grid.iterations)?;
        no_dupes(&label("feedback"), &grid.feedback)?;
        no_dupes(&label("trials"), &grid.trials)?;
        no_dupes(&label("smoother"), &grid.smoother)?;
        no_dupes(&label("food"), &grid.food)?;
        no_dupes(&label("threshold"), &grid.threshold)?;
        no_dupes(&label("teacher"), &grid.teacher)?;
        let runs = [
            grid.scene.len(),
            grid.schedule.len(),
            grid.delta0.len(),
            grid.growth.len(),
            grid.split.len(),
            grid.iterations.len(),
            grid.feedback.len(),
            grid.trials.len(),
            grid.smoother.len(),
            grid.food.len(),
            grid.threshold.len(),
            grid.teacher.len(),
            grid.seeds.len(),
        ]
        .iter()
        .try_fold(1u64, |n, &k| n.checked_mul(k as u64))
        .filter(|&n| n <= MAX_RUNS);
        if runs.is_none() {
            return Err(GridError::TooLarge(format!(
                "the grid's cross product exceeds {MAX_RUNS} runs, the most a sweep holds; \
                 split the study into several sweeps"
            )));
        }
        Ok(grid)
    }

    /// The cross product, in a fixed nested order (scene outermost, seed
    /// innermost).
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut out = Vec::new();
        for scene in &self.scene {
            for schedule in &self.schedule {
                for &delta0 in &self.delta0 {
                    for &growth in &self.growth {
                        for &split in &self.split {
                            for &iterations in &self.iterations {
                                for feedback in &self.feedback {
                                    for &trials in &self.trials {
                                        for &smoother in &self.smoother {
                                            for food in &self.food {
                                                for &threshold in &self.threshold {
                                                    for teacher in &self.teacher {
                                                        for &seed in &self.seeds {
                                                            out.push(RunSpec {
                                                                scene: scene.clone(),
                                                                schedule: *schedule,
                                                                delta0,
                                                                growth,
                                                                split,
                                                                iterations,
                                                                feedback: *feedback,
                                                                trials,
                                                                smoother,
                                                                food: food.clone(),
                                                                threshold,
                                                                teacher: teacher.clone(),
                                                                seed,
                                                            });
                                                        }
                                                    }
                                                }
                                            }
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// A fingerprint of the whole grid (FNV-1a of the sorted run ids), stored
    /// in the output folder so a resumed sweep can tell it is the same grid.
    pub fn fingerprint(&self) -> String {
        fingerprint_of(&self.runs().iter().map(RunSpec::id).collect())
    }
}

/// A share of the runs: `K/N`, shard K (1-based) of N.
///
/// The promise: run `r` belongs to shard `1 + (fnv1a(r.id()) mod N)`. The
/// assignment depends only on the run's parameters (never on the machine, the
/// order of the grid or the other runs), the N shards are disjoint and their
/// union is the whole grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1..=count.
    pub index: u64,
    /// Number of shards, >= 1.
    pub count: u64,
}

impl FromStr for Shard {
    type Err = GridError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |m: &str| value_err("--shard", format!("`{s}`: {m}"));
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| err("expected K/N, e.g. 1/4 (shard K of N, K from 1 to N)"))?;
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| err("K must be a whole number"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| err("N must be a whole number"))?;
        if n == 0 {
            return Err(err("N must be at least 1"));
        }
        if k == 0 || k > n {
            return Err(err(
                "K must be between 1 and N (shards are numbered from 1)",
            ));
        }
        Ok(Self { index: k, count: n })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Whether `run` belongs to this shard.
    pub fn contains(&self, run: &RunSpec) -> bool {
        let id = u64::from_str_radix(&run.id(), 16).expect("ids are 16 hex digits");
        1 + fnv1a(&id.to_le_bytes()) % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// FNV-1a of the canonical text in `id_is_stable_and_documented`,
    /// computed apart (Python), as sweeps before the typed values had it.
    const ID_BEFORE_THRESHOLD: &str = "48cf90235ad30e5b";

    fn raw(pairs: &[(&str, &str)]) -> RawGrid {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), split_list(v)))
            .collect()
    }

    fn flag(k: &str) -> String {
        format!("--{k}")
    }

    #[test]
    fn cross_product_counts_and_half_open_seeds() {
        let g = Grid::from_raw(
            &raw(&[
                ("delta0", "0.05,0.1,0.2"),
                ("growth", "2,3"),
                ("seeds", "0..16"),
            ]),
            &flag,
        )
        .unwrap();
        assert_eq!(g.seeds, (0..16).collect::<Vec<_>>());
        let runs = g.runs();
        assert_eq!(runs.len(), 3 * 2 * 16);
        let mut ids: Vec<String> = runs.iter().map(RunSpec::id).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), runs.len(), "ids are unique");
    }

    #[test]
    fn id_is_stable_and_documented() {
        // The id is FNV-1a of the canonical text: recompute it independently.
        let r = RunSpec {
            scene: "feeding-2d".into(),
            schedule: ScheduleKind::Paper,
            delta0: Some(5.0),
            growth: 2.0,
            split: 0.5,
            iterations: 6,
            feedback: FeedbackKind::None,
            trials: 1,
            smoother: SmootherKind::Spline,
            food: None,
            threshold: None,
            teacher: None,
            seed: 3,
        };
        assert_eq!(
            r.canonical(),
            "scene=feeding-2d;schedule=paper;delta0=5;growth=2;split=0.5;iterations=6;feedback=none;trials=1;smoother=spline;food=default;seed=3"
        );
        // The id of this run before threshold and the typed values existed
        // (FNV-1a of the text above): existing sweep folders resume.
        assert_eq!(r.id(), format!("{:016x}", fnv1a(r.canonical().as_bytes())));
        assert_eq!(r.id(), ID_BEFORE_THRESHOLD);
        let json = serde_json::to_string(&r).unwrap();
        assert!(!json.contains("threshold"), "{json}");
        assert!(json.contains(r#""schedule":"paper""#) && json.contains(r#""smoother":"spline""#));
        let t = RunSpec {
            threshold: Some(0.3),
            ..r.clone()
        };
        assert!(t.canonical().ends_with("food=default;threshold=0.3;seed=3"));
        assert_ne!(t.id(), r.id());
        let back: RunSpec = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
        assert_eq!(back, t);
        // FNV-1a test vectors: "" and "a".
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(r.id().len(), 16);
    }

    #[test]
    fn bad_values_name_the_key() {
        for (k, v, want) in [
            ("growth", "1", "--growth"),
            ("delta0", "-1", "--delta0"),
            ("split", "1.5", "--split"),
            ("iterations", "0", "--iterations"),
            ("seeds", "5..5", "--seeds"),
            ("seeds", "x", "--seeds"),
            ("feedback", "sometimes", "--feedback"),
            ("smoother", "Spline", "--smoother"),
            ("schedule", "papr", "--schedule"),
            ("threshold", "0", "--threshold"),
            ("threshold", "1.5", "--threshold"),
            ("growth", "2,2", "--growth"),
            ("seeds", "0..1000000000", "--seeds"),
            ("seeds", "0..1000001", "1000000 runs"),
        ] {
            let e = Grid::from_raw(&raw(&[(k, v)]), &flag)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{k}={v}: {e}");
        }
    }

    /// Issue 12: `--seeds 0..1000000000` allocated gigabytes before failing.
    /// A grid past MAX_RUNS, by one list or by the cross product, is refused
    /// before any run is made.
    #[test]
    fn grids_past_the_run_limit_are_refused_naming_the_limit() {
        let e = Grid::from_raw(&raw(&[("seeds", "0..600000"), ("growth", "2,3")]), &flag)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1000000 runs") && e.contains("cross product"),
            "{e}"
        );
        let e = Grid::from_raw(&raw(&[("seeds", "0..600000,1000000..1500000")]), &flag)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--seeds") && e.contains("1000000"), "{e}");
        let g = Grid::from_raw(&raw(&[("seeds", "0..500000"), ("growth", "2,3")]), &flag).unwrap();
        assert_eq!(g.seeds.len(), 500_000, "at the limit it is a grid");
    }

    #[test]
    fn toml_grid_parses_and_rejects_unknown_keys() {
        let r = raw_from_toml(
            "delta0 = [2.5, 5]\nseeds = \"0..3\"\nfeedback = \"temporal\"\n",
            "g.toml",
        )
        .unwrap();
        let g = Grid::from_raw(&r, &|k| format!("g.toml: {k}")).unwrap();
        assert_eq!(g.runs().len(), 6);
        let e = raw_from_toml("delta = 3\n", "g.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("g.toml: delta") && e.contains("unknown key"),
            "{e}"
        );
        let e = raw_from_toml("delta0 = [\n", "g.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("g.toml:"), "{e}");
    }

    #[test]
    fn shard_specs() {
        assert_eq!(
            "2/4".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 4 }
        );
        for bad in ["3/2", "0/4", "1/0", "x/2", "12", ""] {
            let e = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains("--shard"), "{bad}: {e}");
        }
    }

    proptest! {
        /// The N shards are disjoint and cover the grid, for any grid and N.
        #[test]
        fn shards_partition_the_grid(n in 1u64..9, nseeds in 1u64..40, ngrowth in 1usize..4) {
            let growth: Vec<String> = (0..ngrowth).map(|i| (2.0 + i as f64).to_string()).collect();
            let g = Grid::from_raw(
                &raw(&[("growth", &growth.join(",")), ("seeds", &format!("0..{nseeds}"))]),
                &flag,
            ).unwrap();
            let runs = g.runs();
            for r in &runs {
                let owners = (1..=n).filter(|&k| Shard { index: k, count: n }.contains(r)).count();
                prop_assert_eq!(owners, 1);
            }
        }
    }
}
