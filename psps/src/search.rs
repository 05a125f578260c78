//! The outer loop (Algorithm 1): ask a [`Schedule`] for a delta, make the
//! smoothest candidate within it ([`candidate`]), ask the [`Teacher`], keep the
//! last success, and repeat `iterations` times.
//!
//! The loop, the stopping rules and the observer live here; the schedule, the
//! inner solver and the teacher are separate pieces (the argmin pattern).

use serde::{Deserialize, Serialize};

use crate::cost::{Cost, FdRoughness, SplineRoughness};
use crate::distance::{self, DistanceConfig};
use crate::schedule::Schedule;
use crate::smooth::{self, SmoothError, Smoothed, SmootherKind};
use crate::teacher::{Query, Teacher, TeacherError, Verdict};
use crate::trajectory::{Trajectory, TrajectoryError};

pub use crate::config::ConfigError;
pub use crate::feedback::Feedback;

/// Why the search could not finish. (A teacher that stops is not an error:
/// see [`SearchOutcome::stopped`].)
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// A configuration value is out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The schedule proposed a delta that is negative or not finite.
    #[error("iteration {iteration}: schedule `{schedule}` proposed delta = {delta}, which is not a finite number >= 0")]
    Schedule {
        /// 0-based iteration.
        iteration: usize,
        /// The schedule's name.
        schedule: String,
        /// The delta proposed.
        delta: f64,
    },
    /// The inner step failed.
    #[error("smoothing with delta = {delta}: {source}")]
    Smooth {
        /// The delta (rad or px).
        delta: f64,
        /// The smoother's error.
        source: SmoothError,
    },
    /// The smoother returned values that do not make a trajectory (e.g. NaN).
    #[error("candidate for delta = {delta}: {source}")]
    Candidate {
        /// The delta (rad or px).
        delta: f64,
        /// Why the values are not a trajectory.
        source: TrajectoryError,
    },
    /// The teacher failed (other than by stopping).
    #[error("iteration {iteration} (delta = {delta}): teacher `{teacher}`: {source}")]
    Teacher {
        /// 0-based iteration.
        iteration: usize,
        /// The delta judged (rad or px).
        delta: f64,
        /// The teacher's name.
        teacher: String,
        /// The teacher's error.
        source: TeacherError,
    },
}

/// How the search runs. The schedule (delta0, growth, ...) is passed apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SearchConfig {
    /// Number of teacher queries N (>= 1; the paper's 6). A schedule may stop earlier.
    pub iterations: usize,
    /// The inner step's minimizer (default: the natural cubic smoothing spline).
    pub smoother: SmootherKind,
    /// The weights of `D` (default: endpoint weight 1000, `w_i = 1` inside).
    pub distance: DistanceConfig,
    /// Reaction to failure times (default: none).
    pub feedback: Feedback,
}

/// The paper's number of iterations.
pub const DEFAULT_ITERATIONS: usize = 6;

impl Default for SearchConfig {
    fn default() -> Self {
        Self {
            iterations: DEFAULT_ITERATIONS,
            smoother: SmootherKind::default(),
            distance: DistanceConfig::default(),
            feedback: Feedback::None,
        }
    }
}

impl SearchConfig {
    /// Checks every field; errors name the parameter (`iterations`, ...).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.iterations == 0 {
            return Err(ConfigError::new(
                "iterations",
                "must be at least 1 (each iteration is one teacher query), got 0",
            ));
        }
        self.distance.validate()?;
        self.feedback.validate()
    }
}

/// One learning step, as the observer sees it and the history keeps it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    /// 0-based iteration.
    pub iteration: usize,
    /// The delta asked (rad or px, RMS per waypoint).
    pub delta: f64,
    /// The candidate judged.
    pub candidate: Trajectory,
    /// Its spline roughness (unit²/s³, [`SplineRoughness`]).
    pub cost: f64,
    /// Its finite-difference roughness (unit²/s⁴, [`FdRoughness`]; the paper's number).
    pub fd_cost: f64,
    /// Its distance `D` to the demo with the BASE weights (unit²), so that
    /// iterations compare even when feedback raised the weights.
    pub distance: f64,
    /// The budget `delta^2 n` (unit²).
    pub budget: f64,
    /// The smoother's multiplier (0 = the demo; infinite = the straight line).
    pub lambda: f64,
    /// Set when the inner step missed its budget ([`Smoothed::budget_miss`]:
    /// |D - budget| / budget above 1e-9, or the breakdown fallback to the
    /// demo); absent from the JSON when the budget was met.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget_miss: Option<String>,
    /// The teacher's verdict.
    pub verdict: Verdict,
    /// The schedule's bracket after this verdict.
    pub bracket: (f64, Option<f64>),
}

