//! The sweep's machinery for any batch of jobs ([`run_batch`]): a folder
//! held by its lock, the jobs already done skipped, the rest run on a thread
//! pool, each row appended as it finishes, progress on stderr. `psps sweep`
//! (runs of a grid) and `psps scan` (rollouts of a delta scan) are two
//! batches; [`Executor`] is what runs one sweep run.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use super::grid::{self, RunSpec, Shard};
use super::store::{self, Job, Row, RunOutcome, RunStore};

/// Runs one sweep run. Implemented by the CLI over the real tasks, and by
/// fakes in tests.
pub trait Executor: Sync {
    /// Checks that the run can start (its scene exists and parses, its
    /// parameters suit the scene), before any run starts.
    fn validate(&self, spec: &RunSpec) -> Result<(), String>;
    /// Runs it. An `Err` is recorded in the row's `error` field.
    fn execute(&self, spec: &RunSpec) -> Result<RunOutcome, String>;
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
