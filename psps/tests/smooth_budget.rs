//! `smooth`: the shared multiplier meets `D = budget` with equality when the
//! constraint is active, returns the demo at budget 0 and the least-squares line
//! past it, and the result is the constrained minimizer (KKT and perturbations).

use psps::smooth::{fd_roughness, fd_second_differences, smooth, spline_roughness, SmootherKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Non-uniform times (steps between 0.3 and 1.7 of the mean) over `duration` s,
/// and `m` wiggly channels with jitter, like a hand-taught demo.
fn demo(seed: u64, n: usize, m: usize, duration: f64, amp: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut t = vec![0.0];
    for _ in 1..n {
        let last = *t.last().unwrap();
        t.push(last + rng.random_range(0.3..1.7));
    }
    let scale = duration / t[n - 1];
    t.iter_mut().for_each(|v| *v *= scale);
    let y = (0..m)
        .map(|_| {
            let f = rng.random_range(0.3..2.0);
            let ph = rng.random_range(0.0..std::f64::consts::TAU);
            let off = rng.random_range(-1.0..1.0);
            t.iter()
                .map(|&ti| amp * (off + (f * ti + ph).sin() + 0.05 * rng.random_range(-1.0..1.0)))
                .collect()
        })
        .collect();
    (t, y)
}

fn pinned(n: usize) -> Vec<f64> {
    let mut w = vec![1.0; n];
    w[0] = 1000.0;
    w[n - 1] = 1000.0;
    w
}

/// D recomputed here from the returned channels.
fn distance(y: &[Vec<f64>], g: &[Vec<f64>], w: &[f64]) -> f64 {
    let mut d = 0.0;
    for (yj, gj) in y.iter().zip(g) {
        for i in 0..w.len() {
            d += w[i] * (yj[i] - gj[i]).powi(2);
        }
    }
    d
}

/// Weighted LS line by the 2x2 normal equations in raw (uncentred) sums.
fn ls_line(t: &[f64], y: &[f64], w: &[f64]) -> Vec<f64> {
    let (mut s, mut st, mut stt, mut sy, mut sty) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..t.len() {
        s += w[i];
        st += w[i] * t[i];
        stt += w[i] * t[i] * t[i];
        sy += w[i] * y[i];
        sty += w[i] * t[i] * y[i];
    }
    let det = s * stt - st * st;
    let a = (stt * sy - st * sty) / det;
    let b = (s * sty - st * sy) / det;
    t.iter().map(|ti| a + b * ti).collect()
}

fn line_distance(t: &[f64], y: &[Vec<f64>], w: &[f64]) -> f64 {
    let lines: Vec<Vec<f64>> = y.iter().map(|yj| ls_line(t, yj, w)).collect();
    distance(y, &lines, w)
}

const KINDS: [SmootherKind; 2] = [SmootherKind::Spline, SmootherKind::Discrete];

#[test]
fn constraint_met_with_equality_multichannel() {
    let cases = [
        (1u64, 91usize, 6usize, 9.0, 0.5), // Pepper-sized, rad
        (2, 544, 2, 20.0, 150.0),          // the 2D task, px
        (3, 10, 3, 1.0, 1.0),
        (4, 4, 1, 0.3, 2.0), // the smallest accepted
    ];
    let mut max_evals = 0;
    for (seed, n, m, dur, amp) in cases {
        let (t, y) = demo(seed, n, m, dur, amp);
        let w = pinned(n);
        let d_line = line_distance(&t, &y, &w);
        for frac in [1e-8, 1e-4, 1e-2, 0.1, 0.5, 0.9, 0.999, 0.999999] {
            let budget = frac * d_line;
            for kind in KINDS {
                let s = smooth(&t, &y, &w, budget, kind).unwrap();
                let d = distance(&y, &s.channels, &w);
                let rel = (d - budget).abs() / budget;
                assert!(s.active, "n={n} frac={frac} {kind:?}: not active");
                assert!(
                    rel <= 1e-9,
                    "n={n} m={m} frac={frac} {kind:?}: D={d} budget={budget} rel={rel:.2e}"
                );
                assert!(
                    (s.distance - d).abs() <= 1e-12 * d,
                    "reported distance {} vs {d}",
                    s.distance
                );
                assert!(s.lambda > 0.0 && s.lambda.is_finite());
                max_evals = max_evals.max(s.evaluations);
            }
        }
    }
    eprintln!("max evaluations: {max_evals}");
    assert!(max_evals <= 30, "root finder used {max_evals} evaluations");
}

#[test]
fn zero_budget_returns_the_demo_bit_for_bit() {
    let (t, y) = demo(5, 91, 6, 9.0, 0.5);
    let w = pinned(91);
    for kind in KINDS {
        let s = smooth(&t, &y, &w, 0.0, kind).unwrap();
        assert_eq!(s.channels, y);
        assert_eq!(s.distance, 0.0);
        assert_eq!(s.lambda, 0.0);
        assert!(s.active);
    }
}

#[test]
fn budget_past_the_line_returns_the_line() {
    let (t, y) = demo(6, 544, 2, 20.0, 150.0);
    let w = pinned(544);
    let d_line = line_distance(&t, &y, &w);
    for budget in [d_line * 1.000001, d_line * 3.0, f64::INFINITY] {
        for kind in KINDS {
            let s = smooth(&t, &y, &w, budget, kind).unwrap();
            assert!(!s.active);
            assert_eq!(s.lambda, f64::INFINITY);
            for (j, gj) in s.channels.iter().enumerate() {
                let line = ls_line(&t, &y[j], &w);
                let scale = line.iter().map(|v| v.abs()).fold(0.0, f64::max);
                let err = gj
                    .iter()
                    .zip(&line)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(
                    err <= 1e-10 * scale,
                    "channel {j}: max diff to LS line {err}"
                );
            }
            assert!((s.distance - d_line).abs() <= 1e-10 * d_line);
            assert!(fd_roughness(&t, &s.channels[0]) < 1e-12 * fd_roughness(&t, &y[0]));
        }
    }
    // Just inside: active, close to the line.
    let s = smooth(&t, &y, &w, d_line * (1.0 - 1e-7), SmootherKind::Spline).unwrap();
    assert!(s.active);
    let line = ls_line(&t, &y[0], &w);
    let err = s.channels[0]
        .iter()
        .zip(&line)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        err < 1e-2 * 150.0,
        "near-line solution far from the line: {err}"
    );
}

