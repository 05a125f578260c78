//! `psps scan`: the ground truth of a setup, as the paper's extra runs (the
//! orange points of Fig. 5). It rolls out the candidate at each delta of a
//! grid on K seeds (piles on rice-serving, fresh hand-drawn
//! demonstrations on feeding-2d), judges each with the scene's noise-free
//! oracle, and estimates the threshold delta* where the mean delivered mass
//! crosses `threshold x` the demonstration's ([`stats`]).
//!
//! A scan is a sweep: its rollouts are jobs of the sweep's machinery
//! ([`crate::sweep::run_batch`]): one JSON row per rollout in
//! `DIR/runs.jsonl`, the folder's lock, resume after a kill, `--jobs`
//! threads. From the rows it writes `scan.csv`, `scan.json` and Fig. 5.
//!
//! The candidate, the seed's pile or demo and the oracle come from the
//! functions the sweep runs use ([`crate::sweep::exec::rice_oracle`],
//! [`crate::sweep::exec::feeding2d_setup`], the run's candidate factory),
//! behind one seam: [`Setup`].

mod figure;
pub mod result;
pub mod stats;

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use psps::{CandidateFactory, Query, Teacher, Trajectory};
use psps_oracles::scale::ScaleOracle;
use serde::Serialize;

use crate::exit::{bad_input, internal};
use crate::scene::{self, Scene};
use crate::sweep::grid::fnv1a;
use crate::sweep::{store, Batch, Job, Row};
pub use result::{ScanJob, ScanOutcome, ScanResult};
pub use stats::{BootstrapConfig, Crossing, ScanStats, ScanTable};

/// The default delta grid on rice-serving (rad).
pub const RICE_DELTAS: &str = "0.02..0.2:0.005";
/// The default delta grid on feeding-2d (px).
pub const FEEDING2D_DELTAS: &str = "2..60:2";

/// `psps scan`'s flags.
#[derive(Debug, Clone, Args)]
pub struct ScanArgs {
    /// The scene: a name in scenes/ or a path.
    #[arg(long, default_value = "rice-serving", value_name = "NAME|PATH")]
    pub scene: String,
    /// Deltas: `A..B:STEP` (A to B inclusive, every STEP) or a list `0.05,0.1,...` (rad or px).
    /// [default: 0.02..0.2:0.005 on rice-serving, 2..60:2 on feeding-2d]
    #[arg(long, value_name = "A..B:STEP|LIST", allow_hyphen_values = true)]
    pub deltas: Option<String>,
    /// Seeds 0 to K-1: piles (rice-serving; 0 = the scene's settled pile) or
    /// hand-drawn demonstrations (feeding-2d), as the sweep's seeds.
    #[arg(long, default_value_t = 4, value_name = "K")]
    pub seeds: u64,
    /// Parallel rollouts. [default: all cores]
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Output folder: runs.jsonl (one row per rollout; running again resumes), scan.csv,
    /// scan.json, fig5.png/svg. [default: out/scan/<scene>]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// A `psps run` output folder: its attempts are drawn beside the scan in Fig. 5.
    #[arg(long, value_name = "DIR")]
    pub run: Option<PathBuf>,
    /// rice-serving: the scale oracle's threshold, a fraction of the demo's mass in (0, 1].
    /// [default: 0.5]
    #[arg(long, value_name = "F")]
    pub threshold: Option<f64>,
    /// Bootstrap resamples of the seeds for delta*'s 90% interval (seeded: same bits).
    #[arg(long, default_value_t = 2000, value_name = "N")]
    pub bootstrap: usize,
    /// The candidate factory (as `psps run`'s).
    #[command(flatten)]
    pub candidate: crate::run::CandidateArgs,
}

pub use crate::sweep::grid::parse_deltas;

