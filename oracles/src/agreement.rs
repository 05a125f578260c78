//! How well two teachers agree: pairing of recorded verdicts, agreement rate,
//! confusion matrix, Cohen's kappa, and the oracle threshold fraction that
//! best reproduces a reference teacher's verdicts.
//!
//! Conventions: teacher A is the reference (usually the human), teacher B the
//! one being assessed (usually the oracle); "positive" means success. So
//! TP = both say success, FN = A success / B failure, FP = A failure /
//! B success, TN = both say failure.

use std::collections::HashMap;

use serde::Serialize;

use crate::verdicts::VerdictRecord;

/// What is wrong with the inputs of an agreement computation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AgreementError {
    /// No usable (finite-mass) samples.
    #[error("no candidates with a finite mass to fit a threshold on ({skipped} skipped)")]
    NoSamples {
        /// Samples left out because their mass was not finite.
        skipped: usize,
    },
    /// The demo's mass is not a positive finite number (g).
    #[error("demo mass {0} g: expected a positive finite number")]
    BadDemoMass(f64),
    /// The grid is empty or not finite.
    #[error(
        "threshold grid {start}..{stop} step {step}: expected finite start <= stop and step > 0"
    )]
    BadGrid {
        /// First fraction.
        start: f64,
        /// Last fraction.
        stop: f64,
        /// Step.
        step: f64,
    },
}

/// 2x2 confusion matrix of verdicts (A = reference, positive = success).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Confusion {
    /// Both success.
    pub tp: usize,
    /// A failure, B success.
    pub fp: usize,
    /// A success, B failure.
    #[serde(rename = "fn")]
    pub fn_: usize,
    /// Both failure.
    pub tn: usize,
}

impl Confusion {
    /// Counts `(a_success, b_success)` pairs.
    pub fn from_pairs(pairs: impl IntoIterator<Item = (bool, bool)>) -> Self {
        let mut c = Self::default();
        for (a, b) in pairs {
            c.add(a, b);
        }
        c
    }

    /// Adds one pair.
    pub fn add(&mut self, a: bool, b: bool) {
        match (a, b) {
            (true, true) => self.tp += 1,
            (false, true) => self.fp += 1,
            (true, false) => self.fn_ += 1,
            (false, false) => self.tn += 1,
        }
    }

    /// Number of pairs.
    pub fn total(&self) -> usize {
        self.tp + self.fp + self.fn_ + self.tn
    }

    /// Fraction of pairs on which A and B agree, `(TP + TN) / n`; `None` when n = 0.
    pub fn agreement(&self) -> Option<f64> {
        let n = self.total();
        (n > 0).then(|| (self.tp + self.tn) as f64 / n as f64)
    }

    /// Agreement expected by chance from the two marginals,
    /// `p_e = (pA_yes pB_yes + pA_no pB_no)`; `None` when n = 0.
    pub fn expected_agreement(&self) -> Option<f64> {
        let n = self.total();
        if n == 0 {
            return None;
        }
        let (a_yes, b_yes) = ((self.tp + self.fn_) as f64, (self.tp + self.fp) as f64);
        let nf = n as f64;
        Some((a_yes * b_yes + (nf - a_yes) * (nf - b_yes)) / (nf * nf))
    }

    /// Cohen's kappa, `(p_o - p_e) / (1 - p_e)`.
    ///
    /// `None` when it is undefined:
    /// - n = 0;
    /// - p_e = 1, which happens exactly when both teachers gave the same
    ///   single answer to every candidate (all success, or all failure). Then
    ///   p_o = 1 too and kappa is 0/0: perfect agreement that says nothing
    ///   about agreement beyond chance. We report "undefined" rather than
    ///   pick 1 or 0 (scikit-learn's `cohen_kappa_score` gives NaN there).
    ///   The test is done in integers, so it is exact.
    ///
    /// When one teacher says all success and the other all failure, p_e = 0,
    /// p_o = 0 and kappa = 0.
    pub fn kappa(&self) -> Option<f64> {
        let n = self.total() as u128;
        if n == 0 {
            return None;
        }
        let a_yes = (self.tp + self.fn_) as u128;
        let b_yes = (self.tp + self.fp) as u128;
        let chance = a_yes * b_yes + (n - a_yes) * (n - b_yes); // p_e * n^2
        if chance == n * n {
            return None;
        }
        let agree = (self.tp + self.tn) as u128; // p_o * n
                                                 // kappa = (p_o - p_e) / (1 - p_e) = (agree n - chance) / (n^2 - chance)
        Some((agree as f64 * n as f64 - chance as f64) / ((n * n - chance) as f64))
    }
}