/// `lambda D^T D g = W (y - g)` (stationarity of the Lagrangian), with D^T
/// applied by its explicit coefficients here.
#[test]
fn discrete_solution_is_kkt_stationary() {
    let (t, y) = demo(7, 91, 3, 9.0, 0.5);
    let w = pinned(91);
    let n = t.len();
    let budget = 0.2 * line_distance(&t, &y, &w);
    let s = smooth(&t, &y, &w, budget, SmootherKind::Discrete).unwrap();
    for (yj, gj) in y.iter().zip(&s.channels) {
        let d2 = fd_second_differences(&t, gj);
        let mut dtd = vec![0.0; n];
        for i in 1..n - 1 {
            let hm = t[i] - t[i - 1];
            let hp = t[i + 1] - t[i];
            let c = 2.0 / (hm + hp);
            dtd[i - 1] += c / hm * d2[i - 1];
            dtd[i] -= c * (1.0 / hm + 1.0 / hp) * d2[i - 1];
            dtd[i + 1] += c / hp * d2[i - 1];
        }
        let resid: Vec<f64> = (0..n).map(|i| w[i] * (yj[i] - gj[i])).collect();
        let scale = resid.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for i in 0..n {
            let e = (s.lambda * dtd[i] - resid[i]).abs();
            assert!(
                e <= 1e-7 * scale,
                "row {i}: lambda D^T D g = {} vs W(y-g) = {}",
                s.lambda * dtd[i],
                resid[i]
            );
        }
    }
}