/// What the search found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchOutcome {
    /// The last successful candidate, or the demo if none succeeded
    /// (Algorithm 1); for a voting schedule, the last success at the delta it
    /// decided succeeds ([`crate::Schedule::decided_success`]).
    pub best: Trajectory,
    /// The delta that made `best` (`None`: `best` is the demo).
    pub best_delta: Option<f64>,
    /// The schedule's final bracket `[lo, hi]` (rad or px).
    pub bracket: (f64, Option<f64>),
    /// Every iteration, in order.
    pub history: Vec<IterationRecord>,
    /// The demo's spline roughness (unit²/s³).
    pub demo_cost: f64,
    /// The demo's finite-difference roughness (unit²/s⁴).
    pub demo_fd_cost: f64,
    /// `Some(reason)` if the search ended before its `iterations`: the
    /// teacher stopped answering, or the schedule could not go on
    /// ([`Schedule::stop_reason`], e.g. a bracket collapsed to float precision).
    pub stopped: Option<String>,
}

impl SearchOutcome {
    /// The spline roughness of `best` (unit²/s³).
    pub fn best_cost(&self) -> f64 {
        self.best_record().map_or(self.demo_cost, |r| r.cost)
    }

    /// The finite-difference roughness of `best` (unit²/s⁴).
    pub fn best_fd_cost(&self) -> f64 {
        self.best_record().map_or(self.demo_fd_cost, |r| r.fd_cost)
    }

    /// `demo_fd_cost / best_fd_cost`, the paper's improvement factor; `None`
    /// when the learned roughness is 0 (or the ratio is not finite). Every
    /// record (`run`'s summary.json, a sweep's rows) reports this one.
    pub fn cost_ratio(&self) -> Option<f64> {
        let (a, b) = (self.demo_fd_cost, self.best_fd_cost());
        (b > 0.0 && (a / b).is_finite()).then(|| a / b)
    }

    /// The record of `best`: the last success at `best_delta`, if any.
    pub fn best_record(&self) -> Option<&IterationRecord> {
        let d = self.best_delta?;
        self.history
            .iter()
            .rev()
            .find(|r| r.verdict.success && r.delta == d)
    }
}

/// The inner step alone: the smoothest trajectory with `D <= delta^2 n`
/// under `weights` (length n), met with equality when the constraint is
/// active. `delta` in rad or px, finite, >= 0 (0 gives the demo).
pub fn candidate(
    demo: &Trajectory,
    delta: f64,
    weights: &[f64],
    smoother: SmootherKind,
) -> Result<(Trajectory, Smoothed), SearchError> {
    if !(delta.is_finite() && delta >= 0.0) {
        return Err(ConfigError::new(
            "delta",
            format!("must be a finite number >= 0 (rad or px), got {delta}"),
        )
        .into());
    }
    if weights.len() != demo.len() {
        return Err(ConfigError::new(
            "weights",
            format!("{} weights for {} waypoints", weights.len(), demo.len()),
        )
        .into());
    }
    let budget = distance::budget(delta, demo.len());
    let sm = smooth::smooth(demo.times(), demo.channels(), weights, budget, smoother)
        .map_err(|source| SearchError::Smooth { delta, source })?;
    let traj = demo
        .with_channels(sm.channels.clone())
        .map_err(|source| SearchError::Candidate { delta, source })?;
    Ok((traj, sm))
}

