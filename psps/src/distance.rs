//! The distance to the demonstration and the feasible set of the inner step.
//!
//! `D(q) = sum_i w_i |q_i - q^d_i|^2` summed over all channels, with `w_i = 1`
//! except the first and last waypoint, weighted [`DEFAULT_ENDPOINT_WEIGHT`]
//! (the paper pins start and end that way). The feasible set for a given
//! delta is `D(q) <= delta^2 n` ([`budget`]): with unit weights, delta is then
//! an RMS deviation per waypoint, in the channels' unit (rad or px).

use serde::{Deserialize, Serialize};

use crate::search::ConfigError;
use crate::trajectory::Trajectory;

/// Weight of the first and last waypoint in `D` by default (the paper's 1000).
pub const DEFAULT_ENDPOINT_WEIGHT: f64 = 1000.0;

/// How the waypoint weights `w_i` of `D` are built.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DistanceConfig {
    /// Factor on the first and last waypoint's weight (dimensionless).
    /// Default [`DEFAULT_ENDPOINT_WEIGHT`] = 1000.
    pub endpoint_weight: f64,
    /// Default `false`: `w_i = 1` inside (the paper's plain sum). `true`: the
    /// trapezoid rule in time, what MATLAB `spaps` uses by default
    /// (`h_0 / 2` at the start, `(h_{i-1} + h_i) / 2` inside, `h_{n-2} / 2` at
    /// the end, in s), the end weights still multiplied by `endpoint_weight`.
    /// `D` is then in unit²·s, so the same delta means a different deviation.
    pub trapezoid: bool,
}

impl Default for DistanceConfig {
    fn default() -> Self {
        Self {
            endpoint_weight: DEFAULT_ENDPOINT_WEIGHT,
            trapezoid: false,
        }
    }
}

impl DistanceConfig {
    /// Checks that `endpoint_weight` is a positive finite number.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.endpoint_weight.is_finite() && self.endpoint_weight > 0.0) {
            return Err(ConfigError::new(
                "endpoint_weight",
                format!(
                    "must be a positive finite number, got {}",
                    self.endpoint_weight
                ),
            ));
        }
        Ok(())
    }
}

/// The base weights `w_i` (length `n`) for waypoints at `times` (s, strictly
/// increasing): 1 inside (or the trapezoid weights, see
/// [`DistanceConfig::trapezoid`]) and `endpoint_weight` times that at the
/// first and last waypoint. A single waypoint gets `endpoint_weight`.
pub fn weights(times: &[f64], cfg: &DistanceConfig) -> Vec<f64> {
    let n = times.len();
    if n == 0 {
        return Vec::new();
    }
    let mut w = if cfg.trapezoid && n >= 2 {
        crate::smooth::trapezoid_weights(times)
    } else {
        vec![1.0; n]
    };
    w[0] *= cfg.endpoint_weight;
    if n > 1 {
        w[n - 1] *= cfg.endpoint_weight;
    }
    w
}

/// `D = sum_i w_i sum_j (cand_ij - demo_ij)^2` (unit², e.g. rad² or px²).
///
/// Both trajectories and `w` must have the same number of waypoints, and the
/// trajectories the same number of channels; otherwise the result is NaN
/// (never a panic, never a silently truncated sum).
pub fn distance(demo: &Trajectory, cand: &Trajectory, w: &[f64]) -> f64 {
    if demo.len() != cand.len() || demo.dim() != cand.dim() || w.len() != demo.len() {
        return f64::NAN;
    }
    demo.channels()
        .iter()
        .zip(cand.channels())
        .map(|(d, c)| {
            d.iter()
                .zip(c)
                .zip(w)
                .map(|((a, b), wi)| wi * (b - a) * (b - a))
                .sum::<f64>()
        })
        .sum()
}

/// The budget of the constraint `D <= delta^2 n` for `n` waypoints
/// (delta in rad or px; the budget in unit²).
pub fn budget(delta: f64, n: usize) -> f64 {
    delta * delta * n as f64
}

/// The delta a candidate spends: `sqrt(D / n)`, the inverse of [`budget`]
/// (rad or px; NaN if the shapes differ, see [`distance`]).
pub fn rms_deviation(demo: &Trajectory, cand: &Trajectory, w: &[f64]) -> f64 {
    (distance(demo, cand, w) / demo.len() as f64).sqrt()
}
