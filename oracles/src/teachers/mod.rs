//! Simulated teachers that behave like people: seeded, deterministic models
//! wrapped around an oracle ([`ModelTeacher`]), after the simulated teachers
//! of B-Pref (Lee, Smith, Dragan and Abbeel, "B-Pref: Benchmarking
//! Preference-Based Reinforcement Learning", NeurIPS 2021 Datasets and
//! Benchmarks). B-Pref's teachers compare two segments; ours say pass/fail
//! on one candidate, so we took:
//!
//! - *stochastic* (B-Pref: a Bradley-Terry choice with a temperature) ->
//!   [`TeacherModel::Noisy`]: the threshold drawn per query as
//!   `threshold x (1 + N(0, sigma))`, and [`TeacherModel::Fitted`], a
//!   logistic psychometric curve fitted to a person ([`logistic`]);
//! - *mistake* (B-Pref: the preference flipped with probability epsilon) ->
//!   [`TeacherModel::Flip`];
//! - *myopic* (B-Pref: recent steps weigh more) -> [`TeacherModel::Myopic`]:
//!   judges what it sees early, the mass in the spoon when it leaves the
//!   container, never the delivery;
//! - a different standard than the oracle's -> [`TeacherModel::Strict`] /
//!   [`TeacherModel::Lenient`] (another threshold fraction).
//!
//! B-Pref's *skip* and *equal* teachers answer "no preference", which a
//! pass/fail search has no use for; they are not modelled.
//!
//! The models read the oracle's measurements (the scale oracle's
//! [`Measurement`]s); only [`TeacherModel::Flip`] works on any verdict (so on
//! feeding-2d too). A rollout that is not a result or that passed a joint
//! limit stays a failure under every mass model. Every random draw comes from
//! the run's seed and the query's iteration (or the trial seed given to
//! [`Teacher::judge_seeded`], so the models compose with
//! [`psps::RepeatedTrials`]): same seed, same verdicts, on every machine.

pub mod logistic;

use std::fmt;
use std::path::PathBuf;

use psps::trials::trial_seed;
use psps::{Query, Teacher, TeacherError, Verdict};

use crate::measurements::Measurement;

pub use logistic::{fit_logistic, fit_mass_samples, FitError, LogisticFit};

/// The measurement keys the models write (they read the scale oracle's,
/// [`Measurement`]).
pub mod keys {
    /// Written by the models: the oracle's own answer (1 success, 0 failure).
    pub const ORACLE_SUCCESS: &str = "oracle_success";
    /// Written by the mass models: the threshold the model applied (g).
    pub const TEACHER_THRESHOLD_G: &str = "teacher_threshold_g";
    /// Written by the fitted model: its probability of success for this candidate.
    pub const TEACHER_P_SUCCESS: &str = "teacher_p_success";
    /// Written by the flip model: 1 if the answer was flipped.
    pub const TEACHER_FLIPPED: &str = "teacher_flipped";
}

/// A teacher model. `F` is what [`TeacherModel::Fitted`] holds: a file
/// name as given ([`ModelSpec`], what `--teacher` parses), or the fitted
/// curve ([`FittedModel`], ready to judge).
#[derive(Debug, Clone, PartialEq)]
pub enum TeacherModel<F = FittedModel> {
    /// `noisy:sigma=S`: success iff delivered >= `threshold x (1 + N(0, S))`
    /// x demo, the threshold drawn per query (the oracle's threshold fraction).
    Noisy {
        /// Relative spread of the threshold (>= 0).
        sigma: f64,
    },
    /// `flip:p=P`: the oracle's answer, flipped with probability `P`.
    Flip {
        /// Flip probability (in [0, 1]).
        p: f64,
    },
    /// `strict:f=F`: success iff delivered >= `F` x demo (stricter than the oracle).
    Strict {
        /// Threshold fraction of the demo's mass (in (0, 1]).
        f: f64,
    },
    /// `lenient:f=F`: success iff delivered >= `F` x demo (more lenient).
    Lenient {
        /// Threshold fraction of the demo's mass (in (0, 1]).
        f: f64,
    },
    /// `myopic`: success iff the mass in the spoon when it left the
    /// container >= the oracle's threshold (g): the scoop alone, never the
    /// delivery.
    Myopic,
    /// `fitted:FILE`: success with probability `fit.p_success(delivered / demo)`.
    Fitted(F),
}