/// How a task makes its candidates from the demonstration: the distance
/// weights (endpoint weight, trapezoid rule) and the inner-step smoother.
///
/// The search ([`SearchConfig::factory`]), the safety pre-check, sweeps and
/// `psps compare` all take their candidates from one of these, so the
/// trajectory that is pre-checked is, bit for bit, the one that is executed.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CandidateFactory {
    /// The inner step's minimizer (default: the natural cubic smoothing spline).
    pub smoother: SmootherKind,
    /// The weights of `D` (default: endpoint weight 1000, `w_i = 1` inside).
    pub distance: DistanceConfig,
}

impl CandidateFactory {
    /// A validated factory; an error names `endpoint_weight`.
    pub fn new(smoother: SmootherKind, distance: DistanceConfig) -> Result<Self, ConfigError> {
        distance.validate()?;
        Ok(Self { smoother, distance })
    }

    /// The base weights `w_i` of `demo`'s waypoints (see [`distance::weights`]).
    pub fn weights(&self, demo: &Trajectory) -> Vec<f64> {
        distance::weights(demo.times(), &self.distance)
    }

    /// The candidate for `delta` (rad or px, RMS per waypoint; finite, >= 0)
    /// with the base weights: what the search asks first, before any
    /// temporal feedback raised a weight.
    pub fn candidate(&self, demo: &Trajectory, delta: f64) -> Result<Trajectory, SearchError> {
        self.candidate_with(demo, delta, &self.weights(demo))
            .map(|(t, _)| t)
    }

    /// The candidate for `delta` with explicit `weights` (length n; the
    /// search passes the weights that temporal feedback raised), and the
    /// smoother's result.
    pub fn candidate_with(
        &self,
        demo: &Trajectory,
        delta: f64,
        weights: &[f64],
    ) -> Result<(Trajectory, Smoothed), SearchError> {
        candidate(demo, delta, weights, self.smoother)
    }

    /// The delta (rad or px) beyond which every candidate is the demo's
    /// weighted least-squares straight line: `sqrt(D_line / n)` with the
    /// base weights. The largest useful delta of a schedule or a pre-check.
    pub fn line_delta(&self, demo: &Trajectory) -> Result<f64, SearchError> {
        let sm = smooth::smooth(
            demo.times(),
            demo.channels(),
            &self.weights(demo),
            f64::INFINITY,
            self.smoother,
        )
        .map_err(|source| SearchError::Smooth {
            delta: f64::INFINITY,
            source,
        })?;
        Ok((sm.distance / demo.len() as f64).sqrt())
    }
}

impl SearchConfig {
    /// The candidate factory of this configuration (its smoother and distance weights).
    pub fn factory(&self) -> CandidateFactory {
        CandidateFactory {
            smoother: self.smoother,
            distance: self.distance,
        }
    }
}

/// Runs Algorithm 1: `config.iterations` queries (fewer if the schedule
/// stops or the teacher stops), calling `observer` after each verdict.
///
/// The weights start as [`distance::weights`] of `config.distance` and, with
/// temporal feedback, are raised after each verdict that carries failure
/// times, for the rest of the search. A teacher's
/// [`TeacherError::Stopped`] ends the search with `Ok` and
/// [`SearchOutcome::stopped`] set; other teacher errors are errors.
pub fn search(
    demo: &Trajectory,
    config: &SearchConfig,
    schedule: &mut dyn Schedule,
    teacher: &mut dyn Teacher,
    observer: &mut dyn FnMut(&IterationRecord),
) -> Result<SearchOutcome, SearchError> {
    let factory = config.factory();
    run(
        demo,
        config,
        schedule,
        teacher,
        observer,
        &mut |delta, w| factory.candidate_with(demo, delta, w),
        &|t| (SplineRoughness.cost(t), FdRoughness.cost(t)),
    )
}

/// A candidate generator: `(delta, weights) -> (candidate, smoother result)`.
type InnerStep<'a> = dyn FnMut(f64, &[f64]) -> Result<(Trajectory, Smoothed), SearchError> + 'a;

