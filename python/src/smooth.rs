//! `psps_bench.smooth`: the inner step, through the function `psps smooth` calls.

use pyo3::prelude::*;

use psps::SmootherKind;

use crate::errors;
use crate::traj::PyTrajectory;

/// `smoother=` as the CLI's `--smoother` takes it.
pub fn smoother_kind(s: &str) -> PyResult<SmootherKind> {
    match s {
        "spline" => Ok(SmootherKind::Spline),
        "discrete" => Ok(SmootherKind::Discrete),
        _ => Err(errors::bad_input(format!(
            "--smoother: expected `spline` or `discrete`, found `{s}`"
        ))),
    }
}

/// The smoothest trajectory within `delta` of a demonstration, with what the smoother found.
///
/// `D = sum_i w_i |q_i - q^d_i|^2` (unit²) is the distance to the demo with the base weights
/// (endpoints `endpoint_weight`, 1 inside); the candidate meets `D = delta² n` (the budget) when
/// the constraint is active, else it is the straight line.
#[pyclass(module = "psps_bench", frozen)]
pub struct Candidate {
    /// The candidate trajectory (the demo's times and names).
    #[pyo3(get)]
    pub trajectory: Py<PyTrajectory>,
    /// The delta asked (rad or px, RMS per waypoint).
    #[pyo3(get)]
    pub delta: f64,
    /// The shared smoothing multiplier (0: the demo; inf: the straight line). Unit s³ for the
    /// spline, s⁴ for the discrete smoother.
    #[pyo3(get)]
    pub lambda_: f64,
    /// The distance D achieved (unit²).
    #[pyo3(get)]
    pub distance: f64,
    /// The budget delta² n (unit²).
    #[pyo3(get)]
    pub budget: f64,
    /// Whether the constraint is active (False: the straight line is inside the budget).
    #[pyo3(get)]
    pub active: bool,
    /// Evaluations of D(lambda) the root finder used.
    #[pyo3(get)]
    pub evaluations: usize,
    /// The candidate's spline roughness (unit²/s³).
    #[pyo3(get)]
    pub cost: f64,
    /// The candidate's finite-difference roughness (unit²/s⁴).
    #[pyo3(get)]
    pub fd_cost: f64,
    /// The demo's spline roughness (unit²/s³).
    #[pyo3(get)]
    pub demo_cost: f64,
    /// The demo's finite-difference roughness (unit²/s⁴).
    #[pyo3(get)]
    pub demo_fd_cost: f64,
    /// What happened when the smoother missed its budget (None when met), as `psps smooth` warns.
    #[pyo3(get)]
    pub budget_miss: Option<String>,
}

#[pymethods]
impl Candidate {
    fn __repr__(&self) -> String {
        format!(
            "Candidate(delta={}, lambda_={:e}, distance={:e}, budget={:e}, cost={:e}, fd_cost={:e}, active={})",
            self.delta,
            self.lambda_,
            self.distance,
            self.budget,
            self.cost,
            self.fd_cost,
            if self.active { "True" } else { "False" }
        )
    }
}

/// The smoothest trajectory within `delta` (rad or px, RMS per waypoint, >= 0) of `demo`: the
/// inner step of PSPS, bit for bit what `psps smooth --delta DELTA` writes.
///
/// `smoother`: `"spline"` (natural cubic smoothing spline, the paper's) or `"discrete"`
/// (Whittaker, exact for the finite-difference roughness). `endpoint_weight` (> 0): the weight of
/// the first and last waypoint in D (the paper's 1000). Raises ValueError with the CLI's message
/// on bad input. The GIL is released while smoothing.
#[pyfunction]
#[pyo3(signature = (demo, delta, smoother = "spline", endpoint_weight = psps::distance::DEFAULT_ENDPOINT_WEIGHT))]
pub fn smooth(
    py: Python<'_>,
    demo: PyRef<'_, PyTrajectory>,
    delta: f64,
    smoother: &str,
    endpoint_weight: f64,
) -> PyResult<Candidate> {
    let kind = smoother_kind(smoother)?;
    let demo = &demo.inner;
    let s = py
        .detach(|| psps_bench::smooth_cmd::smooth(demo, "demo", delta, kind, endpoint_weight))
        .map_err(errors::to_py)?;
    Ok(Candidate {
        trajectory: Py::new(py, PyTrajectory::new(s.candidate))?,
        delta,
        lambda_: s.smoothed.lambda,
        distance: s.smoothed.distance,
        budget: s.budget,
        active: s.smoothed.active,
        evaluations: s.smoothed.evaluations,
        cost: s.candidate_costs[0],
        fd_cost: s.candidate_costs[1],
        demo_cost: s.demo_costs[0],
        demo_fd_cost: s.demo_costs[1],
        budget_miss: s.budget_miss,
    })
}
