//! Temporal feedback (Algorithm 1, lines 22-24): when the teacher says when an
//! attempt went wrong, the distance weights of the waypoints near those times
//! go up, so later candidates stay closer to the demonstration there.
//!
//! The rule: for one verdict with failure times `f_1..f_k` (s, on the
//! candidate's clock, which is the demonstration's), every waypoint `i` with
//! `|t_i - f_l| <= window_s` for at least one `l` has its weight multiplied by
//! `gain`, once per verdict however many failure times it is near. The raised
//! weights persist for the rest of the search, so a region that fails twice
//! is raised twice. The endpoint weights are raised like any other.

use serde::{Deserialize, Serialize};

use crate::search::ConfigError;

/// Default half-width of the window around a failure time (s).
pub const DEFAULT_WINDOW_S: f64 = 0.5;
/// Default factor on the weights inside the window.
pub const DEFAULT_GAIN: f64 = 10.0;

/// Whether and how the search reacts to failure times.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum Feedback {
    /// Ignore failure times (the paper's finding: not needed). The default.
    #[default]
    None,
    /// Multiply the weights within `window_s` (s, >= 0) of a failure time by
    /// `gain` (>= 1). Defaults [`DEFAULT_WINDOW_S`] = 0.5 s, [`DEFAULT_GAIN`] = 10.
    Temporal {
        /// Half-width of the window around each failure time (s).
        window_s: f64,
        /// Factor on the weights inside the window (dimensionless).
        gain: f64,
    },
}

impl Feedback {
    /// Temporal feedback with the default window (0.5 s) and gain (10).
    pub fn temporal() -> Self {
        Self::Temporal {
            window_s: DEFAULT_WINDOW_S,
            gain: DEFAULT_GAIN,
        }
    }

    /// Checks the window (finite, >= 0 s) and gain (finite, >= 1). Errors
    /// name `window_s` or `gain`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Self::Temporal { window_s, gain } = *self {
            if !(window_s.is_finite() && window_s >= 0.0) {
                return Err(ConfigError::new(
                    "window_s",
                    format!("must be a finite number of seconds >= 0, got {window_s}"),
                ));
            }
            if !(gain.is_finite() && gain >= 1.0) {
                return Err(ConfigError::new(
                    "gain",
                    format!("must be a finite number >= 1, got {gain}"),
                ));
            }
        }
        Ok(())
    }

    /// Applies this feedback for one verdict's `failure_times` (s) to the
    /// `weights` of waypoints at `times` (s); returns how many weights were
    /// raised. A no-op for [`Feedback::None`] or no failure times.
    pub fn apply(&self, weights: &mut [f64], times: &[f64], failure_times: &[f64]) -> usize {
        match *self {
            Self::None => 0,
            Self::Temporal { window_s, gain } => {
                raise_weights(weights, times, failure_times, window_s, gain)
            }
        }
    }
}

/// Multiplies by `gain` every weight whose waypoint time (s) lies within
/// `window_s` (s, inclusive) of any of `failure_times` (non-finite failure
/// times are ignored); returns how many weights were raised.
pub fn raise_weights(
    weights: &mut [f64],
    times: &[f64],
    failure_times: &[f64],
    window_s: f64,
    gain: f64,
) -> usize {
    let mut raised = 0;
    for (w, &t) in weights.iter_mut().zip(times) {
        if failure_times
            .iter()
            .any(|&f| f.is_finite() && (t - f).abs() <= window_s)
        {
            *w *= gain;
            raised += 1;
        }
    }
    raised
}
