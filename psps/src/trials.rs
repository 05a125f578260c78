//! Repeated trials: a stochastic success `S_s(q)` judged K times with
//! different seeds, decided by quorum, so that the paper's objective
//! `E[S_s(q) (C(demo) - C(q))]` can be estimated ([`expected_improvement`]).

use std::collections::BTreeMap;

use crate::search::ConfigError;
use crate::teacher::{Query, Teacher, TeacherError, Verdict};

/// Default quorum: success iff at least half of the trials succeed.
pub const DEFAULT_QUORUM: f64 = 0.5;

/// Judges each candidate `k` times with `inner.judge_seeded(query, seed_i)`,
/// `seed_i = trial_seed(base_seed, query.iteration, i)`, and says success iff
/// `successes / k >= quorum` (NOT strict: with the default 0.5 and an even
/// `k`, a tie is a success; `quorum = 1` asks for every trial).
///
/// The verdict's measurements: `success_rate` (successes / k), `trials` (k),
/// `successes`; for every numeric measurement `key` of the inner verdicts,
/// `key_mean` (the mean over the trials that reported it) and the per-trial
/// values `key_0` .. `key_{k-1}`. Its failure times are the sorted union of
/// the trials' failure times. A trial's error ends the judgement with that
/// error (a [`TeacherError::Stopped`] stops the search).
#[derive(Debug, Clone)]
pub struct RepeatedTrials<T: Teacher> {
    inner: T,
    k: usize,
    quorum: f64,
    base_seed: u64,
}

impl<T: Teacher> RepeatedTrials<T> {
    /// `k` (>= 1) trials per candidate, quorum [`DEFAULT_QUORUM`], seeds
    /// derived from `base_seed`. Errors name `k`.
    pub fn new(inner: T, k: usize, base_seed: u64) -> Result<Self, ConfigError> {
        if k == 0 {
            return Err(ConfigError::new(
                "k",
                "the number of trials per candidate must be at least 1, got 0",
            ));
        }
        Ok(Self {
            inner,
            k,
            quorum: DEFAULT_QUORUM,
            base_seed,
        })
    }

    /// Sets the quorum: the fraction of successful trials (in (0, 1]) needed
    /// for a success. Errors name `quorum`.
    pub fn with_quorum(mut self, quorum: f64) -> Result<Self, ConfigError> {
        if !(quorum > 0.0 && quorum <= 1.0) {
            return Err(ConfigError::new(
                "quorum",
                format!("the fraction of successful trials needed must be in (0, 1], got {quorum}"),
            ));
        }
        self.quorum = quorum;
        Ok(self)
    }

    /// Trials per candidate.
    pub fn k(&self) -> usize {
        self.k
    }

    /// The quorum fraction.
    pub fn quorum(&self) -> f64 {
        self.quorum
    }

    /// The seed the per-trial seeds are derived from.
    pub fn base_seed(&self) -> u64 {
        self.base_seed
    }

    /// The wrapped teacher.
    pub fn inner(&self) -> &T {
        &self.inner
    }

    /// The wrapped teacher, mutably.
    pub fn inner_mut(&mut self) -> &mut T {
        &mut self.inner
    }

    /// Unwraps the teacher.
    pub fn into_inner(self) -> T {
        self.inner
    }

    fn judge_with_base(&mut self, query: &Query<'_>, base: u64) -> Result<Verdict, TeacherError> {
        let mut verdicts = Vec::with_capacity(self.k);
        for i in 0..self.k {
            let seed = trial_seed(base, query.iteration as u64, i as u64);
            verdicts.push(self.inner.judge_seeded(query, seed)?);
        }
        Ok(combine(&verdicts, self.quorum))
    }
}

/// Merges the trials' verdicts (see [`RepeatedTrials`]).
fn combine(verdicts: &[Verdict], quorum: f64) -> Verdict {
    let k = verdicts.len();
    let successes = verdicts.iter().filter(|v| v.success).count();
    let rate = successes as f64 / k as f64;
    let success = rate >= quorum;
    let mut per_key: BTreeMap<&str, Vec<(usize, f64)>> = BTreeMap::new();
    for (i, v) in verdicts.iter().enumerate() {
        for (key, &x) in &v.measurements {
            per_key.entry(key.as_str()).or_default().push((i, x));
        }
    }
    let mut measurements = BTreeMap::new();
    for (key, vals) in &per_key {
        let mean = vals.iter().map(|(_, x)| x).sum::<f64>() / vals.len() as f64;
        measurements.insert(format!("{key}_mean"), mean);
        for (i, x) in vals {
            measurements.insert(format!("{key}_{i}"), *x);
        }
    }
    measurements.insert("success_rate".into(), rate);
    measurements.insert("trials".into(), k as f64);
    measurements.insert("successes".into(), successes as f64);
    let mut failure_times: Vec<f64> = verdicts
        .iter()
        .flat_map(|v| v.failure_times.iter().copied())
        .collect();
    failure_times.sort_by(f64::total_cmp);
    failure_times.dedup();
    let mut reason = format!("{successes}/{k} trials succeeded (quorum {quorum})");
    if let Some((i, v)) = verdicts
        .iter()
        .enumerate()
        .find(|(_, v)| !v.success && !v.reason.is_empty())
    {
        reason.push_str(&format!("; trial {i}: {}", v.reason));
    }
    Verdict {
        success,
        failure_times,
        measurements,
        reason,
    }
}

impl<T: Teacher> Teacher for RepeatedTrials<T> {
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError> {
        self.judge_with_base(query, self.base_seed)
    }

    /// Uses `seed` in place of `base_seed` (so that a wrapper can reseed).
    fn judge_seeded(&mut self, query: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        self.judge_with_base(query, seed)
    }

    fn name(&self) -> String {
        format!("{}x{}", self.inner.name(), self.k)
    }
}

/// `inner` judged `k` times per candidate ([`RepeatedTrials`], seeds from
/// `base_seed`) when `k > 1`, or `inner` itself when `k == 1` (no wrapper, so
/// its name and verdicts are unchanged). `k == 0` is an error naming `k`.
pub fn with_trials<'a, T: Teacher + 'a>(
    inner: T,
    k: usize,
    base_seed: u64,
) -> Result<Box<dyn Teacher + 'a>, ConfigError> {
    Ok(match k {
        1 => Box::new(inner),
        _ => Box::new(RepeatedTrials::new(inner, k, base_seed)?),
    })
}

/// The seed of trial `trial` at iteration `iteration`: SplitMix64 applied in
/// turn to `base_seed`, then xor `iteration`, then xor `trial`. A stable
/// promise: the same inputs give the same seed on every machine and version.
pub fn trial_seed(base_seed: u64, iteration: u64, trial: u64) -> u64 {
    let h = splitmix64(base_seed);
    let h = splitmix64(h ^ iteration);
    splitmix64(h ^ trial)
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The paper's stochastic objective for one candidate: `p (C_demo - C)`, the
/// expected improvement of a candidate that succeeds with probability
/// `success_rate` (in the cost's unit; negative if the candidate is worse).
pub fn expected_improvement(success_rate: f64, demo_cost: f64, cost: f64) -> f64 {
    success_rate * (demo_cost - cost)
}
