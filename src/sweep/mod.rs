//! `psps sweep`: many PSPS runs over a grid of schedules and seeds, headless,
//! in parallel, resumable and shardable; `psps merge`: their aggregate.

pub mod exec;
pub mod grid;
pub mod merge;
mod plot;
pub mod store;
pub mod teacher;
pub mod truth;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use clap::Args;
use rayon::prelude::*;
use serde::Serialize;

pub use grid::{Grid, RawGrid, RunSpec, Shard};
pub use store::{Job, Row, RunOutcome, RunRow, RunStore};

/// Runs one sweep run. Implemented by the CLI over the real tasks, and by
/// fakes in tests.
pub trait Executor: Sync {
    /// Checks that the run can start (its scene exists and parses, its
    /// parameters suit the scene), before any run starts.
    fn validate(&self, spec: &RunSpec) -> Result<(), String>;
    /// Runs it. An `Err` is recorded in the row's `error` field.
    fn execute(&self, spec: &RunSpec) -> Result<RunOutcome, String>;
}

/// `psps sweep`: the flags. Each grid flag takes a comma-separated list.
#[derive(Debug, Args, Clone)]
pub struct SweepArgs {
    /// Grid file (TOML: the keys below, each a value or a list). A key may come
    /// from the file or from a flag, not both.
    #[arg(long, value_name = "FILE")]
    pub grid: Option<PathBuf>,
    /// Scenes (names in scenes/ or paths). [default: feeding-2d]
    #[arg(long, value_name = "LIST")]
    pub scene: Option<String>,
    /// Schedules: `paper` (grow, then bisect), `pbisect` (probabilistic bisection) and/or
    /// `majority` (the paper's, each delta decided by 2 of 3 answers: for noisy teachers).
    /// [default: paper]
    #[arg(long, value_name = "LIST")]
    pub schedule: Option<String>,
    /// First deltas (rad or px). [default: the scene's]
    #[arg(long, value_name = "LIST")]
    pub delta0: Option<String>,
    /// Growth factors (> 1). [default: 2]
    #[arg(long, value_name = "LIST")]
    pub growth: Option<String>,
    /// Split ratios of the bisection, in (0, 1). [default: 0.5]
    #[arg(long, value_name = "LIST")]
    pub split: Option<String>,
    /// Learning steps per run. [default: 6]
    #[arg(long, value_name = "LIST")]
    pub iterations: Option<String>,
    /// Feedback: `none` and/or `temporal`. [default: none]
    #[arg(long, value_name = "LIST")]
    pub feedback: Option<String>,
    /// Judgements per candidate (repeated trials). [default: 1]
    #[arg(long, value_name = "LIST")]
    pub trials: Option<String>,
    /// Smoothers: `spline` and/or `discrete`. [default: spline]
    #[arg(long, value_name = "LIST")]
    pub smoother: Option<String>,
    /// Food presets (rice-serving: `rice`, `candy`). [default: the scene's]
    #[arg(long, value_name = "LIST")]
    pub food: Option<String>,
    /// Scale-oracle thresholds, fractions of the demo's mass in (0, 1] (rice-serving). [default: 0.5]
    #[arg(long, value_name = "LIST")]
    pub threshold: Option<String>,
    /// Teachers: `oracle` and/or simulated people (`noisy:sigma=S`, `flip:p=P`, `strict:f=F`,
    /// `lenient:f=F`, `myopic`, `fitted:FILE`), seeded by each run's seed. [default: oracle]
    #[arg(long, value_name = "LIST")]
    pub teacher: Option<String>,
    /// Seeds: whole numbers and half-open ranges, `0..16` = 0 to 15. [default: 0]
    #[arg(long, value_name = "LIST")]
    pub seeds: Option<String>,
    /// Score the runs against the ground truth: the deltas of a `psps scan` of each setup
    /// (`A..B:STEP` or a list), run once and cached in <out>/truth/. With --truth-seeds.
    #[arg(long, value_name = "A..B:STEP|LIST", allow_hyphen_values = true)]
    pub truth_deltas: Option<String>,
    /// The ground-truth scan's seeds, 0 to K-1. With --truth-deltas.
    #[arg(long, value_name = "K")]
    pub truth_seeds: Option<String>,
    /// Parallel runs. [default: all cores]
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Take only shard K of N (1-based): run r belongs to shard 1 + (FNV-1a(r.id) mod N),
    /// stable across machines; the N shards are disjoint and cover the grid.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Output folder: grid.json, runs.jsonl, timings.jsonl. Running again resumes.
    #[arg(long, value_name = "DIR", default_value = "out/sweep")]
    pub out: PathBuf,
    /// List the runs (id and parameters) and exit.
    #[arg(long)]
    pub list: bool,
}