/// What `--teacher` parses: the fitted model still a file (a verdicts.jsonl).
pub type ModelSpec = TeacherModel<PathBuf>;

/// A logistic curve fitted to a person's verdicts ([`fit_logistic`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FittedModel {
    /// The curve.
    pub fit: LogisticFit,
    /// Where it was fitted from (for the name).
    pub source: String,
}

/// A bad teacher-model string; the message names the parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{model}: {message}")]
pub struct SpecError {
    /// The model (`noisy`, `flip`, ...) or the whole string if unknown.
    pub model: String,
    /// What is wrong, naming the parameter.
    pub message: String,
}

/// The forms [`ModelSpec::parse`] accepts, for messages.
pub const MODEL_FORMS: &str =
    "noisy:sigma=S, flip:p=P, strict:f=F, lenient:f=F, myopic or fitted:FILE";

impl ModelSpec {
    /// Parses a model string. `Ok(None)`: not a model (`oracle`, `human`, ...:
    /// the caller's business). A known model with a missing, unknown or
    /// out-of-range parameter is an error naming the parameter.
    pub fn parse(s: &str) -> Result<Option<ModelSpec>, SpecError> {
        let (model, rest) = match s.split_once(':') {
            Some((m, r)) => (m, Some(r)),
            None => (s, None),
        };
        let err = |message: String| SpecError {
            model: model.to_string(),
            message,
        };
        let param = |name: &str, ok: &dyn Fn(f64) -> bool, range: &str| -> Result<f64, SpecError> {
            let Some(rest) = rest else {
                return Err(err(format!("expected `{model}:{name}=VALUE`")));
            };
            let Some((k, v)) = rest.split_once('=') else {
                return Err(err(format!(
                    "expected `{model}:{name}=VALUE`, found `{model}:{rest}`"
                )));
            };
            if k.trim() != name {
                return Err(err(format!(
                    "unknown parameter `{}`: the parameter is `{name}` (`{model}:{name}=VALUE`)",
                    k.trim()
                )));
            }
            let x: f64 = v
                .trim()
                .parse()
                .map_err(|_| err(format!("{name}: expected a number {range}, found `{v}`")))?;
            if !(x.is_finite() && ok(x)) {
                return Err(err(format!("{name}: expected a number {range}, found {v}")));
            }
            Ok(x)
        };
        let fraction = |x: f64| x > 0.0 && x <= 1.0;
        Ok(Some(match model {
            "noisy" => ModelSpec::Noisy {
                sigma: param("sigma", &|x| x >= 0.0, ">= 0")?,
            },
            "flip" => ModelSpec::Flip {
                p: param("p", &|x| (0.0..=1.0).contains(&x), "in [0, 1]")?,
            },
            "strict" => ModelSpec::Strict {
                f: param("f", &fraction, "in (0, 1]")?,
            },
            "lenient" => ModelSpec::Lenient {
                f: param("f", &fraction, "in (0, 1]")?,
            },
            "myopic" => match rest {
                None => ModelSpec::Myopic,
                Some(r) => return Err(err(format!("takes no parameters, found `:{r}`"))),
            },
            "fitted" => match rest {
                Some(f) if !f.is_empty() => ModelSpec::Fitted(PathBuf::from(f)),
                _ => return Err(err("expected `fitted:FILE` (a verdicts.jsonl)".into())),
            },
            _ => return Ok(None),
        }))
    }
}

