//! Distance, weights and costs against hand computations and closed forms.

use psps::cost::{cost_by_name, Cost, FdRoughness, Jerk, PathLength, SplineRoughness, COST_NAMES};
use psps::distance::{budget, distance, rms_deviation, weights, DistanceConfig};
use psps::{CubicSpline, Trajectory};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn traj(t: Vec<f64>, channels: Vec<Vec<f64>>) -> Trajectory {
    let names = (0..channels.len()).map(|j| format!("q{j}")).collect();
    Trajectory::from_columns(t, names, channels, "<test>").unwrap()
}

#[test]
fn default_weights_pin_the_ends() {
    let t = [0.0, 0.1, 0.3, 0.6, 1.0];
    assert_eq!(
        weights(&t, &DistanceConfig::default()),
        [1000.0, 1.0, 1.0, 1.0, 1000.0]
    );
    let cfg = DistanceConfig {
        endpoint_weight: 7.0,
        trapezoid: false,
    };
    assert_eq!(weights(&t, &cfg), [7.0, 1.0, 1.0, 1.0, 7.0]);
}

#[test]
fn trapezoid_weights_by_hand() {
    // h = 0.1, 0.2, 0.3, 0.4: ends h/2 (times 1000), inside the mean of the two steps.
    let t = [0.0, 0.1, 0.3, 0.6, 1.0];
    let cfg = DistanceConfig {
        endpoint_weight: 1000.0,
        trapezoid: true,
    };
    let w = weights(&t, &cfg);
    let want = [0.05 * 1000.0, 0.15, 0.25, 0.35, 0.2 * 1000.0];
    for (a, b) in w.iter().zip(want) {
        assert!((a - b).abs() < 1e-12, "{w:?}");
    }
    // Without the endpoint factor they sum to the duration.
    let plain = weights(
        &t,
        &DistanceConfig {
            endpoint_weight: 1.0,
            trapezoid: true,
        },
    );
    assert!((plain.iter().sum::<f64>() - 1.0).abs() < 1e-12);
}

#[test]
fn distance_by_hand() {
    let t = vec![0.0, 1.0, 2.0, 3.0];
    let demo = traj(
        t.clone(),
        vec![vec![0.0, 1.0, 2.0, 3.0], vec![5.0, 5.0, 5.0, 5.0]],
    );
    let cand = traj(
        t.clone(),
        vec![vec![0.5, 1.0, 1.0, 3.0], vec![5.0, 7.0, 5.0, 4.0]],
    );
    let w = weights(&t, &DistanceConfig::default());
    // Waypoint 0: 0.25 * 1000; 1: 4; 2: 1; 3: 1 * 1000.
    let d = distance(&demo, &cand, &w);
    assert_eq!(d, 250.0 + 4.0 + 1.0 + 1000.0);
    assert_eq!(budget(0.5, 4), 1.0);
    assert_eq!(budget(0.1, 91), 0.1 * 0.1 * 91.0);
    assert!((rms_deviation(&demo, &cand, &w) - (1255.0f64 / 4.0).sqrt()).abs() < 1e-12);
    // Symmetric, zero on itself, NaN on mismatched shapes.
    assert_eq!(distance(&cand, &demo, &w), d);
    assert_eq!(distance(&demo, &demo, &w), 0.0);
    assert!(distance(&demo, &cand, &w[..3]).is_nan());
    let one = traj(t, vec![vec![0.0, 1.0, 2.0, 3.0]]);
    assert!(distance(&demo, &one, &w).is_nan());
}

#[test]
fn fd_roughness_of_a_parabola() {
    // q = t^2 (second derivative 2) and q = -3 t^2 + t (second derivative -6),
    // uniform and non-uniform steps: exact for any parabola.
    for (n, nonuniform) in [(10, false), (91, false), (37, true)] {
        let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
        let mut t = vec![0.0];
        for _ in 1..n {
            let step = if nonuniform {
                rng.random_range(0.05..0.3)
            } else {
                0.1
            };
            t.push(t.last().unwrap() + step);
        }
        let a: Vec<f64> = t.iter().map(|x| x * x).collect();
        let b: Vec<f64> = t.iter().map(|x| -3.0 * x * x + x).collect();
        let c = FdRoughness.cost(&traj(t, vec![a, b]));
        let want = (n - 2) as f64 * (4.0 + 36.0);
        assert!((c - want).abs() < 1e-8 * want, "n = {n}: {c} vs {want}");
    }
}

