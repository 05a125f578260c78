//! The teacher: whoever knows the task's constraints and judges a candidate
//! (a person, or an automated oracle). Implementations live in `psps-oracles`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::trajectory::Trajectory;

/// What the search asks the teacher about.
#[derive(Debug, Clone, Copy)]
pub struct Query<'a> {
    /// 0-based learning step.
    pub iteration: usize,
    /// The distance parameter that produced the candidate (rad or px, RMS per waypoint).
    pub delta: f64,
    /// The trajectory to judge.
    pub candidate: &'a Trajectory,
    /// The demonstration the candidate was derived from.
    pub demo: &'a Trajectory,
}

/// A teacher's answer.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// Whether the candidate completed the task.
    pub success: bool,
    /// On failure, the times (s, on the candidate's clock) when it went wrong,
    /// if the teacher can tell; used by temporal feedback.
    #[serde(default)]
    pub failure_times: Vec<f64>,
    /// Free-form measurements (e.g. `target_mass_g`, `success_rate`).
    #[serde(default)]
    pub measurements: BTreeMap<String, f64>,
    /// A short human-readable reason (e.g. "entered the table at t = 2.1 s").
    #[serde(default)]
    pub reason: String,
}

impl Verdict {
    /// A success with no measurements.
    pub fn success() -> Self {
        Self {
            success: true,
            ..Self::default()
        }
    }

    /// A failure with a reason.
    pub fn failure(reason: impl Into<String>) -> Self {
        Self {
            success: false,
            reason: reason.into(),
            ..Self::default()
        }
    }

    /// Adds a measurement.
    pub fn with_measurement(mut self, key: impl Into<String>, value: f64) -> Self {
        self.measurements.insert(key.into(), value);
        self
    }

    /// Adds failure times (s).
    pub fn with_failure_times(mut self, times: Vec<f64>) -> Self {
        self.failure_times = times;
        self
    }
}

/// Why a teacher could not answer (as opposed to answering "failure").
#[derive(Debug, thiserror::Error)]
pub enum TeacherError {
    /// The teacher stopped answering (end of input, user quit). The search
    /// returns what it has so far.
    #[error("the teacher stopped: {0}")]
    Stopped(String),
    /// The teacher cannot judge this candidate (e.g. a replay file without it).
    #[error("{0}")]
    Failed(String),
    /// Any other error (I/O, a simulation that could not be built).
    #[error(transparent)]
    Other(#[from] Box<dyn std::error::Error + Send + Sync>),
}

/// Judges candidates. The extension point of the search: the scale oracle,
/// the 2D geometric oracle, a human at a terminal, a replay of recorded verdicts.
pub trait Teacher {
    /// Judges one candidate.
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError>;

    /// Judges with a given seed (for stochastic teachers; the repeated-trials
    /// wrapper calls this K times with different seeds). Deterministic teachers
    /// keep the default, which ignores the seed.
    fn judge_seeded(&mut self, query: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        let _ = seed;
        self.judge(query)
    }

    /// A short name for records (`oracle-2d`, `scale`, `human`, `replay`).
    fn name(&self) -> String;
}

impl<T: Teacher + ?Sized> Teacher for &mut T {
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError> {
        (**self).judge(query)
    }
    fn judge_seeded(&mut self, query: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        (**self).judge_seeded(query, seed)
    }
    fn name(&self) -> String {
        (**self).name()
    }
}

impl<T: Teacher + ?Sized> Teacher for Box<T> {
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError> {
        (**self).judge(query)
    }
    fn judge_seeded(&mut self, query: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        (**self).judge_seeded(query, seed)
    }
    fn name(&self) -> String {
        (**self).name()
    }
}