/// Verdicts of two files paired by candidate.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Pairing {
    /// `(index in A, index in B)`, in A's order.
    pub pairs: Vec<(usize, usize)>,
    /// Indices in A with no partner in B.
    pub only_a: Vec<usize>,
    /// Indices in B with no partner in A.
    pub only_b: Vec<usize>,
}

/// Pairs records of A and B on the same candidate: the key is the candidate
/// id and the seed; the k-th record of a key in A is paired with the k-th
/// record of that key in B (so K repeated trials pair trial by trial, and a
/// candidate judged once in each file pairs once). Unmatched records are
/// listed, not dropped silently.
pub fn pair_records(a: &[VerdictRecord], b: &[VerdictRecord]) -> Pairing {
    let mut b_by_key: HashMap<(&str, Option<u64>), Vec<usize>> = HashMap::new();
    for (j, r) in b.iter().enumerate() {
        b_by_key
            .entry((r.candidate_id.as_str(), r.seed))
            .or_default()
            .push(j);
    }
    let mut next: HashMap<(&str, Option<u64>), usize> = HashMap::new();
    let mut used_b = vec![false; b.len()];
    let mut out = Pairing::default();
    for (i, r) in a.iter().enumerate() {
        let key = (r.candidate_id.as_str(), r.seed);
        let k = next.entry(key).or_insert(0);
        match b_by_key.get(&key).and_then(|v| v.get(*k)) {
            Some(&j) => {
                out.pairs.push((i, j));
                used_b[j] = true;
            }
            None => out.only_a.push(i),
        }
        *k += 1;
    }
    out.only_b = (0..b.len()).filter(|&j| !used_b[j]).collect();
    out
}

/// The confusion matrix of paired records (A = reference).
pub fn confusion_of(a: &[VerdictRecord], b: &[VerdictRecord], pairing: &Pairing) -> Confusion {
    Confusion::from_pairs(
        pairing
            .pairs
            .iter()
            .map(|&(i, j)| (a[i].success, b[j].success)),
    )
}

/// The fractions to try: `start, start + step, ..., stop` (inclusive, the
/// last one within half a step of `stop`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThresholdGrid {
    /// First fraction of the demo mass (default 0.05).
    pub start: f64,
    /// Last fraction (default 0.95).
    pub stop: f64,
    /// Step (default 0.01).
    pub step: f64,
}

impl Default for ThresholdGrid {
    fn default() -> Self {
        Self {
            start: 0.05,
            stop: 0.95,
            step: 0.01,
        }
    }
}

impl ThresholdGrid {
    /// The grid values, each rounded to 12 decimals (so 0.05 + 12 * 0.01 is 0.17, not 0.17000000000000001).
    pub fn values(&self) -> Result<Vec<f64>, AgreementError> {
        let ok = self.start.is_finite()
            && self.stop.is_finite()
            && self.step.is_finite()
            && self.step > 0.0
            && self.start <= self.stop;
        if !ok {
            return Err(AgreementError::BadGrid {
                start: self.start,
                stop: self.stop,
                step: self.step,
            });
        }
        let k = ((self.stop - self.start) / self.step + 0.5).floor() as usize;
        Ok((0..=k)
            .map(|i| ((self.start + i as f64 * self.step) * 1e12).round() / 1e12)
            .collect())
    }
}

/// One candidate for the threshold fit: the reference's verdict and the
/// oracle's measured mass (g).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MassSample {
    /// The reference teacher's (human's) verdict.
    pub reference_success: bool,
    /// The oracle's measured mass in the target (g).
    pub mass_g: f64,
}

/// Agreement at one grid fraction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThresholdPoint {
    /// Fraction `f` of the demo mass.
    pub fraction: f64,
    /// Candidates on which "mass >= f * demo_mass" agrees with the reference.
    pub agreements: usize,
}

/// The best-matching threshold fraction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThresholdFit {
    /// The chosen fraction: the midpoint of the chosen best interval, or the
    /// grid value nearest it (see [`best_threshold`]).
    pub fraction: f64,
    /// The chosen best interval `[lo, hi]` of grid fractions (all reach the maximum).
    pub interval: (f64, f64),
    /// Every maximal run of grid fractions reaching the maximum, in increasing order.
    pub best_intervals: Vec<(f64, f64)>,
    /// Agreements at the maximum.
    pub agreements: usize,
    /// Candidates used (finite mass).
    pub total: usize,
    /// `agreements / total`.
    pub agreement: f64,
    /// Cohen's kappa between the reference and "mass >= fraction * demo_mass".
    pub kappa: Option<f64>,
    /// The confusion matrix at the chosen fraction.
    pub confusion: Confusion,
    /// Candidates left out because their mass was not finite.
    pub skipped: usize,
    /// The demo mass used (g).
    pub demo_mass_g: f64,
    /// Agreement at every grid fraction (for plots).
    pub curve: Vec<ThresholdPoint>,
}