/// Bad input to a sweep: the CLI exits with code 2.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The grid or a flag.
    #[error(transparent)]
    Grid(#[from] grid::GridError),
    /// The output folder.
    #[error(transparent)]
    Store(#[from] store::StoreError),
    /// A run that cannot start.
    #[error("run {id} ({canonical}): {message}")]
    Invalid {
        /// Run id.
        id: String,
        /// Its parameters.
        canonical: String,
        /// What is wrong.
        message: String,
    },
    /// The grid file cannot be read.
    #[error("{0}: {1}")]
    Io(String, std::io::Error),
    /// The ground-truth scan of a setup failed.
    #[error("the ground truth: {0:#}")]
    Truth(anyhow::Error),
}

impl SweepArgs {
    /// The grid from `--grid` and the flags.
    pub fn grid(&self) -> Result<Grid, SweepError> {
        let mut raw = RawGrid::new();
        let mut from_file = std::collections::BTreeSet::new();
        let mut file_label = String::new();
        if let Some(path) = &self.grid {
            let text = std::fs::read_to_string(path)
                .map_err(|e| SweepError::Io(path.display().to_string(), e))?;
            file_label = path.display().to_string();
            raw = grid::raw_from_toml(&text, &file_label)?;
            from_file = raw.keys().cloned().collect();
        }
        let flags = [
            ("scene", &self.scene),
            ("schedule", &self.schedule),
            ("delta0", &self.delta0),
            ("growth", &self.growth),
            ("split", &self.split),
            ("iterations", &self.iterations),
            ("feedback", &self.feedback),
            ("trials", &self.trials),
            ("smoother", &self.smoother),
            ("food", &self.food),
            ("threshold", &self.threshold),
            ("teacher", &self.teacher),
            ("seeds", &self.seeds),
            ("truth_deltas", &self.truth_deltas),
            ("truth_seeds", &self.truth_seeds),
        ];
        let mut from_flag = std::collections::BTreeSet::new();
        for (key, value) in flags {
            if let Some(v) = value {
                if raw.contains_key(key) {
                    return Err(grid::GridError::Value {
                        key: format!("--{key}"),
                        message: format!("also set in {file_label}; give it in one place only"),
                    }
                    .into());
                }
                let values = if key == "truth_deltas" {
                    vec![v.clone()]
                } else {
                    grid::split_list(v)
                };
                raw.insert(key.to_string(), values);
                from_flag.insert(key.to_string());
            }
        }
        let label = |k: &str| {
            if from_file.contains(k) {
                format!("{file_label}: {k}")
            } else {
                format!("--{}", k.replace('_', "-"))
            }
        };
        Ok(Grid::from_raw(&raw, &label)?)
    }
}

/// What a finished sweep did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Runs in the grid (this shard's share).
    pub total: usize,
    /// Runs skipped because runs.jsonl already held them.
    pub skipped: usize,
    /// Runs done now.
    pub ran: usize,
    /// Runs whose row carries an error.
    pub errors: usize,
    /// Wall time of the runs done now (s).
    pub wall_time_s: f64,
    /// Bytes of a partial last line cut off at start.
    pub repaired_bytes: u64,
}