/// The loop with the inner step and the cost pair `(spline, fd)` injected
/// (tests replace both).
fn run(
    demo: &Trajectory,
    config: &SearchConfig,
    schedule: &mut dyn Schedule,
    teacher: &mut dyn Teacher,
    observer: &mut dyn FnMut(&IterationRecord),
    inner: &mut InnerStep<'_>,
    costs: &dyn Fn(&Trajectory) -> (f64, f64),
) -> Result<SearchOutcome, SearchError> {
    config.validate()?;
    let base_w = distance::weights(demo.times(), &config.distance);
    let mut w = base_w.clone();
    let (demo_cost, demo_fd_cost) = costs(demo);
    let mut best = demo.clone();
    let mut best_delta = None;
    let mut history = Vec::with_capacity(config.iterations);
    let mut stopped = None;
    for iteration in 0..config.iterations {
        let Some(delta) = schedule.next_delta() else {
            stopped = schedule.stop_reason().map(|r| {
                format!(
                    "the schedule stopped after {iteration} of {} queries: {r}",
                    config.iterations
                )
            });
            break;
        };
        if !(delta.is_finite() && delta >= 0.0) {
            return Err(SearchError::Schedule {
                iteration,
                schedule: schedule.name(),
                delta,
            });
        }
        let (cand, sm) = inner(delta, &w)?;
        let (cost, fd_cost) = costs(&cand);
        let query = Query {
            iteration,
            delta,
            candidate: &cand,
            demo,
        };
        let verdict = match teacher.judge(&query) {
            Ok(v) => v,
            Err(TeacherError::Stopped(reason)) => {
                stopped = Some(reason);
                break;
            }
            Err(source) => {
                return Err(SearchError::Teacher {
                    iteration,
                    delta,
                    teacher: teacher.name(),
                    source,
                })
            }
        };
        schedule.observe(delta, verdict.success);
        if verdict.success {
            best = cand.clone();
            best_delta = Some(delta);
        }
        config
            .feedback
            .apply(&mut w, demo.times(), &verdict.failure_times);
        let record = IterationRecord {
            iteration,
            delta,
            distance: distance::distance(demo, &cand, &base_w),
            candidate: cand,
            cost,
            fd_cost,
            budget: distance::budget(delta, demo.len()),
            lambda: sm.lambda,
            budget_miss: sm.budget_miss(distance::budget(delta, demo.len())),
            verdict,
            bracket: schedule.bracket(),
        };
        observer(&record);
        history.push(record);
    }
    if let Some(decided) = schedule.decided_success() {
        // A voting schedule: learn its decided success, not a minority answer.
        best_delta = decided;
        best = decided
            .and_then(|d| {
                history
                    .iter()
                    .rev()
                    .find(|r| r.verdict.success && r.delta == d)
            })
            .map_or_else(|| demo.clone(), |r| r.candidate.clone());
    }
    Ok(SearchOutcome {
        best,
        best_delta,
        bracket: schedule.bracket(),
        history,
        demo_cost,
        demo_fd_cost,
        stopped,
    })
}

#[cfg(test)]
mod tests {
    //! The loop's logic with a mock inner step (each channel shifted by delta,
    //! so `D` is known in closed form) and mock costs, independent of the smoother.

    use super::*;
    use crate::schedule::PaperSchedule;

    fn demo() -> Trajectory {
        let t: Vec<f64> = (0..10).map(|i| i as f64 * 0.1).collect();
        let a: Vec<f64> = t.iter().map(|x| x.sin()).collect();
        let b: Vec<f64> = t.iter().map(|x| x * x).collect();
        Trajectory::from_columns(t, vec!["a".into(), "b".into()], vec![a, b], "<test>").unwrap()
    }

    /// Shifts every value by `delta`, reports the weights it was given.
    fn shift(
        demo: &Trajectory,
        seen: &mut Vec<Vec<f64>>,
        delta: f64,
        w: &[f64],
    ) -> Result<(Trajectory, Smoothed), SearchError> {
        seen.push(w.to_vec());
        let ch: Vec<Vec<f64>> = demo
            .channels()
            .iter()
            .map(|c| c.iter().map(|v| v + delta).collect())
            .collect();
        let t = demo.with_channels(ch.clone()).unwrap();
        Ok((
            t,
            Smoothed {
                channels: ch,
                lambda: delta,
                distance: 0.0,
                active: true,
                evaluations: 0,
            },
        ))
    }

    struct Threshold {
        at: f64,
        failure_time: Option<f64>,
        stop_after: Option<usize>,
        calls: usize,
    }

