//! Exact-as-f64 planar predicates for the 2D world (px, y down): where along
//! a path segment it first touches a wall segment, enters a polygon or leaves
//! a rectangle. The verdict depends on these, so they are written out here in
//! `f64` rather than taken from parry2d, whose default build is `f32`; parry2d
//! is used for the clearance measurement and, in the tests, as an independent
//! check of the segment intersection.

/// A point or vector in px (`[x, y]`, y down).
pub type P2 = [f64; 2];

fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}

fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The point `a + u (b - a)` (px).
pub fn lerp(a: P2, b: P2, u: f64) -> P2 {
    [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]
}

/// Whether `p` lies on the closed segment `[c, d]` (exactly collinear and within it).
fn on_segment(p: P2, c: P2, d: P2) -> bool {
    cross(sub(d, c), sub(p, c)) == 0.0
        && p[0] >= c[0].min(d[0])
        && p[0] <= c[0].max(d[0])
        && p[1] >= c[1].min(d[1])
        && p[1] <= c[1].max(d[1])
}

/// The smallest `u` in `[0, 1]` at which the moving segment `a + u (b - a)`
/// touches the closed segment `[c, d]`, or `None` if they do not meet.
/// Touching counts (a path that grazes a wall has hit it); collinear overlaps
/// give the first overlapping `u`.
pub fn segment_hit(a: P2, b: P2, c: P2, d: P2) -> Option<f64> {
    let r = sub(b, a);
    let s = sub(d, c);
    let rr = dot(r, r);
    if rr == 0.0 {
        return on_segment(a, c, d).then_some(0.0);
    }
    let qp = sub(c, a);
    let denom = cross(r, s);
    if denom != 0.0 {
        let u = cross(qp, s) / denom;
        let v = cross(qp, r) / denom;
        return ((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)).then_some(u);
    }
    // Parallel: they meet only if collinear.
    if cross(qp, r) != 0.0 {
        return None;
    }
    let u0 = dot(qp, r) / rr;
    let u1 = dot(sub(d, a), r) / rr;
    let (lo, hi) = (u0.min(u1), u0.max(u1));
    (hi >= 0.0 && lo <= 1.0).then_some(lo.max(0.0))
}