/// The setup a scan measures: the scene, its demonstration source, its
/// oracle and the candidate factory. The one seam between the scan and the
/// pipeline that builds candidates and oracles (the task object's place).
pub enum Setup {
    /// feeding-2d: per seed a fresh demonstration, the geometric oracle.
    Feeding2d {
        /// The scene.
        scene: Box<psps_sim::feeding2d::Scene2d>,
        /// The candidate factory.
        factory: CandidateFactory,
        /// The setup's key.
        key: String,
    },
    /// rice-serving: the scene's demonstration, per seed a pile,
    /// the scale oracle.
    Rice {
        /// The scene file.
        path: PathBuf,
        /// The scale oracle's threshold fraction.
        threshold: f64,
        /// The food preset (`None`: the scene's).
        food: Option<String>,
        /// The candidate factory.
        factory: CandidateFactory,
        /// The setup's key.
        key: String,
    },
}

/// A scan's setup key: FNV-1a (16 hex digits) of the task's provenance
/// (scene kind and content hash, demo, URDF, physics after overrides, food
/// and its preset, threshold) and of the candidate factory. Left out: the
/// files' absolute paths (the content hashes stand for them, so a clone
/// elsewhere finds its truth), and what the scan's seeds vary: the pile seed
/// on rice-serving, the drawn demonstration (its seed and hash) on
/// feeding-2d.
pub fn setup_key(p: &psps_oracles::provenance::Provenance, factory: &CandidateFactory) -> String {
    let mut p = p.clone();
    p.scene_file.clear();
    p.demo_file = None;
    p.urdf_file = None;
    p.pile_seed = None;
    if p.demo_seed.take().is_some() {
        p.demo_hash.clear();
    }
    let text = format!(
        "{};factory={factory:?}",
        serde_json::to_string(&p).expect("a provenance serializes")
    );
    format!("{:016x}", fnv1a(text.as_bytes()))
}

