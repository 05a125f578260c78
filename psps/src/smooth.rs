//! The inner step: `argmin C(q) s.t. D(q) <= budget`, the tolerance-form
//! natural cubic smoothing spline (MATLAB `spaps` semantics) with one
//! smoothing parameter shared by all channels, and its discrete (Whittaker)
//! variant.
//!
//! # The two minimizers
//!
//! For each channel `y` (length n, times `t`, weights `w`), with
//! `h_i = t_{i+1} - t_i`:
//!
//! - [`SmootherKind::Spline`] minimizes
//!   `sum_i w_i (y_i - g(t_i))^2 + lambda * integral g''(t)^2 dt` over natural
//!   cubic splines with knots at `t_i` (this is SciPy's
//!   `make_smoothing_spline(t, y, w, lam=lambda)`; the weights are not squared).
//! - [`SmootherKind::Discrete`] minimizes
//!   `sum_i w_i (y_i - g_i)^2 + lambda * sum_{i=1}^{n-2} d2_i(g)^2` with the
//!   second divided differences of [`fd_second_differences`]: the exact
//!   minimizer of the finite-difference roughness [`fd_roughness`].
//!
//! Both are solved in Reinsch's form. Let `Q` be the n x (n-2) matrix with
//! column k (interior knot k+1) holding `1/h_k, -(1/h_k + 1/h_{k+1}), 1/h_{k+1}`
//! in rows k, k+1, k+2, so that `(Q^T y)_k` is the difference of the slopes
//! around knot k+1. The roughness is `g^T Q R^{-1} Q^T g` with
//! - Spline: `R` tridiagonal, `R_kk = (h_k + h_{k+1})/3`, `R_{k,k+1} = h_{k+1}/6`
//!   (`gamma = R^{-1} Q^T g` are the spline's second derivatives at the interior knots);
//! - Discrete: `R` diagonal, `R_kk = ((h_k + h_{k+1})/2)^2`.
//!
//! The minimizer is `g = y - lambda W^{-1} Q gamma` with
//! `(R + lambda Q^T W^{-1} Q) gamma = Q^T y`: an (n-2) x (n-2) symmetric
//! positive definite pentadiagonal system, factored by [`crate::banded::PentaLdl`]
//! in O(n). All channels share the matrix, hence one factorization per lambda.
//!
//! # The shared multiplier
//!
//! [`smooth`] finds the one lambda for which
//! `D(lambda) = sum_j sum_i w_i (y_ij - g_ij)^2 = lambda^2 sum_j |W^{-1/2} Q gamma_j|^2`
//! equals the budget. `D` increases from 0 (lambda = 0, g = y) to `D_line`
//! (lambda -> infinity, the weighted least-squares straight line of each
//! channel). The root finder is Newton's method with the exact derivative
//! `dD/dlambda = 2 lambda sum_j (R gamma_j)^T (R + lambda M)^{-1} M gamma_j`
//! (`M = Q^T W^{-1} Q`; one extra solve with the same factorization), on
//! `D^{-1/2}` against `1/lambda` (Reinsch's choice, linear at both ends of the
//! range) above the budget and on `ln D` against `ln lambda` below it,
//! safeguarded by a bracket, bisection and a trust region. It starts from the
//! small-lambda asymptote `D ~ lambda^2 |W^{-1/2} Q R^{-1} Q^T y|^2` and
//! typically needs 6-10 evaluations (one banded factorization each) to reach
//! [`BUDGET_RTOL`].
//!
//! # Accuracy and its limit
//!
//! For large lambda the condition number of `R + lambda M` grows like
//! `lambda max(M) / max(R)` (up to ~n^4). `Q` and `Q^T` are applied in
//! difference form and, once that ratio exceeds 1e6, each solve is
//! iteratively refined with a residual that applies `M` through `Q`. This keeps
//! `smooth_fixed` within ~1e-11 of 40-digit references on all fixtures (SciPy
//! itself is off by up to 1.4e-7 there) and `D = budget` to ~1e-12 on
//! trajectories up to 1e6 waypoints whose motion has a fixed time scale. It
//! cannot help once the condition number reaches ~1/eps: very long and very
//! slow trajectories smoothed almost to a line (e.g. n = 1e5 with lambda ~ 1e12,
//! `benches/smoother.rs` case `1e5x1-stiff`) get a feasible result with
//! `D` within ~1e-3 of the budget instead of 1e-9. `Smoothed::distance` is
//! always computed from the returned channels, so callers can check.

use crate::banded::PentaLdl;

/// Relative tolerance on `D = budget` that [`smooth`] iterates to (the
/// guarantee documented and tested is 1e-9; the iteration aims lower so that
/// rounding in the returned channels stays well inside it).
pub const BUDGET_RTOL: f64 = 1e-11;

/// The relative miss of `D = budget` that [`smooth`] promises not to exceed
/// while the constraint is active; [`Smoothed::budget_miss`] reports worse.
pub const BUDGET_GUARANTEE: f64 = 1e-9;

/// Smallest number of waypoints the smoothers accept.
pub const MIN_POINTS: usize = 4;

/// Cap on evaluations of `D(lambda)` in [`smooth`] (Newton needs far fewer; the
/// cap only bounds a pathological bisection).
const MAX_EVALUATIONS: usize = 200;

/// Cap on iterative-refinement steps per solve (see `Reinsch::evaluate`).
const MAX_REFINEMENTS: usize = 12;

