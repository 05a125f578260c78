//! What the scale oracle measured of one rollout, typed: a
//! [`RolloutMeasurements`] (fields with units) is what the oracle fills in,
//! and a [`Measurement`] names one of its fields for the readers of a
//! verdict. A verdict (and its record, `verdicts.jsonl`) carries them as
//! `measurements`, keyed by the field names; with repeated trials
//! ([`psps::with_trials`]) the mean over the trials is `<key>_mean`, and
//! [`Measurement::of`] reads that, so no reader spells a key or the suffix.

use std::collections::BTreeMap;

use psps::Verdict;
use psps_sim::rice::RolloutSummary;

/// Relative agreement the particle mass and the scale reading must reach at
/// rest (5%).
pub const SCALE_AGREEMENT: f64 = 0.05;

/// Whether the particle mass and the scale reading agree within
/// [`SCALE_AGREEMENT`] (relative to the larger; both below 0.5 g count as
/// agreeing: an empty bowl).
pub fn scale_agrees(particle_g: f64, scale_g: f64) -> bool {
    let big = particle_g.abs().max(scale_g.abs());
    big < 0.5 || (particle_g - scale_g).abs() <= SCALE_AGREEMENT * big
}

/// The scale oracle's measurements of one rollout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutMeasurements {
    /// Mass of the grains at rest inside the target bowl (g).
    pub target_mass_g: f64,
    /// The scale under the target bowl: the grains' contact force / g (g).
    pub scale_reading_g: f64,
    /// Whether the two agree within [`SCALE_AGREEMENT`].
    pub scale_agrees: bool,
    /// What the demonstration delivered on the same pile (g).
    pub demo_mass_g: f64,
    /// The success threshold: the oracle's fraction of `demo_mass_g` (g).
    pub threshold_g: f64,
    /// Mass still in the spoon at the end (g).
    pub spoon_mass_g: f64,
    /// Most mass the spoon carried out of the rice container (g).
    pub scoop_mass_g: f64,
    /// Mass left in the rice container (g).
    pub source_mass_g: f64,
    /// Mass on the table or floor (g).
    pub spilled_mass_g: f64,
    /// Grains lost from the world (flown off or non-finite; count).
    pub lost_particles: usize,
    /// Whether the grains came to rest before the end.
    pub settled: bool,
    /// Whether the rollout is a result (no blow-up, no grains flying off).
    pub valid: bool,
    /// Joint-limit excursions of the drive (count).
    pub joint_limit_flags: usize,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall time of the rollout (s).
    pub wall_time_s: f64,
}

/// One field of [`RolloutMeasurements`], as a verdict carries it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Measurement {
    /// [`RolloutMeasurements::target_mass_g`] (g).
    TargetMassG,
    /// [`RolloutMeasurements::scale_reading_g`] (g).
    ScaleReadingG,
    /// [`RolloutMeasurements::scale_agrees`] (1 or 0; the fraction of trials).
    ScaleAgrees,
    /// [`RolloutMeasurements::demo_mass_g`] (g).
    DemoMassG,
    /// [`RolloutMeasurements::threshold_g`] (g).
    ThresholdG,
    /// [`RolloutMeasurements::spoon_mass_g`] (g).
    SpoonMassG,
    /// [`RolloutMeasurements::scoop_mass_g`] (g).
    ScoopMassG,
    /// [`RolloutMeasurements::source_mass_g`] (g).
    SourceMassG,
    /// [`RolloutMeasurements::spilled_mass_g`] (g).
    SpilledMassG,
    /// [`RolloutMeasurements::lost_particles`] (count).
    LostParticles,
    /// [`RolloutMeasurements::settled`] (1 or 0; the fraction of trials).
    Settled,
    /// [`RolloutMeasurements::valid`] (1 or 0; the fraction of trials).
    Valid,
    /// [`RolloutMeasurements::joint_limit_flags`] (count).
    JointLimitFlags,
    /// [`RolloutMeasurements::sim_time_s`] (s).
    SimTimeS,
    /// [`RolloutMeasurements::wall_time_s`] (s).
    WallTimeS,
}

