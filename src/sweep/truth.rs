//! The ground truth a sweep's runs are scored against: for each setup of
//! the grid (scene, food, threshold, smoother: what the noise-free oracle's
//! answer depends on, not the schedule, the teacher or the seed) one
//! `psps scan`, run once and cached in `<out>/truth/<setup key>/` (its
//! rows resume like any sweep's), and `<out>/truth.json`, the map from each
//! setup to its delta* that `psps merge` reads.
//!
//! The scores of a run ([`score`]): the learned delta minus delta*; unsafe
//! when the learned delta lies above delta*; whether the learned trajectory
//! truly succeeds (the noise-free oracle's verdict on the run's own pile);
//! the failed queries; the queries until the bracket first holds delta*;
//! the cost ratio.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::grid::{Grid, Named, RunSpec, ScheduleKind, TruthSpec};
use super::store::RunOutcome;
use crate::exit::{bad_input, internal};
use crate::scan::Crossing;

/// The file in a sweep folder that maps setups to their truth.
pub const TRUTH_FILE: &str = "truth.json";

/// A run's setup as text: the parameters the noise-free truth depends on.
pub fn setup_text(p: &RunSpec) -> String {
    format!(
        "scene={};food={};threshold={};smoother={}",
        p.scene,
        p.food.as_deref().unwrap_or("default"),
        p.threshold.map_or("default".into(), |t| t.to_string()),
        p.smoother.name()
    )
}

/// One setup's truth, in `truth.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// The scan's setup key (`psps scan`'s, [`crate::scan::setup_key`]: the
    /// task's provenance and the candidate factory; an older folder's key,
    /// of the files' bytes, is read as it is): the folder under `truth/`.
    pub key: String,
    /// delta* (rad or px), `None` when outside the scanned range.
    pub delta_star: Option<f64>,
    /// `inside`, `below_range` or `above_range`.
    pub delta_star_kind: String,
    /// The bootstrap 90% interval's bounds (`None`: outside the range).
    pub lo: Option<f64>,
    /// Upper bound.
    pub hi: Option<f64>,
    /// The scan's deltas and seeds.
    pub spec: TruthSpec,
}

/// Scans every setup of the grid that `truth.json` lacks (resuming a
/// half-done scan), and writes `truth.json`. Returns the map.
pub fn measure(
    grid: &Grid,
    spec: &TruthSpec,
    out: &Path,
    jobs: Option<usize>,
) -> Result<BTreeMap<String, Truth>> {
    let path = out.join(TRUTH_FILE);
    let mut map = read(out)?.unwrap_or_default();
    let deltas = crate::scan::parse_deltas(&spec.deltas)
        .map_err(|e| bad_input(format!("truth_deltas: {e}")))?;
    let mut setups: BTreeMap<String, RunSpec> = BTreeMap::new();
    for r in grid.runs() {
        setups.entry(setup_text(&r)).or_insert(r);
    }
    for (text, r) in &setups {
        if map.get(text).is_some_and(|t| &t.spec == spec) {
            continue;
        }
        let factory = psps::CandidateFactory {
            smoother: r.smoother,
            distance: psps::DistanceConfig::default(),
        };
        let setup = crate::scan::Setup::new(&r.scene, r.threshold, r.food.as_deref(), factory)?;
        eprintln!(
            "sweep: the ground truth of {text}: psps scan of {} deltas x {} seeds into {}",
            deltas.len(),
            spec.seeds,
            out.join("truth").join(setup.key()).display()
        );
        let dir = out.join("truth").join(setup.key());
        let s = crate::scan::scan(
            &r.scene,
            &setup,
            &deltas,
            spec.seeds,
            jobs,
            &crate::scan::BootstrapConfig::default(),
            &dir,
        )?;
        crate::scan::write_outputs(&r.scene, &setup, &s, spec.seeds, None, &dir)?;
        eprintln!(
            "sweep: delta* = {} ({}), 90% interval [{}, {}]",
            s.stats
                .delta_star
                .delta()
                .map_or("-".into(), |d| format!("{d:.5}")),
            s.stats.delta_star.kind(),
            s.stats
                .interval
                .lo
                .map_or("-".into(), |d| format!("{d:.5}")),
            s.stats
                .interval
                .hi
                .map_or("-".into(), |d| format!("{d:.5}")),
        );
        map.insert(
            text.clone(),
            Truth {
                key: setup.key().to_string(),
                delta_star: s.stats.delta_star.delta(),
                delta_star_kind: s.stats.delta_star.kind().into(),
                lo: s.stats.interval.lo,
                hi: s.stats.interval.hi,
                spec: spec.clone(),
            },
        );
        let text = serde_json::to_string_pretty(&map)
            .map_err(|e| internal("serializing truth.json", e))?;
        std::fs::write(&path, text + "\n")
            .map_err(|e| internal(format!("writing {}", path.display()), e))?;
    }
    Ok(map)
}

