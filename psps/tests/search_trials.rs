//! Repeated trials and temporal feedback: seeds, success rate, quorum,
//! measurements, and exactly which weights feedback raises.

use psps::feedback::{raise_weights, Feedback};
use psps::trials::{expected_improvement, trial_seed, RepeatedTrials};
use psps::{Query, Teacher, TeacherError, Trajectory, Verdict};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn demo() -> Trajectory {
    let t: Vec<f64> = (0..10).map(|i| i as f64 * 0.1).collect();
    let x = t.iter().map(|v| v * 2.0).collect();
    Trajectory::from_columns(t, vec!["x".into()], vec![x], "<test>").unwrap()
}

/// Succeeds with probability `p`, drawn from the given seed; reports the
/// seed and a mass, and fails at t = seed % 10 / 10 s.
struct Bernoulli {
    p: f64,
    seeds: Vec<u64>,
}

impl Teacher for Bernoulli {
    fn judge(&mut self, q: &Query<'_>) -> Result<Verdict, TeacherError> {
        self.judge_seeded(q, 0)
    }
    fn judge_seeded(&mut self, _: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        self.seeds.push(seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let ok = rng.random_bool(self.p);
        let mass = rng.random_range(0.0..30.0);
        let v = if ok {
            Verdict::success()
        } else {
            Verdict::failure("too little rice").with_failure_times(vec![(seed % 10) as f64 / 10.0])
        };
        Ok(v.with_measurement("target_mass_g", mass))
    }
    fn name(&self) -> String {
        "bernoulli".into()
    }
}

fn query<'a>(demo: &'a Trajectory, iteration: usize) -> Query<'a> {
    Query {
        iteration,
        delta: 0.1,
        candidate: demo,
        demo,
    }
}

#[test]
fn deterministic_given_base_seed() {
    let d = demo();
    let run = |base| {
        let mut rt = RepeatedTrials::new(
            Bernoulli {
                p: 0.5,
                seeds: vec![],
            },
            8,
            base,
        )
        .unwrap();
        let vs: Vec<Verdict> = (0..3).map(|it| rt.judge(&query(&d, it)).unwrap()).collect();
        (vs, rt.into_inner().seeds)
    };
    let (a, sa) = run(42);
    let (b, sb) = run(42);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    // 24 distinct seeds, derived from (base, iteration, trial).
    let mut uniq = sa.clone();
    uniq.sort_unstable();
    uniq.dedup();
    assert_eq!(uniq.len(), 24);
    assert_eq!(sa[8 + 3], trial_seed(42, 1, 3));
    let (_, sc) = run(43);
    assert!(sa.iter().zip(&sc).all(|(x, y)| x != y));
}

/// Vigna's SplitMix64 generator, written as the reference C code is.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^ (z >> 31)
    }
}

#[test]
fn trial_seed_is_stable() {
    // The reference generator's published first outputs from state 0.
    let mut g = SplitMix64(0);
    assert_eq!(g.next(), 0xe220a8397b1dcdaf);
    assert_eq!(g.next(), 0x6e789e6aa1b965f4);
    // trial_seed = first output of SplitMix64 seeded in turn with base,
    // (that) ^ iteration, (that) ^ trial.
    let first = |s: u64| SplitMix64(s).next();
    for (b, i, k) in [(0, 0, 0), (1, 2, 3), (u64::MAX, 7, 0), (42, 1, 3)] {
        assert_eq!(trial_seed(b, i, k), first(first(first(b) ^ i) ^ k));
    }
    // Pinned: the same seeds on every machine and in every version.
    assert_eq!(
        [
            trial_seed(0, 0, 0),
            trial_seed(1, 2, 3),
            trial_seed(u64::MAX, 7, 0)
        ],
        [0x238275bc38fcbe91, 0xd0734750fde362b3, 0x21fc44cf1ce11025]
    );
    assert_ne!(trial_seed(0, 0, 1), trial_seed(0, 1, 0));
}

