//! The statistics of a ground-truth scan, pure (no simulation, no files):
//! per-delta mean and spread over seeds, the threshold delta* where the mean
//! curve crosses `fraction x` the demonstration's mean (interpolated), a
//! seeded bootstrap interval over seeds, and whether the curve is monotone
//! (non-increasing) within its noise.
//!
//! A scan measures one value per (delta, seed): the grams a candidate
//! delivered (rice-serving) or its verdict as 1/0 (feeding-2d), and per seed
//! a reference (the demonstration's grams on that pile; 1 on feeding-2d, so
//! the threshold 0.5 is a success rate of one half). The seeds are the unit
//! of resampling: one pile is shared by every delta, so a
//! bootstrap draw takes whole seeds (all their deltas and their reference).

use serde::Serialize;

/// The values of a scan: `values[s][d]` is seed `seeds[s]` at `deltas[d]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanTable {
    /// The deltas, strictly increasing (rad or px).
    pub deltas: Vec<f64>,
    /// The seeds (piles, or 2D demonstrations).
    pub seeds: Vec<u64>,
    /// One row per seed, one value per delta (g, or 1/0 for a verdict).
    pub values: Vec<Vec<f64>>,
    /// One reference per seed: what the threshold is a fraction of (g, or 1).
    pub reference: Vec<f64>,
}

/// The mean and spread of one delta's values over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeltaStat {
    /// The delta (rad or px).
    pub delta: f64,
    /// Seeds measured.
    pub n: usize,
    /// Mean over the seeds.
    pub mean: f64,
    /// Sample standard deviation over the seeds (0 for one seed).
    pub sd: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// Where a mean curve crosses the threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Crossing {
    /// At this delta, linearly interpolated between the last grid delta at or
    /// above the threshold and the first one below it.
    At(f64),
    /// Already below the threshold at the smallest delta: delta* is smaller
    /// than the scanned range.
    BelowRange,
    /// Never below the threshold: delta* is larger than the scanned range.
    AboveRange,
}

impl Crossing {
    /// The delta, if inside the range.
    pub fn delta(self) -> Option<f64> {
        match self {
            Crossing::At(d) => Some(d),
            _ => None,
        }
    }

    /// A short word for the JSON (`inside`, `below_range`, `above_range`).
    pub fn kind(self) -> &'static str {
        match self {
            Crossing::At(_) => "inside",
            Crossing::BelowRange => "below_range",
            Crossing::AboveRange => "above_range",
        }
    }
}

/// How the bootstrap resamples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BootstrapConfig {
    /// Resamples of the seeds (with replacement).
    pub resamples: usize,
    /// Seed of the resampling (same seed, same interval).
    pub seed: u64,
    /// Coverage of the interval (0.9: the 5th and 95th percentiles).
    pub level: f64,
}

impl Default for BootstrapConfig {
    fn default() -> Self {
        Self {
            resamples: 2000,
            seed: 0,
            level: 0.9,
        }
    }
}

/// The bootstrap interval of delta*: the percentiles of the resampled
/// crossings, ordered with "below the range" first and "above the range"
/// last. A bound that falls among the out-of-range resamples (or between one
/// and an inside one) is `None`, and its kind says on which side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Interval {
    /// Lower bound (rad or px), or `None` (see `lo_kind`).
    pub lo: Option<f64>,
    /// `inside`, `below_range` or `above_range`.
    pub lo_kind: String,
    /// Upper bound, or `None` (see `hi_kind`).
    pub hi: Option<f64>,
    /// `inside`, `below_range` or `above_range`.
    pub hi_kind: String,
    /// Resamples whose curve was below the threshold already at the smallest delta.
    pub below_range: usize,
    /// Resamples whose curve never went below the threshold.
    pub above_range: usize,
    /// The configuration used.
    pub config: BootstrapConfig,
}

/// A rise of the mean curve larger than its noise allows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rise {
    /// The smaller delta.
    pub from: f64,
    /// The larger delta, where the mean is higher.
    pub to: f64,
    /// How much higher (value units).
    pub rise: f64,
    /// What the noise allows ([`MONOTONE_Z`] standard errors of the difference).
    pub allowed: f64,
}

/// Standard errors of a difference of two means that a rise may reach and
/// still count as noise.
pub const MONOTONE_Z: f64 = 2.0;

