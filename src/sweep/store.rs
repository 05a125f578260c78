//! The sweep's output folder: `grid.json` (which grid this folder belongs to),
//! `runs.jsonl` (one JSON line per finished run, appended and flushed at once)
//! and `timings.jsonl` (wall times, kept apart so that `runs.jsonl` rows are
//! byte-identical whatever `--jobs` or the machine).
//!
//! Exclusive use: while a sweep runs, it holds an OS lock (`flock` on Unix,
//! `LockFileEx` on Windows) on `sweep.lock` in the folder; a second sweep
//! into the same folder is refused at once. The OS drops the lock when the
//! process ends, however it ends (a kill included), so a resumed sweep is
//! never blocked by a dead one. The file itself stays; only the lock matters.
//!
//! Crash safety: a row is written with one `write` call of the whole line and
//! its newline, on a file opened for appending, and nothing is buffered in the
//! process. A kill at any moment leaves every finished row intact and at most
//! one partial last line, which the next open detects and cuts off.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::grid::{fingerprint_of, Grid, RunSpec};

/// One job of a batch kept in such a folder: a sweep run ([`RunSpec`]) or a
/// scan's rollout (`crate::scan::ScanJob`). Its id names its row.
pub trait Job: Clone + PartialEq + Serialize + DeserializeOwned + Send + Sync {
    /// The stable id (16 hex digits), a function of the parameters only.
    fn id(&self) -> String;
    /// Every parameter as text, for messages.
    fn canonical(&self) -> String;
}

impl Job for RunSpec {
    fn id(&self) -> String {
        RunSpec::id(self)
    }
    fn canonical(&self) -> String {
        RunSpec::canonical(self)
    }
}

/// What one run found. Every field is deterministic for a given [`RunSpec`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOutcome {
    /// The deltas queried, in order.
    pub deltas: Vec<f64>,
    /// The teacher's verdicts, in order.
    pub successes: Vec<bool>,
    /// Largest delta known to succeed (0 if none).
    pub bracket_lo: f64,
    /// Smallest delta known to fail, if any failed.
    pub bracket_hi: Option<f64>,
    /// The delta of the returned trajectory (`None`: the demonstration itself).
    pub best_delta: Option<f64>,
    /// Finite-difference roughness of the demonstration.
    pub demo_cost: f64,
    /// Finite-difference roughness of the returned trajectory.
    pub best_cost: f64,
    /// `demo_cost / best_cost` (1 when nothing succeeded; `null` when
    /// `best_cost` is 0, as in `psps run`'s summary.json).
    pub cost_ratio: Option<f64>,
    /// Failed attempts among the queries (the risky ones on a real robot).
    pub failures: usize,
    /// 1-based query number of the first failure, if any.
    pub queries_to_first_failure: Option<usize>,
    /// Mass delivered by the returned trajectory (g), rice-serving only.
    pub final_mass_g: Option<f64>,
    /// Mass the demonstration delivered on the run's pile (g), rice-serving
    /// only (the threshold is a fraction of it); absent from older rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demo_mass_g: Option<f64>,
    /// Set when the run could not complete; the other fields are then empty.
    pub error: Option<String>,
    /// 1-based queries whose candidate missed the smoother's budget
    /// (`psps::Smoothed::budget_miss`); absent from the JSON when none did.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub budget_misses: Vec<usize>,
    /// Whether the learned trajectory (the demo if none succeeded) truly
    /// succeeds: the noise-free oracle's verdict on the run's own pile,
    /// asked after the search when the teacher was not that oracle
    /// (`sweep::teacher::judged_search`); absent when it was (then it is
    /// true by construction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_success: Option<bool>,
}

/// One line of `runs.jsonl`: a job, its id and what it found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row<J, R> {
    /// [`Job::id`].
    pub id: String,
    /// All the job's parameters.
    pub params: J,
    /// Its results.
    pub result: R,
}

/// One line of a sweep's `runs.jsonl`.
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
            demo_mass_g: None,
            error: Some(error),
            budget_misses: Vec::new(),
            true_success: None,
        }
    }
}

pub type RunRow = Row<RunSpec, RunOutcome>;

/// One line of `timings.jsonl`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TimingRow {
    /// [`RunSpec::id`].
    pub id: String,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
}

/// What `grid.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct GridFile {
    fingerprint: String,
    runs: usize,
    /// A sweep's [`Grid`], or a scan's parameters.
    grid: serde_json::Value,
}