/// Reads `<dir>/truth.json`, if the folder has one.
pub fn read(dir: &Path) -> Result<Option<BTreeMap<String, Truth>>> {
    let path = dir.join(TRUTH_FILE);
    match std::fs::read_to_string(&path) {
        Ok(t) => Ok(Some(serde_json::from_str(&t).map_err(|e| {
            bad_input(format!("{}: not a sweep's truth file: {e}", path.display()))
        })?)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(internal(format!("reading {}", path.display()), e)),
    }
}

/// Each pile's own delta* of a setup's truth, by seed: where the pile's
/// curve (the scan's grams at each delta on that seed) first goes below the
/// threshold fraction `fraction` of the demo's grams on that same pile, as
/// the scale oracle judges it, interpolated as the pooled delta*
/// ([`crate::scan::stats::crossing`]). Read from the scan's rows in
/// `<dir>/truth/<key>/runs.jsonl` (no rollout; an older sweep folder
/// merges as it is); seeds the folder holds no complete curve of are left
/// out.
pub fn per_pile(dir: &Path, truth: &Truth, fraction: f64) -> Result<BTreeMap<u64, Crossing>> {
    use crate::scan::{ScanJob, ScanOutcome};
    let path = dir.join("truth").join(&truth.key).join("runs.jsonl");
    let (rows, _, _) = super::store::read_rows::<ScanJob, ScanOutcome>(&path)
        .map_err(|e| bad_input(format!("{}: {e}", path.display())))?;
    let deltas = crate::scan::parse_deltas(&truth.spec.deltas)
        .map_err(|e| bad_input(format!("{}: truth_deltas: {e}", path.display())))?;
    let mut curves: BTreeMap<u64, BTreeMap<u64, &ScanOutcome>> = BTreeMap::new();
    for r in &rows {
        let j = &r.params;
        if j.setup == truth.key && j.seed < truth.spec.seeds && r.result.error.is_none() {
            curves
                .entry(j.seed)
                .or_default()
                .insert(j.delta.to_bits(), &r.result);
        }
    }
    let mut piles = BTreeMap::new();
    for (seed, at) in curves {
        let curve: Option<Vec<(f64, f64)>> = deltas
            .iter()
            .map(|d| at.get(&d.to_bits()).map(|o| (*d, o.value)))
            .collect();
        let (Some(curve), Some(first)) = (curve, at.get(&deltas[0].to_bits())) else {
            continue;
        };
        piles.insert(
            seed,
            crate::scan::stats::crossing(&curve, fraction * first.reference),
        );
    }
    Ok(piles)
}

/// A run scored against its setup's delta*.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// The learned delta (0 when the answer is the demo) minus delta*.
    pub delta_error: f64,
    /// The learned delta lies above delta*: past the true threshold, the
    /// answer is expected to fail more often than not.
    pub unsafe_answer: bool,
    /// The noise-free oracle says the learned trajectory succeeds on the run's pile.
    pub true_success: bool,
    /// Failed queries (the risky ones for the person being fed).
    pub failures: usize,
    /// 1-based query after which the bracket first holds delta*; `None`:
    /// never. The bracket is the largest success and the smallest failure
    /// so far, of the answers the schedule took: every answer, but for
    /// `majority` only its decided ones ([`decided_answers`]).
    pub queries_to_contain: Option<usize>,
    /// Demo roughness over learned roughness.
    pub cost_ratio: Option<f64>,
    /// Against the run's own pile's delta* ([`per_pile`]), when the truth
    /// scan's seeds include the run's seed and the pile's crossing lies
    /// inside the scanned range: (learned delta minus it, whether above it).
    pub pile: Option<(f64, bool)>,
}

