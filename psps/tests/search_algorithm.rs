//! Algorithm 1 end to end with the real smoother, its stopping behaviour,
//! temporal feedback, and the schedules (the paper's and probabilistic
//! bisection) against threshold teachers with known answers.

use psps::distance::{self, DistanceConfig};
use psps::schedule::{PaperSchedule, ProbabilisticBisection, Schedule};
use psps::{
    search, Cost, FdRoughness, Feedback, Query, SearchConfig, SearchError, SmootherKind, Teacher,
    TeacherError, Trajectory, Verdict,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A kinesthetic-looking demonstration: 91 waypoints x 6 joints over 9 s,
/// each joint moving in a few bursts and holding still in between (friction),
/// with a little sensor noise. Seeded.
fn pepper_like_demo(seed: u64) -> Trajectory {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = 91;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
    let names = [
        "LShoulderPitch",
        "LShoulderRoll",
        "LElbowYaw",
        "LElbowRoll",
        "LWristYaw",
        "LHand",
    ];
    let channels = names
        .iter()
        .map(|_| {
            let mut q = rng.random_range(-1.0..1.0);
            let mut out = Vec::with_capacity(n);
            let mut i = 0;
            while i < n {
                let len = rng.random_range(5..20).min(n - i);
                let moving = rng.random_bool(0.5);
                let step = if moving {
                    rng.random_range(-0.05..0.05)
                } else {
                    0.0
                };
                for _ in 0..len {
                    q += step;
                    out.push(q + rng.random_range(-0.005..0.005));
                }
                i += len;
            }
            out
        })
        .collect();
    Trajectory::from_columns(
        t,
        names.iter().map(|s| s.to_string()).collect(),
        channels,
        "<demo>",
    )
    .unwrap()
}

/// Succeeds iff delta <= `at`; can report a failure time and stop after a few queries.
struct Threshold {
    at: f64,
    stop_at: Option<usize>,
    calls: usize,
}

impl Threshold {
    fn new(at: f64) -> Self {
        Self {
            at,
            stop_at: None,
            calls: 0,
        }
    }
}

impl Teacher for Threshold {
    fn judge(&mut self, q: &Query<'_>) -> Result<Verdict, TeacherError> {
        self.calls += 1;
        if self.stop_at == Some(q.iteration) {
            return Err(TeacherError::Stopped("end of input".into()));
        }
        Ok(if q.delta <= self.at {
            Verdict::success()
        } else {
            Verdict::failure("spilled")
        })
    }
    fn name(&self) -> String {
        "threshold".into()
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

/// THE paper test: delta0 = 0.1 rad, growth 2, six queries, a teacher that
/// succeeds iff delta <= 0.15 (with 1e-9 of slack: 0.1 + 0.05 is
/// 0.15000000000000002 in binary).
#[test]
fn paper_pepper_sequence() {
    let demo = pepper_like_demo(2026);
    let mut schedule = PaperSchedule::new(0.1, 2.0, 0.5).unwrap();
    let mut teacher = Threshold::new(0.15 + 1e-9);
    let mut seen = Vec::new();
    let out = search(
        &demo,
        &SearchConfig::default(),
        &mut schedule,
        &mut teacher,
        &mut |r| seen.push((r.delta, r.verdict.success)),
    )
    .unwrap();
    let want = [
        (0.1, true),
        (0.2, false),
        (0.15, true),
        (0.175, false),
        (0.1625, false),
        (0.15625, false),
    ];
    assert_eq!(seen.len(), 6);
    for ((d, s), (wd, ws)) in seen.iter().zip(want) {
        assert!(close(*d, wd) && *s == ws, "{seen:?}");
    }
    assert!(close(out.bracket.0, 0.15), "{:?}", out.bracket);
    assert!(close(out.bracket.1.unwrap(), 0.15625), "{:?}", out.bracket);
    assert!(close(out.best_delta.unwrap(), 0.15));
    assert!(out.stopped.is_none());
    // best is the candidate of the last success (iteration 2).
    assert_eq!(out.best, out.history[2].candidate);
    // Each candidate spends its budget exactly (constraint active) and is
    // smoother than the demo; the cost falls as delta grows.
    for r in &out.history {
        assert!(
            (r.distance - r.budget).abs() <= 1e-8 * r.budget,
            "{} vs {}",
            r.distance,
            r.budget
        );
        assert!(close(r.budget, r.delta * r.delta * 91.0));
        assert!(r.fd_cost < out.demo_fd_cost);
        assert_eq!(r.fd_cost, FdRoughness.cost(&r.candidate));
    }
    let by_delta = |d: f64| out.history.iter().find(|r| close(r.delta, d)).unwrap();
    assert!(by_delta(0.2).cost < by_delta(0.175).cost);
    assert!(by_delta(0.175).cost < by_delta(0.15).cost);
    assert!(by_delta(0.15).cost < by_delta(0.1).cost);
    assert!(out.best_fd_cost() < out.demo_fd_cost);
}

#[test]
fn paper_sequence_with_the_discrete_smoother() {
    let demo = pepper_like_demo(7);
    let mut schedule = PaperSchedule::paper(0.1).unwrap();
    let mut teacher = Threshold::new(0.15 + 1e-9);
    let config = SearchConfig {
        smoother: SmootherKind::Discrete,
        ..SearchConfig::default()
    };
    let out = search(&demo, &config, &mut schedule, &mut teacher, &mut |_| {}).unwrap();
    let deltas: Vec<f64> = out.history.iter().map(|r| r.delta).collect();
    for (d, w) in deltas.iter().zip([0.1, 0.2, 0.15, 0.175, 0.1625, 0.15625]) {
        assert!(close(*d, w), "{deltas:?}");
    }
    for r in &out.history {
        assert!((r.distance - r.budget).abs() <= 1e-8 * r.budget);
    }
}

#[test]
fn stops_cleanly_when_the_teacher_stops() {
    let demo = pepper_like_demo(1);
    let mut schedule = PaperSchedule::paper(0.1).unwrap();
    let mut teacher = Threshold::new(0.15 + 1e-9);
    teacher.stop_at = Some(3);
    let mut observed = 0;
    let out = search(
        &demo,
        &SearchConfig::default(),
        &mut schedule,
        &mut teacher,
        &mut |_| observed += 1,
    )
    .unwrap();
    assert_eq!(out.stopped.as_deref(), Some("end of input"));
    assert_eq!(out.history.len(), 3);
    assert_eq!(observed, 3);
    assert_eq!(teacher.calls, 4);
    assert!(close(out.best_delta.unwrap(), 0.15));
    assert!(close(out.bracket.0, 0.15) && close(out.bracket.1.unwrap(), 0.2));
}

#[test]
fn stopped_before_any_verdict_returns_the_demo() {
    let demo = pepper_like_demo(3);
    let mut schedule = PaperSchedule::paper(0.1).unwrap();
    let mut teacher = Threshold::new(1.0);
    teacher.stop_at = Some(0);
    let out = search(
        &demo,
        &SearchConfig::default(),
        &mut schedule,
        &mut teacher,
        &mut |_| {},
    )
    .unwrap();
    assert!(out.history.is_empty());
    assert_eq!(out.best, demo);
    assert_eq!(out.best_delta, None);
    assert_eq!(out.bracket, (0.0, None));
    assert!(out.stopped.is_some());
}

#[test]
fn zero_iterations_is_a_config_error() {
    let demo = pepper_like_demo(3);
    let mut schedule = PaperSchedule::paper(0.1).unwrap();
    let mut teacher = Threshold::new(1.0);
    let config = SearchConfig {
        iterations: 0,
        ..SearchConfig::default()
    };
    match search(&demo, &config, &mut schedule, &mut teacher, &mut |_| {}) {
        Err(SearchError::Config(e)) => {
            assert_eq!(e.parameter, "iterations");
            assert!(e.to_string().starts_with("iterations:"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(teacher.calls, 0);
}

#[test]
fn bad_config_values_name_the_parameter() {
    let demo = pepper_like_demo(3);
    let cases = [
        (
            SearchConfig {
                distance: DistanceConfig {
                    endpoint_weight: -1.0,
                    trapezoid: false,
                },
                ..SearchConfig::default()
            },
            "endpoint_weight",
        ),
        (
            SearchConfig {
                feedback: Feedback::Temporal {
                    window_s: f64::NAN,
                    gain: 10.0,
                },
                ..SearchConfig::default()
            },
            "window_s",
        ),
        (
            SearchConfig {
                feedback: Feedback::Temporal {
                    window_s: 0.5,
                    gain: 0.5,
                },
                ..SearchConfig::default()
            },
            "gain",
        ),
    ];
    for (config, param) in cases {
        let mut schedule = PaperSchedule::paper(0.1).unwrap();
        match search(
            &demo,
            &config,
            &mut schedule,
            &mut Threshold::new(1.0),
            &mut |_| {},
        ) {
            Err(SearchError::Config(e)) => assert_eq!(e.parameter, param),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn paper_schedule_rejects_bad_parameters_by_name() {
    let cases: [(f64, f64, f64, &str); 10] = [
        (0.0, 2.0, 0.5, "delta0"),
        (-0.1, 2.0, 0.5, "delta0"),
        (f64::NAN, 2.0, 0.5, "delta0"),
        (f64::INFINITY, 2.0, 0.5, "delta0"),
        (0.1, 1.0, 0.5, "growth"),
        (0.1, 0.5, 0.5, "growth"),
        (0.1, f64::INFINITY, 0.5, "growth"),
        (0.1, 2.0, 0.0, "split"),
        (0.1, 2.0, 1.0, "split"),
        (0.1, 2.0, f64::NAN, "split"),
    ];
    for (d, g, s, param) in cases {
        let e = PaperSchedule::new(d, g, s).unwrap_err();
        assert_eq!(e.parameter, param, "{d} {g} {s}");
        assert!(e.to_string().starts_with(param), "{e}");
    }
}

/// Runs a schedule against a truth function without the smoother.
fn drive(s: &mut dyn Schedule, n: usize, mut truth: impl FnMut(f64) -> bool) -> Vec<f64> {
    let mut asked = Vec::new();
    for _ in 0..n {
        let Some(d) = s.next_delta() else { break };
        s.observe(d, truth(d));
        asked.push(d);
    }
    asked
}

#[test]
fn paper_schedule_growth_and_split() {
    // growth 3, split 0.25, threshold 1.0: 0.1 ok, 0.3 ok, 0.9 ok, 2.7 fail,
    // then lo + (hi - lo) / 4: 1.35 fail, 1.0125 fail, 0.928125 ok.
    let mut s = PaperSchedule::new(0.1, 3.0, 0.25).unwrap();
    let asked = drive(&mut s, 7, |d| d <= 1.0);
    let want = [0.1, 0.3, 0.9, 2.7, 1.35, 1.0125, 0.928125];
    for (a, w) in asked.iter().zip(want) {
        assert!((a - w).abs() < 1e-12, "{asked:?}");
    }
    let (lo, hi) = s.bracket();
    assert!((lo - 0.928125).abs() < 1e-12 && (hi.unwrap() - 1.0125).abs() < 1e-12);
    assert!(s.name().contains("growth=3") && s.name().contains("split=0.25"));
}

#[test]
fn paper_schedule_stop_width() {
    let mut s = PaperSchedule::paper(0.1)
        .unwrap()
        .with_stop_width(0.01)
        .unwrap();
    // 0.1 ok, 0.2 fail, 0.15 ok, 0.175 fail, 0.1625 fail, 0.15625 fail, 0.153125:
    // width 0.00625 < 0.01 after the sixth, so six queries.
    let asked = drive(&mut s, 100, |d| d <= 0.15 + 1e-9);
    assert_eq!(asked.len(), 6, "{asked:?}");
    assert!(PaperSchedule::paper(0.1)
        .unwrap()
        .with_stop_width(0.0)
        .is_err());
}

#[test]
fn probabilistic_bisection_noiseless_shrinks_around_threshold() {
    let truth = 0.137;
    let mut pb = ProbabilisticBisection::new(0.4, 0.8).unwrap();
    assert!(
        (pb.next_delta().unwrap() - 0.2).abs() < 1e-15,
        "prior median first"
    );
    let mut pb = ProbabilisticBisection::new(0.4, 0.8).unwrap();
    let mut widths = Vec::new();
    for _ in 0..40 {
        let d = pb.next_delta().unwrap();
        pb.observe(d, d <= truth);
        let (lo, hi) = pb.bracket();
        let hi = hi.unwrap();
        assert!(lo <= truth && truth <= hi, "[{lo}, {hi}] misses {truth}");
        widths.push(hi - lo);
    }
    assert!(widths[39] < 0.01 * widths[0], "{widths:?}");
    assert!(widths[39] < 0.005, "{}", widths[39]);
    assert!((pb.median() - truth).abs() < 0.002, "{}", pb.median());
    let total: f64 = pb.posterior().iter().map(|s| s.2).sum();
    assert!((total - 1.0).abs() < 1e-12);
}

#[test]
fn probabilistic_bisection_noisy_teacher_finds_threshold_in_most_seeds() {
    let truth = 0.15;
    let mut good = 0;
    let mut errors = Vec::new();
    for seed in 0..20 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pb = ProbabilisticBisection::new(0.4, 0.8).unwrap();
        for _ in 0..30 {
            let d = pb.next_delta().unwrap();
            let right = rng.random_bool(0.8);
            pb.observe(d, (d <= truth) == right);
        }
        errors.push((pb.median() - truth).abs());
        if (pb.median() - truth).abs() < 0.02 {
            good += 1;
        }
    }
    eprintln!("{good}/20 seeds within 0.02 of the threshold: {errors:.4?}");
    assert!(good >= 16, "{good}/20 seeds within 0.02 of the threshold");
}

#[test]
fn probabilistic_bisection_options_and_errors() {
    assert_eq!(
        ProbabilisticBisection::new(0.0, 0.8).unwrap_err().parameter,
        "delta_max"
    );
    assert_eq!(
        ProbabilisticBisection::new(f64::NAN, 0.8)
            .unwrap_err()
            .parameter,
        "delta_max"
    );
    for p in [0.5, 1.0, 0.2, f64::NAN] {
        assert_eq!(
            ProbabilisticBisection::new(1.0, p).unwrap_err().parameter,
            "p"
        );
    }
    let pb = ProbabilisticBisection::new(1.0, 0.8).unwrap();
    assert_eq!(
        pb.clone().with_first_query(1.5).unwrap_err().parameter,
        "delta0"
    );
    assert_eq!(
        pb.clone().with_credible(1.0).unwrap_err().parameter,
        "credible"
    );
    let mut first = pb.clone().with_first_query(0.05).unwrap();
    assert_eq!(first.next_delta(), Some(0.05));
    // A success at 0.05: mass 0.95 * 0.8 above, 0.05 * 0.2 below, normalized.
    first.observe(0.05, true);
    let post = first.posterior();
    let z = 0.95 * 0.8 + 0.05 * 0.2;
    assert_eq!(post.len(), 2);
    assert!((post[0].2 - 0.01 / z).abs() < 1e-15 && (post[1].2 - 0.76 / z).abs() < 1e-15);
    // The median lies in the upper segment: 0.05 + (0.5 - m0) / m1 * 0.95.
    let want = 0.05 + (0.5 - 0.01 / z) / (0.76 / z) * 0.95;
    assert!((first.next_delta().unwrap() - want).abs() < 1e-12);
    // The stopping rule ends the queries once the interval is narrow.
    let mut s = ProbabilisticBisection::new(1.0, 0.9)
        .unwrap()
        .with_stop_width(0.05)
        .unwrap();
    let asked = drive(&mut s, 1000, |d| d <= 0.3);
    assert!(asked.len() < 100, "{}", asked.len());
    let (lo, hi) = s.bracket();
    assert!(hi.unwrap() - lo < 0.05);
}

/// Temporal feedback in the loop: a teacher that reports a failure time makes
/// the next candidate stay closer to the demo around it.
#[test]
fn temporal_feedback_pulls_the_next_candidate_towards_the_demo() {
    struct FailsAt(f64);
    impl Teacher for FailsAt {
        fn judge(&mut self, _: &Query<'_>) -> Result<Verdict, TeacherError> {
            Ok(Verdict::failure("hit the bowl").with_failure_times(vec![self.0]))
        }
        fn name(&self) -> String {
            "fails-at".into()
        }
    }
    let demo = pepper_like_demo(11);
    let local = |cand: &Trajectory| {
        // Squared deviation from the demo within 0.5 s of t = 4 s.
        (0..demo.len())
            .filter(|&i| (demo.times()[i] - 4.0).abs() <= 0.5)
            .map(|i| {
                (0..demo.dim())
                    .map(|j| (cand.channel(j)[i] - demo.channel(j)[i]).powi(2))
                    .sum::<f64>()
            })
            .sum::<f64>()
    };
    let mut runs = Vec::new();
    for feedback in [Feedback::None, Feedback::temporal()] {
        let config = SearchConfig {
            iterations: 2,
            feedback,
            ..SearchConfig::default()
        };
        // Two queries, both at 0.1 (split irrelevant: the schedule is fixed).
        struct Fixed;
        impl Schedule for Fixed {
            fn next_delta(&mut self) -> Option<f64> {
                Some(0.1)
            }
            fn observe(&mut self, _: f64, _: bool) {}
            fn bracket(&self) -> (f64, Option<f64>) {
                (0.0, None)
            }
            fn name(&self) -> String {
                "fixed".into()
            }
        }
        let out = search(&demo, &config, &mut Fixed, &mut FailsAt(4.0), &mut |_| {}).unwrap();
        runs.push(out);
    }
    let base = distance::weights(demo.times(), &DistanceConfig::default());
    let none = &runs[0].history;
    let temporal = &runs[1].history;
    // Without feedback both queries give the same candidate; the first query
    // is the same either way.
    assert_eq!(none[0].candidate, none[1].candidate);
    assert_eq!(none[0].candidate, temporal[0].candidate);
    // With feedback the second stays closer near t = 4 s and is rougher.
    let (l0, l1) = (local(&temporal[0].candidate), local(&temporal[1].candidate));
    assert!(l1 < 0.3 * l0, "{l1} vs {l0}");
    // The smoother met the budget with the raised weights (x10 inside the
    // window, base weight 1 there), so D with the base weights falls short of
    // the budget by exactly 9 times the local deviation.
    let r = &temporal[1];
    let gap = r.budget - r.distance;
    assert!(
        (gap - 9.0 * l1).abs() < 1e-8 * r.budget,
        "{gap} vs {}",
        9.0 * l1
    );
    assert_eq!(
        temporal[1].distance,
        distance::distance(&demo, &temporal[1].candidate, &base)
    );
    assert!(temporal[1].cost > temporal[0].cost);
}