impl<F> TeacherModel<F> {
    /// The same model with its fitted part replaced by `fitted(F)`.
    pub fn try_map_fitted<G, E>(
        self,
        fitted: impl FnOnce(F) -> Result<G, E>,
    ) -> Result<TeacherModel<G>, E> {
        Ok(match self {
            TeacherModel::Noisy { sigma } => TeacherModel::Noisy { sigma },
            TeacherModel::Flip { p } => TeacherModel::Flip { p },
            TeacherModel::Strict { f } => TeacherModel::Strict { f },
            TeacherModel::Lenient { f } => TeacherModel::Lenient { f },
            TeacherModel::Myopic => TeacherModel::Myopic,
            TeacherModel::Fitted(x) => TeacherModel::Fitted(fitted(x)?),
        })
    }

    /// Whether the model judges by the scale oracle's masses (all but `flip`),
    /// so it needs a rice-serving scene.
    pub fn needs_mass(&self) -> bool {
        !matches!(self, TeacherModel::Flip { .. })
    }
}

impl fmt::Display for TeacherModel {
    /// The model with its parameters, as the verdict records name it
    /// (`noisy:sigma=0.1`, `fitted:FILE(midpoint=0.48,slope=21.3)`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TeacherModel::Noisy { sigma } => write!(f, "noisy:sigma={sigma}"),
            TeacherModel::Flip { p } => write!(f, "flip:p={p}"),
            TeacherModel::Strict { f: x } => write!(f, "strict:f={x}"),
            TeacherModel::Lenient { f: x } => write!(f, "lenient:f={x}"),
            TeacherModel::Myopic => write!(f, "myopic"),
            TeacherModel::Fitted(FittedModel { fit, source }) => write!(
                f,
                "fitted:{source}(midpoint={:.4},slope={:.4})",
                fit.midpoint, fit.slope
            ),
        }
    }
}

/// Domain separation of the models' draws from the trial seeds themselves.
const DRAW_SALT: u64 = 0x7465_6163_6865_7273; // "teachers"

/// Uniform in [0, 1) from 53 bits.
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The `k`-th uniform draw of a query: a pure function of `seed`, the
/// iteration and `k` ([`trial_seed`], SplitMix64), so stable across
/// machines and versions.
pub fn draw_uniform(seed: u64, iteration: usize, k: u64) -> f64 {
    unit(trial_seed(seed ^ DRAW_SALT, iteration as u64, k))
}