/// The answers a schedule of `kind` took from a run's raw answers, one per
/// query: `Some(success)` when the query's answer moved the schedule, `None`
/// when it did not. Every answer of `paper` and `pbisect`; for `majority`
/// the answer that decided its delta (the majority of
/// [`psps::schedule::DEFAULT_MAJORITY_VOTES`] votes), at the query that
/// decided it, and `None` for the votes before.
pub fn decided_answers(
    kind: ScheduleKind,
    deltas: &[f64],
    successes: &[bool],
) -> Vec<Option<bool>> {
    if kind != ScheduleKind::Majority {
        return successes.iter().map(|&s| Some(s)).collect();
    }
    let need = psps::schedule::DEFAULT_MAJORITY_VOTES / 2 + 1;
    let (mut yes, mut no) = (0, 0);
    let mut asked: Option<f64> = None;
    deltas
        .iter()
        .zip(successes)
        .map(|(&d, &ok)| {
            if asked != Some(d) {
                // a new delta: the votes start again (as the schedule does after a decision)
                (yes, no, asked) = (0, 0, Some(d));
            }
            if ok {
                yes += 1;
            } else {
                no += 1;
            }
            if yes >= need || no >= need {
                asked = None;
                Some(yes >= need)
            } else {
                None
            }
        })
        .collect()
}

