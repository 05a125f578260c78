//! The scale oracle: the paper's rice-serving teacher, automated.
//!
//! It rolls a candidate out in the rice-serving scene, lets the grains settle,
//! weighs the target bowl and answers success when the bowl holds at least
//! `threshold` times what the demonstration delivered (the paper: 29.8 g
//! demo, 50%, 14.9 g threshold). The demonstration is rolled out first, once
//! per pile seed, and its mass cached.
//!
//! The weight is the mass of the grains at rest inside the target bowl,
//! cross-checked against a scale reading (the contact force of the grains on
//! the bowl divided by g); the verdict reports both, and whether they agree
//! within [`SCALE_AGREEMENT`].
//!
//! A rollout that is not a result (a blow-up, grains flying off) or that
//! drove a joint past its limit is a failure with that reason, never a
//! success.

use std::collections::BTreeMap;

use psps::{Query, Teacher, TeacherError, Trajectory, Verdict};
use psps_sim::rice::{RiceScene, RolloutOptions, RolloutRecord, RolloutSummary, SettledScene};
use serde::Serialize;

use crate::measurements::RolloutMeasurements;
pub use crate::measurements::{scale_agrees, SCALE_AGREEMENT};

/// Time resolution (s) of the failure times reported for temporal feedback:
/// grains leaving the spoon within one such bin give one time.
pub const FAILURE_TIME_RESOLUTION_S: f64 = 0.1;

/// Configuration of the scale oracle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleConfig {
    /// Success iff target mass >= `threshold` x the demo's (default 0.5).
    pub threshold: f64,
    /// Seed of the settled pile every rollout starts from (default 0).
    pub pile_seed: u64,
    /// Perturbation seed of [`Teacher::judge`] (`None`: the settled pile as
    /// is). [`Teacher::judge_seeded`] uses its seed instead.
    pub perturb_seed: Option<u64>,
}

impl Default for ScaleConfig {
    fn default() -> Self {
        Self {
            threshold: 0.5,
            pile_seed: 0,
            perturb_seed: None,
        }
    }
}

/// Why the oracle cannot start.
#[derive(Debug, thiserror::Error)]
pub enum ScaleError {
    /// The threshold is not in (0, 1].
    #[error("--threshold: expected a fraction in (0, 1], found {0}")]
    Threshold(f64),
    /// The demonstration's own rollout is not a result.
    #[error("the demonstration's rollout is not usable: {0}")]
    DemoInvalid(String),
    /// The demonstration delivers nothing, so no threshold can be set.
    #[error("the demonstration delivers {0:.2} g to the target bowl: nothing to compare with (check the scene and the demo)")]
    DemoDeliversNothing(f64),
    /// The rollout could not run.
    #[error("rollout: {0}")]
    Rollout(String),
}

/// One judged rollout, kept for the run's outputs (Fig. 5, summary).
#[derive(Debug, Clone, Serialize)]
pub struct Attempt {
    /// Learning step of the search (`None` for the demonstration).
    pub iteration: Option<usize>,
    /// Delta of the candidate (0 for the demonstration).
    pub delta: f64,
    /// Perturbation seed of the rollout.
    pub perturb_seed: Option<u64>,
    /// Candidate id ([`Trajectory::content_hash`]).
    pub candidate_id: String,
    /// The rollout's summary.
    pub summary: RolloutSummary,
    /// Whether it was judged a success.
    pub success: bool,
    /// Why, in words.
    pub reason: String,
}

/// Called after every rollout (e.g. to print progress or keep the record).
pub type RolloutHook<'a> = Box<dyn FnMut(&Attempt, &RolloutRecord) + 'a>;

/// The scale oracle.
pub struct ScaleOracle<'a> {
    settled: SettledScene,
    demo: Trajectory,
    config: ScaleConfig,
    demo_mass: BTreeMap<Option<u64>, f64>,
    attempts: Vec<Attempt>,
    hook: Option<RolloutHook<'a>>,
    #[cfg(feature = "rerun")]
    rerun: Option<&'a rerun::RecordingStream>,
}

impl<'a> ScaleOracle<'a> {
    /// Settles the scene's pile (seed `config.pile_seed`) and readies the
    /// oracle for `demo`. The demo's own rollout happens on first use.
    pub fn new(
        scene: &RiceScene,
        demo: Trajectory,
        config: ScaleConfig,
    ) -> Result<Self, ScaleError> {
        check_threshold(config.threshold)?;
        Self::with_settled(scene.settle(config.pile_seed), demo, config)
    }