/// Which minimizer to use for the inner step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SmootherKind {
    /// Natural cubic smoothing spline: minimizes the integral of the squared
    /// second derivative of the interpolating natural cubic spline.
    #[default]
    Spline,
    /// Whittaker smoother: minimizes the finite-difference roughness
    /// (sum of squared second divided differences, [`fd_roughness`]) exactly.
    Discrete,
}

/// Why smoothing failed.
#[derive(Debug, thiserror::Error)]
pub enum SmoothError {
    /// Inputs of inconsistent length or invalid values (the message names the
    /// argument, channel and index).
    #[error("{0}")]
    Invalid(String),
}

/// The result of one inner step.
#[derive(Debug, Clone)]
pub struct Smoothed {
    /// The smoothed channels, each of length n (same unit as the input).
    pub channels: Vec<Vec<f64>>,
    /// The shared smoothing parameter lambda of
    /// `sum_i w_i (y_i - g_i)^2 + lambda * roughness(g)` (0 = the data; infinity = the line).
    /// Unit: (channel unit)^0 * s^3 for `Spline` (roughness in unit²/s³), s^4 for `Discrete`.
    pub lambda: f64,
    /// `D = sum_j sum_i w_i (y_ij - g_ij)^2` achieved, computed from `channels`
    /// (unit²; e.g. rad² or px²).
    pub distance: f64,
    /// Whether the constraint is active (false: the budget is at least the straight
    /// line's distance, and the line is returned). A zero budget is active (the data).
    pub active: bool,
    /// Number of evaluations of D(lambda) the root finder used (one banded
    /// factorization each; 0 for the two limits).
    pub evaluations: usize,
}

impl Smoothed {
    /// `Some(what happened)` when this result misses `D = budget` (unit²) by
    /// more than [`BUDGET_GUARANTEE`] relative: the numerical-breakdown
    /// fallback that returns the data itself (D = 0), or a root finder that
    /// stagnated short of the budget. `None` when the budget is met, and when
    /// the constraint is inactive (the straight line is inside the budget).
    pub fn budget_miss(&self, budget: f64) -> Option<String> {
        if !self.active || budget <= 0.0 {
            return None;
        }
        let rel = (self.distance - budget).abs() / budget;
        if rel <= BUDGET_GUARANTEE {
            return None;
        }
        Some(if self.lambda == 0.0 && self.distance == 0.0 {
            format!(
                "the smoother broke down and fell back to the demo itself (D = 0, budget {budget:e})"
            )
        } else {
            format!(
                "D = {:e} misses the budget {budget:e} by {rel:.3e} relative (promised: {BUDGET_GUARANTEE:e}; lambda {:e})",
                self.distance, self.lambda
            )
        })
    }
}

/// Smooths all channels `y` (each of length n, sampled at times `t` in s) with
/// weights `w` (length n, > 0) and ONE shared lambda chosen so that
/// `D = budget` (to 1e-9 relative; budget in the channels' unit squared) when
/// the constraint is active.
///
/// Limits: `budget == 0` returns the data (lambda 0, active); `budget >= D_line`
/// (including `+inf`) returns each channel's weighted least-squares straight
/// line in `t` (lambda = infinity, not active). A negative or NaN budget is
/// [`SmoothError::Invalid`].
pub fn smooth(
    t: &[f64],
    y: &[Vec<f64>],
    w: &[f64],
    budget: f64,
    kind: SmootherKind,
) -> Result<Smoothed, SmoothError> {
    validate(t, y, w)?;
    if budget.is_nan() || budget < 0.0 {
        return Err(SmoothError::Invalid(format!(
            "budget must be >= 0 (a squared distance), got {budget}"
        )));
    }
    if budget == 0.0 {
        return Ok(Smoothed {
            channels: y.to_vec(),
            lambda: 0.0,
            distance: 0.0,
            active: true,
            evaluations: 0,
        });
    }
    let lines: Vec<Vec<f64>> = y.iter().map(|yj| ls_line(t, yj, w)).collect();
    let d_line = weighted_distance(y, &lines, w);
    if budget >= d_line {
        return Ok(line_result(lines, d_line));
    }
    let mut solver = Reinsch::new(t, w, kind, y);
    let out = solver.solve_budget(budget);
    let Some((lambda, evaluations)) = out else {
        // Only reachable through a numerical breakdown of the banded solve at
        // lambda = 0 (R alone is well conditioned, so not expected): the data is
        // feasible, the line is not.
        return Ok(Smoothed {
            channels: y.to_vec(),
            lambda: 0.0,
            distance: 0.0,
            active: true,
            evaluations: 1,
        });
    };
    let channels = solver.fitted(y, lambda);
    let distance = weighted_distance(y, &channels, w);
    Ok(Smoothed {
        channels,
        lambda,
        distance,
        active: true,
        evaluations,
    })
}

/// Smooths with a fixed lambda (what SciPy's `make_smoothing_spline(x, y, w, lam)`
/// computes for `Spline`); returns the smoothed values at the knots.
/// `lambda == 0` returns the data, `lambda == +inf` the weighted least-squares
/// lines; a negative or NaN lambda is [`SmoothError::Invalid`].
pub fn smooth_fixed(
    t: &[f64],
    y: &[Vec<f64>],
    w: &[f64],
    lambda: f64,
    kind: SmootherKind,
) -> Result<Vec<Vec<f64>>, SmoothError> {
    validate(t, y, w)?;
    if lambda.is_nan() || lambda < 0.0 {
        return Err(SmoothError::Invalid(format!(
            "lambda must be >= 0, got {lambda}"
        )));
    }
    if lambda == 0.0 {
        return Ok(y.to_vec());
    }
    if lambda == f64::INFINITY {
        return Ok(y.iter().map(|yj| ls_line(t, yj, w)).collect());
    }
    let mut solver = Reinsch::new(t, w, kind, y);
    if let Err(e) = solver.factor(lambda) {
        return Err(SmoothError::Invalid(format!(
            "lambda = {lambda} gives a numerically singular system ({e})"
        )));
    }
    let refine = solver.needs_refinement(lambda);
    // Cannot fail: the same factorization just succeeded.
    let _ = solver.evaluate(lambda, refine);
    Ok(solver.fitted(y, lambda))
}

