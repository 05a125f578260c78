#![doc = include_str!("../README.md")]

pub mod banded;
pub mod builtin;
mod config;
pub mod cost;
pub mod distance;
pub mod feedback;
pub mod schedule;
pub mod search;
pub mod smooth;
pub mod teacher;
pub mod trajectory;
pub mod trials;

pub use builtin::BuiltinSchedule;
pub use cost::{cost_by_name, Cost, FdRoughness, Jerk, PathLength, SplineRoughness};
pub use distance::{budget, distance, rms_deviation, weights, DistanceConfig};
pub use feedback::Feedback;
pub use schedule::{MajorityBisection, PaperSchedule, ProbabilisticBisection, Schedule};
pub use search::{
    candidate, search, CandidateFactory, ConfigError, IterationRecord, SearchConfig, SearchError,
    SearchOutcome,
};
pub use smooth::{CubicSpline, SmoothError, Smoothed, SmootherKind};
pub use teacher::{Query, Teacher, TeacherError, Verdict};
pub use trajectory::{Trajectory, TrajectoryError, MIN_WAYPOINTS};
pub use trials::{expected_improvement, with_trials, RepeatedTrials};
