//! Costs `C(q)` of a trajectory, known to the robot, that the search improves.
//!
//! The inner step always minimizes roughness; the other costs are reported
//! and compared (the paper names path length and jerk as alternatives).
//! Every cost sums over channels, in the channels' unit (rad or px) and s.

use crate::smooth::{fd_roughness, CubicSpline};
use crate::trajectory::Trajectory;

/// A cost of a whole trajectory (lower is better).
pub trait Cost {
    /// A short stable name for records and the CLI (e.g. `spline-roughness`).
    fn name(&self) -> &'static str;
    /// The cost of `traj` (unit in each impl's doc).
    fn cost(&self, traj: &Trajectory) -> f64;
}

/// Roughness of the interpolating natural cubic spline: the sum over
/// channels of `∫ q_j''(t)^2 dt` over `[t_0, t_{n-1}]` (unit²/s³). What the
/// spline smoother minimizes.
#[derive(Debug, Clone, Copy, Default)]
pub struct SplineRoughness;

/// Finite-difference roughness: the sum over channels and interior waypoints
/// of the squared second derivative estimate
/// `2 f[t_{i-1}, t_i, t_{i+1}] = 2 ((q_{i+1}-q_i)/h_i - (q_i-q_{i-1})/h_{i-1}) / (h_{i-1}+h_i)`
/// (unit²/s⁴; `(q_{i+1} - 2 q_i + q_{i-1}) / h^2` for uniform steps). Not
/// multiplied by a time step: the number the paper reports (demo 9.78,
/// learned 0.461 rad/s² on Pepper). `t^2` sampled anywhere gives 4 per
/// interior waypoint.
#[derive(Debug, Clone, Copy, Default)]
pub struct FdRoughness;

/// Jerk: the sum over channels and windows of four consecutive waypoints of
/// the squared third derivative estimate `6 f[t_i, .., t_{i+3}]` (the third
/// divided difference; unit²/s⁶), the same finite-difference convention as
/// [`FdRoughness`]: `t^3` gives 36 per window, any parabola 0.
#[derive(Debug, Clone, Copy, Default)]
pub struct Jerk;

/// Path length: the sum of the Euclidean lengths of the segments between
/// consecutive waypoints in channel space (rad or px; mixes joints as if
/// they were Cartesian axes).
#[derive(Debug, Clone, Copy, Default)]
pub struct PathLength;

/// The names [`cost_by_name`] knows, in a stable order (for CLI messages).
pub const COST_NAMES: &[&str] = &["spline-roughness", "fd-roughness", "jerk", "path-length"];

/// The cost called `name` (one of [`COST_NAMES`]; `roughness` is accepted
/// for `spline-roughness`), or `None`.
pub fn cost_by_name(name: &str) -> Option<Box<dyn Cost>> {
    match name {
        "spline-roughness" | "roughness" => Some(Box::new(SplineRoughness)),
        "fd-roughness" => Some(Box::new(FdRoughness)),
        "jerk" => Some(Box::new(Jerk)),
        "path-length" => Some(Box::new(PathLength)),
        _ => None,
    }
}

impl Cost for SplineRoughness {
    fn name(&self) -> &'static str {
        "spline-roughness"
    }
    fn cost(&self, traj: &Trajectory) -> f64 {
        traj.channels()
            .iter()
            .map(|q| CubicSpline::natural(traj.times(), q).roughness())
            .sum()
    }
}

impl Cost for FdRoughness {
    fn name(&self) -> &'static str {
        "fd-roughness"
    }
    fn cost(&self, traj: &Trajectory) -> f64 {
        traj.channels()
            .iter()
            .map(|q| fd_roughness(traj.times(), q))
            .sum()
    }
}

impl Cost for Jerk {
    fn name(&self) -> &'static str {
        "jerk"
    }
    fn cost(&self, traj: &Trajectory) -> f64 {
        traj.channels()
            .iter()
            .map(|q| fd_jerk(traj.times(), q))
            .sum()
    }
}

impl Cost for PathLength {
    fn name(&self) -> &'static str {
        "path-length"
    }
    fn cost(&self, traj: &Trajectory) -> f64 {
        (1..traj.len())
            .map(|i| {
                traj.channels()
                    .iter()
                    .map(|c| (c[i] - c[i - 1]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum()
    }
}

/// Sum of squared third-derivative estimates of one channel (see [`Jerk`]).
fn fd_jerk(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len().min(y.len());
    let dd1 = |i: usize| (y[i + 1] - y[i]) / (t[i + 1] - t[i]);
    let dd2 = |i: usize| (dd1(i + 1) - dd1(i)) / (t[i + 2] - t[i]);
    (0..n.saturating_sub(3))
        .map(|i| {
            let d3 = 6.0 * (dd2(i + 1) - dd2(i)) / (t[i + 3] - t[i]);
            d3 * d3
        })
        .sum()
}