/// The second divided differences of one channel (unit/s²), length n-2 (empty
/// for n < 3): for `i = 1..n-2`,
/// `d2_i = 2 ((y_{i+1} - y_i)/h_i - (y_i - y_{i-1})/h_{i-1}) / (h_i + h_{i-1})`,
/// `h_i = t_{i+1} - t_i`. For uniform steps this is `(y_{i+1} - 2 y_i + y_{i-1}) / h^2`.
/// Times must be strictly increasing (not checked here; see [`smooth`]).
pub fn fd_second_differences(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len().min(y.len());
    if n < 3 {
        return Vec::new();
    }
    (1..n - 1)
        .map(|i| {
            let hm = t[i] - t[i - 1];
            let hp = t[i + 1] - t[i];
            2.0 * ((y[i + 1] - y[i]) / hp - (y[i] - y[i - 1]) / hm) / (hp + hm)
        })
        .collect()
}

/// The finite-difference roughness of one channel, the number the paper
/// reports (unit²/s⁴): the plain sum (no time weighting) of the squared second
/// divided differences of [`fd_second_differences`],
/// `sum_{i=1}^{n-2} d2_i^2`. [`SmootherKind::Discrete`] minimizes exactly this.
pub fn fd_roughness(t: &[f64], y: &[f64]) -> f64 {
    fd_second_differences(t, y).iter().map(|d| d * d).sum()
}

/// The spline roughness of one channel (unit²/s³): the integral of the squared
/// second derivative of the natural cubic spline through `(t_i, y_i)`
/// ([`CubicSpline::roughness`]). [`SmootherKind::Spline`] minimizes exactly this.
pub fn spline_roughness(t: &[f64], y: &[f64]) -> f64 {
    CubicSpline::natural(t, y).roughness()
}

/// Trapezoid-rule weights in time (s): `h_0/2` and `h_{n-2}/2` at the ends,
/// `(h_{i-1} + h_i)/2` inside. These are MATLAB `spaps`'s default weights; use
/// them only to compare with `spaps` defaults (the paper's constraint uses
/// `w = 1` with endpoints 1000). Empty input gives an empty vector; a single
/// time gives `[0]`.
pub fn trapezoid_weights(t: &[f64]) -> Vec<f64> {
    let n = t.len();
    (0..n)
        .map(|i| {
            let left = if i > 0 { t[i] - t[i - 1] } else { 0.0 };
            let right = if i + 1 < n { t[i + 1] - t[i] } else { 0.0 };
            0.5 * (left + right)
        })
        .collect()
}

fn invalid(msg: String) -> SmoothError {
    SmoothError::Invalid(msg)
}

/// Checks lengths, n >= 4, finiteness, strictly increasing times, w > 0.
fn validate(t: &[f64], y: &[Vec<f64>], w: &[f64]) -> Result<(), SmoothError> {
    let n = t.len();
    if n < MIN_POINTS {
        return Err(invalid(format!(
            "need at least {MIN_POINTS} waypoints, got {n} times"
        )));
    }
    if y.is_empty() {
        return Err(invalid("no channels to smooth".into()));
    }
    if w.len() != n {
        return Err(invalid(format!("weights: length {} != {n} times", w.len())));
    }
    for (j, yj) in y.iter().enumerate() {
        if yj.len() != n {
            return Err(invalid(format!(
                "channel {j}: length {} != {n} times",
                yj.len()
            )));
        }
        if let Some(i) = yj.iter().position(|v| !v.is_finite()) {
            return Err(invalid(format!(
                "channel {j}: value at index {i} is {}",
                yj[i]
            )));
        }
    }
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(invalid(format!("times: t[{i}] = {} is not finite", t[i])));
    }
    if let Some(i) = (1..n).find(|&i| t[i] <= t[i - 1]) {
        return Err(invalid(format!(
            "times: not strictly increasing at index {i} (t[{}] = {}, t[{i}] = {})",
            i - 1,
            t[i - 1],
            t[i]
        )));
    }
    if let Some(i) = w.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(invalid(format!(
            "weights: w[{i}] = {} must be finite and > 0",
            w[i]
        )));
    }
    Ok(())
}

fn line_result(lines: Vec<Vec<f64>>, d_line: f64) -> Smoothed {
    Smoothed {
        channels: lines,
        lambda: f64::INFINITY,
        distance: d_line,
        active: false,
        evaluations: 0,
    }
}

/// `sum_j sum_i w_i (a_ij - b_ij)^2`.
fn weighted_distance(a: &[Vec<f64>], b: &[Vec<f64>], w: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(aj, bj)| {
            aj.iter()
                .zip(bj)
                .zip(w)
                .map(|((x, y), wi)| wi * (x - y) * (x - y))
                .sum::<f64>()
        })
        .sum()
}