impl Measurement {
    /// Every measurement, in key order.
    pub const ALL: [Measurement; 15] = [
        Measurement::DemoMassG,
        Measurement::JointLimitFlags,
        Measurement::LostParticles,
        Measurement::ScaleAgrees,
        Measurement::ScaleReadingG,
        Measurement::ScoopMassG,
        Measurement::Settled,
        Measurement::SimTimeS,
        Measurement::SourceMassG,
        Measurement::SpilledMassG,
        Measurement::SpoonMassG,
        Measurement::TargetMassG,
        Measurement::ThresholdG,
        Measurement::Valid,
        Measurement::WallTimeS,
    ];

    /// The key in a verdict's `measurements` (the field's name).
    pub fn key(self) -> &'static str {
        match self {
            Measurement::TargetMassG => "target_mass_g",
            Measurement::ScaleReadingG => "scale_reading_g",
            Measurement::ScaleAgrees => "scale_agrees",
            Measurement::DemoMassG => "demo_mass_g",
            Measurement::ThresholdG => "threshold_g",
            Measurement::SpoonMassG => "spoon_mass_g",
            Measurement::ScoopMassG => "scoop_mass_g",
            Measurement::SourceMassG => "source_mass_g",
            Measurement::SpilledMassG => "spilled_mass_g",
            Measurement::LostParticles => "lost_particles",
            Measurement::Settled => "settled",
            Measurement::Valid => "valid",
            Measurement::JointLimitFlags => "joint_limit_flags",
            Measurement::SimTimeS => "sim_time_s",
            Measurement::WallTimeS => "wall_time_s",
        }
    }

    /// Its value in a verdict's `measurements`: the mean over repeated trials
    /// (`<key>_mean`) when there is one, else the single rollout's; `None`
    /// when the teacher did not report it (a person, a replayed file without
    /// it).
    pub fn of(self, measurements: &BTreeMap<String, f64>) -> Option<f64> {
        measurements
            .get(&format!("{}_mean", self.key()))
            .or_else(|| measurements.get(self.key()))
            .copied()
    }
}

impl RolloutMeasurements {
    /// The measurements of a rollout whose summary is `s`, judged against
    /// `demo_mass_g` and `threshold_g` (g); `scoop_mass_g` (g) is the most the
    /// spoon carried out of the container.
    pub fn of_rollout(
        s: &RolloutSummary,
        demo_mass_g: f64,
        threshold_g: f64,
        scoop_mass_g: f64,
    ) -> Self {
        Self {
            target_mass_g: s.target_mass_g,
            scale_reading_g: s.scale_target_g,
            scale_agrees: scale_agrees(s.target_mass_g, s.scale_target_g),
            demo_mass_g,
            threshold_g,
            spoon_mass_g: s.spoon_mass_g,
            scoop_mass_g,
            source_mass_g: s.source_mass_g,
            spilled_mass_g: s.spilled_mass_g,
            lost_particles: s.lost_particles,
            settled: s.settled,
            valid: s.valid,
            joint_limit_flags: s.joint_limit_flags,
            sim_time_s: s.sim_time_s,
            wall_time_s: s.wall_time_s,
        }
    }

    /// The value of one field, as a verdict carries it (flags as 1 or 0,
    /// counts as numbers).
    pub fn get(&self, m: Measurement) -> f64 {
        let flag = |b: bool| f64::from(u8::from(b));
        match m {
            Measurement::TargetMassG => self.target_mass_g,
            Measurement::ScaleReadingG => self.scale_reading_g,
            Measurement::ScaleAgrees => flag(self.scale_agrees),
            Measurement::DemoMassG => self.demo_mass_g,
            Measurement::ThresholdG => self.threshold_g,
            Measurement::SpoonMassG => self.spoon_mass_g,
            Measurement::ScoopMassG => self.scoop_mass_g,
            Measurement::SourceMassG => self.source_mass_g,
            Measurement::SpilledMassG => self.spilled_mass_g,
            Measurement::LostParticles => self.lost_particles as f64,
            Measurement::Settled => flag(self.settled),
            Measurement::Valid => flag(self.valid),
            Measurement::JointLimitFlags => self.joint_limit_flags as f64,
            Measurement::SimTimeS => self.sim_time_s,
            Measurement::WallTimeS => self.wall_time_s,
        }
    }