/// No feasible point near the solution is smoother: perturb in random
/// directions, pull back onto the constraint surface (scaling the deviation from
/// the demo so that D = budget exactly), and compare costs.
#[test]
fn perturbations_within_the_constraint_never_lower_the_cost() {
    let (t, y) = demo(8, 91, 2, 9.0, 0.5);
    let w = pinned(91);
    let n = t.len();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for kind in KINDS {
        let cost = |g: &[Vec<f64>]| -> f64 {
            g.iter()
                .map(|gj| match kind {
                    SmootherKind::Spline => spline_roughness(&t, gj),
                    SmootherKind::Discrete => fd_roughness(&t, gj),
                })
                .sum()
        };
        for frac in [0.01, 0.3] {
            let budget = frac * line_distance(&t, &y, &w);
            let s = smooth(&t, &y, &w, budget, kind).unwrap();
            let c0 = cost(&s.channels);
            for trial in 0..200 {
                let eps = [1e-4, 1e-3, 1e-2][trial % 3] * 0.5;
                let mut g: Vec<Vec<f64>> = s
                    .channels
                    .iter()
                    .map(|gj| {
                        gj.iter()
                            .map(|v| v + eps * rng.random_range(-1.0..1.0))
                            .collect()
                    })
                    .collect();
                let d = distance(&y, &g, &w);
                let k = (budget / d).sqrt();
                for (gj, yj) in g.iter_mut().zip(&y) {
                    for i in 0..n {
                        gj[i] = yj[i] + k * (gj[i] - yj[i]);
                    }
                }
                let c = cost(&g);
                assert!(
                    c >= c0 * (1.0 - 1e-10),
                    "{kind:?} frac {frac} trial {trial}: {c} < {c0}"
                );
            }
        }
    }
}

#[test]
fn bad_inputs_are_named() {
    let (t, y) = demo(10, 20, 2, 2.0, 1.0);
    let w = pinned(20);
    let msg = |r: Result<psps::Smoothed, psps::SmoothError>| r.unwrap_err().to_string();
    let k = SmootherKind::Spline;
    assert!(msg(smooth(&t[..3], &[y[0][..3].to_vec()], &w[..3], 1.0, k)).contains("at least 4"));
    assert!(msg(smooth(&t, &[], &w, 1.0, k)).contains("no channels"));
    assert!(msg(smooth(&t, &y, &w[..19], 1.0, k)).contains("weights: length 19"));
    let mut bad = y.clone();
    bad[1].pop();
    assert!(msg(smooth(&t, &bad, &w, 1.0, k)).contains("channel 1: length 19"));
    let mut bad = y.clone();
    bad[1][7] = f64::NAN;
    assert!(msg(smooth(&t, &bad, &w, 1.0, k)).contains("channel 1: value at index 7"));
    let mut tb = t.clone();
    tb[5] = tb[4];
    assert!(msg(smooth(&tb, &y, &w, 1.0, k)).contains("not strictly increasing at index 5"));
    let mut tb = t.clone();
    tb[2] = f64::INFINITY;
    assert!(msg(smooth(&tb, &y, &w, 1.0, k)).contains("t[2]"));
    let mut wb = w.clone();
    wb[3] = 0.0;
    assert!(msg(smooth(&t, &y, &wb, 1.0, k)).contains("w[3]"));
    assert!(msg(smooth(&t, &y, &w, -1.0, k)).contains("budget"));
    assert!(msg(smooth(&t, &y, &w, f64::NAN, k)).contains("budget"));
    assert!(psps::smooth::smooth_fixed(&t, &y, &w, -1.0, k)
        .unwrap_err()
        .to_string()
        .contains("lambda"));
}