/// The weighted least-squares straight line in `t` through `y`, at the knots
/// (centred at the weighted mean time for accuracy).
fn ls_line(t: &[f64], y: &[f64], w: &[f64]) -> Vec<f64> {
    let sw: f64 = w.iter().sum();
    let tm = t.iter().zip(w).map(|(ti, wi)| wi * ti).sum::<f64>() / sw;
    let ym = y.iter().zip(w).map(|(yi, wi)| wi * yi).sum::<f64>() / sw;
    let (mut stt, mut sty) = (0.0, 0.0);
    for ((ti, yi), wi) in t.iter().zip(y).zip(w) {
        let dt = ti - tm;
        stt += wi * dt * dt;
        sty += wi * dt * (yi - ym);
    }
    let slope = sty / stt;
    t.iter().map(|ti| ym + slope * (ti - tm)).collect()
}

/// Reinsch-form workspace: the bands of `R` and `M = Q^T W^{-1} Q`, the
/// right-hand sides `Q^T y_j`, and scratch, all allocated once.
struct Reinsch {
    /// Number of waypoints.
    n: usize,
    /// Number of channels.
    m: usize,
    /// `1/h_i`, length n-1.
    ih: Vec<f64>,
    /// `1/w_i`.
    winv: Vec<f64>,
    /// `R` diagonal (n-2) and subdiagonal (n-3; zeros for Discrete).
    r0: Vec<f64>,
    r1: Vec<f64>,
    /// `M` diagonal (n-2), first (n-3) and second (n-4) subdiagonals.
    m0: Vec<f64>,
    m1: Vec<f64>,
    m2: Vec<f64>,
    /// Largest diagonal entries of M and R (for [`Reinsch::needs_refinement`]).
    m_scale: f64,
    r_scale: f64,
    /// `Q^T y_j`, channel-major (m blocks of n-2).
    rhs: Vec<f64>,
    /// `gamma_j` at the current lambda, channel-major.
    gamma: Vec<f64>,
    /// `M gamma_j` at the current lambda, channel-major.
    mgamma: Vec<f64>,
    /// Scratch of length n (`Q gamma`) and m (n-2) (`z`, channel-major).
    v: Vec<f64>,
    z: Vec<f64>,
    ldl: PentaLdl,
}

impl Reinsch {
    fn new(t: &[f64], w: &[f64], kind: SmootherKind, y: &[Vec<f64>]) -> Self {
        let n = t.len();
        let k = n - 2;
        let ih: Vec<f64> = t.windows(2).map(|p| 1.0 / (p[1] - p[0])).collect();
        let h: Vec<f64> = t.windows(2).map(|p| p[1] - p[0]).collect();
        let qd: Vec<f64> = (0..k).map(|c| ih[c] + ih[c + 1]).collect();
        let winv: Vec<f64> = w.iter().map(|wi| 1.0 / wi).collect();
        let (r0, r1): (Vec<f64>, Vec<f64>) = match kind {
            SmootherKind::Spline => (
                (0..k).map(|c| (h[c] + h[c + 1]) / 3.0).collect(),
                (0..k - 1).map(|c| h[c + 1] / 6.0).collect(),
            ),
            SmootherKind::Discrete => (
                (0..k)
                    .map(|c| {
                        let a = 0.5 * (h[c] + h[c + 1]);
                        a * a
                    })
                    .collect(),
                vec![0.0; k - 1],
            ),
        };
        let m0: Vec<f64> = (0..k)
            .map(|c| {
                ih[c] * ih[c] * winv[c]
                    + qd[c] * qd[c] * winv[c + 1]
                    + ih[c + 1] * ih[c + 1] * winv[c + 2]
            })
            .collect();
        let m1 = (0..k - 1)
            .map(|c| -qd[c] * ih[c + 1] * winv[c + 1] - ih[c + 1] * qd[c + 1] * winv[c + 2])
            .collect();
        let m2 = (0..k.saturating_sub(2))
            .map(|c| ih[c + 1] * ih[c + 2] * winv[c + 2])
            .collect();
        let mut rhs = vec![0.0; y.len() * k];
        for (yj, bj) in y.iter().zip(rhs.chunks_exact_mut(k)) {
            Self::apply_qt(&ih, yj, bj);
        }
        let m_scale = m0.iter().fold(0.0, |a: f64, b| a.max(*b));
        let r_scale = r0.iter().fold(0.0, |a: f64, b| a.max(*b));
        Reinsch {
            m_scale,
            r_scale,
            n,
            m: y.len(),
            ih,
            winv,
            r0,
            r1,
            m0,
            m1,
            m2,
            gamma: vec![0.0; y.len() * k],
            mgamma: vec![0.0; y.len() * k],
            rhs,
            v: vec![0.0; n],
            z: vec![0.0; y.len() * k],
            ldl: PentaLdl::new(),
        }
    }

    /// Factors `R + lambda M`.
    fn factor(&mut self, lambda: f64) -> Result<(), crate::banded::NotPositiveDefinite> {
        let (r0, r1, m0, m1, m2) = (&self.r0, &self.r1, &self.m0, &self.m1, &self.m2);
        let k = r0.len();
        self.ldl.factor_with(k, |i| {
            let c0 = r0[i] + lambda * m0[i];
            let c1 = if i >= 1 {
                r1[i - 1] + lambda * m1[i - 1]
            } else {
                0.0
            };
            let c2 = if i >= 2 { lambda * m2[i - 2] } else { 0.0 };
            (c0, c1, c2)
        })
    }

