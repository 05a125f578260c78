//! The inner step to tolerance: `smooth(...)` with the budget met to 1e-9, on the
//! paper's sizes and on long trajectories (issue 2, Performance). Also the
//! hand-written pentadiagonal `L D L^T` against faer's sparse Cholesky (symbolic
//! factorization reused) for one factor + solve, which is what justifies
//! `psps::banded`.
//!
//! Run: `cargo bench -p psps-solver-bench --bench smoother`. After the criterion groups, a
//! linearity line prints the time per waypoint of each size (one timed loop per
//! size, outside criterion).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use psps::banded::PentaLdl;
use psps::smooth::{smooth, SmootherKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A demo-like trajectory: uneven time steps (mean 0.1 s), per channel two
/// sines of fixed frequency (0.05-0.2 Hz and 0.3-1 Hz, so a longer trajectory
/// has more motion, not slower motion) plus hand jitter; endpoint weights 1000;
/// budget = 5% of the straight line's distance (an active constraint).
///
/// `stiff` instead scales the frequencies with the duration (0.5-6 cycles over
/// the whole trajectory): at n = 1e5 that puts lambda near 1e11, where the
/// banded system's condition number approaches 1/eps and the solver needs
/// several refinement steps per evaluation (see `Reinsch::evaluate`).
struct Case {
    label: &'static str,
    t: Vec<f64>,
    y: Vec<Vec<f64>>,
    w: Vec<f64>,
    budget: f64,
}

fn case(label: &'static str, n: usize, m: usize, seed: u64, stiff: bool) -> Case {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut t = vec![0.0];
    for _ in 1..n {
        let last = *t.last().unwrap();
        t.push(last + 0.1 * rng.random_range(0.5..1.5));
    }
    let dur = t[n - 1];
    let y: Vec<Vec<f64>> = (0..m)
        .map(|_| {
            let (f1, f2): (f64, f64) = if stiff {
                (
                    rng.random_range(0.5..2.0) / dur,
                    rng.random_range(2.0..6.0) / dur,
                )
            } else {
                (rng.random_range(0.05..0.2), rng.random_range(0.3..1.0))
            };
            t.iter()
                .map(|&ti| {
                    (std::f64::consts::TAU * f1 * ti).sin()
                        + 0.3 * (std::f64::consts::TAU * f2 * ti).cos()
                        + 0.02 * rng.random_range(-1.0..1.0)
                })
                .collect()
        })
        .collect();
    let mut w = vec![1.0; n];
    w[0] = 1000.0;
    w[n - 1] = 1000.0;
    let line = smooth(&t, &y, &w, f64::INFINITY, SmootherKind::Spline).unwrap();
    let budget = 0.05 * line.distance;
    Case {
        label,
        t,
        y,
        w,
        budget,
    }
}

fn cases() -> Vec<Case> {
    vec![
        case("91x6", 91, 6, 1, false),
        case("544x2", 544, 2, 2, false),
        case("1e4x1", 10_000, 1, 3, false),
        case("1e5x1", 100_000, 1, 4, false),
        case("1e6x1", 1_000_000, 1, 5, false),
        case("1e5x1-stiff", 100_000, 1, 6, true),
    ]
}

fn bench_smooth(c: &mut Criterion) {
    let mut g = c.benchmark_group("smooth-to-tolerance");
    for cs in cases() {
        let n = cs.t.len();
        if n >= 100_000 {
            g.sample_size(10)
                .measurement_time(Duration::from_secs(if n >= 1_000_000 { 8 } else { 3 }));
        } else {
            g.sample_size(20).measurement_time(Duration::from_secs(2));
        }
        g.warm_up_time(Duration::from_millis(500));
        for kind in [SmootherKind::Spline, SmootherKind::Discrete] {
            let s = smooth(&cs.t, &cs.y, &cs.w, cs.budget, kind).unwrap();
            let rel = (s.distance - cs.budget).abs() / cs.budget;
            eprintln!(
                "{} {kind:?}: lambda {:.4e}, {} evaluations, |D/budget - 1| = {rel:.1e}{}",
                cs.label,
                s.lambda,
                s.evaluations,
                if rel < 1e-9 { "" } else { "  (ABOVE 1e-9)" }
            );
            g.bench_with_input(
                BenchmarkId::new(format!("{kind:?}"), cs.label),
                &cs,
                |b, cs| {
                    b.iter(|| {
                        smooth(black_box(&cs.t), black_box(&cs.y), &cs.w, cs.budget, kind).unwrap()
                    })
                },
            );
        }
    }
    g.finish();
}

/// A pentadiagonal SPD matrix of the smoother's shape (`R + lambda M`, uniform steps).
fn penta(n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let lam = 10.0;
    let a0 = vec![2.0 / 3.0 + lam * 6.0; n];
    let a1 = vec![1.0 / 6.0 - lam * 4.0; n - 1];
    let a2 = vec![lam; n - 2];
    (a0, a1, a2)
}

fn bench_penta(c: &mut Criterion) {
    let mut g = c.benchmark_group("pentadiagonal-solve");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(300));
    for n in [10_000usize, 100_000] {
        let (a0, a1, a2) = penta(n);
        let b: Vec<f64> = (0..n)
            .map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5)
            .collect();
        g.bench_with_input(BenchmarkId::new("psps-banded-ldl", n), &n, |bch, _| {
            let mut ldl = PentaLdl::new();
            let mut x = b.clone();
            bch.iter(|| {
                ldl.factor(&a0, &a1, &a2).unwrap();
                x.copy_from_slice(&b);
                ldl.solve_in_place(&mut x);
                black_box(x[n / 2])
            })
        });
        // faer: lower triangle in CSC, symbolic factorization once, numeric per iteration.
        let mut trip = Vec::with_capacity(3 * n);
        for i in 0..n {
            trip.push(Triplet::new(i, i, a0[i]));
            if i + 1 < n {
                trip.push(Triplet::new(i + 1, i, a1[i]));
            }
            if i + 2 < n {
                trip.push(Triplet::new(i + 2, i, a2[i]));
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip).unwrap();
        let symbolic = SymbolicLlt::try_new(a.symbolic(), Side::Lower).unwrap();
        // Same answer as the banded solver.
        {
            let llt =
                Llt::try_new_with_symbolic(symbolic.clone(), a.as_ref(), Side::Lower).unwrap();
            let mut x = Mat::from_fn(n, 1, |i, _| b[i]);
            faer::linalg::solvers::Solve::solve_in_place(&llt, x.as_mut());
            let mut ldl = PentaLdl::new();
            ldl.factor(&a0, &a1, &a2).unwrap();
            let mut y = b.clone();
            ldl.solve_in_place(&mut y);
            let err = (0..n).map(|i| (x[(i, 0)] - y[i]).abs()).fold(0.0, f64::max);
            let scale = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
            assert!(err <= 1e-10 * scale, "faer and banded disagree: {err:e}");
        }
        g.bench_with_input(BenchmarkId::new("faer-sparse-cholesky", n), &n, |bch, _| {
            let mut x = Mat::from_fn(n, 1, |i, _| b[i]);
            bch.iter(|| {
                let llt =
                    Llt::try_new_with_symbolic(symbolic.clone(), a.as_ref(), Side::Lower).unwrap();
                for i in 0..n {
                    x[(i, 0)] = b[i];
                }
                faer::linalg::solvers::Solve::solve_in_place(&llt, x.as_mut());
                black_box(x[(n / 2, 0)])
            })
        });
    }
    g.finish();
}

