//! The simulated teachers of `psps_oracles::teachers` on a synthetic scale
//! oracle (no physics): each model is deterministic per seed, its verdicts
//! change where its parameters say, its noise has the rate its parameters
//! say (checked against the normal CDF and the flip probability computed
//! independently), and the logistic fit recovers a known model within its
//! interval.

use std::collections::BTreeMap;

use psps::{Query, RepeatedTrials, Teacher, TeacherError, Trajectory, Verdict};
use psps_oracles::teachers::{
    draw_uniform, fit_logistic, FitError, FittedModel, LogisticFit, ModelSpec, ModelTeacher,
    TeacherModel,
};

const DEMO_G: f64 = 20.0;
const THRESHOLD: f64 = 0.5;

/// A scale oracle without physics: delivers `DEMO_G x (1 - delta)` g (so
/// the fraction of the demo is `1 - delta`), scoops `scoop_g`, threshold 50%.
struct Synthetic {
    scoop_g: f64,
    valid: bool,
}

impl Synthetic {
    fn new() -> Self {
        Self {
            scoop_g: 15.0,
            valid: true,
        }
    }
}

impl Teacher for Synthetic {
    fn judge(&mut self, q: &Query<'_>) -> Result<Verdict, TeacherError> {
        let m = DEMO_G * (1.0 - q.delta);
        let ok = self.valid && m >= THRESHOLD * DEMO_G;
        let mut v = if ok {
            Verdict::success()
        } else {
            Verdict::failure("below").with_failure_times(vec![1.0])
        };
        v.measurements = BTreeMap::from([
            ("target_mass_g".to_string(), m),
            ("demo_mass_g".to_string(), DEMO_G),
            ("threshold_g".to_string(), THRESHOLD * DEMO_G),
            ("scoop_mass_g".to_string(), self.scoop_g),
            ("valid".to_string(), f64::from(u8::from(self.valid))),
            ("joint_limit_flags".to_string(), 0.0),
        ]);
        Ok(v)
    }
    fn name(&self) -> String {
        "synthetic".into()
    }
}

fn traj() -> Trajectory {
    Trajectory::from_columns(
        vec![0.0, 1.0, 2.0, 3.0],
        vec!["x".into()],
        vec![vec![0.0, 1.0, 2.0, 3.0]],
        "t",
    )
    .unwrap()
}

/// The verdicts of `teacher` on `n` queries at `delta`, iterations 0..n.
fn answers(teacher: &mut dyn Teacher, delta: f64, n: usize) -> Vec<bool> {
    let t = traj();
    (0..n)
        .map(|i| teacher.judge(&query(&t, i, delta)).unwrap().success)
        .collect()
}

fn model(s: &str) -> TeacherModel {
    ModelSpec::parse(s)
        .unwrap()
        .unwrap()
        .try_map_fitted(|_| Err::<FittedModel, _>("a file"))
        .unwrap()
}

fn fitted(fit: LogisticFit, seed: u64) -> ModelTeacher<Synthetic> {
    let source = "synthetic".into();
    ModelTeacher::new(
        Synthetic::new(),
        TeacherModel::Fitted(FittedModel { fit, source }),
        seed,
    )
}

/// A query on the test trajectory.
fn query(t: &Trajectory, iteration: usize, delta: f64) -> Query<'_> {
    Query {
        iteration,
        delta,
        candidate: t,
        demo: t,
    }
}

fn with(s: &str, seed: u64) -> ModelTeacher<Synthetic> {
    ModelTeacher::new(Synthetic::new(), model(s), seed)
}

#[test]
fn every_model_is_deterministic_per_seed_and_noisy_and_flip_differ_across_seeds() {
    for s in [
        "noisy:sigma=0.2",
        "flip:p=0.3",
        "strict:f=0.7",
        "lenient:f=0.3",
        "myopic",
    ] {
        // delta 0.45: delivered 55% of the demo, near the threshold
        let a = answers(&mut with(s, 7), 0.45, 200);
        let b = answers(&mut with(s, 7), 0.45, 200);
        assert_eq!(a, b, "{s}: same seed, same verdicts");
        let c = answers(&mut with(s, 8), 0.45, 200);
        if s.starts_with("noisy") || s.starts_with("flip") {
            assert_ne!(a, c, "{s}: another seed, other verdicts");
        } else {
            assert_eq!(a, c, "{s} draws nothing");
        }
    }
    let fit = fit_logistic(&synthetic_logistic(0.55, 20.0, 400, 3)).unwrap();
    let a = answers(&mut fitted(fit, 7), 0.45, 200);
    assert_eq!(a, answers(&mut fitted(fit, 7), 0.45, 200));
    assert_ne!(a, answers(&mut fitted(fit, 8), 0.45, 200));
}