thread_local! {
    /// One scale oracle per (setup, seed) and thread: the demo is rolled out
    /// once per pile and thread, not once per candidate.
    static ORACLES: RefCell<BTreeMap<(String, u64), (Trajectory, ScaleOracle<'static>)>> =
        const { RefCell::new(BTreeMap::new()) };
}

impl Setup {
    /// The setup of a scene (name or path) with a threshold (rice-serving;
    /// `None`: 0.5) and a candidate factory. Bad input is an error naming
    /// the flag or file.
    pub fn new(
        scene_arg: &str,
        threshold: Option<f64>,
        food: Option<&str>,
        factory: CandidateFactory,
    ) -> Result<Self> {
        let loc = scene::locate(scene_arg)?;
        let s = scene::load(&loc)?;
        match s {
            Scene::Feeding2d(scene) => {
                if threshold.is_some() {
                    return Err(bad_input(
                        "--threshold: only rice-serving scenes have a scale oracle (feeding-2d's oracle is geometric)",
                    ));
                }
                if food.is_some() {
                    return Err(bad_input(
                        "--food: only rice-serving scenes have food presets",
                    ));
                }
                let p = crate::sweep::exec::feeding2d_task(&scene, 0, factory)
                    .map_err(bad_input)?
                    .provenance()
                    .clone();
                let key = setup_key(&p, &factory);
                Ok(Setup::Feeding2d {
                    scene,
                    factory,
                    key,
                })
            }
            Scene::RiceServing { ref path, .. } => {
                let path = path.clone();
                let threshold = threshold.unwrap_or(crate::sweep::grid::DEFAULT_THRESHOLD);
                if !(threshold > 0.0 && threshold <= 1.0) {
                    return Err(bad_input(format!(
                        "--threshold: expected a fraction of the demo's mass in (0, 1], found {threshold}"
                    )));
                }
                let p = crate::sweep::exec::rice_provenance(&loc, s, food, threshold)
                    .map_err(bad_input)?;
                let key = setup_key(&p, &factory);
                Ok(Setup::Rice {
                    path,
                    threshold,
                    food: food.map(String::from),
                    factory,
                    key,
                })
            }
        }
    }

    /// The setup's key ([`setup_key`]): the task's provenance and the
    /// candidate factory.
    pub fn key(&self) -> &str {
        match self {
            Setup::Feeding2d { key, .. } | Setup::Rice { key, .. } => key,
        }
    }

    /// The unit of delta (`px` or `rad`).
    pub fn unit(&self) -> &'static str {
        match self {
            Setup::Feeding2d { .. } => "px",
            Setup::Rice { .. } => "rad",
        }
    }

    /// The threshold fraction of the statistics: the scale oracle's on
    /// rice-serving; one half (a success rate) on feeding-2d.
    pub fn fraction(&self) -> f64 {
        match self {
            Setup::Feeding2d { .. } => 0.5,
            Setup::Rice { threshold, .. } => *threshold,
        }
    }

    /// Rolls out one job's candidate and judges it with the noise-free oracle.
    pub fn execute(&self, job: &ScanJob) -> std::result::Result<ScanOutcome, String> {
        match self {
            Setup::Feeding2d { scene, factory, .. } => {
                let task = crate::sweep::exec::feeding2d_task(scene, job.seed, *factory)?;
                let (demo, oracle) = (task.demo(), task.oracle());
                let cand = task.candidate(job.delta).map_err(|e| e.to_string())?;
                let v = oracle.verdict(&cand).map_err(|e| e.to_string())?;
                let d = oracle.verdict(demo).map_err(|e| e.to_string())?;
                let clearance = v
                    .measurements
                    .get(psps_oracles::geometric::keys::MIN_CLEARANCE_PX)
                    .copied();
                Ok(ScanOutcome {
                    target_g: None,
                    demo_g: None,
                    valid: true,
                    success: v.success,
                    clearance_px: clearance,
                    value: f64::from(u8::from(v.success)),
                    reference: f64::from(u8::from(d.success)),
                    reason: v.reason,
                    error: None,
                })
            }
            Setup::Rice {
                path,
                threshold,
                food,
                factory,
                key,
            } => ORACLES.with(|cell| {
                let mut map = cell.borrow_mut();
                let slot = (key.clone(), job.seed);
                if !map.contains_key(&slot) {
                    let made = crate::sweep::exec::rice_oracle(
                        path,
                        food.as_deref(),
                        *threshold,
                        job.seed,
                    )?;
                    map.insert(slot.clone(), made);
                }
                let (demo, oracle) = map.get_mut(&slot).expect("inserted above");
                let cand = factory
                    .candidate(demo, job.delta)
                    .map_err(|e| e.to_string())?;
                let v = oracle
                    .judge(&Query {
                        iteration: 0,
                        delta: job.delta,
                        candidate: &cand,
                        demo,
                    })
                    .map_err(|e| e.to_string())?;
                let measured =
                    psps_oracles::measurements::RolloutMeasurements::read(&v.measurements)
                        .map_err(|e| e.to_string())?;
                let (target, demo_g) = (measured.target_mass_g, measured.demo_mass_g);
                let valid = measured.valid;
                Ok(ScanOutcome {
                    target_g: Some(target),
                    demo_g: Some(demo_g),
                    valid,
                    success: v.success,
                    clearance_px: None,
                    value: if valid { target } else { 0.0 },
                    reference: demo_g,
                    reason: v.reason,
                    error: None,
                })
            }),
        }
    }
}