/// Why an output folder cannot be used. Nothing in it is changed then.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// Reading or writing failed.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        error: std::io::Error,
    },
    /// `--out` exists and is not a folder, or the folder cannot be made.
    #[error("--out {dir}: {message}")]
    OutDir {
        /// The folder.
        dir: String,
        /// What is wrong.
        message: String,
    },
    /// Another sweep holds the folder's lock.
    #[error("--out {dir}: another sweep is writing into this folder (it holds {lock}); wait for it to finish, or use another --out")]
    Locked {
        /// The folder.
        dir: String,
        /// The lock file.
        lock: String,
    },
    /// The folder holds another grid's results.
    #[error("{dir} holds rows from a different grid ({detail}); use another --out, or delete the folder to start over")]
    OtherGrid {
        /// The folder.
        dir: String,
        /// What differs.
        detail: String,
    },
    /// A complete line that does not parse: not something a kill can cause, so
    /// it is left for a person to look at.
    #[error("{path}: line {line}: not a run row ({message}); the file was not changed")]
    Corrupt {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// serde_json's message.
        message: String,
    },
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> StoreError + '_ {
    move |error| StoreError::Io {
        path: path.display().to_string(),
        error,
    }
}

/// The complete rows of a `runs.jsonl`, the byte length of the complete
/// part and of a partial last line.
pub type ReadRows<J, R> = (Vec<Row<J, R>>, u64, u64);

/// Reads the complete rows of a `runs.jsonl`. Returns the rows and the byte
/// length of the complete part (a partial last line, left by a kill, is not
/// counted).
pub fn read_rows<J: DeserializeOwned, R: DeserializeOwned>(
    path: &Path,
) -> Result<ReadRows<J, R>, StoreError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), 0, 0)),
        Err(e) => return Err(io_err(path)(e)),
    };
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut rows = Vec::new();
    for (i, line) in bytes[..complete].split(|&b| b == b'\n').enumerate() {
        if line.is_empty() {
            continue;
        }
        let row: Row<J, R> = serde_json::from_slice(line).map_err(|e| StoreError::Corrupt {
            path: path.display().to_string(),
            line: i + 1,
            message: e.to_string(),
        })?;
        rows.push(row);
    }
    Ok((rows, complete as u64, (bytes.len() - complete) as u64))
}

/// The lock file in a sweep folder (see the module's doc).
pub const LOCK_FILE: &str = "sweep.lock";

/// A sweep folder's exclusive lock, held until dropped (or the process ends).
pub struct FolderLock {
    file: File,
    dir: PathBuf,
}

impl FolderLock {
    /// Makes `dir` if needed and takes its exclusive lock, without waiting: a
    /// folder another sweep holds is [`StoreError::Locked`]; an `--out` that is
    /// a file, or a folder that cannot be made, is [`StoreError::OutDir`].
    pub fn take(dir: &Path) -> Result<Self, StoreError> {
        Ok(Self {
            file: lock_folder(dir)?,
            dir: dir.to_path_buf(),
        })
    }

    /// The folder it holds.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

fn lock_folder(dir: &Path) -> Result<File, StoreError> {
    let out_dir = |message: String| StoreError::OutDir {
        dir: dir.display().to_string(),
        message,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(out_dir(
            "exists and is not a folder; give a folder path".into(),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| out_dir(format!("cannot make the folder: {e}")))?;
    let path = dir.join(LOCK_FILE);
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| {
            out_dir(format!(
                "cannot write in the folder ({}): {e}",
                path.display()
            ))
        })?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(StoreError::Locked {
            dir: dir.display().to_string(),
            lock: path.display().to_string(),
        }),
        Err(std::fs::TryLockError::Error(e)) => Err(io_err(&path)(e)),
    }
}

/// An open output folder, ready to append rows from several threads.
pub struct RunStore {
    /// Holds the folder's lock for as long as the store lives.
    _lock: File,
    runs: Mutex<File>,
    timings: Mutex<File>,
    /// The folder.
    pub dir: PathBuf,
}

/// What [`RunStore::open`] found in the folder.
pub struct Opened<J, R> {
    /// The store.
    pub store: RunStore,
    /// Rows already finished, by id.
    pub done: BTreeMap<String, Row<J, R>>,
    /// Bytes of a partial last line that were cut off (0 if none).
    pub repaired_bytes: u64,
}

impl RunStore {
    /// Opens the folder held by `lock` for `grid`. Refuses a folder of another
    /// grid: its `grid.json` differs, or its rows name runs this grid lacks.
    pub fn open(lock: FolderLock, grid: &Grid) -> Result<Opened<RunSpec, RunOutcome>, StoreError> {
        let ids: BTreeSet<String> = grid.runs().iter().map(RunSpec::id).collect();
        let json = serde_json::to_value(grid).expect("a grid serializes");
        Self::open_batch(lock, &ids, json)
    }