    impl Teacher for Threshold {
        fn judge(&mut self, q: &Query<'_>) -> Result<Verdict, TeacherError> {
            self.calls += 1;
            if self.stop_after.is_some_and(|s| q.iteration >= s) {
                return Err(TeacherError::Stopped("user quit".into()));
            }
            Ok(if q.delta <= self.at {
                Verdict::success()
            } else {
                Verdict::failure("too far")
                    .with_failure_times(self.failure_time.into_iter().collect())
            })
        }
        fn name(&self) -> String {
            "threshold".into()
        }
    }

    fn threshold(at: f64) -> Threshold {
        Threshold {
            at,
            failure_time: None,
            stop_after: None,
            calls: 0,
        }
    }

    #[test]
    fn paper_sequence_with_mock_inner_step() {
        let d = demo();
        let mut seen = Vec::new();
        let mut sched = PaperSchedule::new(0.1, 2.0, 0.5).unwrap();
        // 1e-9 of slack: 0.1 + 0.05 is 0.15000000000000002 in binary.
        let mut teacher = threshold(0.15 + 1e-9);
        let mut observed = Vec::new();
        let out = run(
            &d,
            &SearchConfig::default(),
            &mut sched,
            &mut teacher,
            &mut |r| observed.push(r.delta),
            &mut |delta, w| shift(&d, &mut seen, delta, w),
            &|t| (t.channel(0)[0], 1.0),
        )
        .unwrap();
        let want = [0.1, 0.2, 0.15, 0.175, 0.1625, 0.15625];
        assert_eq!(observed.len(), 6);
        for (got, want) in observed.iter().zip(want) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        assert!((out.bracket.0 - 0.15).abs() < 1e-12);
        assert!((out.bracket.1.unwrap() - 0.15625).abs() < 1e-12);
        assert!((out.best_delta.unwrap() - 0.15).abs() < 1e-12);
        // best is the candidate of the last success: demo shifted by 0.15.
        assert!((out.best.channel(0)[3] - d.channel(0)[3] - 0.15).abs() < 1e-12);
        // D with base weights: shift^2 * (2 channels) * (8 inner + 2 * 1000).
        let r = &out.history[1];
        let want_d = 0.2f64.powi(2) * 2.0 * (8.0 + 2000.0);
        assert!(
            (r.distance - want_d).abs() < 1e-9 * want_d,
            "{}",
            r.distance
        );
        assert!((r.budget - 0.04 * 10.0).abs() < 1e-12);
        assert_eq!(r.lambda, 0.2);
        assert_eq!(r.bracket, (0.1, Some(0.2)));
        assert_eq!(out.history[0].bracket, (0.1, None));
        assert_eq!(out.demo_fd_cost, 1.0);
        assert!(out.stopped.is_none());
        // No feedback: the weights never change.
        assert!(seen.iter().all(|w| w == &seen[0]));
    }

    /// Issue 12: `--iterations` far past the point where the bracket has
    /// collapsed to float precision asked the same delta again and again
    /// (one rollout each on rice-serving). The search stops there and says so.
    #[test]
    fn a_bracket_collapsed_to_float_precision_stops_the_search_and_says_so() {
        let d = demo();
        let mut sched = PaperSchedule::paper(0.1).unwrap();
        let mut teacher = Threshold {
            at: 0.15625 + 1e-3,
            failure_time: None,
            stop_after: None,
            calls: 0,
        };
        let mut seen = Vec::new();
        let cfg = SearchConfig {
            iterations: 500,
            ..SearchConfig::default()
        };
        let out = run(
            &d,
            &cfg,
            &mut sched,
            &mut teacher,
            &mut |_| {},
            &mut |delta, w| shift(&d, &mut seen, delta, w),
            &|t| (t.channel(0)[0], 1.0),
        )
        .unwrap();
        let n = out.history.len();
        // Bisection halves a bracket of width 0.05 down to one ulp of 0.157: about 50 steps.
        assert!((40..70).contains(&n), "{n} queries");
        assert_eq!(teacher.calls, n, "no query after the collapse");
        let mut deltas: Vec<f64> = out.history.iter().map(|r| r.delta).collect();
        deltas.sort_by(f64::total_cmp);
        deltas.dedup();
        assert_eq!(deltas.len(), n, "every delta asked once");
        let (lo, hi) = (out.bracket.0, out.bracket.1.unwrap());
        assert_eq!(lo.next_up(), hi, "the bracket is one ulp wide");
        let why = out.stopped.expect("the stop is said");
        assert!(
            why.contains(&format!("after {n} of 500 queries")) && why.contains("double precision"),
            "{why}"
        );
    }