#[test]
fn strict_and_lenient_move_the_verdict_to_their_fraction() {
    // fraction delivered = 1 - delta
    let at = |s: &str, fraction: f64| answers(&mut with(s, 0), 1.0 - fraction, 1)[0];
    assert!(!at("strict:f=0.7", 0.69));
    assert!(at("strict:f=0.7", 0.71));
    assert!(at("lenient:f=0.3", 0.31));
    assert!(!at("lenient:f=0.3", 0.29));
    // the oracle (0.5) says the opposite at 0.6 (strict) and at 0.4 (lenient)
    assert!(answers(&mut Synthetic::new(), 0.4, 1)[0]);
    assert!(!at("strict:f=0.7", 0.6));
    assert!(!answers(&mut Synthetic::new(), 0.6, 1)[0]);
    assert!(at("lenient:f=0.3", 0.4));
}

/// The standard normal CDF (Abramowitz-Stegun 7.1.26 erf, |error| < 1.5e-7).
fn phi(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    0.5 * (1.0 + erf.copysign(z))
}

#[test]
fn noisy_accepts_at_the_rate_of_its_normal_threshold() {
    // delivered 55%: success iff 0.5 (1 + 0.1 z) <= 0.55, i.e. z <= 1: Phi(1) = 0.8413
    for (fraction, sigma) in [(0.55, 0.1), (0.45, 0.1), (0.5, 0.3), (0.6, 0.3)] {
        let n = 4000;
        let a = answers(
            &mut with(&format!("noisy:sigma={sigma}"), 11),
            1.0 - fraction,
            n,
        );
        let rate = a.iter().filter(|x| **x).count() as f64 / n as f64;
        let want = phi((fraction / THRESHOLD - 1.0) / sigma);
        // 4 binomial standard errors
        let tol = 4.0 * (want * (1.0 - want) / n as f64).sqrt() + 1e-3;
        assert!(
            (rate - want).abs() < tol,
            "fraction {fraction}, sigma {sigma}: rate {rate}, expected {want}"
        );
    }
    // sigma 0: exactly the oracle
    assert_eq!(
        answers(&mut with("noisy:sigma=0", 3), 0.49, 50),
        vec![true; 50]
    );
}

#[test]
fn flip_flips_at_its_rate_and_only_its_draws_decide() {
    let n = 4000;
    for p in [0.1, 0.3] {
        let a = answers(&mut with(&format!("flip:p={p}"), 5), 0.2, n);
        let flips = a.iter().filter(|x| !**x).count() as f64 / n as f64;
        assert!((flips - p).abs() < 4.0 * (p * (1.0 - p) / n as f64).sqrt());
        // the flips are exactly the draws below p
        for (i, x) in a.iter().enumerate() {
            assert_eq!(!*x, draw_uniform(5, i, 0) < p);
        }
    }
}

#[test]
fn myopic_judges_the_scoop_and_never_the_delivery() {
    // delivers 10% of the demo, scooped 15 g >= 10 g: success for the myopic teacher
    let mut m = with("myopic", 0);
    assert!(answers(&mut m, 0.9, 1)[0]);
    assert!(!answers(&mut Synthetic::new(), 0.9, 1)[0]);
    // scooped 9 g < 10 g: failure, even when the delivery is full
    let mut m = ModelTeacher::new(
        Synthetic {
            scoop_g: 9.0,
            valid: true,
        },
        model("myopic"),
        0,
    );
    assert!(!answers(&mut m, 0.0, 1)[0]);
}

#[test]
fn an_invalid_rollout_stays_a_failure_under_every_mass_model() {
    for s in ["noisy:sigma=0.5", "lenient:f=0.1", "myopic"] {
        let mut m = ModelTeacher::new(
            Synthetic {
                scoop_g: 20.0,
                valid: false,
            },
            model(s),
            0,
        );
        assert_eq!(answers(&mut m, 0.0, 20), vec![false; 20], "{s}");
    }
}

