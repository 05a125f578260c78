//! Exact extrema of a natural cubic spline and its derivatives on each
//! interval between knots (the spline is a cubic there, its derivative a
//! quadratic, its second derivative linear), so the joint checks need no
//! sampling.

use psps::CubicSpline;

/// Times (s) in `[t_i, t_{i+1}]` where the spline's value can be extreme:
/// the two knots and the roots of the derivative (a quadratic) inside.
pub(crate) fn value_candidates(s: &CubicSpline, i: usize, out: &mut Vec<f64>) {
    let (t, y, m) = (s.knots(), s.values(), s.second_derivatives());
    let h = t[i + 1] - t[i];
    out.push(t[i]);
    out.push(t[i + 1]);
    // S'(b) = c + bb * b + a * b^2, b = (x - t_i) / h in [0, 1]
    let a = h * (m[i + 1] - m[i]) / 2.0;
    let bb = h * m[i];
    let c = (y[i + 1] - y[i]) / h - h * (2.0 * m[i] + m[i + 1]) / 6.0;
    let mut push = |b: f64| {
        if b > 0.0 && b < 1.0 {
            out.push(t[i] + b * h);
        }
    };
    if a.abs() < 1e-300 {
        if bb.abs() > 1e-300 {
            push(-c / bb);
        }
    } else {
        let disc = bb * bb - 4.0 * a * c;
        if disc >= 0.0 {
            let r = disc.sqrt();
            // numerically stable roots
            let qq = -0.5 * (bb + bb.signum() * r);
            if qq != 0.0 {
                push(qq / a);
                push(c / qq);
            } else {
                push(0.0);
            }
        }
    }
}

/// Times in `[t_i, t_{i+1}]` where the spline's derivative can be extreme:
/// the knots and the zero of the (linear) second derivative.
pub(crate) fn deriv_candidates(s: &CubicSpline, i: usize, out: &mut Vec<f64>) {
    let (t, m) = (s.knots(), s.second_derivatives());
    let h = t[i + 1] - t[i];
    out.push(t[i]);
    out.push(t[i + 1]);
    let dm = m[i + 1] - m[i];
    if dm.abs() > 1e-300 {
        let b = -m[i] / dm;
        if b > 0.0 && b < 1.0 {
            out.push(t[i] + b * h);
        }
    }
}

/// Largest |S'| on `[t_i, t_{i+1}]` (unit/s).
pub(crate) fn max_abs_deriv(s: &CubicSpline, i: usize, scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    deriv_candidates(s, i, scratch);
    scratch
        .iter()
        .map(|&x| s.deriv(x).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The candidates find the extrema a fine brute-force scan finds.
    #[test]
    fn candidates_match_a_fine_scan() {
        let t = [0.0, 0.4, 1.0, 1.3, 2.0, 2.2];
        let y = [0.0, 1.0, -0.5, 0.7, 0.2, 0.9];
        let s = CubicSpline::natural(&t, &y);
        let mut c = Vec::new();
        for i in 0..t.len() - 1 {
            c.clear();
            value_candidates(&s, i, &mut c);
            let exact_max = c.iter().map(|&x| s.eval(x)).fold(f64::MIN, f64::max);
            let exact_min = c.iter().map(|&x| s.eval(x)).fold(f64::MAX, f64::min);
            let mut scan_max = f64::MIN;
            let mut scan_min = f64::MAX;
            for k in 0..=100_000 {
                let x = t[i] + (t[i + 1] - t[i]) * k as f64 / 100_000.0;
                scan_max = scan_max.max(s.eval(x));
                scan_min = scan_min.min(s.eval(x));
            }
            assert!(exact_max >= scan_max - 1e-12 && exact_max <= scan_max + 1e-8);
            assert!(exact_min <= scan_min + 1e-12 && exact_min >= scan_min - 1e-8);
            let vmax = max_abs_deriv(&s, i, &mut c);
            let mut scan_v: f64 = 0.0;
            for k in 0..=100_000 {
                let x = t[i] + (t[i + 1] - t[i]) * k as f64 / 100_000.0;
                scan_v = scan_v.max(s.deriv(x).abs());
            }
            assert!(
                vmax >= scan_v - 1e-12 && vmax <= scan_v + 1e-6,
                "{vmax} {scan_v}"
            );
        }
    }
}