    /// `gamma_j = (R + lambda M)^{-1} Q^T y_j` for every channel (after `factor`).
    fn solve_all(&mut self) {
        self.gamma.copy_from_slice(&self.rhs);
        self.ldl.solve_blocks_in_place(&mut self.gamma);
    }

    /// `v = Q gamma` (length n), in difference form:
    /// `(Q gamma)_i = (gamma_i - gamma_{i-1})/h_i - (gamma_{i-1} - gamma_{i-2})/h_{i-1}`
    /// (gamma = 0 outside 0..n-2). Differencing first keeps the rounding
    /// relative to the differences, not to gamma (which matters for smooth gamma,
    /// the nearly singular directions of M).
    fn apply_q(ih: &[f64], gamma: &[f64], v: &mut [f64]) {
        let k = gamma.len();
        let n = k + 2;
        let (mut gm1, mut dprev, mut ihprev) = (0.0, 0.0, 0.0);
        for (i, vi) in v.iter_mut().enumerate().take(n) {
            let gi = if i < k { gamma[i] } else { 0.0 };
            let d = gi - gm1;
            let ihi = if i + 1 < n { ih[i] } else { 0.0 };
            *vi = ihi * d - ihprev * dprev;
            gm1 = gi;
            dprev = d;
            ihprev = ihi;
        }
    }

    /// `u = Q^T x` (length n-2) in difference form: the change of slope
    /// `(x_{c+2} - x_{c+1})/h_{c+1} - (x_{c+1} - x_c)/h_c`.
    #[inline]
    fn apply_qt(ih: &[f64], x: &[f64], u: &mut [f64]) {
        let mut slope = ih[0] * (x[1] - x[0]);
        for (c, uc) in u.iter_mut().enumerate() {
            let next = ih[c + 1] * (x[c + 2] - x[c + 1]);
            *uc = next - slope;
            slope = next;
        }
    }

    /// `v <- W^{-1} Q gamma`, `u <- Q^T v = M gamma`; returns `gamma^T M gamma`
    /// summed as `sum_i (Q gamma)_i^2 / w_i` (squares: no cancellation).
    #[inline]
    fn apply_m(ih: &[f64], winv: &[f64], gamma: &[f64], u: &mut [f64]) -> f64 {
        // One pass, same arithmetic as `apply_q`, scaling, then `apply_qt`:
        // v_i = (Q gamma)_i / w_i is produced and consumed on the fly.
        let k = gamma.len();
        let n = k + 2;
        let mut s = 0.0;
        let (mut gm1, mut dprev, mut ihprev) = (0.0, 0.0, 0.0);
        let (mut vprev, mut slope_prev) = (0.0, 0.0);
        for i in 0..n {
            let gi = if i < k { gamma[i] } else { 0.0 };
            let d = gi - gm1;
            let ihi = if i + 1 < n { ih[i] } else { 0.0 };
            let qv = ihi * d - ihprev * dprev;
            let vi = qv * winv[i];
            s += qv * vi;
            if i >= 1 {
                let slope = ih[i - 1] * (vi - vprev);
                if i >= 2 {
                    u[i - 2] = slope - slope_prev;
                }
                slope_prev = slope;
            }
            gm1 = gi;
            dprev = d;
            ihprev = ihi;
            vprev = vi;
        }
        s
    }

    /// Solves at `lambda` and returns `S = sum_j |W^{-1/2} Q gamma_j|^2` (so
    /// `D = lambda^2 S`), leaving `gamma_j` and `M gamma_j` in the workspace.
    ///
    /// With `refine`, steps of iterative refinement (until S settles) whose residual
    /// `Q^T y - R gamma - lambda Q^T W^{-1} Q gamma` applies `M` through `Q`
    /// rather than through its rounded bands: for large lambda the bands lose
    /// the cancellation that makes `M` nearly singular on smooth vectors
    /// (relative error ~ eps n^4 in D), and the step recovers it (~ eps n^2).
    fn evaluate(&mut self, lambda: f64, refine: bool) -> Option<f64> {
        self.factor(lambda).ok()?;
        self.solve_all();
        let k = self.n - 2;
        let mut s = self.apply_m_all();
        if !refine {
            return Some(s);
        }
        // Repeat while it still changes S: each step contracts the error by
        // about eps * cond(A), which approaches 0.1 for n ~ 1e5 and large lambda.
        let mut last_change = f64::INFINITY;
        for _ in 0..MAX_REFINEMENTS {
            let chunks = self
                .gamma
                .chunks_exact(k)
                .zip(self.mgamma.chunks_exact(k))
                .zip(self.rhs.chunks_exact(k))
                .zip(self.z.chunks_exact_mut(k));
            for (((gj, uj), bj), zj) in chunks {
                Self::apply_r(&self.r0, &self.r1, gj, zj);
                for ((z, b), u) in zj.iter_mut().zip(bj).zip(uj) {
                    *z = b - *z - lambda * u;
                }
            }
            self.solve_z();
            for (g, dz) in self.gamma.iter_mut().zip(&self.z) {
                *g += dz;
            }
            let next = self.apply_m_all();
            let change = (next - s).abs();
            s = next;
            // Settled, or not contracting (cond(A) * eps >= 1: refinement cannot
            // help and the result is only as good as the conditioning allows).
            if change <= 1e-14 * s || change >= 0.5 * last_change {
                break;
            }
            last_change = change;
        }
        Some(s)
    }

