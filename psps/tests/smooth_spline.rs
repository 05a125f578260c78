//! `CubicSpline`: natural cubic interpolation checked against hand-computed
//! values, line reproduction, and its derivatives against finite differences.

use psps::smooth::{trapezoid_weights, CubicSpline};

/// Points (0,0), (1,1), (2,0): by hand, m_1 = -3 (2(1+1) m_1 = 6(-1 - 1)),
/// so on [0,1] g = 1.5 x - 0.5 x^3 and the roughness is 2 * int_0^1 (3x)^2 = 6.
#[test]
fn hand_computed_three_points() {
    let s = CubicSpline::natural(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0]);
    assert!((s.second_derivatives()[1] + 3.0).abs() < 1e-14);
    assert!((s.roughness() - 6.0).abs() < 1e-13);
    assert!((s.eval(0.5) - 0.6875).abs() < 1e-14);
    assert!((s.eval(1.5) - 0.6875).abs() < 1e-14);
    assert!((s.deriv(0.0) - 1.5).abs() < 1e-14);
    assert!((s.deriv(1.0)).abs() < 1e-14);
    assert!((s.deriv2(0.5) + 1.5).abs() < 1e-14);
}

#[test]
fn interpolates_and_clamps() {
    let t = [0.0, 0.3, 0.35, 1.0, 2.5, 2.6];
    let y = [1.0, -2.0, 0.5, 3.0, 3.0, -1.0];
    let s = CubicSpline::natural(&t, &y);
    for (ti, yi) in t.iter().zip(&y) {
        assert!((s.eval(*ti) - yi).abs() < 1e-12, "at {ti}");
    }
    assert_eq!(s.eval(-1.0), 1.0);
    assert_eq!(s.eval(10.0), -1.0);
    assert_eq!(s.deriv(-1.0), 0.0);
    assert_eq!(s.deriv2(10.0), 0.0);
    assert_eq!(s.second_derivatives()[0], 0.0);
    assert_eq!(s.second_derivatives()[5], 0.0);
}

#[test]
fn reproduces_straight_lines_exactly() {
    let t = [0.0, 0.1, 0.5, 0.6, 2.0];
    let y: Vec<f64> = t.iter().map(|x| 3.0 - 2.0 * x).collect();
    let s = CubicSpline::natural(&t, &y);
    assert!(s.roughness().abs() < 1e-20);
    for k in 0..=40 {
        let x = 2.0 * k as f64 / 40.0;
        assert!((s.eval(x) - (3.0 - 2.0 * x)).abs() < 1e-13);
        assert!((s.deriv(x) + 2.0).abs() < 1e-12);
    }
}

/// Roughness against composite Simpson quadrature of deriv2^2 per interval
/// (exact for the piecewise quadratic integrand), and derivatives against
/// central differences of eval.
#[test]
fn roughness_and_derivatives_consistent() {
    let t = [0.0, 0.2, 0.7, 0.9, 1.6, 2.0, 2.1];
    let y = [0.0, 0.4, -0.3, 0.2, 1.0, 0.8, 0.0];
    let s = CubicSpline::natural(&t, &y);
    let mut q = 0.0;
    for i in 0..t.len() - 1 {
        let (a, b) = (t[i], t[i + 1]);
        let f = |x: f64| s.deriv2(x).powi(2);
        q += (b - a) / 6.0 * (f(a) + 4.0 * f(0.5 * (a + b)) + f(b));
    }
    assert!(
        (q - s.roughness()).abs() < 1e-12 * q,
        "{q} vs {}",
        s.roughness()
    );
    for x in [0.1, 0.5, 1.0, 1.9, 2.05] {
        let e = 1e-6;
        let d = (s.eval(x + e) - s.eval(x - e)) / (2.0 * e);
        assert!((d - s.deriv(x)).abs() < 1e-7, "deriv at {x}");
        let d2 = (s.deriv(x + e) - s.deriv(x - e)) / (2.0 * e);
        assert!((d2 - s.deriv2(x)).abs() < 1e-6, "deriv2 at {x}");
    }
}

#[test]
fn try_natural_rejects_bad_input() {
    assert!(CubicSpline::try_natural(&[0.0, 1.0], &[1.0])
        .unwrap_err()
        .to_string()
        .contains("2 times but 1"));
    assert!(CubicSpline::try_natural(&[0.0, 0.0, 1.0], &[1.0, 2.0, 3.0])
        .unwrap_err()
        .to_string()
        .contains("index 1"));
    assert!(CubicSpline::try_natural(&[0.0], &[1.0]).is_err());
    assert!(CubicSpline::try_natural(&[0.0, 1.0], &[1.0, f64::NAN]).is_err());
    // The non-checking constructor never panics.
    let s = CubicSpline::natural(&[], &[]);
    assert!(s.eval(0.0).is_nan());
    let s = CubicSpline::natural(&[1.0], &[4.0]);
    assert_eq!(s.eval(0.0), 4.0);
    assert_eq!(s.roughness(), 0.0);
}

#[test]
fn trapezoid_weights_match_spaps_defaults() {
    let w = trapezoid_weights(&[0.0, 1.0, 3.0, 4.0]);
    assert_eq!(w, vec![0.5, 1.5, 1.5, 0.5]);
}