/// A folder that holds a scan of another setup key is refused before
/// anything in it changes, saying why: the setup differs, or the folder was
/// written by a psps that keyed setups by their files' bytes rather than by
/// the task's provenance ([`setup_key`]).
fn refuse_another_setup(out: &Path, key: &str) -> Result<()> {
    let path = out.join("grid.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let old = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v["grid"]["scan"]["setup"].as_str().map(String::from));
    match old {
        Some(old) if old != key => Err(bad_input(format!(
            "{}: this folder holds a scan of setup {old}, and this setup's key is {key}: either the setup differs (scene, demo, URDF, physics, food, threshold or candidate factory), or the folder was written by an older psps, which keyed a setup by its files' bytes instead of the task's provenance; scan into another --out (its rows stay readable where they are)",
            out.display()
        ))),
        _ => Ok(()),
    }
}

/// Runs (or resumes) the scan of `setup` at `deltas` on seeds `0..seeds`
/// in `out`, on `jobs` threads; returns the rows and statistics (nothing
/// written but runs.jsonl). A rollout that failed to run is an error naming it.
pub fn scan(
    scene_arg: &str,
    setup: &Setup,
    deltas: &[f64],
    seeds: u64,
    jobs: Option<usize>,
    bootstrap: &BootstrapConfig,
    out: &Path,
) -> Result<ScanResult> {
    let lock = store::FolderLock::take(out).map_err(|e| bad_input(e.to_string()))?;
    refuse_another_setup(out, setup.key())?;
    let mine: Vec<ScanJob> = deltas
        .iter()
        .flat_map(|&delta| {
            (0..seeds).map(move |seed| ScanJob {
                scene: scene_arg.to_string(),
                setup: setup.key().to_string(),
                delta,
                seed,
            })
        })
        .collect();
    let ids: BTreeSet<String> = mine.iter().map(Job::id).collect();
    let description = serde_json::json!({
        "scan": {
            "scene": scene_arg,
            "setup": setup.key(),
            "deltas": deltas,
            "seeds": seeds,
        }
    });
    let batch = Batch {
        what: "scan",
        unit: "rollouts",
        shard: None,
        jobs,
    };
    crate::sweep::run_batch(
        lock,
        &ids,
        description,
        &mine,
        &batch,
        &|job: &ScanJob| setup.execute(job),
        &ScanOutcome::failed,
        &|row: &Row<ScanJob, ScanOutcome>| match &row.result.error {
            Some(e) => format!(
                "delta {} seed {}: error: {e}",
                row.params.delta, row.params.seed
            ),
            None => format!(
                "delta {} seed {}: {}{}",
                row.params.delta,
                row.params.seed,
                row.result
                    .target_g
                    .map_or(String::new(), |g| format!("{g:.2} g, ")),
                if row.result.success {
                    "success"
                } else {
                    "failure"
                }
            ),
        },
    )
    .map_err(|e| match e {
        crate::sweep::SweepError::Store(store::StoreError::Io { .. }) => {
            internal("writing the scan's rows", e)
        }
        e => bad_input(e.to_string()),
    })?;
    let (all, _, _) = store::read_rows::<ScanJob, ScanOutcome>(&out.join("runs.jsonl"))
        .map_err(|e| bad_input(e.to_string()))?;
    let mut rows: Vec<Row<ScanJob, ScanOutcome>> =
        all.into_iter().filter(|r| ids.contains(&r.id)).collect();
    rows.sort_by(|a, b| {
        a.params
            .delta
            .total_cmp(&b.params.delta)
            .then(a.params.seed.cmp(&b.params.seed))
    });
    if let Some(bad) = rows.iter().find(|r| r.result.error.is_some()) {
        return Err(internal(
            format!(
                "scan rollout delta {} seed {} (row {} of {})",
                bad.params.delta,
                bad.params.seed,
                bad.id,
                out.join("runs.jsonl").display()
            ),
            anyhow::anyhow!("{}", bad.result.error.clone().unwrap_or_default()),
        ));
    }
    let seed_list: Vec<u64> = (0..seeds).collect();
    let index: BTreeMap<(u64, u64), &ScanOutcome> = rows
        .iter()
        .map(|r| ((r.params.delta.to_bits(), r.params.seed), &r.result))
        .collect();
    let get = |d: f64, s: u64| {
        index
            .get(&(d.to_bits(), s))
            .copied()
            .ok_or_else(|| internal("scan", anyhow::anyhow!("no row for delta {d} seed {s}")))
    };
    let mut values = Vec::new();
    let mut reference = Vec::new();
    for &s in &seed_list {
        let row: Vec<f64> = deltas
            .iter()
            .map(|&d| get(d, s).map(|o| o.value))
            .collect::<Result<_>>()?;
        values.push(row);
        reference.push(get(deltas[0], s)?.reference);
    }
    let table = ScanTable {
        deltas: deltas.to_vec(),
        seeds: seed_list,
        values,
        reference,
    };
    let stats = stats::analyze(&table, setup.fraction(), bootstrap)
        .map_err(|e| internal("scan statistics", e))?;
    Ok(ScanResult { rows, stats })
}

/// `scan.json`: what the scan found.
#[derive(Debug, Clone, Serialize)]
pub struct ScanSummary {
    /// The scene as given.
    pub scene: String,
    /// The setup's key.
    pub setup: String,
    /// Unit of delta (`rad` or `px`).
    pub unit: String,
    /// What is averaged: `target_g` (rice-serving, 0 for an invalid rollout) or `success` (1/0).
    pub value: String,
    /// The threshold fraction.
    pub threshold_fraction: f64,
    /// Mean over seeds of the reference (the demo's grams, or its verdict).
    pub reference_mean: f64,
    /// The threshold on the mean curve (g, or a success rate).
    pub threshold: f64,
    /// The deltas.
    pub deltas: Vec<f64>,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Mean and spread per delta.
    pub per_delta: Vec<stats::DeltaStat>,
    /// delta*: where the mean crosses the threshold (`null` outside the range).
    pub delta_star: Option<f64>,
    /// `inside`, `below_range` or `above_range`.
    pub delta_star_kind: String,
    /// Its bootstrap interval over seeds.
    pub interval: stats::Interval,
    /// Whether the mean curve is non-increasing within its noise.
    pub monotone: bool,
    /// The rises that break monotony.
    pub rises: Vec<stats::Rise>,
    /// Pooled standard deviation over seeds.
    pub pooled_sd: f64,
}

impl ScanSummary {
    /// The summary of a scan.
    pub fn new(scene: &str, setup: &Setup, s: &ScanStats) -> Self {
        Self {
            scene: scene.to_string(),
            setup: setup.key().to_string(),
            unit: setup.unit().into(),
            value: match setup {
                Setup::Feeding2d { .. } => "success".into(),
                Setup::Rice { .. } => "target_g".into(),
            },
            threshold_fraction: s.fraction,
            reference_mean: s.reference_mean,
            threshold: s.threshold,
            deltas: s.per_delta.iter().map(|p| p.delta).collect(),
            seeds: Vec::new(),
            per_delta: s.per_delta.clone(),
            delta_star: s.delta_star.delta(),
            delta_star_kind: s.delta_star.kind().into(),
            interval: s.interval.clone(),
            monotone: s.monotone,
            rises: s.rises.clone(),
            pooled_sd: s.pooled_sd,
        }
    }
}

/// The CSV text of a scan's rows.
pub fn scan_csv(rows: &[Row<ScanJob, ScanOutcome>]) -> String {
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    let mut s = String::from("delta,seed,target_g,valid,success,demo_g,clearance_px\n");
    for r in rows {
        let o = &r.result;
        s += &format!(
            "{},{},{},{},{},{},{}\n",
            r.params.delta,
            r.params.seed,
            opt(o.target_g),
            u8::from(o.valid),
            u8::from(o.success),
            opt(o.demo_g),
            opt(o.clearance_px)
        );
    }
    s
}

/// Writes scan.csv, scan.json and Fig. 5 (with a run's attempts) into `out`.
pub fn write_outputs(
    scene: &str,
    setup: &Setup,
    r: &ScanResult,
    seeds: u64,
    attempts: Option<&[(f64, f64, bool)]>,
    out: &Path,
) -> Result<()> {
    let mut summary = ScanSummary::new(scene, setup, &r.stats);
    summary.seeds = (0..seeds).collect();
    let w = |p: PathBuf, text: String| {
        std::fs::write(&p, text).map_err(|e| internal(format!("writing {}", p.display()), e))
    };
    w(out.join("scan.csv"), scan_csv(&r.rows))?;
    w(
        out.join("scan.json"),
        serde_json::to_string_pretty(&summary).map_err(|e| internal("serializing scan.json", e))?
            + "\n",
    )?;
    figure::write(
        r,
        setup.unit(),
        matches!(setup, Setup::Rice { .. }),
        attempts,
        &out.join("fig5.png"),
        &out.join("fig5.svg"),
    )
}

/// The attempts of a `psps run` folder, for Fig. 5: (delta, value, success).
fn run_attempts(dir: &Path) -> Result<Vec<(f64, f64, bool)>> {
    let p = dir.join("summary.json");
    let text = std::fs::read_to_string(&p).map_err(|e| {
        bad_input(format!(
            "--run {}: {e} (expected the --out folder of a `psps run`)",
            p.display()
        ))
    })?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| bad_input(format!("--run {}: {e}", p.display())))?;
    let nums = |k: &str| -> Option<Vec<f64>> {
        v.get(k)?
            .as_array()?
            .iter()
            .map(|x| x.as_f64())
            .collect::<Option<Vec<_>>>()
    };
    let deltas = nums("deltas")
        .ok_or_else(|| bad_input(format!("--run {}: no `deltas` list", p.display())))?;
    let successes: Vec<bool> = v
        .get("successes")
        .and_then(|x| x.as_array())
        .and_then(|a| a.iter().map(|x| x.as_bool()).collect::<Option<Vec<_>>>())
        .ok_or_else(|| bad_input(format!("--run {}: no `successes` list", p.display())))?;
    let values = nums("masses_g")
        .unwrap_or_else(|| successes.iter().map(|&s| f64::from(u8::from(s))).collect());
    if deltas.len() != successes.len() || deltas.len() != values.len() {
        return Err(bad_input(format!(
            "--run {}: `deltas`, `successes` and `masses_g` differ in length",
            p.display()
        )));
    }
    Ok(deltas
        .into_iter()
        .zip(values)
        .zip(successes)
        .map(|((d, m), s)| (d, m, s))
        .collect())
}

