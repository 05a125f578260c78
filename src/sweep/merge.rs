//! `psps merge DIR...`: combines sweep folders (shards, or resumed pieces)
//! into `summary.csv`, one row per schedule (and teacher) aggregated over its
//! seeds, and figures of the cost ratio and the failures per schedule. When
//! the folders hold the ground truth (`truth.json`, a sweep with
//! `truth_deltas`), each group is scored against it ([`GroupScores`]) and
//! two more figures are drawn: error against failed queries, and the
//! true-success rate.
//!
//! The rows are grouped by [`RunSpec::schedule_key`] and sorted by it; inside a
//! group the runs are taken in id order, so sharded-then-merged and whole
//! give the same bytes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::Args;

use super::grid::{Named, RunSpec};
use super::store::{read_rows, RunRow, StoreError};
pub use super::summary::{GroupScores, ScheduleSummary};

/// `psps merge`: the flags.
#[derive(Debug, Args, Clone)]
pub struct MergeArgs {
    /// Sweep output folders (each with a runs.jsonl).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Where to write summary.csv and the figures.
    #[arg(long, value_name = "DIR", default_value = "out/merged")]
    pub out: PathBuf,
}

/// Bad input to a merge (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A folder without runs.jsonl.
    #[error("{0}: no runs.jsonl here (expected the --out folder of a `psps sweep`)")]
    NotASweep(String),
    /// A runs.jsonl that cannot be read.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Two folders disagree about the same run: not the same code or grid.
    #[error("run {id} differs between {a} and {b}: were they made by the same psps version?")]
    Conflict {
        /// The run id.
        id: String,
        /// One folder.
        a: String,
        /// The other.
        b: String,
    },
    /// No runs at all.
    #[error("the folders hold no finished runs")]
    Empty,
    /// Writing the outputs failed.
    #[error("{0}: {1}")]
    Write(String, String),
    /// A truth.json that cannot be read or disagrees with another.
    #[error("{0}")]
    Truth(String),
}

/// A setup's truth and the folder whose `truth.json` holds it (its scan's
/// rows give each pile's own delta*, [`super::truth::per_pile`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TruthAt {
    /// The truth.
    pub truth: super::truth::Truth,
    /// The sweep folder.
    pub dir: PathBuf,
}

/// z of a two-sided 90% interval.
const Z90: f64 = 1.644_853_626_951_472_2;