/// On-CPU time of the calling thread in ns (Linux `/proc/thread-self/schedstat`,
/// first field), so that the linearity line is not inflated by other processes
/// competing for the cores; `None` elsewhere.
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Time per waypoint of one `smooth` per size, printed on one line: wall time
/// and on-CPU time per solve (the machine is shared; CPU time is the fairer
/// number when the load average exceeds the core count).
fn linearity(_c: &mut Criterion) {
    let mut parts = Vec::new();
    for cs in cases() {
        let n = cs.t.len() * cs.y.len();
        let reps = (3_000_000 / n).clamp(3, 5000);
        let cpu0 = thread_cpu_ns();
        let start = Instant::now();
        for _ in 0..reps {
            black_box(smooth(&cs.t, &cs.y, &cs.w, cs.budget, SmootherKind::Spline).unwrap());
        }
        let wall = start.elapsed().as_secs_f64() / reps as f64;
        let cpu = match (cpu0, thread_cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-9 / reps as f64,
            _ => f64::NAN,
        };
        parts.push(format!(
            "{}: {:.3e} s wall, {:.3e} s cpu per solve = {:.0} ns/pt cpu",
            cs.label,
            wall,
            cpu,
            cpu / n as f64 * 1e9
        ));
    }
    println!(
        "linearity (Spline; pt = waypoint x channel): {}",
        parts.join("; ")
    );
}

criterion_group!(benches, bench_smooth, bench_penta, linearity);
criterion_main!(benches);
