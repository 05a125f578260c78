//! The built-in schedules by name: what `psps run --schedule`, a sweep's
//! `schedule` axis and the Python package's `schedule=` build, one way.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::schedule::{
    MajorityBisection, PaperSchedule, ProbabilisticBisection, Schedule, DEFAULT_MAJORITY_VOTES,
};
use crate::search::CandidateFactory;
use crate::trajectory::Trajectory;

/// Probability that the teacher's verdict is right, assumed by the built-in
/// probabilistic bisection (`pbisect`).
pub const PBISECT_P: f64 = 0.9;

/// A built-in schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BuiltinSchedule {
    /// Algorithm 1 ([`PaperSchedule`]): doubling from delta0, then bisection.
    #[default]
    Paper,
    /// Probabilistic bisection ([`ProbabilisticBisection`], p = [`PBISECT_P`])
    /// over [0, the straight line's delta], first asking delta0 (or half the
    /// range if smaller).
    Pbisect,
    /// Algorithm 1 with each delta asked until [`DEFAULT_MAJORITY_VOTES`]`/2 + 1`
    /// answers agree ([`MajorityBisection`]).
    Majority,
}

impl BuiltinSchedule {
    /// Every built-in schedule with its name.
    pub const ALL: [(&'static str, BuiltinSchedule); 3] = [
        ("paper", BuiltinSchedule::Paper),
        ("pbisect", BuiltinSchedule::Pbisect),
        ("majority", BuiltinSchedule::Majority),
    ];

    /// The name (`paper`, `pbisect`, `majority`).
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, s)| *s == self)
            .map(|(n, _)| *n)
            .expect("every schedule is named")
    }

    /// Whether this is Algorithm 1 (the default).
    pub fn is_paper(&self) -> bool {
        *self == BuiltinSchedule::Paper
    }

    /// The schedule, starting at `delta0` (rad or px), with Algorithm 1's
    /// `growth` and `split` (paper, majority); `pbisect` takes its range from
    /// the straight line of `demo` under `factory`. Errors name the parameter
    /// (`delta0`, `growth`, `split`, `delta_max`; `demo` when its straight
    /// line cannot be computed).
    pub fn build(
        self,
        delta0: f64,
        growth: f64,
        split: f64,
        factory: &CandidateFactory,
        demo: &Trajectory,
    ) -> Result<Box<dyn Schedule + Send>, ConfigError> {
        Ok(match self {
            BuiltinSchedule::Paper => Box::new(PaperSchedule::new(delta0, growth, split)?),
            BuiltinSchedule::Majority => Box::new(MajorityBisection::new(
                delta0,
                growth,
                split,
                DEFAULT_MAJORITY_VOTES,
            )?),
            BuiltinSchedule::Pbisect => {
                let dmax = factory
                    .line_delta(demo)
                    .map_err(|e| ConfigError::new("demo", e.to_string()))?;
                Box::new(
                    ProbabilisticBisection::new(dmax, PBISECT_P)?
                        .with_first_query(delta0.min(dmax / 2.0))?,
                )
            }
        })
    }
}

impl fmt::Display for BuiltinSchedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for BuiltinSchedule {
    type Err = ConfigError;

    /// `paper`, `pbisect` or `majority`; anything else is an error naming
    /// `schedule` and the three.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .iter()
            .find(|(n, _)| *n == s)
            .map(|(_, k)| *k)
            .ok_or_else(|| {
                ConfigError::new(
                    "schedule",
                    format!("expected `paper`, `pbisect` or `majority`, found `{s}`"),
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo() -> Trajectory {
        let t: Vec<f64> = (0..30).map(|i| f64::from(i) * 0.1).collect();
        let q: Vec<f64> = t.iter().map(|x| (3.0 * x).sin()).collect();
        Trajectory::from_columns(t, vec!["q".into()], vec![q], "<test>").unwrap()
    }

    /// The names parse back, and each builds the library's own schedule
    /// with the same first deltas and name.
    #[test]
    fn each_name_builds_its_schedule() {
        let f = CandidateFactory::default();
        let d = demo();
        for (n, k) in BuiltinSchedule::ALL {
            assert_eq!(n.parse::<BuiltinSchedule>().unwrap(), k);
            assert_eq!(k.to_string(), n);
        }
        let mut p = BuiltinSchedule::Paper.build(0.1, 2.0, 0.5, &f, &d).unwrap();
        assert_eq!(p.name(), PaperSchedule::paper(0.1).unwrap().name());
        let mut m = BuiltinSchedule::Majority
            .build(0.1, 2.0, 0.5, &f, &d)
            .unwrap();
        assert!(m.name().starts_with("majority(") && m.name().ends_with("votes=3)"));
        assert_eq!((p.next_delta(), m.next_delta()), (Some(0.1), Some(0.1)));
        let dmax = f.line_delta(&d).unwrap();
        let mut b = BuiltinSchedule::Pbisect
            .build(0.1, 2.0, 0.5, &f, &d)
            .unwrap();
        assert_eq!(b.name(), format!("pb(delta_max={dmax},p=0.9)"));
        assert_eq!(b.next_delta(), Some(0.1f64.min(dmax / 2.0)));
        let e = "bisect".parse::<BuiltinSchedule>().unwrap_err();
        assert_eq!(e.parameter, "schedule");
        let e = BuiltinSchedule::Majority
            .build(0.1, 0.5, 0.5, &f, &d)
            .err()
            .unwrap();
        assert_eq!(e.parameter, "growth");
    }
}