/// Rounds a distance to 1e-9 so that ties in exact arithmetic stay ties in
/// floating point (then the lower candidate wins: `min_by` keeps the first).
fn near(d: f64) -> f64 {
    (d * 1e9).round()
}

/// The confusion matrix of the reference against "mass >= f * demo_mass"
/// (masses that are not finite are left out).
pub fn confusion_at(samples: &[MassSample], demo_mass_g: f64, fraction: f64) -> Confusion {
    Confusion::from_pairs(
        samples
            .iter()
            .filter(|s| s.mass_g.is_finite())
            .map(|s| (s.reference_success, s.mass_g >= fraction * demo_mass_g)),
    )
}

/// Finds the threshold fraction `f` on `grid` for which the rule
/// "success iff mass >= f * demo_mass" (inclusive) agrees with the reference
/// verdicts on the most candidates.
///
/// Ties: the grid fractions reaching the maximum form one or more runs of
/// consecutive grid values; the run whose midpoint is nearest 0.5 (the
/// paper's threshold) wins, the lower one if two are equally near, and the
/// fraction reported is that run's midpoint (which may fall between grid
/// values). A single separating gap between the masses thus gives the middle
/// of the gap, not its edge. If a mass ratio lies between the midpoint and
/// its grid neighbours so that the midpoint itself agrees less, the run's
/// grid value nearest the midpoint is reported instead (lower one on a tie).
pub fn best_threshold(
    samples: &[MassSample],
    demo_mass_g: f64,
    grid: &ThresholdGrid,
) -> Result<ThresholdFit, AgreementError> {
    if !(demo_mass_g.is_finite() && demo_mass_g > 0.0) {
        return Err(AgreementError::BadDemoMass(demo_mass_g));
    }
    let values = grid.values()?;
    let used: Vec<MassSample> = samples
        .iter()
        .copied()
        .filter(|s| s.mass_g.is_finite())
        .collect();
    let skipped = samples.len() - used.len();
    if used.is_empty() {
        return Err(AgreementError::NoSamples { skipped });
    }
    let curve: Vec<ThresholdPoint> = values
        .iter()
        .map(|&f| {
            let c = confusion_at(&used, demo_mass_g, f);
            ThresholdPoint {
                fraction: f,
                agreements: c.tp + c.tn,
            }
        })
        .collect();
    let best = curve.iter().map(|p| p.agreements).max().unwrap_or(0);
    let mut runs: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<(f64, f64)> = None;
    for p in &curve {
        if p.agreements == best {
            open = Some(match open {
                Some((lo, _)) => (lo, p.fraction),
                None => (p.fraction, p.fraction),
            });
        } else if let Some(r) = open.take() {
            runs.push(r);
        }
    }
    runs.extend(open);
    let chosen = runs
        .iter()
        .copied()
        .min_by(|a, b| {
            let da = near(((a.0 + a.1) / 2.0 - 0.5).abs());
            let db = near(((b.0 + b.1) / 2.0 - 0.5).abs());
            da.total_cmp(&db)
        })
        .expect("the maximum is reached somewhere");
    let mut fraction = (chosen.0 + chosen.1) / 2.0;
    let mut confusion = confusion_at(&used, demo_mass_g, fraction);
    if confusion.tp + confusion.tn < best {
        // A mass ratio between two grid values: fall back to the grid value
        // of the run nearest the midpoint, which reaches the maximum.
        let mid = fraction;
        fraction = curve
            .iter()
            .filter(|p| p.agreements == best && p.fraction >= chosen.0 && p.fraction <= chosen.1)
            .map(|p| p.fraction)
            .min_by(|a, b| near((a - mid).abs()).total_cmp(&near((b - mid).abs())))
            .unwrap_or(chosen.0);
        confusion = confusion_at(&used, demo_mass_g, fraction);
    }
    Ok(ThresholdFit {
        fraction,
        interval: chosen,
        best_intervals: runs,
        agreements: confusion.tp + confusion.tn,
        total: used.len(),
        agreement: (confusion.tp + confusion.tn) as f64 / used.len() as f64,
        kappa: confusion.kappa(),
        confusion,
        skipped,
        demo_mass_g,
        curve,
    })
}