    /// As [`ScaleOracle::new`], from an already settled pile (settling is
    /// the expensive part: share it). The threshold must be in (0, 1].
    pub fn with_settled(
        settled: SettledScene,
        demo: Trajectory,
        config: ScaleConfig,
    ) -> Result<Self, ScaleError> {
        check_threshold(config.threshold)?;
        Ok(Self {
            settled,
            demo,
            config,
            demo_mass: BTreeMap::new(),
            attempts: Vec::new(),
            hook: None,
            #[cfg(feature = "rerun")]
            rerun: None,
        })
    }

    /// Calls `hook` after every rollout, the demonstration's included.
    pub fn with_hook(mut self, hook: RolloutHook<'a>) -> Self {
        self.hook = Some(hook);
        self
    }

    /// Logs every rollout into `rec`, the demonstration under
    /// `attempt/demo...`, candidates under `attempt/<iteration>...`.
    #[cfg(feature = "rerun")]
    pub fn with_rerun(mut self, rec: &'a rerun::RecordingStream) -> Self {
        self.rerun = Some(rec);
        self
    }

    /// The configuration.
    pub fn config(&self) -> &ScaleConfig {
        &self.config
    }

    /// The settled pile rollouts start from.
    pub fn settled(&self) -> &SettledScene {
        &self.settled
    }

    /// Every rollout judged so far, the demonstration's first.
    pub fn attempts(&self) -> &[Attempt] {
        &self.attempts
    }

    /// The demonstration's delivered mass (g) for a perturbation seed,
    /// rolling it out the first time.
    pub fn demo_mass_g(&mut self, perturb_seed: Option<u64>) -> Result<f64, ScaleError> {
        if let Some(m) = self.demo_mass.get(&perturb_seed) {
            return Ok(*m);
        }
        let label = match perturb_seed {
            None => "demo".to_string(),
            Some(s) => format!("demo_seed{s}"),
        };
        let demo = self.demo.clone();
        let (rec, s) = self.roll(&demo, label, perturb_seed)?;
        let reason = invalid_reason(&rec, &s);
        let success = reason.is_none() && s.target_mass_g > 0.0;
        let attempt = Attempt {
            iteration: None,
            delta: 0.0,
            perturb_seed,
            candidate_id: demo.content_hash(),
            summary: s.clone(),
            success,
            reason: reason
                .clone()
                .unwrap_or_else(|| format!("the demonstration delivered {:.2} g", s.target_mass_g)),
        };
        self.finish(attempt, &rec);
        if let Some(r) = reason {
            return Err(ScaleError::DemoInvalid(r));
        }
        if s.target_mass_g <= 0.0 {
            return Err(ScaleError::DemoDeliversNothing(s.target_mass_g));
        }
        self.demo_mass.insert(perturb_seed, s.target_mass_g);
        Ok(s.target_mass_g)
    }

    fn roll(
        &self,
        traj: &Trajectory,
        label: String,
        perturb_seed: Option<u64>,
    ) -> Result<(RolloutRecord, RolloutSummary), ScaleError> {
        let opts = RolloutOptions {
            attempt: label,
            perturb_seed,
            settle: true,
            ..RolloutOptions::default()
        };
        #[cfg(feature = "rerun")]
        let mut observer = psps_sim::rerun_log::RerunObserver::new(self.rerun);
        #[cfg(not(feature = "rerun"))]
        let mut observer = psps_sim::rice::NoObserver;
        let rec = psps_sim::rice::rollout_observed(&self.settled, traj, &opts, &mut observer)
            .map_err(|e| ScaleError::Rollout(e.to_string()))?;
        let s = rec.summary();
        Ok((rec, s))
    }

    fn finish(&mut self, attempt: Attempt, rec: &RolloutRecord) {
        if let Some(h) = self.hook.as_mut() {
            h(&attempt, rec);
        }
        self.attempts.push(attempt);
    }