/// Whether `p` is inside the closed polygon `poly` (boundary counts as inside;
/// even-odd rule, so the polygon may be concave).
pub fn in_polygon(p: P2, poly: &[P2]) -> bool {
    let n = poly.len();
    let mut inside = false;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        if on_segment(p, a, b) {
            return true;
        }
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// The smallest `u` in `[u_lo, 1]` at which `a + u (b - a)` is inside the
/// closed polygon, or `None`.
pub fn first_inside(a: P2, b: P2, u_lo: f64, poly: &[P2]) -> Option<f64> {
    if in_polygon(lerp(a, b, u_lo), poly) {
        return Some(u_lo);
    }
    let start = lerp(a, b, u_lo);
    let n = poly.len();
    let mut best: Option<f64> = None;
    for i in 0..n {
        if let Some(v) = segment_hit(start, b, poly[i], poly[(i + 1) % n]) {
            let u = u_lo + v * (1.0 - u_lo);
            best = Some(best.map_or(u, |x: f64| x.min(u)));
        }
    }
    best
}

/// The smallest `u` in `[0, 1]` at which `a + u (b - a)` is strictly outside
/// the rectangle `[0, width] x [0, height]`, or `None` if the segment stays in it.
pub fn first_outside_rect(a: P2, b: P2, width: f64, height: f64) -> Option<f64> {
    let out = |p: P2| p[0] < 0.0 || p[0] > width || p[1] < 0.0 || p[1] > height;
    if out(a) {
        return Some(0.0);
    }
    if !out(b) {
        return None;
    }
    // a is inside, b outside: the exit is where the first coordinate crosses a bound.
    let mut u = 1.0_f64;
    for (k, bound) in [(0, 0.0), (0, width), (1, 0.0), (1, height)] {
        let (pa, pb) = (a[k], b[k]);
        let crosses = if bound == 0.0 { pb < 0.0 } else { pb > bound };
        if crosses && pb != pa {
            u = u.min((bound - pa) / (pb - pa));
        }
    }
    Some(u.clamp(0.0, 1.0))
}

/// Distance (px) from `p` to the closed segment `[c, d]`.
pub fn point_segment_distance(p: P2, c: P2, d: P2) -> f64 {
    let s = sub(d, c);
    let ss = dot(s, s);
    let u = if ss == 0.0 {
        0.0
    } else {
        (dot(sub(p, c), s) / ss).clamp(0.0, 1.0)
    };
    let q = lerp(c, d, u);
    let e = sub(p, q);
    dot(e, e).sqrt()
}

/// Signed area of a polygon (px²; positive when counter-clockwise in a y-up frame).
pub fn signed_area(poly: &[P2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| cross(poly[i], poly[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

/// Whether two non-adjacent edges of the polygon cross (a self-intersecting outline).
pub fn self_intersects(poly: &[P2]) -> bool {
    let n = poly.len();
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                continue;
            }
            if segment_hit(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]).is_some() {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_segments_meet_where_expected() {
        // The path from (0,0) to (10,0) meets the vertical wall x = 4 at u = 0.4.
        let u = segment_hit([0.0, 0.0], [10.0, 0.0], [4.0, -1.0], [4.0, 1.0]).unwrap();
        assert!((u - 0.4).abs() < 1e-15);
        assert!(segment_hit([0.0, 0.0], [3.9, 0.0], [4.0, -1.0], [4.0, 1.0]).is_none());
        // Touching an end point counts.
        assert_eq!(
            segment_hit([0.0, 0.0], [4.0, 1.0], [4.0, 1.0], [4.0, 5.0]),
            Some(1.0)
        );
        // Collinear overlap starts where the wall starts.
        let u = segment_hit([0.0, 0.0], [10.0, 0.0], [5.0, 0.0], [20.0, 0.0]).unwrap();
        assert!((u - 0.5).abs() < 1e-15);
        // Parallel, apart.
        assert!(segment_hit([0.0, 0.0], [10.0, 0.0], [0.0, 1.0], [10.0, 1.0]).is_none());
        // A repeated point (zero-length step) on a wall.
        assert_eq!(
            segment_hit([2.0, 0.0], [2.0, 0.0], [0.0, 0.0], [4.0, 0.0]),
            Some(0.0)
        );
    }

    #[test]
    fn polygon_membership_and_entry() {
        let sq = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
        assert!(in_polygon([5.0, 5.0], &sq));
        assert!(in_polygon([10.0, 5.0], &sq));
        assert!(!in_polygon([10.5, 5.0], &sq));
        let u = first_inside([-10.0, 5.0], [10.0, 5.0], 0.0, &sq).unwrap();
        assert!((u - 0.5).abs() < 1e-15);
        let u = first_inside([-10.0, 5.0], [10.0, 5.0], 0.75, &sq).unwrap();
        assert_eq!(u, 0.75);
        assert!(first_inside([-10.0, 20.0], [10.0, 20.0], 0.0, &sq).is_none());
        // A concave (U-shaped) polygon: the notch is outside.
        let u_shape = [
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 7.0],
            [7.0, 7.0],
            [7.0, 0.0],
            [10.0, 0.0],
            [10.0, 10.0],
            [0.0, 10.0],
        ];
        assert!(!in_polygon([5.0, 3.0], &u_shape));
        assert!(in_polygon([5.0, 8.0], &u_shape));
        assert!(in_polygon([1.0, 3.0], &u_shape));
    }

    #[test]
    fn leaving_the_map() {
        assert_eq!(first_outside_rect([5.0, 5.0], [6.0, 6.0], 10.0, 10.0), None);
        let u = first_outside_rect([5.0, 5.0], [15.0, 5.0], 10.0, 10.0).unwrap();
        assert!((u - 0.5).abs() < 1e-15);
        let u = first_outside_rect([5.0, 2.0], [5.0, -2.0], 10.0, 10.0).unwrap();
        assert!((u - 0.5).abs() < 1e-15);
        assert_eq!(
            first_outside_rect([-1.0, 5.0], [5.0, 5.0], 10.0, 10.0),
            Some(0.0)
        );
        // Running along the border is inside.
        assert_eq!(
            first_outside_rect([0.0, 0.0], [10.0, 0.0], 10.0, 10.0),
            None
        );
    }

    #[test]
    fn polygon_checks() {
        let sq = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
        assert_eq!(signed_area(&sq), 100.0);
        assert!(!self_intersects(&sq));
        let bow = [[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]];
        assert!(self_intersects(&bow));
        assert!((point_segment_distance([5.0, 3.0], [0.0, 0.0], [10.0, 0.0]) - 3.0).abs() < 1e-15);
        assert!((point_segment_distance([13.0, 4.0], [0.0, 0.0], [10.0, 0.0]) - 5.0).abs() < 1e-15);
    }

    /// parry2d's (f32) segment intersection agrees with ours on random segments
    /// whenever the answer is not within rounding of a touch.
    #[test]
    fn agrees_with_parry2d() {
        use parry2d::math::Vector;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut hits = 0;
        for _ in 0..20_000 {
            let mut p = || [rng.random_range(0.0..100.0), rng.random_range(0.0..100.0)];
            let (a, b, c, d) = (p(), p(), p(), p());
            let ours = segment_hit(a, b, c, d);
            let v = |q: P2| Vector::new(q[0] as f32, q[1] as f32);
            let theirs = parry2d::utils::segments_intersection2d(v(a), v(b), v(c), v(d), 1e-6);
            // Skip near-touching cases, where f32 rounding may decide either way.
            let near = [a, b]
                .iter()
                .map(|&q| point_segment_distance(q, c, d))
                .chain([c, d].iter().map(|&q| point_segment_distance(q, a, b)))
                .fold(f64::INFINITY, f64::min);
            if near < 1e-3 {
                continue;
            }
            assert_eq!(ours.is_some(), theirs.is_some(), "{a:?} {b:?} {c:?} {d:?}");
            hits += usize::from(ours.is_some());
        }
        assert!(
            hits > 1000,
            "the test should exercise both outcomes ({hits} hits)"
        );
    }
}