#[test]
fn the_record_names_the_model_and_keeps_the_oracles_answer() {
    let t = traj();
    let q = query(&t, 0, 0.4);
    let mut m = with("strict:f=0.7", 0);
    assert_eq!(m.name(), "strict:f=0.7");
    let v = m.judge(&q).unwrap();
    assert!(!v.success);
    assert_eq!(v.measurements["oracle_success"], 1.0);
    assert_eq!(v.measurements["teacher_threshold_g"], 14.0);
    assert!(
        v.failure_times.is_empty(),
        "no failure times the oracle did not see"
    );
    assert!(v
        .reason
        .starts_with("strict:f=0.7: delivered 12.00 g < threshold 14.00 g"));
    assert_eq!(with("noisy:sigma=0.1", 0).name(), "noisy:sigma=0.1");
    assert_eq!(with("flip:p=0.25", 0).name(), "flip:p=0.25");
}

#[test]
fn models_compose_with_repeated_trials_each_trial_its_own_draw() {
    let t = traj();
    let q = query(&t, 3, 0.2);
    let run = |seed| {
        let mut r = RepeatedTrials::new(with("flip:p=0.5", 0), 16, seed).unwrap();
        assert_eq!(r.name(), "flip:p=0.5x16");
        r.judge(&q).unwrap()
    };
    let a = run(1);
    assert_eq!(a, run(1));
    let flips: Vec<f64> = (0..16)
        .map(|i| a.measurements[&format!("teacher_flipped_{i}")])
        .collect();
    assert!(flips.contains(&0.0) && flips.contains(&1.0), "{flips:?}");
    assert_eq!(
        a.measurements["success_rate"],
        1.0 - flips.iter().sum::<f64>() / 16.0
    );
    assert_ne!(a, run(2));
}

#[test]
fn a_model_without_its_measurement_is_an_error_naming_it() {
    struct Bare;
    impl Teacher for Bare {
        fn judge(&mut self, _: &Query<'_>) -> Result<Verdict, TeacherError> {
            Ok(Verdict::success())
        }
        fn name(&self) -> String {
            "bare".into()
        }
    }
    let t = traj();
    let q = query(&t, 0, 0.2);
    let e = ModelTeacher::new(Bare, model("myopic"), 0)
        .judge(&q)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`threshold_g`"), "{e}");
    // flip needs nothing
    assert!(
        ModelTeacher::new(Bare, model("flip:p=0"), 0)
            .judge(&q)
            .unwrap()
            .success
    );
}

#[test]
fn bad_model_strings_name_the_parameter() {
    let err = |s: &str| ModelSpec::parse(s).unwrap_err().to_string();
    assert_eq!(
        err("noisy:sigma=-1"),
        "noisy: sigma: expected a number >= 0, found -1"
    );
    assert_eq!(
        err("flip:p=1.5"),
        "flip: p: expected a number in [0, 1], found 1.5"
    );
    assert_eq!(
        err("flip:p=abc"),
        "flip: p: expected a number in [0, 1], found `abc`"
    );
    assert!(err("strict:g=0.6").contains("unknown parameter `g`: the parameter is `f`"));
    assert!(err("lenient:f=0").contains("f: expected a number in (0, 1]"));
    assert!(err("noisy").contains("expected `noisy:sigma=VALUE`"));
    assert!(err("myopic:x=1").contains("takes no parameters"));
    assert!(err("fitted:").contains("fitted:FILE"));
    assert_eq!(ModelSpec::parse("oracle").unwrap(), None);
    assert_eq!(
        ModelSpec::parse("noisy:sigma=0.1").unwrap(),
        Some(ModelSpec::Noisy { sigma: 0.1 })
    );
}

/// `n` verdicts at mass fractions uniform in [0.2, 0.9], success drawn with
/// probability `1 / (1 + exp(-slope (x - midpoint)))`, from seeded draws.
fn synthetic_logistic(midpoint: f64, slope: f64, n: usize, seed: u64) -> Vec<(f64, bool)> {
    (0..n)
        .map(|i| {
            let x = 0.2 + 0.7 * draw_uniform(seed, i, 10);
            let p = 1.0 / (1.0 + (-slope * (x - midpoint)).exp());
            (x, draw_uniform(seed, i, 11) < p)
        })
        .collect()
}