/// A standard normal draw of a query (Box-Muller on draws 0 and 1).
pub fn draw_normal(seed: u64, iteration: usize) -> f64 {
    let u1 = draw_uniform(seed, iteration, 0);
    let u2 = draw_uniform(seed, iteration, 1);
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// An oracle's verdict re-decided by a [`TeacherModel`].
///
/// [`Teacher::judge`] draws from `(seed, iteration)`;
/// [`Teacher::judge_seeded`] passes its seed to the oracle and draws from
/// `(that seed, iteration)`: wrapped in [`psps::RepeatedTrials`], each trial
/// gets its own pile and its own draw. The verdict keeps the
/// oracle's measurements and adds [`keys::ORACLE_SUCCESS`] and the model's
/// own ([`keys::TEACHER_THRESHOLD_G`], [`keys::TEACHER_P_SUCCESS`],
/// [`keys::TEACHER_FLIPPED`]); its reason says what the model did. A verdict
/// that lacks a measurement the model needs is [`TeacherError::Failed`]
/// naming it.
#[derive(Debug, Clone)]
pub struct ModelTeacher<T: Teacher> {
    inner: T,
    model: TeacherModel,
    seed: u64,
}

impl<T: Teacher> ModelTeacher<T> {
    /// `model` judging through `inner`, draws seeded by `seed` (the run's seed).
    pub fn new(inner: T, model: TeacherModel, seed: u64) -> Self {
        Self { inner, model, seed }
    }

    /// The model.
    pub fn model(&self) -> &TeacherModel {
        &self.model
    }

    /// The wrapped oracle.
    pub fn inner(&self) -> &T {
        &self.inner
    }

    fn decide(&self, v: Verdict, seed: u64, iteration: usize) -> Result<Verdict, TeacherError> {
        decide(&self.model, v, seed, iteration)
    }
}

/// `model`'s verdict given the oracle's verdict `v` and the draws of
/// `(seed, iteration)` (see [`ModelTeacher`]).
pub fn decide(
    model: &TeacherModel,
    v: Verdict,
    seed: u64,
    iteration: usize,
) -> Result<Verdict, TeacherError> {
    let get = |key: &str| {
        v.measurements.get(key).copied().ok_or_else(|| {
            TeacherError::Failed(format!(
                "teacher {model} judges by the oracle's `{key}` measurement, and the oracle gave none (a rice-serving scene's scale oracle gives it)"
            ))
        })
    };
    let hard = v
        .measurements
        .get(Measurement::Valid.key())
        .is_some_and(|x| *x == 0.0)
        || v.measurements
            .get(Measurement::JointLimitFlags.key())
            .is_some_and(|x| *x > 0.0);
    let mut out = v.clone();
    out.measurements
        .insert(keys::ORACLE_SUCCESS.into(), f64::from(u8::from(v.success)));
    let by_mass = |out: &mut Verdict, measured_key: &str, what: &str, threshold_g: f64| {
        let m = get(measured_key)?;
        out.measurements
            .insert(keys::TEACHER_THRESHOLD_G.into(), threshold_g);
        out.success = !hard && m >= threshold_g;
        out.reason = if hard {
            format!("{model}: failure, as the oracle: {}", v.reason)
        } else {
            format!(
                "{model}: {what} {m:.2} g {} threshold {threshold_g:.2} g",
                if out.success { ">=" } else { "<" }
            )
        };
        Ok::<(), TeacherError>(())
    };
    match model {
        TeacherModel::Flip { p } => {
            let flipped = draw_uniform(seed, iteration, 0) < *p;
            out.success = v.success != flipped;
            out.measurements
                .insert(keys::TEACHER_FLIPPED.into(), f64::from(u8::from(flipped)));
            out.reason = if flipped {
                format!("{model}: flipped the oracle's answer ({})", v.reason)
            } else {
                format!("{model}: as the oracle: {}", v.reason)
            };
        }
        TeacherModel::Noisy { sigma } => {
            let demo = get(Measurement::DemoMassG.key())?;
            let fraction = get(Measurement::ThresholdG.key())? / demo;
            let drawn = fraction * (1.0 + sigma * draw_normal(seed, iteration));
            by_mass(
                &mut out,
                Measurement::TargetMassG.key(),
                "delivered",
                drawn * demo,
            )?;
        }
        TeacherModel::Strict { f } | TeacherModel::Lenient { f } => {
            let demo = get(Measurement::DemoMassG.key())?;
            by_mass(
                &mut out,
                Measurement::TargetMassG.key(),
                "delivered",
                f * demo,
            )?;
        }
        TeacherModel::Myopic => {
            let threshold = get(Measurement::ThresholdG.key())?;
            by_mass(
                &mut out,
                Measurement::ScoopMassG.key(),
                "scooped",
                threshold,
            )?;
        }
        TeacherModel::Fitted(FittedModel { fit, .. }) => {
            let x = get(Measurement::TargetMassG.key())? / get(Measurement::DemoMassG.key())?;
            let p = fit.p_success(x);
            out.measurements.insert(keys::TEACHER_P_SUCCESS.into(), p);
            out.success = !hard && draw_uniform(seed, iteration, 0) < p;
            out.reason = if hard {
                format!("{model}: failure, as the oracle: {}", v.reason)
            } else {
                format!(
                    "{model}: delivered {:.1}% of the demo's mass, P(success) {p:.3}: {}",
                    100.0 * x,
                    if out.success { "success" } else { "failure" }
                )
            };
        }
    }
    // Failure times are the oracle's, and only when both say failure: a
    // teacher who fails a candidate the oracle passed cannot say when.
    if out.success || v.success {
        out.failure_times.clear();
    }
    Ok(out)
}

impl<T: Teacher> Teacher for ModelTeacher<T> {
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError> {
        let v = self.inner.judge(query)?;
        self.decide(v, self.seed, query.iteration)
    }

    fn judge_seeded(&mut self, query: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        let v = self.inner.judge_seeded(query, seed)?;
        self.decide(v, seed, query.iteration)
    }

    fn name(&self) -> String {
        self.model.to_string()
    }
}