/// What a scan's values say.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanStats {
    /// Mean and spread per delta, in delta order.
    pub per_delta: Vec<DeltaStat>,
    /// Mean of the per-seed references (g, or 1).
    pub reference_mean: f64,
    /// The threshold on the mean curve: `fraction x reference_mean`.
    pub threshold: f64,
    /// The fraction.
    pub fraction: f64,
    /// Where the mean curve crosses the threshold.
    pub delta_star: Crossing,
    /// Its bootstrap interval over seeds.
    pub interval: Interval,
    /// Whether the mean curve is non-increasing within its noise.
    pub monotone: bool,
    /// The rises that break it (largest first), empty when monotone.
    pub rises: Vec<Rise>,
    /// The pooled standard deviation of one value about its delta's mean.
    pub pooled_sd: f64,
}

/// Why a table cannot be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    /// Too few deltas or seeds, or ragged rows.
    #[error("scan statistics: {0}")]
    Shape(String),
    /// A value that is not a finite number.
    #[error("scan statistics: seed {seed}, delta {delta}: the value {value} is not finite")]
    NotFinite {
        /// Seed.
        seed: u64,
        /// Delta.
        delta: f64,
        /// Value.
        value: f64,
    },
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn sample_sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Where the curve `(delta, mean)` (deltas increasing) first goes below
/// `threshold`, interpolated linearly.
pub fn crossing(curve: &[(f64, f64)], threshold: f64) -> Crossing {
    match curve.iter().position(|&(_, m)| m < threshold) {
        None => Crossing::AboveRange,
        Some(0) => Crossing::BelowRange,
        Some(i) => {
            let (d0, m0) = curve[i - 1];
            let (d1, m1) = curve[i];
            // m0 >= threshold > m1, so m0 - m1 > 0
            Crossing::At(d0 + (m0 - threshold) / (m0 - m1) * (d1 - d0))
        }
    }
}

/// The `q` quantile (0..=1) of sorted values, linear between order
/// statistics (Hyndman and Fan's type 7, R's and NumPy's default).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let i = h.floor() as usize;
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + (h - i as f64) * (sorted[j] - sorted[i])
}

/// SplitMix64 (Steele, Lea and Flood 2014): a fixed, documented generator,
/// so the bootstrap's draws never change with a crate version.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform index below `n` (> 0), by rejection (no modulo bias).
    pub fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let x = self.next_u64();
            if x < zone {
                return (x % n) as usize;
            }
        }
    }
}

impl ScanTable {
    fn check(&self) -> Result<(), StatsError> {
        let shape = |m: String| Err(StatsError::Shape(m));
        if self.deltas.is_empty() {
            return shape("no deltas".into());
        }
        if self.seeds.is_empty() {
            return shape("no seeds".into());
        }
        if self
            .deltas
            .windows(2)
            .any(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less))
        {
            return shape("the deltas must be strictly increasing".into());
        }
        if self.values.len() != self.seeds.len() || self.reference.len() != self.seeds.len() {
            return shape(format!(
                "{} seeds but {} value rows and {} references",
                self.seeds.len(),
                self.values.len(),
                self.reference.len()
            ));
        }
        for (s, row) in self.seeds.iter().zip(&self.values) {
            if row.len() != self.deltas.len() {
                return shape(format!(
                    "seed {s} has {} values for {} deltas",
                    row.len(),
                    self.deltas.len()
                ));
            }
            for (d, v) in self.deltas.iter().zip(row) {
                if !v.is_finite() {
                    return Err(StatsError::NotFinite {
                        seed: *s,
                        delta: *d,
                        value: *v,
                    });
                }
            }
        }
        for (s, v) in self.seeds.iter().zip(&self.reference) {
            if !v.is_finite() {
                return Err(StatsError::NotFinite {
                    seed: *s,
                    delta: 0.0,
                    value: *v,
                });
            }
        }
        Ok(())
    }

    /// The mean curve and the threshold over the seeds at `rows` (indices,
    /// repeats allowed).
    fn curve_of(&self, rows: &[usize], fraction: f64) -> (Vec<(f64, f64)>, f64) {
        let n = rows.len() as f64;
        let curve = self
            .deltas
            .iter()
            .enumerate()
            .map(|(d, &delta)| {
                (
                    delta,
                    rows.iter().map(|&s| self.values[s][d]).sum::<f64>() / n,
                )
            })
            .collect();
        let reference = rows.iter().map(|&s| self.reference[s]).sum::<f64>() / n;
        (curve, fraction * reference)
    }
}