#[test]
fn success_rate_matches_the_trials() {
    let d = demo();
    let k = 400;
    let mut rt = RepeatedTrials::new(
        Bernoulli {
            p: 0.3,
            seeds: vec![],
        },
        k,
        7,
    )
    .unwrap();
    let v = rt.judge(&query(&d, 0)).unwrap();
    // Recount independently from the seeds the teacher saw.
    let seeds = rt.inner().seeds.clone();
    let mut successes = 0;
    let mut masses = Vec::new();
    for s in &seeds {
        let mut rng = ChaCha8Rng::seed_from_u64(*s);
        successes += usize::from(rng.random_bool(0.3));
        masses.push(rng.random_range(0.0..30.0));
    }
    let rate = successes as f64 / k as f64;
    assert_eq!(v.measurements["success_rate"], rate);
    assert_eq!(v.measurements["trials"], k as f64);
    assert_eq!(v.measurements["successes"], successes as f64);
    assert!((rate - 0.3).abs() < 0.08, "{rate}");
    assert!(!v.success, "30% < quorum 50%");
    let mean = masses.iter().sum::<f64>() / k as f64;
    assert!((v.measurements["target_mass_g_mean"] - mean).abs() < 1e-12);
    assert_eq!(v.measurements["target_mass_g_0"], masses[0]);
    assert_eq!(
        v.measurements[&format!("target_mass_g_{}", k - 1)],
        masses[k - 1]
    );
    // Failure times: the sorted union of the failed trials' times.
    let mut want: Vec<f64> = seeds.iter().map(|s| (s % 10) as f64 / 10.0).collect();
    want.clear();
    for s in &seeds {
        let mut rng = ChaCha8Rng::seed_from_u64(*s);
        if !rng.random_bool(0.3) {
            want.push((s % 10) as f64 / 10.0);
        }
    }
    want.sort_by(f64::total_cmp);
    want.dedup();
    assert_eq!(v.failure_times, want);
    assert!(
        v.reason
            .starts_with(&format!("{successes}/{k} trials succeeded")),
        "{}",
        v.reason
    );
}

/// Answers from a fixed list, in order.
#[derive(Debug)]
struct Script(Vec<bool>, usize);

impl Teacher for Script {
    fn judge(&mut self, _: &Query<'_>) -> Result<Verdict, TeacherError> {
        let ok = self.0[self.1 % self.0.len()];
        self.1 += 1;
        Ok(if ok {
            Verdict::success()
        } else {
            Verdict::failure("no")
        })
    }
    fn name(&self) -> String {
        "script".into()
    }
}

#[test]
fn quorum_is_inclusive() {
    let d = demo();
    let decide = |answers: &[bool], quorum: Option<f64>| {
        let mut rt = RepeatedTrials::new(Script(answers.to_vec(), 0), answers.len(), 0).unwrap();
        if let Some(q) = quorum {
            rt = rt.with_quorum(q).unwrap();
        }
        rt.judge(&query(&d, 0)).unwrap().success
    };
    // Default 0.5: a tie is a success, one short is not.
    assert!(decide(&[true, false], None));
    assert!(decide(&[true, true, false, false], None));
    assert!(!decide(&[true, false, false], None));
    // quorum 2/3 with 3 trials: exactly 2 passes.
    assert!(decide(&[true, true, false], Some(2.0 / 3.0)));
    assert!(!decide(&[true, false, false], Some(2.0 / 3.0)));
    // quorum 1: every trial.
    assert!(decide(&[true; 5], Some(1.0)));
    assert!(!decide(&[true, true, true, true, false], Some(1.0)));
    // Tiny quorum: one success suffices.
    assert!(decide(&[false, false, true], Some(0.01)));
    assert!(!decide(&[false, false, false], Some(0.01)));
}

#[test]
fn bad_trial_parameters_name_the_parameter() {
    let e = RepeatedTrials::new(Script(vec![true], 0), 0, 0).unwrap_err();
    assert_eq!(e.parameter, "k");
    for q in [0.0, -0.5, 1.5, f64::NAN] {
        let rt = RepeatedTrials::new(Script(vec![true], 0), 3, 0).unwrap();
        assert_eq!(rt.with_quorum(q).unwrap_err().parameter, "quorum");
    }
}

#[test]
fn a_stopped_trial_stops_the_judgement() {
    struct StopsAt(usize, usize);
    impl Teacher for StopsAt {
        fn judge(&mut self, _: &Query<'_>) -> Result<Verdict, TeacherError> {
            self.1 += 1;
            if self.1 > self.0 {
                Err(TeacherError::Stopped("quit".into()))
            } else {
                Ok(Verdict::success())
            }
        }
        fn name(&self) -> String {
            "stops".into()
        }
    }
    let d = demo();
    let mut rt = RepeatedTrials::new(StopsAt(2, 0), 5, 0).unwrap();
    assert!(matches!(
        rt.judge(&query(&d, 0)),
        Err(TeacherError::Stopped(_))
    ));
    assert_eq!(rt.inner().1, 3);
    assert_eq!(rt.name(), "stopsx5");
}