/// The Wilson score interval of `k` successes in `n` at [`Z90`].
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (n, p, z2) = (n as f64, k as f64 / n as f64, Z90 * Z90);
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z90 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Scores each group's runs against the truth of its setup (`truth` maps
/// [`super::truth::setup_text`] to it), pooled and, where the scan has the
/// run's pile, against that pile's own delta*; groups without a delta* stay
/// unscored. A truth folder whose scan rows cannot be read is an error.
pub fn score_summaries(
    summaries: &mut [ScheduleSummary],
    rows: &[RunRow],
    truth: &BTreeMap<String, TruthAt>,
) -> Result<(), MergeError> {
    for s in summaries.iter_mut() {
        let Some(at) = truth.get(&super::truth::setup_text(&s.params)) else {
            continue;
        };
        let Some(d) = at.truth.delta_star else {
            continue;
        };
        let piles = super::truth::per_pile(&at.dir, &at.truth, s.params.threshold_or_default())
            .map_err(|e| MergeError::Truth(format!("{e:#}")))?;
        let scores: Vec<super::truth::Score> = rows
            .iter()
            .filter(|r| r.params.schedule_key() == s.key && r.result.error.is_none())
            .map(|r| {
                let own = piles.get(&r.params.seed).and_then(|c| c.delta());
                super::truth::score(&r.result, r.params.schedule, d, own)
            })
            .collect();
        if scores.is_empty() {
            continue;
        }
        let n = scores.len();
        let errs: Vec<f64> = scores.iter().map(|x| x.delta_error).collect();
        let m = mean(&errs).unwrap_or(f64::NAN);
        let sd = if n > 1 {
            (errs.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let half = Z90 * sd / (n as f64).sqrt();
        let ok = scores.iter().filter(|x| x.true_success).count();
        let (lo, hi) = wilson(ok, n);
        let contained: Vec<f64> = scores
            .iter()
            .filter_map(|x| x.queries_to_contain.map(|q| q as f64))
            .collect();
        let own: Vec<(f64, bool)> = scores.iter().filter_map(|x| x.pile).collect();
        let own_errors: Vec<f64> = own.iter().map(|p| p.0).collect();
        s.scores = Some(GroupScores {
            delta_star: d,
            scored: n,
            delta_error_mean: m,
            delta_error_lo: m - half,
            delta_error_hi: m + half,
            abs_error_mean: errs.iter().map(|e| e.abs()).sum::<f64>() / n as f64,
            unsafe_rate: scores.iter().filter(|x| x.unsafe_answer).count() as f64 / n as f64,
            true_success_rate: ok as f64 / n as f64,
            true_success_lo: lo,
            true_success_hi: hi,
            contained_runs: contained.len(),
            queries_to_contain_mean: mean(&contained),
            pile_scored: own.len(),
            pile_delta_error_mean: mean(&own_errors),
            pile_unsafe_rate: (!own.is_empty())
                .then(|| own.iter().filter(|p| p.1).count() as f64 / own.len() as f64),
        });
    }
    Ok(())
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Reads and de-duplicates the rows of several sweep folders, sorted by id.
pub fn collect_rows(dirs: &[PathBuf]) -> Result<Vec<RunRow>, MergeError> {
    let mut by_id: BTreeMap<String, (RunRow, String)> = BTreeMap::new();
    for dir in dirs {
        let path = dir.join("runs.jsonl");
        if !path.exists() {
            return Err(MergeError::NotASweep(dir.display().to_string()));
        }
        let (rows, _, partial) = read_rows::<RunSpec, super::store::RunOutcome>(&path)?;
        if partial > 0 {
            eprintln!(
                "merge: {}: ignoring a partial last line ({partial} bytes) of an interrupted sweep",
                path.display()
            );
        }
        for r in rows {
            match by_id.get(&r.id) {
                Some((old, where_)) if old != &r => {
                    return Err(MergeError::Conflict {
                        id: r.id.clone(),
                        a: where_.clone(),
                        b: dir.display().to_string(),
                    })
                }
                Some(_) => {}
                None => {
                    by_id.insert(r.id.clone(), (r, dir.display().to_string()));
                }
            }
        }
    }
    if by_id.is_empty() {
        return Err(MergeError::Empty);
    }
    Ok(by_id.into_values().map(|(r, _)| r).collect())
}

/// The union of the folders' `truth.json`; two folders that disagree on a
/// setup's truth are an error.
pub fn collect_truth(dirs: &[PathBuf]) -> Result<BTreeMap<String, TruthAt>, MergeError> {
    let mut all: BTreeMap<String, (super::truth::Truth, &PathBuf)> = BTreeMap::new();
    for dir in dirs {
        let Some(map) = super::truth::read(dir).map_err(|e| MergeError::Truth(format!("{e:#}")))?
        else {
            continue;
        };
        for (k, t) in map {
            match all.get(&k) {
                Some((old, where_)) if old != &t => {
                    return Err(MergeError::Truth(format!(
                        "the truth of {k} differs between {} and {}",
                        where_.display(),
                        dir.display()
                    )))
                }
                Some(_) => {}
                None => {
                    all.insert(k, (t, dir));
                }
            }
        }
    }
    Ok(all
        .into_iter()
        .map(|(k, (truth, dir))| {
            (
                k,
                TruthAt {
                    truth,
                    dir: dir.clone(),
                },
            )
        })
        .collect())
}

/// Aggregates rows (any order) per schedule, sorted by schedule key.
pub fn summarize(rows: &[RunRow]) -> Vec<ScheduleSummary> {
    let mut groups: BTreeMap<String, Vec<&RunRow>> = BTreeMap::new();
    for r in rows {
        groups.entry(r.params.schedule_key()).or_default().push(r);
    }
    groups
        .into_iter()
        .enumerate()
        .map(|(i, (key, mut group))| {
            group.sort_by(|a, b| a.id.cmp(&b.id));
            let ok: Vec<&&RunRow> = group.iter().filter(|r| r.result.error.is_none()).collect();
            // A run whose learned roughness is 0 has no ratio (null): left out.
            let ratios: Vec<f64> = ok.iter().filter_map(|r| r.result.cost_ratio).collect();
            let m = mean(&ratios).unwrap_or(f64::NAN);
            let std = if ratios.len() > 1 {
                (ratios.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (ratios.len() - 1) as f64)
                    .sqrt()
            } else {
                0.0
            };
            let failures: Vec<f64> = ok.iter().map(|r| r.result.failures as f64).collect();
            let widths: Vec<f64> = ok
                .iter()
                .filter_map(|r| r.result.bracket_hi.map(|hi| hi - r.result.bracket_lo))
                .collect();
            let firsts: Vec<f64> = ok
                .iter()
                .filter_map(|r| r.result.queries_to_first_failure.map(|q| q as f64))
                .collect();
            let masses: Vec<f64> = ok.iter().filter_map(|r| r.result.final_mass_g).collect();
            let demo_g: Vec<f64> = ok.iter().filter_map(|r| r.result.demo_mass_g).collect();
            ScheduleSummary {
                label: format!("S{}", i + 1),
                key,
                params: group[0].params.clone(),
                runs: group.len(),
                errors: group.len() - ok.len(),
                cost_ratio_mean: m,
                cost_ratio_std: std,
                cost_ratio_min: ratios.iter().copied().fold(f64::INFINITY, f64::min),
                cost_ratio_max: ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                failures_mean: mean(&failures).unwrap_or(f64::NAN),
                failures_total: ok.iter().map(|r| r.result.failures).sum(),
                bracket_width_mean: mean(&widths),
                no_failure_runs: ok.iter().filter(|r| r.result.bracket_hi.is_none()).count(),
                first_failure_mean: mean(&firsts),
                final_mass_g_mean: mean(&masses),
                demo_mass_g_mean: mean(&demo_g),
                scores: None,
            }
        })
        .collect()
}

/// The CSV text of the summaries (header and one row per schedule).
pub fn summary_csv(summaries: &[ScheduleSummary]) -> String {
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    let mut s = String::from(
        "label,scene,schedule,delta0,growth,split,iterations,feedback,trials,smoother,food,runs,errors,\
         cost_ratio_mean,cost_ratio_std,cost_ratio_min,cost_ratio_max,failures_mean,failures_total,\
         bracket_width_mean,no_failure_runs,first_failure_mean,final_mass_g_mean,threshold,teacher,\
         delta_star,scored,delta_error_mean,delta_error_lo,delta_error_hi,abs_error_mean,unsafe_rate,\
         true_success_rate,true_success_lo,true_success_hi,contained_runs,queries_to_contain_mean,\
         pile_scored,pile_delta_error_mean,pile_unsafe_rate,demo_mass_g_mean\n",
    );
    for x in summaries {
        let p = &x.params;
        let scores = x.scores.as_ref().map_or_else(
            || ",".repeat(14),
            |g| {
                format!(
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    g.delta_star,
                    g.scored,
                    g.delta_error_mean,
                    g.delta_error_lo,
                    g.delta_error_hi,
                    g.abs_error_mean,
                    g.unsafe_rate,
                    g.true_success_rate,
                    g.true_success_lo,
                    g.true_success_hi,
                    g.contained_runs,
                    opt(g.queries_to_contain_mean),
                    g.pile_scored,
                    opt(g.pile_delta_error_mean),
                    opt(g.pile_unsafe_rate)
                )
            },
        );
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            x.label,
            csv_field(&p.scene),
            p.schedule,
            opt(p.delta0),
            p.growth,
            p.split,
            p.iterations,
            p.feedback,
            p.trials,
            p.smoother.name(),
            p.food.clone().unwrap_or_default(),
            x.runs,
            x.errors,
            x.cost_ratio_mean,
            x.cost_ratio_std,
            x.cost_ratio_min,
            x.cost_ratio_max,
            x.failures_mean,
            x.failures_total,
            opt(x.bracket_width_mean),
            x.no_failure_runs,
            opt(x.first_failure_mean),
            opt(x.final_mass_g_mean),
            opt(p.threshold),
            csv_field(p.teacher.as_deref().unwrap_or("oracle")),
            scores,
            opt(x.demo_mass_g_mean),
        );
    }
    s
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `psps merge`: writes summary.csv and the figures; returns the summaries.
pub fn merge(args: &MergeArgs) -> Result<Vec<ScheduleSummary>, MergeError> {
    let rows = collect_rows(&args.dirs)?;
    let mut summaries = summarize(&rows);
    let truth = collect_truth(&args.dirs)?;
    score_summaries(&mut summaries, &rows, &truth)?;
    let werr = |p: &Path, e: String| MergeError::Write(p.display().to_string(), e);
    std::fs::create_dir_all(&args.out).map_err(|e| werr(&args.out, e.to_string()))?;
    let csv_path = args.out.join("summary.csv");
    std::fs::write(&csv_path, summary_csv(&summaries))
        .map_err(|e| werr(&csv_path, e.to_string()))?;
    super::plot::sweep_bars(&args.out, &summaries).map_err(|e| werr(&args.out, e))?;
    if summaries.iter().any(|s| s.scores.is_some()) {
        super::plot::truth_figures(&args.out, &summaries).map_err(|e| werr(&args.out, e))?;
    }
    eprintln!(
        "merge: {} runs, {} schedules -> {}",
        rows.len(),
        summaries.len(),
        csv_path.display()
    );
    Ok(summaries)
}

#[cfg(test)]
mod tests {
    use super::super::grid::{FeedbackKind, ScheduleKind};
    use super::super::store::RunOutcome;
    use super::*;

    fn row(seed: u64, growth: f64, ratio: f64, hi: Option<f64>) -> RunRow {
        let params = RunSpec {
            scene: "feeding-2d".into(),
            schedule: ScheduleKind::Paper,
            delta0: None,
            growth,
            split: 0.5,
            iterations: 6,
            feedback: FeedbackKind::None,
            trials: 1,
            smoother: psps::SmootherKind::Spline,
            food: None,
            threshold: None,
            teacher: None,
            seed,
        };
        RunRow {
            id: params.id(),
            params,
            result: RunOutcome {
                budget_misses: Vec::new(),
                true_success: None,
                deltas: vec![1.0],
                successes: vec![true],
                bracket_lo: 1.0,
                bracket_hi: hi,
                best_delta: Some(1.0),
                demo_cost: ratio,
                best_cost: 1.0,
                cost_ratio: Some(ratio),
                failures: usize::from(hi.is_some()),
                queries_to_first_failure: hi.map(|_| 2),
                final_mass_g: None,
                demo_mass_g: None,
                error: None,
            },
        }
    }

    /// Issue 14: delta* is the mean over piles, so an oracle run can be
    /// flagged unsafe while safe on its own pile. Where the truth scan holds
    /// the run's pile, the run is also scored against that pile's own
    /// crossing (threshold x that pile's demo grams); the pooled score stays.
    #[test]
    fn runs_are_also_scored_against_their_own_piles_delta_star() {
        use crate::scan::{ScanJob, ScanOutcome};
        let dir = std::env::temp_dir().join(format!("psps-merge-piles-{}", std::process::id()));
        let scan_dir = dir.join("truth").join("k");
        std::fs::create_dir_all(&scan_dir).unwrap();
        // pile 0: demo 20 g, so 10 g at 0.5: 12, 9, 6 g cross at 0.09 + 2/3 x 0.01;
        // pile 1: demo 22 g, 11 g: 14, 12, 8 g cross at 0.1 + 1/4 x 0.01.
        let piles = [(0u64, 20.0, [12.0, 9.0, 6.0]), (1, 22.0, [14.0, 12.0, 8.0])];
        let mut lines = String::new();
        for (seed, demo, grams) in piles {
            for (delta, g) in [0.09, 0.1, 0.11].into_iter().zip(grams) {
                let job = ScanJob {
                    scene: "x".into(),
                    setup: "k".into(),
                    delta,
                    seed,
                };
                let row = super::super::store::Row {
                    id: crate::sweep::Job::id(&job),
                    params: job,
                    result: ScanOutcome {
                        target_g: Some(g),
                        demo_g: Some(demo),
                        valid: true,
                        success: g >= 0.5 * demo,
                        clearance_px: None,
                        value: g,
                        reference: demo,
                        reason: String::new(),
                        error: None,
                    },
                };
                lines += &(serde_json::to_string(&row).unwrap() + "\n");
            }
        }
        std::fs::write(scan_dir.join("runs.jsonl"), lines).unwrap();
        let truth = super::super::truth::Truth {
            key: "k".into(),
            delta_star: Some(0.0997),
            delta_star_kind: "inside".into(),
            lo: Some(0.099),
            hi: Some(0.1004),
            spec: super::super::grid::TruthSpec {
                deltas: "0.09..0.11:0.01".into(),
                seeds: 2,
            },
        };
        let own = super::super::truth::per_pile(&dir, &truth, 0.5).unwrap();
        let at = |s: u64| own[&s].delta().unwrap();
        assert!((at(0) - (0.09 + 0.01 * 2.0 / 3.0)).abs() < 1e-12, "{own:?}");
        assert!((at(1) - 0.1025).abs() < 1e-12, "{own:?}");
        // seed 0 learned 0.095 (safe both ways), seed 1 learned 0.1 (above the
        // pooled 0.0997, below its own 0.1025), seed 5 (not scanned) 0.09
        let rows: Vec<RunRow> = [(0, 0.095), (1, 0.1), (5, 0.09)]
            .into_iter()
            .map(|(seed, learned)| {
                let mut r = row(seed, 2.0, 2.0, Some(0.2));
                r.result.best_delta = Some(learned);
                r
            })
            .collect();
        let mut sums = summarize(&rows);
        let text = super::super::truth::setup_text(&rows[0].params);
        let map = BTreeMap::from([(
            text,
            TruthAt {
                truth,
                dir: dir.clone(),
            },
        )]);
        score_summaries(&mut sums, &rows, &map).unwrap();
        let g = sums[0].scores.as_ref().unwrap();
        assert_eq!(g.scored, 3);
        assert!(
            (g.unsafe_rate - 1.0 / 3.0).abs() < 1e-12,
            "pooled: seed 1 is above 0.0997"
        );
        assert_eq!(g.pile_scored, 2);
        assert_eq!(
            g.pile_unsafe_rate,
            Some(0.0),
            "on its own pile seed 1 is safe"
        );
        let want = ((0.095 - at(0)) + (0.1 - at(1))) / 2.0;
        assert!((g.pile_delta_error_mean.unwrap() - want).abs() < 1e-12);
        let csv = summary_csv(&sums);
        let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let vals: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(head.len(), vals.len());
        let col = |n: &str| vals[head.iter().position(|h| *h == n).unwrap()];
        assert_eq!((col("pile_scored"), col("pile_unsafe_rate")), ("2", "0"));
        // an older folder without the scan's rows: no pile scores, the pooled ones as before
        std::fs::remove_dir_all(&dir).unwrap();
        let mut sums = summarize(&rows);
        score_summaries(&mut sums, &rows, &map).unwrap();
        let g = sums[0].scores.as_ref().unwrap();
        assert_eq!((g.scored, g.pile_scored, g.pile_unsafe_rate), (3, 0, None));
    }

    #[test]
    fn aggregates_per_schedule_independent_of_order() {
        let rows = vec![
            row(0, 2.0, 2.0, Some(1.5)),
            row(1, 2.0, 4.0, None),
            row(0, 3.0, 10.0, Some(2.0)),
        ];
        let mut reversed = rows.clone();
        reversed.reverse();
        let a = summarize(&rows);
        assert_eq!(a, summarize(&reversed));
        assert_eq!(a.len(), 2);
        let g2 = a.iter().find(|s| s.params.growth == 2.0).unwrap();
        assert_eq!(g2.runs, 2);
        assert_eq!(g2.cost_ratio_mean, 3.0);
        assert!((g2.cost_ratio_std - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(g2.failures_total, 1);
        assert_eq!(g2.no_failure_runs, 1);
        assert_eq!(g2.bracket_width_mean, Some(0.5));
        assert_eq!(summary_csv(&a), summary_csv(&summarize(&reversed)));
    }
}