    /// `mgamma_j = M gamma_j` for all channels; returns `sum_j gamma_j^T M gamma_j`.
    fn apply_m_all(&mut self) -> f64 {
        let k = self.n - 2;
        let mut s = 0.0;
        for (gj, uj) in self
            .gamma
            .chunks_exact(k)
            .zip(self.mgamma.chunks_exact_mut(k))
        {
            s += Self::apply_m(&self.ih, &self.winv, gj, uj);
        }
        s
    }

    /// `out = R g` (R tridiagonal, bands r0, r1).
    #[inline]
    fn apply_r(r0: &[f64], r1: &[f64], g: &[f64], out: &mut [f64]) {
        let k = g.len();
        out[0] = r0[0] * g[0] + if k > 1 { r1[0] * g[1] } else { 0.0 };
        for c in 1..k - 1 {
            out[c] = r1[c - 1] * g[c - 1] + r0[c] * g[c] + r1[c] * g[c + 1];
        }
        if k > 1 {
            out[k - 1] = r1[k - 2] * g[k - 2] + r0[k - 1] * g[k - 1];
        }
    }

    /// Solves with the current factorization for every channel block of `z`.
    fn solve_z(&mut self) {
        self.ldl.solve_blocks_in_place(&mut self.z);
    }

    /// `P = sum_j (R gamma_j)^T (R + lambda M)^{-1} M gamma_j` after `evaluate`,
    /// so that `dD/dlambda = 2 lambda P` and `d ln D / d ln lambda = 2 P / S`.
    fn derivative_term(&mut self) -> f64 {
        let k = self.n - 2;
        self.z.copy_from_slice(&self.mgamma);
        self.solve_z();
        let mut p = 0.0;
        for (gj, zj) in self.gamma.chunks_exact(k).zip(self.z.chunks_exact(k)) {
            // (R gamma)^T z = gamma^T (R z), R symmetric.
            p += gj[0] * (self.r0[0] * zj[0] + self.r1[0] * zj[1]);
            for c in 1..k - 1 {
                p += gj[c]
                    * (self.r1[c - 1] * zj[c - 1] + self.r0[c] * zj[c] + self.r1[c] * zj[c + 1]);
            }
            p += gj[k - 1] * (self.r1[k - 2] * zj[k - 2] + self.r0[k - 1] * zj[k - 1]);
        }
        p
    }

    /// Finds lambda with `lambda^2 S(lambda) = budget` (0 < budget < D_line).
    /// Returns `(lambda, evaluations)`, with `gamma` left at that lambda; `None`
    /// if the data has no curvature at all (S(0) = 0).
    ///
    /// Newton's method on `G(mu) = D^{-1/2}` against `mu = 1/lambda` (Reinsch's
    /// choice): G is linear in mu at both ends (`D ~ c lambda^2` for small
    /// lambda, `D ~ D_line - a/lambda` for large), so Newton is nearly exact
    /// everywhere. Safeguard: a bracket in `ln lambda`, bisected when a step
    /// leaves it.
    fn solve_budget(&mut self, budget: f64) -> Option<(f64, usize)> {
        let g_target = 1.0 / budget.sqrt();
        // lambda = 0: gamma_0 = R^{-1} Q^T y, D ~ lambda^2 S(0) for small lambda.
        let s0 = self.evaluate(0.0, false)?;
        let mut evaluations = 1;
        if !(s0 > 0.0 && s0.is_finite()) {
            return None;
        }
        let mut x = 0.5 * (budget.ln() - s0.ln());
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY); // ln lambda with D < / > budget
        let mut best: Option<(f64, f64)> = None; // (lambda, |rel err|) of the best feasible point
        loop {
            let lambda = x.exp();
            let refine = self.needs_refinement(lambda);
            let Some(s) = self
                .evaluate(lambda, refine)
                .filter(|s| s.is_finite() && *s > 0.0)
            else {
                // Numerically singular at this lambda (overflow): treat as too far right.
                evaluations += 1;
                hi = x;
                x = if lo.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    x - 2.0
                };
                if evaluations >= MAX_EVALUATIONS {
                    break;
                }
                continue;
            };
            evaluations += 1;
            let d = lambda * lambda * s;
            let rel = (d - budget) / budget;
            if rel.abs() <= BUDGET_RTOL {
                return Some((lambda, evaluations));
            }
            if d < budget {
                lo = x;
                if best.is_none_or(|(_, e)| rel.abs() < e) {
                    best = Some((lambda, rel.abs()));
                }
            } else {
                hi = x;
            }
            if evaluations >= MAX_EVALUATIONS || hi - lo <= 1e-10 * x.abs().max(1.0) {
                break;
            }
            let p = self.derivative_term();
            // G = D^{-1/2}, dG/dmu = lambda^3 P D^{-3/2} (dD/dlambda = 2 lambda P).
            let g = 1.0 / d.sqrt();
            let dg = lambda * lambda * lambda * p * g * g * g;
            let mu = (1.0 / lambda) - (g - g_target) / dg;
            let inside = |c: f64| c.is_finite() && c > lo && c < hi;
            let newton_mu = if mu > 0.0 && dg > 0.0 {
                -mu.ln()
            } else {
                f64::NAN
            };
            // Second candidate: Newton on ln D against ln lambda (slope 2P/S).
            let slope = 2.0 * p / s;
            let newton_log = if slope > 0.0 {
                x - (d / budget).ln() / slope
            } else {
                f64::NAN
            };
            // G(mu) is concave (a power mean of order -2 of functions linear in
            // mu, in the Demmler-Reinsch basis), so from above the budget the mu
            // step undershoots and converges monotonically; from below it
            // overshoots, and the log step is usually the better one, except in
            // the saturated regime (small log-slope) where it crawls. The
            // bracket catches whatever these heuristics get wrong.
            let prefer_mu = d > budget || slope < 0.25;
            let newton = match (inside(newton_mu), inside(newton_log)) {
                (true, true) => {
                    if prefer_mu {
                        newton_mu
                    } else {
                        newton_log
                    }
                }
                (true, false) => newton_mu,
                (false, true) => newton_log,
                (false, false) => f64::NAN,
            };
            // Trust region while unbracketed: at most a factor e^8 in lambda per
            // step (a step from a plateau of D can otherwise leave the range
            // where the solve is meaningful).
            let newton = newton.clamp(x - 8.0, x + 8.0);
            x = if newton.is_finite() {
                newton
            } else if lo.is_finite() && hi.is_finite() {
                0.5 * (lo + hi)
            } else if lo.is_finite() {
                x + 2.0
            } else {
                x - 2.0
            };
        }
        // Stagnated within rounding (or hit the cap): return the best point
        // inside the budget, re-solved so that gamma matches it. (No feasible
        // point seen at all is not expected, but lambda = 0, the data, is feasible.)
        let lambda = best.map_or(0.0, |(l, _)| l);
        self.evaluate(lambda, self.needs_refinement(lambda))?;
        evaluations += 1;
        Some((lambda, evaluations))
    }

    /// Whether `lambda M` dominates `R` enough for the bands of M to lose
    /// accuracy (see [`Reinsch::evaluate`]).
    fn needs_refinement(&self, lambda: f64) -> bool {
        lambda * self.m_scale > 1e6 * self.r_scale
    }

    /// `g_j = y_j - lambda W^{-1} Q gamma_j` from the current `gamma`.
    fn fitted(&mut self, y: &[Vec<f64>], lambda: f64) -> Vec<Vec<f64>> {
        let k = self.n - 2;
        let mut out = Vec::with_capacity(self.m);
        for (yj, gj) in y.iter().zip(self.gamma.chunks_exact(k)) {
            Self::apply_q(&self.ih, gj, &mut self.v);
            out.push(
                yj.iter()
                    .zip(&self.v)
                    .zip(&self.winv)
                    .map(|((yi, vi), wi)| yi - lambda * vi * wi)
                    .collect(),
            );
        }
        out
    }
}