    /// Issue 12: `run` reported a zero learned cost's ratio as null, `sweep` as 1.
    /// Both now take this one.
    #[test]
    fn cost_ratio_is_none_for_a_zero_learned_cost() {
        let d = demo();
        let mut sched = PaperSchedule::paper(0.1).unwrap();
        let mut seen = Vec::new();
        let mut out = run(
            &d,
            &SearchConfig::default(),
            &mut sched,
            &mut threshold(1.0),
            &mut |_| {},
            &mut |delta, w| shift(&d, &mut seen, delta, w),
            &|t| (1.0, if t == &d { 8.0 } else { 2.0 }),
        )
        .unwrap();
        assert_eq!(out.cost_ratio(), Some(4.0));
        for r in &mut out.history {
            r.fd_cost = 0.0;
        }
        assert_eq!(out.cost_ratio(), None);
    }

    #[test]
    fn no_success_keeps_the_demo() {
        let d = demo();
        let mut sched = PaperSchedule::paper(0.1).unwrap();
        let mut teacher = threshold(0.001);
        let out = run(
            &d,
            &SearchConfig::default(),
            &mut sched,
            &mut teacher,
            &mut |_| {},
            &mut |delta, w| shift(&d, &mut Vec::new(), delta, w),
            &|_| (2.0, 3.0),
        )
        .unwrap();
        assert_eq!(out.best, d);
        assert_eq!(out.best_delta, None);
        assert_eq!(out.best_cost(), 2.0);
        assert_eq!(out.best_fd_cost(), 3.0);
        let deltas: Vec<f64> = out.history.iter().map(|r| r.delta).collect();
        assert_eq!(deltas, vec![0.1, 0.05, 0.025, 0.0125, 0.00625, 0.003125]);
    }

    #[test]
    fn stopped_teacher_returns_history_so_far() {
        let d = demo();
        let mut sched = PaperSchedule::paper(0.1).unwrap();
        let mut teacher = threshold(1.0);
        teacher.stop_after = Some(2);
        let out = run(
            &d,
            &SearchConfig::default(),
            &mut sched,
            &mut teacher,
            &mut |_| {},
            &mut |delta, w| shift(&d, &mut Vec::new(), delta, w),
            &|_| (0.0, 0.0),
        )
        .unwrap();
        assert_eq!(out.history.len(), 2);
        assert_eq!(out.stopped.as_deref(), Some("user quit"));
        assert_eq!(out.best_delta, Some(0.2));
        assert_eq!(teacher.calls, 3);
    }

    #[test]
    fn temporal_feedback_reaches_the_next_inner_step() {
        let d = demo();
        let mut seen = Vec::new();
        let mut sched = PaperSchedule::paper(0.1).unwrap();
        let mut teacher = threshold(0.0);
        teacher.failure_time = Some(0.3);
        let config = SearchConfig {
            iterations: 3,
            feedback: Feedback::Temporal {
                window_s: 0.15,
                gain: 10.0,
            },
            ..SearchConfig::default()
        };
        let out = run(
            &d,
            &config,
            &mut sched,
            &mut teacher,
            &mut |_| {},
            &mut |delta, w| shift(&d, &mut seen, delta, w),
            &|_| (0.0, 0.0),
        )
        .unwrap();
        // t = 0.2, 0.3, 0.4 lie within 0.15 s of 0.3 (t = 0.15 and 0.45 would not).
        let mut want = distance::weights(d.times(), &DistanceConfig::default());
        assert_eq!(seen[0], want);
        for x in &mut want[2..=4] {
            *x *= 10.0;
        }
        assert_eq!(seen[1], want);
        for x in &mut want[2..=4] {
            *x *= 10.0;
        }
        assert_eq!(seen[2], want);
        // The recorded distance uses the base weights.
        let base = distance::weights(d.times(), &DistanceConfig::default());
        assert_eq!(
            out.history[2].distance,
            distance::distance(&d, &out.history[2].candidate, &base)
        );
    }

