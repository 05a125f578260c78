//! `psps sweep`: many PSPS runs over a grid of schedules and seeds, headless,
//! in parallel, resumable and shardable; `psps merge`: their aggregate.

pub mod batch;
pub mod exec;
pub mod grid;
pub mod merge;
mod plot;
pub mod store;
pub mod summary;
pub mod teacher;
pub mod truth;

use std::path::PathBuf;

use clap::Args;

pub use batch::{run_batch, Batch, Executor, SweepError, SweepReport};
pub use grid::{Grid, RawGrid, RunSpec, Shard};
pub use store::{Job, Row, RunOutcome, RunRow, RunStore};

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