    /// Judges one trajectory with a perturbation seed.
    fn judge_with(
        &mut self,
        query: &Query<'_>,
        perturb_seed: Option<u64>,
    ) -> Result<Verdict, TeacherError> {
        let demo_g = self
            .demo_mass_g(perturb_seed)
            .map_err(|e| TeacherError::Failed(e.to_string()))?;
        let threshold_g = self.config.threshold * demo_g;
        let label = match perturb_seed {
            None => format!("{}", query.iteration),
            Some(s) => format!("{}_seed{s}", query.iteration),
        };
        let (rec, s) = self
            .roll(query.candidate, label, perturb_seed)
            .map_err(|e| TeacherError::Failed(e.to_string()))?;
        let mut verdict = match invalid_reason(&rec, &s) {
            Some(r) => Verdict::failure(r),
            None if s.target_mass_g >= threshold_g => Verdict::success(),
            None => Verdict::failure(format!(
                "delivered {:.2} g, below the threshold {:.2} g ({}% of the demo's {:.2} g)",
                s.target_mass_g,
                threshold_g,
                self.config.threshold * 100.0,
                demo_g
            )),
        };
        if verdict.success {
            verdict.reason = format!(
                "delivered {:.2} g >= threshold {:.2} g",
                s.target_mass_g, threshold_g
            );
        } else {
            verdict.failure_times = bin_times(
                &rec.left_spoon_not_over_target_times(),
                FAILURE_TIME_RESOLUTION_S,
            );
            if verdict.failure_times.is_empty() && s.valid {
                // Nothing left the spoon anywhere but over the target: the spoon
                // carried too little, so what went wrong is the scoop. Report the
                // times the spoon's bowl was inside the rice container.
                verdict.failure_times =
                    bin_times(&scoop_times(&self.settled, &rec), FAILURE_TIME_RESOLUTION_S);
                if !verdict.failure_times.is_empty() {
                    verdict
                        .reason
                        .push_str("; too little scooped: the failure times are the scoop");
                }
            }
        }
        let scoop_g = rec.scooped_mass_g(&self.settled.scene().geometry().source);
        verdict = RolloutMeasurements::of_rollout(&s, demo_g, threshold_g, scoop_g).record(verdict);
        let attempt = Attempt {
            iteration: Some(query.iteration),
            delta: query.delta,
            perturb_seed,
            candidate_id: query.candidate.content_hash(),
            summary: s,
            success: verdict.success,
            reason: verdict.reason.clone(),
        };
        self.finish(attempt, &rec);
        Ok(verdict)
    }
}

/// A threshold is a fraction of the demo's mass in (0, 1].
fn check_threshold(threshold: f64) -> Result<(), ScaleError> {
    if threshold > 0.0 && threshold <= 1.0 {
        Ok(())
    } else {
        Err(ScaleError::Threshold(threshold))
    }
}

/// Why a rollout cannot count as a success, if it cannot.
fn invalid_reason(rec: &RolloutRecord, s: &RolloutSummary) -> Option<String> {
    if !s.valid {
        return Some(format!(
            "invalid rollout: {}",
            s.invalid_reason
                .clone()
                .unwrap_or_else(|| "not a result".into())
        ));
    }
    if let Some(f) = rec.joint_limit_flags.first() {
        return Some(format!(
            "joint limit: {} reached {:.4} rad at t = {:.2} s, past its {} limit {:.4} rad{}",
            f.joint,
            f.value,
            f.t_worst,
            f.side,
            f.limit,
            if rec.joint_limit_flags.len() > 1 {
                format!(" (and {} more excursions)", rec.joint_limit_flags.len() - 1)
            } else {
                String::new()
            }
        ));
    }
    None
}

/// Sample times (s) at which the spoon's bowl centre was inside the rice
/// container's inner volume: the scoop.
fn scoop_times(settled: &SettledScene, rec: &RolloutRecord) -> Vec<f64> {
    let source = &settled.scene().geometry().source;
    rec.samples
        .t
        .iter()
        .zip(&rec.samples.bowl_pos)
        .filter(|(_, p)| source.contains(&nalgebra::Point3::new(p[0], p[1], p[2]), 0.0))
        .map(|(t, _)| *t)
        .collect()
}

/// Sorted, distinct times rounded down to multiples of `resolution`.
fn bin_times(times: &[f64], resolution: f64) -> Vec<f64> {
    let per_second = 1.0 / resolution;
    let mut bins: Vec<i64> = times
        .iter()
        .map(|t| (t * per_second).floor() as i64)
        .collect();
    bins.sort_unstable();
    bins.dedup();
    bins.into_iter().map(|b| b as f64 / per_second).collect()
}

impl Teacher for ScaleOracle<'_> {
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError> {
        let seed = self.config.perturb_seed;
        self.judge_with(query, seed)
    }

    fn judge_seeded(&mut self, query: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        self.judge_with(query, Some(seed))
    }

    fn name(&self) -> String {
        "scale".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agreement_rule() {
        assert!(scale_agrees(20.0, 20.9));
        assert!(!scale_agrees(20.0, 21.2));
        assert!(scale_agrees(0.1, 0.3), "an empty bowl agrees");
        assert!(!scale_agrees(0.0, 3.0));
    }

    #[test]
    fn failure_times_are_binned() {
        assert_eq!(
            bin_times(&[1.01, 1.05, 1.19, 3.0, 0.5], 0.1),
            vec![0.5, 1.0, 1.1, 3.0]
        );
        assert!(bin_times(&[], 0.1).is_empty());
    }
}