    #[test]
    fn zero_iterations_is_a_config_error() {
        let d = demo();
        let mut sched = PaperSchedule::paper(0.1).unwrap();
        let mut teacher = threshold(1.0);
        let err = search(
            &d,
            &SearchConfig {
                iterations: 0,
                ..SearchConfig::default()
            },
            &mut sched,
            &mut teacher,
            &mut |_| {},
        )
        .unwrap_err();
        match err {
            SearchError::Config(c) => assert_eq!(c.parameter, "iterations"),
            e => panic!("{e}"),
        }
        assert_eq!(teacher.calls, 0);
    }

    #[test]
    fn other_teacher_errors_are_errors() {
        struct Broken;
        impl Teacher for Broken {
            fn judge(&mut self, _: &Query<'_>) -> Result<Verdict, TeacherError> {
                Err(TeacherError::Failed(
                    "no such candidate in the replay".into(),
                ))
            }
            fn name(&self) -> String {
                "replay".into()
            }
        }
        let d = demo();
        let mut sched = PaperSchedule::paper(0.1).unwrap();
        let err = run(
            &d,
            &SearchConfig::default(),
            &mut sched,
            &mut Broken,
            &mut |_| {},
            &mut |delta, w| shift(&d, &mut Vec::new(), delta, w),
            &|_| (0.0, 0.0),
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("iteration 0") && msg.contains("replay"),
            "{msg}"
        );
    }

    #[test]
    fn candidate_rejects_bad_delta_and_weights() {
        let d = demo();
        let w = vec![1.0; d.len()];
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            match candidate(&d, bad, &w, SmootherKind::Spline) {
                Err(SearchError::Config(c)) => assert_eq!(c.parameter, "delta"),
                other => panic!("{other:?}"),
            }
        }
        match candidate(&d, 0.1, &w[1..], SmootherKind::Spline) {
            Err(SearchError::Config(c)) => assert_eq!(c.parameter, "weights"),
            other => panic!("{other:?}"),
        }
    }

    /// A voting schedule's minority success is not learned: at 0.1 the
    /// answers fail, succeed, fail (decided: failure), at 0.05 fail, fail.
    #[test]
    fn a_voting_schedule_learns_its_decided_success_not_a_minority_answer() {
        struct Scripted(Vec<bool>);
        impl Teacher for Scripted {
            fn judge(&mut self, q: &Query<'_>) -> Result<Verdict, TeacherError> {
                Ok(if self.0[q.iteration] {
                    Verdict::success()
                } else {
                    Verdict::failure("no")
                })
            }
            fn name(&self) -> String {
                "scripted".into()
            }
        }
        let d = demo();
        let run_with = |answers: Vec<bool>| {
            let mut sched = crate::schedule::MajorityBisection::new(0.1, 2.0, 0.5, 3).unwrap();
            let config = SearchConfig {
                iterations: answers.len(),
                ..SearchConfig::default()
            };
            run(
                &d,
                &config,
                &mut sched,
                &mut Scripted(answers),
                &mut |_| {},
                &mut |delta, w| shift(&d, &mut Vec::new(), delta, w),
                &|t| (t.channel(0)[0], t.channel(0)[0]),
            )
            .unwrap()
        };
        let out = run_with(vec![false, true, false, false, false]);
        let deltas: Vec<f64> = out.history.iter().map(|r| r.delta).collect();
        assert_eq!(deltas, vec![0.1, 0.1, 0.1, 0.05, 0.05]);
        assert_eq!((out.best_delta, &out.best), (None, &d));
        assert!(out.best_record().is_none());
        // decided success at 0.1 (2 of 3), then a minority success at 0.2
        let out = run_with(vec![true, false, true, true, false, false]);
        assert_eq!(out.best_delta, Some(0.1));
        assert_eq!(out.best_record().unwrap().iteration, 2);
        assert_eq!(out.best_cost(), d.channel(0)[0] + 0.1);
    }
}