#[test]
fn the_logistic_fit_recovers_a_known_model_within_its_interval() {
    let (mid, slope) = (0.55, 20.0);
    // One data set (a 95% interval misses on about 1 seed in 20; seed 1's
    // slope interval does, which the coverage count below allows for).
    let fit = fit_logistic(&synthetic_logistic(mid, slope, 400, 2)).unwrap();
    assert!(
        fit.midpoint_ci[0] <= mid && mid <= fit.midpoint_ci[1],
        "{fit:?}"
    );
    assert!(
        fit.slope_ci[0] <= slope && slope <= fit.slope_ci[1],
        "{fit:?}"
    );
    assert!((fit.midpoint - mid).abs() < 0.03 && (fit.slope / slope - 1.0).abs() < 0.4);
    // The 95% intervals cover the truth about 95% of the time over 200 data sets.
    let (mut cover_mid, mut cover_slope) = (0, 0);
    for seed in 0..200 {
        let f = fit_logistic(&synthetic_logistic(mid, slope, 150, 1000 + seed)).unwrap();
        cover_mid += usize::from(f.midpoint_ci[0] <= mid && mid <= f.midpoint_ci[1]);
        cover_slope += usize::from(f.slope_ci[0] <= slope && slope <= f.slope_ci[1]);
    }
    assert!(
        (180..=198).contains(&cover_mid),
        "midpoint covered {cover_mid}/200"
    );
    assert!(
        (180..=198).contains(&cover_slope),
        "slope covered {cover_slope}/200"
    );
}

#[test]
fn the_fit_agrees_with_a_hand_computed_maximum() {
    // x = 0, 1, 2, 3 with answers F, T, F, T: the score equations are
    // sum(y - p) = 0 and sum((y - p) x) = 0; check them at the fit.
    let data = [(0.0, false), (1.0, true), (2.0, false), (3.0, true)];
    let f = fit_logistic(&data).unwrap();
    let (mut g0, mut g1) = (0.0, 0.0);
    for (x, y) in data {
        let r = f64::from(u8::from(y)) - f.p_success(x);
        g0 += r;
        g1 += r * x;
    }
    assert!(g0.abs() < 1e-9 && g1.abs() < 1e-9, "{g0} {g1}");
    assert_eq!((f.n, f.successes), (4, 2));
}

#[test]
fn separated_or_one_sided_verdicts_are_reported_not_fitted() {
    let sep = [(0.3, false), (0.4, false), (0.6, true), (0.7, true)];
    assert_eq!(
        fit_logistic(&sep).unwrap_err(),
        FitError::Separated {
            fail_max: 0.4,
            success_min: 0.6
        }
    );
    assert!(fit_logistic(&sep)
        .unwrap_err()
        .to_string()
        .contains("0.500"));
    let rev = [(0.3, true), (0.4, true), (0.6, false)];
    assert!(matches!(
        fit_logistic(&rev).unwrap_err(),
        FitError::Reversed { .. }
    ));
    assert!(matches!(
        fit_logistic(&[(0.3, true), (0.4, true), (0.6, true)]).unwrap_err(),
        FitError::OneAnswer { success: true, .. }
    ));
    assert_eq!(
        fit_logistic(&[(0.3, true), (0.4, false)]).unwrap_err(),
        FitError::TooFew(2)
    );
}

#[test]
fn the_fitted_teacher_answers_with_the_fitted_probability() {
    let fit = fit_logistic(&synthetic_logistic(0.55, 20.0, 400, 3)).unwrap();
    let mut m = fitted(fit, 9);
    assert!(m.name().starts_with("fitted:synthetic(midpoint=0.5"));
    let n = 4000;
    for fraction in [0.5, 0.55, 0.6] {
        let a = answers(&mut m, 1.0 - fraction, n);
        let rate = a.iter().filter(|x| **x).count() as f64 / n as f64;
        let want = fit.p_success(fraction);
        assert!(
            (rate - want).abs() < 4.0 * (want * (1.0 - want) / n as f64).sqrt() + 1e-3,
            "{fraction}: {rate} vs {want}"
        );
    }
}