    /// Opens the folder held by `lock` for a batch of jobs with these `ids`,
    /// described by `description` (kept in `grid.json`). Refuses a folder of
    /// another batch, as [`RunStore::open`] does.
    pub fn open_batch<J: Job, R: DeserializeOwned>(
        lock: FolderLock,
        ids: &BTreeSet<String>,
        description: serde_json::Value,
    ) -> Result<Opened<J, R>, StoreError> {
        let FolderLock { file: lock, dir } = lock;
        let dir = dir.as_path();
        let fingerprint = fingerprint_of(ids);
        let grid_path = dir.join("grid.json");
        let runs_path = dir.join("runs.jsonl");
        let (rows, complete, partial) = read_rows::<J, R>(&runs_path)?;
        match std::fs::read_to_string(&grid_path) {
            Ok(text) => {
                let old: GridFile =
                    serde_json::from_str(&text).map_err(|e| StoreError::OtherGrid {
                        dir: dir.display().to_string(),
                        detail: format!("its grid.json does not parse: {e}"),
                    })?;
                if old.fingerprint != fingerprint {
                    return Err(StoreError::OtherGrid {
                        dir: dir.display().to_string(),
                        detail: format!(
                            "its grid.json has fingerprint {} ({} runs), this grid {} ({} runs)",
                            old.fingerprint,
                            old.runs,
                            fingerprint,
                            ids.len()
                        ),
                    });
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io_err(&grid_path)(e)),
        }
        if let Some(stray) = rows.iter().find(|r| !ids.contains(&r.id)) {
            return Err(StoreError::OtherGrid {
                dir: dir.display().to_string(),
                detail: format!(
                    "runs.jsonl has run {} ({}), which this grid lacks",
                    stray.id,
                    stray.params.canonical()
                ),
            });
        }
        // Only now change anything: write grid.json, cut a partial last line.
        if !grid_path.exists() {
            let text = serde_json::to_string_pretty(&GridFile {
                fingerprint,
                runs: ids.len(),
                grid: description,
            })
            .expect("a grid serializes");
            std::fs::write(&grid_path, text + "\n").map_err(io_err(&grid_path))?;
        }
        if partial > 0 {
            let f = OpenOptions::new()
                .write(true)
                .open(&runs_path)
                .map_err(io_err(&runs_path))?;
            f.set_len(complete).map_err(io_err(&runs_path))?;
        }
        let open_append = |p: &Path| {
            OpenOptions::new()
                .create(true)
                .append(true)
                .open(p)
                .map_err(io_err(p))
        };
        let runs = open_append(&runs_path)?;
        let timings = open_append(&dir.join("timings.jsonl"))?;
        let mut done = BTreeMap::new();
        for r in rows {
            done.insert(r.id.clone(), r);
        }
        Ok(Opened {
            store: RunStore {
                _lock: lock,
                runs: Mutex::new(runs),
                timings: Mutex::new(timings),
                dir: dir.to_path_buf(),
            },
            done,
            repaired_bytes: partial,
        })
    }

    /// Appends a finished job: one write of the whole line, then flush.
    pub fn append<J: Serialize, R: Serialize>(
        &self,
        row: &Row<J, R>,
        wall_time_s: f64,
    ) -> Result<(), StoreError> {
        let line = serde_json::to_string(row).expect("a row serializes") + "\n";
        let path = self.dir.join("runs.jsonl");
        {
            let mut f = self
                .runs
                .lock()
                .expect("no writer panics while holding the lock");
            f.write_all(line.as_bytes()).map_err(io_err(&path))?;
            f.flush().map_err(io_err(&path))?;
        }
        let t = serde_json::to_string(&TimingRow {
            id: row.id.clone(),
            wall_time_s,
        })
        .expect("a timing serializes")
            + "\n";
        let tpath = self.dir.join("timings.jsonl");
        let mut f = self
            .timings
            .lock()
            .expect("no writer panics while holding the lock");
        f.write_all(t.as_bytes()).map_err(io_err(&tpath))?;
        f.flush().map_err(io_err(&tpath))
    }
}