/// Runs the sweep: opens the folder, skips finished runs, runs the rest on
/// `jobs` threads, appending each row as it finishes.
pub fn sweep(args: &SweepArgs, exec: &dyn Executor) -> Result<SweepReport, SweepError> {
    let grid = args.grid()?;
    let all = grid.runs();
    let mine: Vec<RunSpec> = match args.shard {
        Some(s) => all.into_iter().filter(|r| s.contains(r)).collect(),
        None => all,
    };
    if args.list {
        for r in &mine {
            println!("{} {}", r.id(), r.canonical());
        }
        return Ok(SweepReport {
            total: mine.len(),
            skipped: 0,
            ran: 0,
            errors: 0,
            wall_time_s: 0.0,
            repaired_bytes: 0,
        });
    }
    // The folder first: a second sweep into it stops here, before any other work.
    let lock = store::FolderLock::take(&args.out)?;
    for r in &mine {
        exec.validate(r).map_err(|message| SweepError::Invalid {
            id: r.id(),
            canonical: r.canonical(),
            message,
        })?;
    }
    teacher::prepare(&grid, &mine, &args.out).map_err(|message| SweepError::Invalid {
        id: "-".into(),
        canonical: "the grid's teachers".into(),
        message,
    })?;
    if let Some(t) = &grid.truth {
        truth::measure(&grid, t, &args.out, args.jobs).map_err(SweepError::Truth)?;
    }
    let json = serde_json::to_value(&grid).expect("a grid serializes");
    let batch = Batch {
        what: "sweep",
        unit: "runs",
        shard: args.shard,
        jobs: args.jobs,
    };
    // The whole grid's ids make the fingerprint (a shard's folder is the grid's).
    let all_ids: std::collections::BTreeSet<String> = grid.runs().iter().map(RunSpec::id).collect();
    let report = run_batch(
        lock,
        &all_ids,
        json,
        &mine,
        &batch,
        &|spec: &RunSpec| exec.execute(spec),
        &RunOutcome::failed,
        &|row: &RunRow| {
            if !row.result.budget_misses.is_empty() {
                eprintln!(
                    "sweep: warning: run {} ({}): the smoother missed its budget at query(ies) {:?} (the row's budget_misses)",
                    row.id,
                    row.params.canonical(),
                    row.result.budget_misses
                );
            }
            match &row.result.error {
                Some(e) => format!("error: {e}"),
                None => format!(
                    "cost ratio {}, {} failure(s){}",
                    row.result
                        .cost_ratio
                        .map_or("inf".into(), |r| format!("{r:.2}")),
                    row.result.failures,
                    if row.result.budget_misses.is_empty() {
                        ""
                    } else {
                        "; the smoother missed its budget"
                    }
                ),
            }
        },
    )?;
    Ok(report)
}

/// How a batch names itself on stderr.
#[derive(Debug, Clone, Copy)]
pub struct Batch {
    /// The command (`sweep`, `scan`).
    pub what: &'static str,
    /// What its jobs are called (`runs`, `rollouts`).
    pub unit: &'static str,
    /// The shard taken, if any.
    pub shard: Option<Shard>,
    /// Parallel jobs (`None`: all cores).
    pub jobs: Option<usize>,
}