#[test]
fn jerk_of_a_cubic() {
    // t^3: third derivative 6 everywhere; a parabola: 0.
    let t: Vec<f64> = [0.0, 0.2, 0.3, 0.7, 0.8, 1.1, 1.5, 1.6].to_vec();
    let cube: Vec<f64> = t.iter().map(|x| x * x * x).collect();
    let para: Vec<f64> = t.iter().map(|x| 2.0 * x * x - x).collect();
    let c = Jerk.cost(&traj(t.clone(), vec![cube, para]));
    let want = (t.len() - 3) as f64 * 36.0;
    assert!((c - want).abs() < 1e-8 * want, "{c} vs {want}");
}

#[test]
fn path_length_of_a_polyline() {
    // (0,0) -> (3,4) -> (3,4) -> (6,0) -> (6,-2): 5 + 0 + 5 + 2.
    let t = vec![0.0, 1.0, 2.0, 3.0, 4.0];
    let x = vec![0.0, 3.0, 3.0, 6.0, 6.0];
    let y = vec![0.0, 4.0, 4.0, 0.0, -2.0];
    assert!((PathLength.cost(&traj(t.clone(), vec![x, y])) - 12.0).abs() < 1e-12);
    // In 3 channels: a (1, 2, 2) step has length 3.
    let q: Vec<Vec<f64>> = (1..=3)
        .map(|k| vec![0.0, k.min(2) as f64, 0.0, 0.0, 0.0])
        .collect();
    assert!((PathLength.cost(&traj(t, q)) - 6.0).abs() < 1e-12);
}

#[test]
fn spline_roughness_of_a_line_is_zero() {
    let t = vec![0.0, 0.5, 0.7, 1.9, 2.0];
    let a = t.iter().map(|x| 3.0 * x - 1.0).collect();
    let b = t.iter().map(|x| -0.5 * x + 2.0).collect();
    let c = SplineRoughness.cost(&traj(t, vec![a, b]));
    assert!(c.abs() < 1e-20, "{c}");
}

/// The integral of g''^2 computed independently: g'' is linear on each
/// interval, so Simpson's rule on each interval is exact.
fn quadrature(t: &[f64], y: &[f64]) -> f64 {
    let s = CubicSpline::natural(t, y);
    t.windows(2)
        .map(|p| {
            let (a, b) = (p[0], p[1]);
            // Stay inside the interval, where the cubic of [a, b] applies.
            let eps = 1e-12 * (b - a);
            let fa = s.deriv2(a + eps).powi(2);
            let fm = s.deriv2(0.5 * (a + b)).powi(2);
            let fb = s.deriv2(b - eps).powi(2);
            (b - a) / 6.0 * (fa + 4.0 * fm + fb)
        })
        .sum()
}

#[test]
fn spline_roughness_matches_quadrature() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut t = vec![0.0];
    for _ in 1..40 {
        t.push(t.last().unwrap() + rng.random_range(0.05..0.4));
    }
    let channels: Vec<Vec<f64>> = (0..3)
        .map(|_| t.iter().map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect();
    let want: f64 = channels.iter().map(|y| quadrature(&t, y)).sum();
    let got = SplineRoughness.cost(&traj(t, channels));
    assert!((got - want).abs() < 1e-8 * want, "{got} vs {want}");
}

#[test]
fn spline_roughness_of_a_parabola_is_below_the_exact_integral() {
    // The natural spline through samples of t^2 is not t^2 (its ends have
    // g'' = 0), and minimizes the roughness among interpolants, so its
    // roughness is below that of t^2 itself: 4 (t_end - t_0).
    let t: Vec<f64> = (0..21).map(|i| i as f64 * 0.1).collect();
    let y: Vec<f64> = t.iter().map(|x| x * x).collect();
    let c = SplineRoughness.cost(&traj(t.clone(), vec![y.clone()]));
    assert!(c < 4.0 * 2.0 && c > 0.5 * 4.0 * 2.0, "{c}");
    assert!((c - quadrature(&t, &y)).abs() < 1e-9 * c);
}

#[test]
fn costs_by_name() {
    for name in COST_NAMES {
        assert_eq!(cost_by_name(name).unwrap().name(), *name);
    }
    assert_eq!(
        cost_by_name("roughness").unwrap().name(),
        "spline-roughness"
    );
    assert!(cost_by_name("smoothness").is_none());
}