/// A natural cubic spline interpolating `(t_i, y_i)`: for playback at the
/// physics rate and for the spline roughness cost. Times in s, values in the
/// channel's unit.
#[derive(Debug, Clone)]
pub struct CubicSpline {
    t: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots (0 at both ends).
    m: Vec<f64>,
}

impl CubicSpline {
    /// The natural cubic spline through the points (`t` strictly increasing, n >= 2).
    ///
    /// Never panics: extra values of the longer slice are ignored; one point
    /// gives a constant, none a spline that evaluates to NaN. Times that are
    /// not strictly increasing give non-finite coefficients; use
    /// [`CubicSpline::try_natural`] to have them rejected.
    pub fn natural(t: &[f64], y: &[f64]) -> Self {
        let n = t.len().min(y.len());
        let (t, y) = (&t[..n], &y[..n]);
        let mut m = vec![0.0; n];
        if n >= 3 {
            // Tridiagonal system for the interior second derivatives (Thomas):
            // h_{i-1} m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_i m_{i+1}
            //   = 6 ((y_{i+1} - y_i)/h_i - (y_i - y_{i-1})/h_{i-1}).
            let k = n - 2;
            let mut diag = vec![0.0; k];
            let mut rhs = vec![0.0; k];
            for c in 0..k {
                let hm = t[c + 1] - t[c];
                let hp = t[c + 2] - t[c + 1];
                diag[c] = 2.0 * (hm + hp);
                rhs[c] = 6.0 * ((y[c + 2] - y[c + 1]) / hp - (y[c + 1] - y[c]) / hm);
            }
            // Off-diagonal between unknowns c-1 and c is h_c = t[c+1] - t[c].
            for c in 1..k {
                let off = t[c + 1] - t[c];
                let f = off / diag[c - 1];
                diag[c] -= f * off;
                rhs[c] -= f * rhs[c - 1];
            }
            m[k] = rhs[k - 1] / diag[k - 1];
            for c in (0..k - 1).rev() {
                let off = t[c + 2] - t[c + 1];
                m[c + 1] = (rhs[c] - off * m[c + 2]) / diag[c];
            }
        }
        CubicSpline {
            t: t.to_vec(),
            y: y.to_vec(),
            m,
        }
    }