#[test]
fn expected_improvement_is_rate_times_gain() {
    assert_eq!(expected_improvement(0.5, 9.78, 0.46), 0.5 * (9.78 - 0.46));
    assert_eq!(expected_improvement(0.0, 9.78, 0.46), 0.0);
    assert!(expected_improvement(1.0, 1.0, 2.0) < 0.0);
}

#[test]
fn temporal_feedback_raises_exactly_the_weights_in_the_window() {
    let times: Vec<f64> = (0..=20).map(|i| i as f64 * 0.25).collect(); // 0 .. 5 s
    let base: Vec<f64> = (0..times.len()).map(|i| 1.0 + i as f64).collect();
    let mut w = base.clone();
    // Windows [1.0, 2.0] and [3.75, 4.75]: t = 1.0..2.0 (5 points) and 3.75..4.75 (5 points).
    let raised = raise_weights(&mut w, &times, &[1.5, 4.25], 0.5, 10.0);
    assert_eq!(raised, 10);
    for (i, &t) in times.iter().enumerate() {
        let inside = (1.0..=2.0).contains(&t) || (3.75..=4.75).contains(&t);
        assert_eq!(
            w[i],
            if inside { base[i] * 10.0 } else { base[i] },
            "t = {t}"
        );
    }
    // Overlapping windows raise once per verdict.
    let mut w2 = base.clone();
    assert_eq!(raise_weights(&mut w2, &times, &[2.0, 2.25], 0.25, 3.0), 4);
    assert_eq!(
        &w2[7..=10],
        &[base[7] * 3.0, base[8] * 3.0, base[9] * 3.0, base[10] * 3.0]
    );
    assert_eq!(w2[6], base[6]);
    assert_eq!(w2[11], base[11]);
    // Through Feedback: None is a no-op; Temporal uses its window and gain;
    // the weights persist (a second verdict multiplies again).
    let mut w3 = base.clone();
    assert_eq!(Feedback::None.apply(&mut w3, &times, &[1.0]), 0);
    assert_eq!(w3, base);
    let fb = Feedback::temporal();
    assert_eq!(
        fb,
        Feedback::Temporal {
            window_s: 0.5,
            gain: 10.0
        }
    );
    fb.apply(&mut w3, &times, &[0.0]);
    fb.apply(&mut w3, &times, &[0.25]);
    // t = 0, 0.25, 0.5 are within 0.5 of both; t = 0.75 only of 0.25.
    assert_eq!(
        &w3[..5],
        &[
            base[0] * 100.0,
            base[1] * 100.0,
            base[2] * 100.0,
            base[3] * 10.0,
            base[4]
        ]
    );
    // No failure times, or NaN ones: nothing changes.
    let mut w4 = base.clone();
    assert_eq!(fb.apply(&mut w4, &times, &[]), 0);
    assert_eq!(fb.apply(&mut w4, &times, &[f64::NAN]), 0);
    assert_eq!(w4, base);
}

#[test]
fn with_trials_wraps_only_when_asked_for_more_than_one() {
    let d = demo();
    let bern = || Bernoulli {
        p: 0.5,
        seeds: vec![],
    };
    // k = 1: the teacher itself (same name, same verdicts as unwrapped)
    let mut one = psps::with_trials(bern(), 1, 7).unwrap();
    assert_eq!(one.name(), "bernoulli");
    let mut plain = bern();
    for i in 0..5 {
        assert_eq!(
            one.judge(&query(&d, i)).unwrap(),
            plain.judge(&query(&d, i)).unwrap()
        );
    }
    // k = 3: the repeated-trials judge with the same base seed
    let mut three = psps::with_trials(bern(), 3, 7).unwrap();
    let mut rt = RepeatedTrials::new(bern(), 3, 7).unwrap();
    assert_eq!(three.name(), rt.name());
    for i in 0..5 {
        assert_eq!(
            three.judge(&query(&d, i)).unwrap(),
            rt.judge(&query(&d, i)).unwrap()
        );
    }
    assert_eq!(
        psps::with_trials(bern(), 0, 7).err().unwrap().parameter,
        "k"
    );
}