/// Analyses a scan table: see the module's doc. `fraction` is the
/// threshold's fraction of the reference (the scale oracle's 0.5).
pub fn analyze(
    table: &ScanTable,
    fraction: f64,
    boot: &BootstrapConfig,
) -> Result<ScanStats, StatsError> {
    table.check()?;
    if !(fraction.is_finite() && fraction > 0.0) {
        return Err(StatsError::Shape(format!(
            "the threshold fraction must be > 0, found {fraction}"
        )));
    }
    if boot.resamples == 0 || !(boot.level > 0.0 && boot.level < 1.0) {
        return Err(StatsError::Shape(
            "the bootstrap needs >= 1 resample and a level in (0, 1)".into(),
        ));
    }
    let per_delta: Vec<DeltaStat> = table
        .deltas
        .iter()
        .enumerate()
        .map(|(d, &delta)| {
            let col: Vec<f64> = table.values.iter().map(|r| r[d]).collect();
            DeltaStat {
                delta,
                n: col.len(),
                mean: mean(&col),
                sd: sample_sd(&col),
                min: col.iter().copied().fold(f64::INFINITY, f64::min),
                max: col.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            }
        })
        .collect();
    let all: Vec<usize> = (0..table.seeds.len()).collect();
    let (curve, threshold) = table.curve_of(&all, fraction);
    let delta_star = crossing(&curve, threshold);

    // Bootstrap over seeds: whole seeds, with replacement.
    let mut rng = SplitMix64::new(boot.seed);
    let k = table.seeds.len();
    let mut rows = vec![0usize; k];
    let (mut below, mut above) = (0usize, 0usize);
    let mut inside = Vec::with_capacity(boot.resamples);
    for _ in 0..boot.resamples {
        for r in rows.iter_mut() {
            *r = rng.below(k);
        }
        let (c, t) = table.curve_of(&rows, fraction);
        match crossing(&c, t) {
            Crossing::At(d) => inside.push(d),
            Crossing::BelowRange => below += 1,
            Crossing::AboveRange => above += 1,
        }
    }
    inside.sort_by(f64::total_cmp);
    // The resamples in order: `below` of them below the range, the inside
    // ones, `above` of them above the range.
    let n = boot.resamples;
    let at = |q: f64| -> Crossing {
        let h = (n - 1) as f64 * q;
        let i = h.floor() as usize;
        let j = (i + 1).min(n - 1);
        let get = |r: usize| -> Crossing {
            if r < below {
                Crossing::BelowRange
            } else if r < below + inside.len() {
                Crossing::At(inside[r - below])
            } else {
                Crossing::AboveRange
            }
        };
        match (get(i), get(j)) {
            (Crossing::At(a), Crossing::At(b)) => Crossing::At(a + (h - i as f64) * (b - a)),
            // between an out-of-range resample and another: the outer one
            (Crossing::BelowRange, _) => Crossing::BelowRange,
            (_, other) => other,
        }
    };
    let tail = (1.0 - boot.level) / 2.0;
    let (lo, hi) = (at(tail), at(1.0 - tail));
    let interval = Interval {
        lo: lo.delta(),
        lo_kind: lo.kind().into(),
        hi: hi.delta(),
        hi_kind: hi.kind().into(),
        below_range: below,
        above_range: above,
        config: *boot,
    };

    // Monotone within noise: no later mean above an earlier one by more than
    // MONOTONE_Z standard errors of the difference (pooled variance).
    let dof: usize = per_delta.iter().map(|s| s.n.saturating_sub(1)).sum();
    let pooled_sd = if dof == 0 {
        0.0
    } else {
        (per_delta
            .iter()
            .map(|s| s.sd * s.sd * s.n.saturating_sub(1) as f64)
            .sum::<f64>()
            / dof as f64)
            .sqrt()
    };
    let mut rises = Vec::new();
    for i in 0..per_delta.len() {
        for j in i + 1..per_delta.len() {
            let (a, b) = (&per_delta[i], &per_delta[j]);
            let se = pooled_sd * (1.0 / a.n as f64 + 1.0 / b.n as f64).sqrt();
            let allowed = MONOTONE_Z * se;
            let rise = b.mean - a.mean;
            if rise > allowed + 1e-12 * a.mean.abs().max(1.0) {
                rises.push(Rise {
                    from: a.delta,
                    to: b.delta,
                    rise,
                    allowed,
                });
            }
        }
    }
    rises.sort_by(|a, b| (b.rise - b.allowed).total_cmp(&(a.rise - a.allowed)));
    Ok(ScanStats {
        reference_mean: mean(&table.reference),
        threshold,
        fraction,
        delta_star,
        interval,
        monotone: rises.is_empty(),
        rises,
        pooled_sd,
        per_delta,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic teacher: the demo delivers `demo` g on every pile, a
    /// candidate `demo x (1 - slope x delta)` plus the seed's noise; with the
    /// fraction 0.5 the true threshold is `0.5 / slope`.
    fn synthetic(deltas: &[f64], slope: f64, noise: &[f64], demo: f64) -> ScanTable {
        ScanTable {
            deltas: deltas.to_vec(),
            seeds: (0..noise.len() as u64).collect(),
            values: noise
                .iter()
                .map(|e| {
                    deltas
                        .iter()
                        .map(|d| demo * (1.0 - slope * d) + e)
                        .collect()
                })
                .collect(),
            reference: vec![demo; noise.len()],
        }
    }

    fn grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
        let n = ((hi - lo) / step).round() as usize;
        (0..=n).map(|i| lo + step * i as f64).collect()
    }

    #[test]
    fn recovers_a_known_threshold_from_a_synthetic_teacher() {
        // True threshold 0.5 / 5 = 0.1 rad, between grid points 0.095 and 0.1025.
        let deltas = grid(0.02, 0.2, 0.0075);
        // Zero-mean noise per seed: the mean curve is the noiseless line,
        // so linear interpolation recovers the threshold exactly.
        let t = synthetic(&deltas, 5.0, &[-1.5, 1.5, -0.5, 0.5], 24.0);
        let s = analyze(&t, 0.5, &BootstrapConfig::default()).unwrap();
        let d = s.delta_star.delta().unwrap();
        assert!((d - 0.1).abs() < 1e-12, "delta* {d}");
        assert!((s.threshold - 12.0).abs() < 1e-12);
        // Each bootstrap curve is the line shifted by a mean noise e in
        // [-1.5, 1.5] g: its crossing 0.1 + e / (24 x 5) lies in
        // [0.0875, 0.1125]; the interval contains the truth and stays there.
        let (lo, hi) = (s.interval.lo.unwrap(), s.interval.hi.unwrap());
        assert!(lo < 0.1 && 0.1 < hi, "[{lo}, {hi}]");
        assert!(lo >= 0.0875 - 1e-12 && hi <= 0.1125 + 1e-12, "[{lo}, {hi}]");
        assert!(s.monotone, "{:?}", s.rises);
        // The per-delta spread is the noise's sample sd (the line cancels).
        let sd = sample_sd(&[-1.5, 1.5, -0.5, 0.5]);
        assert!(s.per_delta.iter().all(|p| (p.sd - sd).abs() < 1e-9));
        assert_eq!(s.per_delta[0].n, 4);
    }

    #[test]
    fn the_interval_covers_the_truth_under_random_noise_most_of_the_time() {
        // 40 synthetic studies of 8 seeds with N(0, 2 g)-ish noise (sum of
        // uniforms); the 90% interval should hold the true 0.1 in most.
        let deltas = grid(0.02, 0.2, 0.005);
        let mut rng = SplitMix64::new(42);
        let mut covered = 0;
        for study in 0..40 {
            let noise: Vec<f64> = (0..8)
                .map(|_| {
                    (0..12)
                        .map(|_| rng.next_u64() as f64 / u64::MAX as f64)
                        .sum::<f64>()
                        * 2.0
                        - 12.0
                })
                .collect();
            let t = synthetic(&deltas, 5.0, &noise, 24.0);
            let boot = BootstrapConfig {
                resamples: 500,
                seed: study,
                level: 0.9,
            };
            let s = analyze(&t, 0.5, &boot).unwrap();
            if let (Some(lo), Some(hi)) = (s.interval.lo, s.interval.hi) {
                covered += usize::from(lo <= 0.1 && 0.1 <= hi);
            }
        }
        // The percentile bootstrap of 8 seeds under-covers a little; far
        // below 90% would mean the interval is not over seeds.
        assert!(covered >= 28, "covered {covered}/40");
    }

    #[test]
    fn same_seed_same_interval_and_another_seed_another() {
        let deltas = grid(0.05, 0.15, 0.01);
        let t = synthetic(&deltas, 5.0, &[-2.0, 0.3, 1.1, 0.6, -0.2], 20.0);
        let b = BootstrapConfig {
            resamples: 300,
            seed: 7,
            level: 0.9,
        };
        let a = analyze(&t, 0.5, &b).unwrap();
        assert_eq!(a, analyze(&t, 0.5, &b).unwrap());
        let c = analyze(&t, 0.5, &BootstrapConfig { seed: 8, ..b }).unwrap();
        assert_ne!(a.interval.lo, c.interval.lo);
        assert_eq!(a.delta_star, c.delta_star);
    }

    #[test]
    fn out_of_range_thresholds_are_said_not_invented() {
        let deltas = grid(0.02, 0.06, 0.01);
        // threshold 0.1: never below within [0.02, 0.06]
        let t = synthetic(&deltas, 5.0, &[0.0, 0.0], 24.0);
        let s = analyze(&t, 0.5, &BootstrapConfig::default()).unwrap();
        assert_eq!(s.delta_star, Crossing::AboveRange);
        assert_eq!(s.interval.hi, None);
        assert_eq!(s.interval.hi_kind, "above_range");
        assert_eq!(s.interval.lo_kind, "above_range");
        assert_eq!(s.interval.above_range, s.interval.config.resamples);
        let deltas = grid(0.15, 0.2, 0.01);
        let t = synthetic(&deltas, 5.0, &[0.0, 0.0], 24.0);
        let s = analyze(&t, 0.5, &BootstrapConfig::default()).unwrap();
        assert_eq!(s.delta_star, Crossing::BelowRange);
        assert_eq!(s.interval.lo, None);
        assert_eq!(s.interval.hi_kind, "below_range");
    }

    #[test]
    fn a_rise_beyond_the_noise_is_not_monotone_and_noise_is() {
        let deltas = vec![0.05, 0.06, 0.07, 0.08];
        // seeds differ by +-0.5 g: pooled sd 0.71, allowed rise 2 x 0.71 x 0.71 = 1 g
        let base = [20.0, 18.0, 18.5, 10.0];
        let t = |bump: f64| ScanTable {
            deltas: deltas.clone(),
            seeds: vec![0, 1],
            values: [-0.5, 0.5]
                .iter()
                .map(|e| {
                    base.iter()
                        .enumerate()
                        .map(|(i, b)| b + e + if i == 2 { bump } else { 0.0 })
                        .collect()
                })
                .collect(),
            reference: vec![22.0, 22.0],
        };
        let s = analyze(&t(0.0), 0.5, &BootstrapConfig::default()).unwrap();
        assert!(
            s.monotone,
            "a 0.5 g rise is within the noise: {:?}",
            s.rises
        );
        let s = analyze(&t(3.0), 0.5, &BootstrapConfig::default()).unwrap();
        assert!(!s.monotone);
        assert_eq!((s.rises[0].from, s.rises[0].to), (0.06, 0.07));
        assert!((s.rises[0].rise - 3.5).abs() < 1e-12);
        assert!((s.rises[0].allowed - 2.0 * 0.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn crossing_interpolates_and_quantile_is_type_7() {
        let c = [(1.0, 10.0), (2.0, 8.0), (3.0, 4.0)];
        assert_eq!(crossing(&c, 6.0), Crossing::At(2.5));
        assert_eq!(crossing(&c, 8.0), Crossing::At(2.0 + 0.0));
        assert_eq!(crossing(&c, 11.0), Crossing::BelowRange);
        assert_eq!(crossing(&c, 3.0), Crossing::AboveRange);
        // numpy.quantile([1, 2, 3, 4], 0.1) = 1.3
        assert!((quantile(&[1.0, 2.0, 3.0, 4.0], 0.1) - 1.3).abs() < 1e-12);
        assert_eq!(quantile(&[5.0], 0.95), 5.0);
    }

    #[test]
    fn bad_tables_are_errors() {
        let ok = synthetic(&[0.1, 0.2], 1.0, &[0.0], 10.0);
        let mut t = ok.clone();
        t.deltas = vec![0.2, 0.1];
        assert!(analyze(&t, 0.5, &BootstrapConfig::default()).is_err());
        let mut t = ok.clone();
        t.values[0].pop();
        assert!(analyze(&t, 0.5, &BootstrapConfig::default()).is_err());
        let mut t = ok;
        t.values[0][1] = f64::NAN;
        let e = analyze(&t, 0.5, &BootstrapConfig::default()).unwrap_err();
        assert!(e.to_string().contains("delta 0.2"), "{e}");
    }

    #[test]
    fn splitmix64_matches_its_reference_vector() {
        // First outputs for seed 1234567 from the reference C code
        // (Vigna's splitmix64.c).
        let mut r = SplitMix64::new(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        assert_eq!(r.next_u64(), 3203168211198807973);
    }
}