/// Runs a batch of jobs in the folder held by `lock`, the sweep's machinery
/// for any job type: opens the folder for the batch whose job ids are `ids`
/// (described by `description` in grid.json), skips the jobs already in
/// runs.jsonl, runs the rest of `mine` on `batch.jobs` threads, and appends
/// each row as it finishes. `exec` runs one job (a panic or an `Err` becomes
/// the row `failed(message)`); `note` says on stderr what a row found.
#[allow(clippy::too_many_arguments)]
pub fn run_batch<J: Job, R: Serialize + serde::de::DeserializeOwned + Send>(
    lock: store::FolderLock,
    ids: &std::collections::BTreeSet<String>,
    description: serde_json::Value,
    mine: &[J],
    batch: &Batch,
    exec: &(dyn Fn(&J) -> Result<R, String> + Sync),
    failed: &(dyn Fn(String) -> R + Sync),
    note: &(dyn Fn(&Row<J, R>) -> String + Sync),
) -> Result<SweepReport, SweepError> {
    let dir = lock.dir().to_path_buf();
    let opened = RunStore::open_batch::<J, R>(lock, ids, description)?;
    let what = batch.what;
    if opened.repaired_bytes > 0 {
        eprintln!(
            "{what}: {}: cut off a partial last line ({} bytes) left by an interrupted run",
            dir.join("runs.jsonl").display(),
            opened.repaired_bytes
        );
    }
    let pending: Vec<&J> = mine
        .iter()
        .filter(|r| !opened.done.contains_key(&r.id()))
        .collect();
    let skipped = mine.len() - pending.len();
    let jobs = batch
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let unit = batch.unit;
    eprintln!(
        "{what}: {} {unit}{}, {} already in {}, {} to run on {} job(s)",
        mine.len(),
        batch
            .shard
            .map_or(String::new(), |s| format!(" in shard {s}")),
        skipped,
        dir.display(),
        pending.len(),
        jobs
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .expect("a thread pool of at least one thread");
    let progress = Progress::new(pending.len(), unit);
    let errors = AtomicUsize::new(0);
    let start = Instant::now();
    let store = &opened.store;
    let result: Result<(), SweepError> = pool.install(|| {
        pending.par_iter().try_for_each(|spec| {
            let t0 = Instant::now();
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| exec(spec)))
                .unwrap_or_else(|p| Err(format!("the run panicked: {}", panic_text(&p))));
            let result = outcome.unwrap_or_else(|e| {
                errors.fetch_add(1, Ordering::Relaxed);
                failed(e)
            });
            let row = Row {
                id: spec.id(),
                params: (*spec).clone(),
                result,
            };
            store.append(&row, t0.elapsed().as_secs_f64())?;
            progress.tick(&row.id, &note(&row));
            Ok(())
        })
    });
    result?;
    progress.finish();
    let wall = start.elapsed().as_secs_f64();
    let report = SweepReport {
        total: mine.len(),
        skipped,
        ran: pending.len(),
        errors: errors.into_inner(),
        wall_time_s: wall,
        repaired_bytes: opened.repaired_bytes,
    };
    if report.ran > 0 {
        eprintln!(
            "{what}: {} {unit} in {:.1} s on {} job(s): {:.1} {unit}/min{}",
            report.ran,
            wall,
            jobs,
            report.ran as f64 / wall * 60.0,
            if report.errors > 0 {
                format!(", {} with errors (see the rows' `error`)", report.errors)
            } else {
                String::new()
            }
        );
    }
    Ok(report)
}

fn panic_text(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

impl RunOutcome {
    /// The row of a run that could not complete.
    pub fn failed(error: String) -> Self {
        Self {
            deltas: Vec::new(),
            successes: Vec::new(),
            bracket_lo: 0.0,
            bracket_hi: None,
            best_delta: None,
            demo_cost: 0.0,
            best_cost: 0.0,
            cost_ratio: None,
            failures: 0,
            queries_to_first_failure: None,
            final_mass_g: None,
            error: Some(error),
            budget_misses: Vec::new(),
            true_success: None,
        }
    }
}

/// Progress: a bar on a terminal, a line per job otherwise (CI logs).
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    unit: &'static str,
    done: AtomicUsize,
    start: Instant,
}

impl Progress {
    fn new(total: usize, unit: &'static str) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template(&format!(
                    "{{bar:40}} {{pos}}/{{len}} {unit}  {{per_sec}}  ETA {{eta}}  {{msg}}"
                ))
                .expect("a valid template"),
            );
            b
        });
        Self {
            bar,
            total,
            unit,
            done: AtomicUsize::new(0),
            start: Instant::now(),
        }
    }

    fn tick(&self, id: &str, what: &str) {
        let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        match &self.bar {
            Some(b) => {
                b.inc(1);
                b.set_message(format!("{id} {what}"));
            }
            // Plain lines (CI logs): every job of a small batch, about a hundred for a large one.
            None if !n.is_multiple_of((self.total / 100).max(1)) && n != self.total => {}
            None => {
                let el = self.start.elapsed().as_secs_f64();
                let rate = n as f64 / el.max(1e-9);
                let eta = (self.total - n) as f64 / rate;
                eprintln!(
                    "[{n}/{}] {id} {what}  ({:.1} {}/min, ETA {:.0} s)",
                    self.total,
                    rate * 60.0,
                    self.unit,
                    eta
                );
            }
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