    /// `verdict` with these measurements added (keys: [`Measurement::key`]).
    pub fn record(&self, verdict: Verdict) -> Verdict {
        Measurement::ALL
            .iter()
            .fold(verdict, |v, &m| v.with_measurement(m.key(), self.get(m)))
    }

    /// Reads one rollout's measurements back from a verdict's `measurements`
    /// (as [`Self::record`] wrote them); the error names the first key
    /// missing.
    pub fn read(measurements: &BTreeMap<String, f64>) -> Result<Self, MissingMeasurement> {
        let v = |m: Measurement| {
            measurements
                .get(m.key())
                .copied()
                .ok_or(MissingMeasurement { key: m.key() })
        };
        let flag = |m: Measurement| v(m).map(|x| x > 0.5);
        let count = |m: Measurement| v(m).map(|x| x as usize);
        Ok(Self {
            target_mass_g: v(Measurement::TargetMassG)?,
            scale_reading_g: v(Measurement::ScaleReadingG)?,
            scale_agrees: flag(Measurement::ScaleAgrees)?,
            demo_mass_g: v(Measurement::DemoMassG)?,
            threshold_g: v(Measurement::ThresholdG)?,
            spoon_mass_g: v(Measurement::SpoonMassG)?,
            scoop_mass_g: v(Measurement::ScoopMassG)?,
            source_mass_g: v(Measurement::SourceMassG)?,
            spilled_mass_g: v(Measurement::SpilledMassG)?,
            lost_particles: count(Measurement::LostParticles)?,
            settled: flag(Measurement::Settled)?,
            valid: flag(Measurement::Valid)?,
            joint_limit_flags: count(Measurement::JointLimitFlags)?,
            sim_time_s: v(Measurement::SimTimeS)?,
            wall_time_s: v(Measurement::WallTimeS)?,
        })
    }
}

/// A verdict lacks one of the scale oracle's measurements.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the scale oracle's verdict lacks `{key}`")]
pub struct MissingMeasurement {
    /// The key missing.
    pub key: &'static str,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> RolloutMeasurements {
        RolloutMeasurements {
            target_mass_g: 11.5,
            scale_reading_g: 11.25,
            scale_agrees: true,
            demo_mass_g: 23.0,
            threshold_g: 11.5,
            spoon_mass_g: 0.5,
            scoop_mass_g: 28.0,
            source_mass_g: 640.0,
            spilled_mass_g: 1.5,
            lost_particles: 2,
            settled: true,
            valid: false,
            joint_limit_flags: 3,
            sim_time_s: 14.5,
            wall_time_s: 4.0,
        }
    }

    #[test]
    fn keys_are_sorted_distinct_and_the_field_names() {
        let keys: Vec<&str> = Measurement::ALL.iter().map(|m| m.key()).collect();
        let mut sorted = keys.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(keys, sorted, "ALL in key order, no key twice");
        // the field names, as Debug prints them
        let debug = format!("{:?}", sample());
        for k in &keys {
            assert!(debug.contains(&format!("{k}: ")), "{k} is not a field");
        }
        assert_eq!(debug.matches(": ").count(), keys.len());
    }

    #[test]
    fn recorded_measurements_read_back_and_means_come_first() {
        let m = sample();
        let v = m.record(Verdict::success());
        assert_eq!(v.measurements.len(), Measurement::ALL.len());
        assert_eq!(v.measurements["scale_reading_g"], 11.25);
        assert_eq!(v.measurements["valid"], 0.0);
        assert_eq!(v.measurements["lost_particles"], 2.0);
        assert_eq!(RolloutMeasurements::read(&v.measurements), Ok(m));
        assert_eq!(Measurement::TargetMassG.of(&v.measurements), Some(11.5));
        // repeated trials: the mean wins over a single value
        let mut trials = v.measurements.clone();
        trials.insert("target_mass_g_mean".into(), 9.0);
        assert_eq!(Measurement::TargetMassG.of(&trials), Some(9.0));
        // a person's verdict carries none
        let none = BTreeMap::new();
        assert_eq!(Measurement::TargetMassG.of(&none), None);
        let mut partial = v.measurements;
        partial.remove("scoop_mass_g");
        assert_eq!(
            RolloutMeasurements::read(&partial),
            Err(MissingMeasurement {
                key: "scoop_mass_g"
            })
        );
    }
}