    /// Like [`CubicSpline::natural`], but rejects inputs of different lengths,
    /// fewer than 2 points, non-finite values and times that are not strictly
    /// increasing.
    pub fn try_natural(t: &[f64], y: &[f64]) -> Result<Self, SmoothError> {
        if t.len() != y.len() {
            return Err(invalid(format!(
                "spline: {} times but {} values",
                t.len(),
                y.len()
            )));
        }
        if t.len() < 2 {
            return Err(invalid(format!(
                "spline: need at least 2 points, got {}",
                t.len()
            )));
        }
        if let Some(i) = t.iter().position(|v| !v.is_finite()) {
            return Err(invalid(format!("spline: t[{i}] = {} is not finite", t[i])));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(invalid(format!("spline: y[{i}] = {} is not finite", y[i])));
        }
        if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
            return Err(invalid(format!(
                "spline: times not strictly increasing at index {i} ({} then {})",
                t[i - 1],
                t[i]
            )));
        }
        Ok(Self::natural(t, y))
    }

    /// The knot times (s).
    pub fn knots(&self) -> &[f64] {
        &self.t
    }

    /// The values at the knots.
    pub fn values(&self) -> &[f64] {
        &self.y
    }

    /// The second derivatives at the knots (unit/s²; 0 at both ends).
    pub fn second_derivatives(&self) -> &[f64] {
        &self.m
    }

    /// Interval index i with t_i <= x <= t_{i+1}, or None outside the knots
    /// (or fewer than 2 knots).
    fn locate(&self, x: f64) -> Option<usize> {
        let n = self.t.len();
        if n < 2 || !(x >= self.t[0] && x <= self.t[n - 1]) {
            return None;
        }
        let i = self.t.partition_point(|&ti| ti <= x);
        Some(i.saturating_sub(1).min(n - 2))
    }

    /// Value at `x` (s) (clamped outside the knots: held at the end values; NaN
    /// for an empty spline or NaN `x`).
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.t.len();
        if n == 0 || x.is_nan() {
            return f64::NAN;
        }
        match self.locate(x) {
            Some(i) => {
                let h = self.t[i + 1] - self.t[i];
                let a = (self.t[i + 1] - x) / h;
                let b = 1.0 - a;
                a * self.y[i]
                    + b * self.y[i + 1]
                    + ((a * a * a - a) * self.m[i] + (b * b * b - b) * self.m[i + 1]) * h * h / 6.0
            }
            None if x < self.t[0] => self.y[0],
            None => self.y[n - 1],
        }
    }

    /// First derivative at `x` (unit/s; 0 outside the knots).
    pub fn deriv(&self, x: f64) -> f64 {
        match self.locate(x) {
            Some(i) => {
                let h = self.t[i + 1] - self.t[i];
                let a = (self.t[i + 1] - x) / h;
                let b = 1.0 - a;
                (self.y[i + 1] - self.y[i]) / h - (3.0 * a * a - 1.0) / 6.0 * h * self.m[i]
                    + (3.0 * b * b - 1.0) / 6.0 * h * self.m[i + 1]
            }
            None => 0.0,
        }
    }

    /// Second derivative at `x` (unit/s²; 0 outside the knots).
    pub fn deriv2(&self, x: f64) -> f64 {
        match self.locate(x) {
            Some(i) => {
                let h = self.t[i + 1] - self.t[i];
                let a = (self.t[i + 1] - x) / h;
                a * self.m[i] + (1.0 - a) * self.m[i + 1]
            }
            None => 0.0,
        }
    }

    /// Integral of the squared second derivative over `[t_0, t_{n-1}]` (unit²/s³):
    /// g'' is piecewise linear, so exactly `sum_i h_i (m_i^2 + m_i m_{i+1} + m_{i+1}^2) / 3`.
    pub fn roughness(&self) -> f64 {
        self.t
            .windows(2)
            .zip(self.m.windows(2))
            .map(|(t, m)| (t[1] - t[0]) * (m[0] * m[0] + m[0] * m[1] + m[1] * m[1]) / 3.0)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 12: the smoother reports when it misses its budget.
    #[test]
    fn budget_misses_are_reported_and_met_budgets_are_not() {
        let r = |distance: f64, lambda: f64, active: bool| Smoothed {
            channels: Vec::new(),
            lambda,
            distance,
            active,
            evaluations: 3,
        };
        assert_eq!(r(2.0 * (1.0 + 5e-10), 1.0, true).budget_miss(2.0), None);
        assert_eq!(
            r(1.0, f64::INFINITY, false).budget_miss(2.0),
            None,
            "the line"
        );
        assert_eq!(
            r(0.0, 0.0, true).budget_miss(0.0),
            None,
            "a zero budget is the data"
        );
        let m = r(2.0 * (1.0 - 1e-3), 1e11, true).budget_miss(2.0).unwrap();
        assert!(
            m.contains("misses the budget 2e0") && m.contains("1.000e-3"),
            "{m}"
        );
        let m = r(0.0, 0.0, true).budget_miss(2.0).unwrap();
        assert!(m.contains("fell back to the demo"), "{m}");
        // And what `smooth` returns meets its budget on an ordinary demo.
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let y = vec![t
            .iter()
            .map(|x| (3.0 * x).sin() + 0.1 * (17.0 * x).cos())
            .collect::<Vec<_>>()];
        let s = smooth(&t, &y, &vec![1.0; 50], 0.3, SmootherKind::Spline).unwrap();
        assert!(s.active);
        assert_eq!(s.budget_miss(0.3), None, "D = {}", s.distance);
    }

    #[test]
    fn trapezoid_weights_sum_to_duration() {
        let t = [0.0, 0.1, 0.3, 0.6, 1.0];
        let w = trapezoid_weights(&t);
        assert_eq!(w.len(), 5);
        assert!((w[0] - 0.05).abs() < 1e-15);
        assert!((w[1] - 0.15).abs() < 1e-15);
        assert!((w[4] - 0.2).abs() < 1e-15);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn fd_uniform_matches_plain_second_difference() {
        let t: Vec<f64> = (0..6).map(|i| 0.5 * i as f64).collect();
        let y = [0.0, 1.0, 4.0, 2.0, 2.0, -1.0];
        let d = fd_second_differences(&t, &y);
        for i in 1..5 {
            let plain = (y[i + 1] - 2.0 * y[i] + y[i - 1]) / 0.25;
            assert!((d[i - 1] - plain).abs() < 1e-12);
        }
    }
}