/// Scores a run's row (of a run with schedule `kind`) against delta*. A row
/// without `true_success` was judged by the noise-free oracle itself, so its
/// answer truly succeeds.
pub fn score(
    r: &RunOutcome,
    kind: ScheduleKind,
    delta_star: f64,
    pile_delta_star: Option<f64>,
) -> Score {
    let learned = r.best_delta.unwrap_or(0.0);
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    let mut queries_to_contain = None;
    let taken = decided_answers(kind, &r.deltas, &r.successes);
    for (i, (&d, ok)) in r.deltas.iter().zip(taken).enumerate() {
        let Some(ok) = ok else { continue };
        if ok {
            lo = lo.max(d);
        } else {
            hi = hi.min(d);
        }
        if queries_to_contain.is_none() && hi.is_finite() && lo <= delta_star && delta_star < hi {
            queries_to_contain = Some(i + 1);
        }
    }
    Score {
        delta_error: learned - delta_star,
        unsafe_answer: learned > delta_star,
        true_success: r.true_success.unwrap_or(true),
        failures: r.failures,
        queries_to_contain,
        cost_ratio: r.cost_ratio,
        pile: pile_delta_star.map(|p| (learned - p, learned > p)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(deltas: &[f64], successes: &[bool], best: Option<f64>) -> RunOutcome {
        RunOutcome {
            failures: successes.iter().filter(|s| !**s).count(),
            deltas: deltas.to_vec(),
            successes: successes.to_vec(),
            best_delta: best,
            cost_ratio: Some(3.0),
            true_success: Some(false),
            ..RunOutcome::failed(String::new())
        }
    }

    #[test]
    fn a_learned_delta_above_delta_star_is_unsafe_and_below_is_not() {
        // A noisy teacher said yes at 0.12 although delta* is 0.095.
        let r = row(
            &[0.1, 0.2, 0.15, 0.125, 0.1125],
            &[true, false, false, true, false],
            Some(0.125),
        );
        let s = score(&r, ScheduleKind::Paper, 0.095, None);
        assert!(s.unsafe_answer);
        assert!((s.delta_error - 0.03).abs() < 1e-12);
        assert_eq!(s.failures, 3);
        assert!(!s.true_success);
        // the bracket [0.1, 0.2] after query 2 already misses 0.095, and
        // never holds it again (lo only grows)
        assert_eq!(s.queries_to_contain, None);
        assert_eq!(s.cost_ratio, Some(3.0));
        // The oracle's own run, below delta*: safe, truly successful
        let r = RunOutcome {
            true_success: None,
            ..row(
                &[0.1, 0.05, 0.075, 0.0875],
                &[false, true, true, true],
                Some(0.0875),
            )
        };
        let s = score(&r, ScheduleKind::Paper, 0.095, None);
        assert!(!s.unsafe_answer);
        assert!((s.delta_error + 0.0075).abs() < 1e-12);
        assert!(s.true_success);
        // [0, 0.1) holds 0.095 from the first failure on
        assert_eq!(s.queries_to_contain, Some(1));
        // No success at all: the answer is the demo, delta 0, safe
        let s = score(
            &row(&[0.1, 0.05], &[false, false], None),
            ScheduleKind::Paper,
            0.095,
            None,
        );
        assert!(!s.unsafe_answer && (s.delta_error + 0.095).abs() < 1e-12);
    }

    /// Issue 14: `majority`'s bracket moves only by decided answers, so its
    /// queries-until-the-bracket-holds-delta* counts those, not a minority
    /// vote (which, taken raw, would close the bracket below delta*).
    #[test]
    fn majority_is_scored_by_its_decided_answers() {
        // delta* = 0.15. 0.1: yes, no (a wrong vote), yes: decided yes at
        // query 3; 0.2: no, no: decided no at query 5 -> [0.1, 0.2) holds it;
        // then the split (0.15 up to rounding): yes, yes. The deltas are the
        // library schedule's own, driven by these answers.
        let answers = [true, false, true, false, false, true, true];
        let mut m = psps::MajorityBisection::new(0.1, 2.0, 0.5, 3).unwrap();
        let (mut deltas, mut brackets) = (Vec::new(), Vec::new());
        for &ok in &answers {
            use psps::Schedule;
            let d = m.next_delta().unwrap();
            m.observe(d, ok);
            deltas.push(d);
            brackets.push(m.bracket());
        }
        assert_eq!(deltas[..5], [0.1, 0.1, 0.1, 0.2, 0.2]);
        assert!((deltas[5] - 0.15).abs() < 1e-12 && deltas[6] == deltas[5]);
        assert_eq!(
            decided_answers(ScheduleKind::Majority, &deltas, &answers),
            [None, None, Some(true), None, Some(false), None, Some(true)]
        );
        // the schedule's bracket moved exactly at the decided answers
        assert_eq!(brackets[1], (0.0, None));
        assert_eq!(brackets[2], (0.1, None));
        assert_eq!(brackets[4], (0.1, Some(0.2)));
        let r = row(&deltas, &answers, Some(0.15));
        assert_eq!(
            score(&r, ScheduleKind::Majority, 0.15, None).queries_to_contain,
            Some(5)
        );
        // raw, the minority "no" at 0.1 would have closed the bracket at 0.1: never holds 0.15
        assert_eq!(
            score(&r, ScheduleKind::Paper, 0.15, None).queries_to_contain,
            None
        );
        // a delta asked again after its decision (the bracket cannot split further) votes anew
        assert_eq!(
            decided_answers(
                ScheduleKind::Majority,
                &[0.1, 0.1, 0.1, 0.1],
                &[true, true, false, false]
            ),
            [None, Some(true), None, Some(false)]
        );
    }
}
