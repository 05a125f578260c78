//! Property tests of `smooth`: as the budget grows the cost (spline roughness
//! for `Spline`, finite-difference roughness for `Discrete`) never increases,
//! and the distance never exceeds the budget.

use proptest::prelude::*;
use psps::smooth::{fd_roughness, smooth, spline_roughness, SmootherKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn data(seed: u64, n: usize, m: usize) -> (Vec<f64>, Vec<Vec<f64>>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut t = vec![0.0];
    for _ in 1..n {
        let last = *t.last().unwrap();
        t.push(last + rng.random_range(0.05..0.5));
    }
    let y = (0..m)
        .map(|_| (0..n).map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect();
    let mut w: Vec<f64> = (0..n).map(|_| rng.random_range(0.5..2.0)).collect();
    w[0] = 1000.0;
    w[n - 1] = 1000.0;
    (t, y, w)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn cost_monotone_and_distance_within_budget(
        seed in any::<u64>(),
        n in 4usize..60,
        m in 1usize..4,
        discrete in any::<bool>(),
        mut fracs in proptest::collection::vec(0.0f64..1.2, 2..6),
    ) {
        let kind = if discrete { SmootherKind::Discrete } else { SmootherKind::Spline };
        let (t, y, w) = data(seed, n, m);
        let d_line = smooth(&t, &y, &w, f64::INFINITY, kind).unwrap().distance;
        fracs.sort_by(f64::total_cmp);
        let cost = |g: &[Vec<f64>]| -> f64 {
            g.iter().map(|gj| if discrete { fd_roughness(&t, gj) } else { spline_roughness(&t, gj) }).sum()
        };
        let mut prev = f64::INFINITY;
        for f in fracs {
            let budget = f * d_line;
            let s = smooth(&t, &y, &w, budget, kind).unwrap();
            prop_assert!(s.distance <= budget * (1.0 + 1e-9) + 1e-300, "D {} > budget {}", s.distance, budget);
            let c = cost(&s.channels);
            prop_assert!(c <= prev * (1.0 + 1e-9) + 1e-12 * cost(&y), "cost rose: {prev} -> {c} at frac {f}");
            prev = c;
        }
    }
}
