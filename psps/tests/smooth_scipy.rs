//! `smooth_fixed` against reference values computed independently in Python
//! (`tests/fixtures/make_scipy_fixtures.py`): SciPy's `make_smoothing_spline`
//! for the spline, and 40-digit (mpmath) solutions of both minimizers.
//!
//! Relative error of a channel = max_i |g_i - ref_i| / max_i |ref_i|.

use psps::smooth::{smooth_fixed, CubicSpline, SmootherKind};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixtures {
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    kind: String,
    t: Vec<f64>,
    y: Vec<Vec<f64>>,
    w: Vec<f64>,
    lam: f64,
    /// SciPy's values at the knots (spline cases only).
    g: Option<Vec<Vec<f64>>>,
    /// 40-digit reference.
    g_mp: Vec<Vec<f64>>,
    /// SciPy's own error against `g_mp`.
    scipy_error: Option<f64>,
    /// SciPy's integral of g''^2 per channel (spline cases only).
    roughness: Option<Vec<f64>>,
}

fn load() -> Fixtures {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/scipy_smoothing.json"
    );
    let text = std::fs::read_to_string(path).expect("fixture file");
    serde_json::from_str(&text).expect("fixture JSON")
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let num = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let den = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
    num / den
}

fn kind(c: &Case) -> SmootherKind {
    match c.kind.as_str() {
        "spline" => SmootherKind::Spline,
        "discrete" => SmootherKind::Discrete,
        k => panic!("unknown kind {k}"),
    }
}

/// Spline: agreement with SciPy to 1e-8 wherever SciPy itself is within 1e-9
/// of the 40-digit answer (for the largest lambdas SciPy's own float64 error
/// is ~1e-7, see the fixture script; there we demand agreement within SciPy's
/// error plus 1e-8).
#[test]
fn spline_matches_scipy_make_smoothing_spline() {
    let fx = load();
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for c in fx.cases.iter().filter(|c| c.kind == "spline") {
        let g = smooth_fixed(&c.t, &c.y, &c.w, c.lam, kind(c)).unwrap();
        let scipy = c.g.as_ref().unwrap();
        let serr = c.scipy_error.unwrap();
        let tol = if serr < 1e-9 { 1e-8 } else { 1e-8 + 2.0 * serr };
        for (j, (gj, sj)) in g.iter().zip(scipy).enumerate() {
            let e = rel(gj, sj);
            if serr < 1e-9 {
                worst = worst.max(e);
            }
            assert!(
                e <= tol,
                "{} channel {j}: rel diff to SciPy {e:.2e} > {tol:.1e}",
                c.name
            );
        }
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} spline cases");
    eprintln!("worst rel diff to SciPy (well-conditioned cases): {worst:.2e}");
}

/// Both kinds against the 40-digit references (exact to float64), to 1e-10.
#[test]
fn both_kinds_match_high_precision_reference() {
    let fx = load();
    for c in &fx.cases {
        let g = smooth_fixed(&c.t, &c.y, &c.w, c.lam, kind(c)).unwrap();
        for (j, (gj, rj)) in g.iter().zip(&c.g_mp).enumerate() {
            let e = rel(gj, rj);
            // Measured worst: 1.1e-11 (Discrete, n = 544, lam = 1); SciPy itself
            // reaches 1.4e-7 on the hardest spline case.
            assert!(
                e <= 1e-10,
                "{} channel {j}: rel diff to 40-digit reference {e:.2e}",
                c.name
            );
        }
    }
}

/// The roughness of the natural cubic interpolant of our smoothed values equals
/// SciPy's integral of its spline's g''^2.
#[test]
fn spline_roughness_matches_scipy() {
    let fx = load();
    for c in fx
        .cases
        .iter()
        .filter(|c| c.kind == "spline" && c.scipy_error.unwrap() < 1e-9)
    {
        let g = smooth_fixed(&c.t, &c.y, &c.w, c.lam, SmootherKind::Spline).unwrap();
        for (j, (gj, r)) in g.iter().zip(c.roughness.as_ref().unwrap()).enumerate() {
            let ours = CubicSpline::natural(&c.t, gj).roughness();
            let e = (ours - r).abs() / r.abs();
            assert!(
                e < 1e-6,
                "{} channel {j}: roughness {ours} vs SciPy {r} (rel {e:.1e})",
                c.name
            );
        }
    }
}