/// Runs `psps scan`: exit 0, or 2 on bad input.
pub fn execute(args: &ScanArgs) -> Result<u8> {
    if args.seeds == 0 {
        return Err(bad_input("--seeds: expected K >= 1 (seeds 0 to K-1)"));
    }
    if args.seeds > 10_000 {
        return Err(bad_input("--seeds: at most 10000"));
    }
    if args.bootstrap == 0 {
        return Err(bad_input("--bootstrap: expected N >= 1 resamples"));
    }
    let setup = Setup::new(&args.scene, args.threshold, None, args.candidate.factory()?)?;
    let deltas = parse_deltas(args.deltas.as_deref().unwrap_or(match setup {
        Setup::Feeding2d { .. } => FEEDING2D_DELTAS,
        Setup::Rice { .. } => RICE_DELTAS,
    }))
    .map_err(|e| bad_input(format!("--deltas: {e}")))?;
    let attempts = match &args.run {
        Some(d) => Some(run_attempts(d)?),
        None => None,
    };
    let name = scene::locate(&args.scene)?.name;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join("scan").join(&name));
    let boot = BootstrapConfig {
        resamples: args.bootstrap,
        ..BootstrapConfig::default()
    };
    let r = scan(
        &args.scene,
        &setup,
        &deltas,
        args.seeds,
        args.jobs,
        &boot,
        &out,
    )?;
    write_outputs(
        &args.scene,
        &setup,
        &r,
        args.seeds,
        attempts.as_deref(),
        &out,
    )?;
    let u = setup.unit();
    let (first, last) = (deltas[0], deltas[deltas.len() - 1]);
    let fmt = |x: Option<f64>, kind: &str| match x {
        Some(d) => format!("{d:.5}"),
        None if kind == "below_range" => format!("below {first}"),
        None => format!("above {last}"),
    };
    println!(
        "psps scan: {} deltas x {} seeds on {}: delta* = {} {u} (90% bootstrap interval [{}, {}]), threshold {:.3}{} ({}% of {:.3}); {}",
        deltas.len(),
        args.seeds,
        name,
        fmt(r.stats.delta_star.delta(), r.stats.delta_star.kind()),
        fmt(r.stats.interval.lo, &r.stats.interval.lo_kind),
        fmt(r.stats.interval.hi, &r.stats.interval.hi_kind),
        r.stats.threshold,
        if matches!(setup, Setup::Rice { .. }) { " g" } else { " success rate" },
        r.stats.fraction * 100.0,
        r.stats.reference_mean,
        if r.stats.monotone {
            "monotone within noise".to_string()
        } else {
            format!("NOT monotone within noise ({} rises)", r.stats.rises.len())
        }
    );
    println!("  wrote {}", out.display());
    Ok(crate::exit::OK)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 14: a scan's setup is keyed by the task's provenance: the same
    /// setup found through another path, on another pile seed or with
    /// another drawn 2D demonstration (what the scan's seeds vary) keeps its
    /// key; any recorded part of the setup, or the candidate factory,
    /// changes it.
    #[test]
    fn the_setup_key_is_the_tasks_provenance() {
        let loc = scene::locate("feeding-2d").unwrap();
        let Scene::Feeding2d(s) = scene::load(&loc).unwrap() else {
            panic!("feeding-2d is a 2D scene")
        };
        let f = CandidateFactory::default();
        let p = crate::sweep::exec::feeding2d_task(&s, 0, f)
            .unwrap()
            .provenance()
            .clone();
        let key = setup_key(&p, &f);
        assert_eq!(key.len(), 16);
        let other_demo = crate::sweep::exec::feeding2d_task(&s, 7, f)
            .unwrap()
            .provenance()
            .clone();
        assert_ne!(other_demo.demo_hash, p.demo_hash);
        assert_eq!(setup_key(&other_demo, &f), key, "the seeds' demos");
        let same: [fn(&mut psps_oracles::provenance::Provenance); 3] = [
            |p| p.scene_file = "/elsewhere/feeding-2d.toml".into(),
            |p| p.pile_seed = Some(3),
            |p| p.urdf_file = Some("/elsewhere/pepper.urdf".into()),
        ];
        for change in same {
            let mut q = p.clone();
            change(&mut q);
            assert_eq!(setup_key(&q, &f), key, "{q:?}");
        }
        let differ: [fn(&mut psps_oracles::provenance::Provenance); 5] = [
            |p| p.scene_hash = "0000000000000000".into(),
            |p| p.threshold = Some(0.4),
            |p| p.food = Some("candy".into()),
            |p| p.urdf_hash = Some("0123456789abcdef".into()),
            |p| p.kind = "rice-serving".into(),
        ];
        for change in differ {
            let mut q = p.clone();
            change(&mut q);
            assert_ne!(setup_key(&q, &f), key, "{q:?}");
        }
        let discrete = CandidateFactory {
            smoother: psps::SmootherKind::Discrete,
            ..f
        };
        assert_ne!(setup_key(&p, &discrete), key);
        // the scan of the scene has that key
        let setup = Setup::new("feeding-2d", None, None, f).unwrap();
        assert_eq!(setup.key(), key);
    }

    /// A folder holding a scan of another setup key (a setup that differs,
    /// or one written by a psps that keyed setups by their files' bytes) is
    /// refused before anything in it changes, saying so.
    #[test]
    fn a_folder_of_another_setup_key_is_refused_saying_why() {
        let dir = std::env::temp_dir().join(format!("psps-scan-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let grid = r#"{"fingerprint":"x","runs":2,"grid":{"scan":{"setup":"00000000deadbeef"}}}"#;
        std::fs::write(dir.join("grid.json"), grid).unwrap();
        let e = format!(
            "{:#}",
            refuse_another_setup(&dir, "0123456789abcdef").unwrap_err()
        );
        assert!(
            e.contains("00000000deadbeef") && e.contains("older psps") && e.contains("--out"),
            "{e}"
        );
        assert_eq!(
            crate::exit::classify(&refuse_another_setup(&dir, "x").unwrap_err()),
            crate::exit::BAD_INPUT
        );
        refuse_another_setup(&dir, "00000000deadbeef").unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("grid.json")).unwrap(),
            grid
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
