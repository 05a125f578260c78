//! The logistic psychometric model of a pass/fail teacher:
//! `P(success | x) = 1 / (1 + exp(-slope (x - midpoint)))`, with `x` the
//! delivered mass as a fraction of the demonstration's, fitted by maximum
//! likelihood (Newton-Raphson on the log-likelihood) to recorded verdicts,
//! with Wald confidence intervals (the inverse Fisher information; the
//! midpoint's by the delta method).
//!
//! The midpoint is the mass fraction the person accepts half the time (their
//! threshold); the slope says how sharp they are (a perfectly consistent
//! teacher has an infinite slope, and its verdicts are *separated*: no
//! maximum-likelihood fit exists, which [`fit_logistic`] reports as
//! [`FitError::Separated`] instead of returning a huge number).

use serde::Serialize;

/// Two-sided normal quantile of the default 95% intervals.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// A fitted logistic model with its intervals.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LogisticFit {
    /// `x` at which success has probability 1/2 (fraction of the demo's mass).
    pub midpoint: f64,
    /// Steepness at the midpoint (per unit of `x`; > 0: more mass, more success).
    pub slope: f64,
    /// 95% Wald interval of the midpoint.
    pub midpoint_ci: [f64; 2],
    /// 95% Wald interval of the slope.
    pub slope_ci: [f64; 2],
    /// Verdicts fitted.
    pub n: usize,
    /// Of which successes.
    pub successes: usize,
    /// Log-likelihood at the fit (nats).
    pub log_likelihood: f64,
}

impl LogisticFit {
    /// `P(success | x)` under the fitted point estimate.
    pub fn p_success(&self, x: f64) -> f64 {
        logistic(self.slope * (x - self.midpoint))
    }
}

/// Why no fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Fewer than 3 usable verdicts.
    #[error("{0} verdict(s) with a mass: at least 3 are needed for a logistic fit")]
    TooFew(usize),
    /// Every verdict is the same answer.
    #[error("every one of the {n} verdicts is a {}: a logistic fit needs both answers", if *.success { "success" } else { "failure" })]
    OneAnswer {
        /// Verdicts.
        n: usize,
        /// The one answer.
        success: bool,
    },
    /// Some `x` is not finite.
    #[error("verdict {0}: the mass fraction is not a finite number")]
    NotFinite(usize),
    /// A threshold separates the answers perfectly: the slope is unbounded.
    #[error("the verdicts are separated: every failure is at a mass fraction <= {fail_max:.4} and every success at >= {success_min:.4}, so the teacher behaves as a sharp threshold between them and the maximum-likelihood slope is infinite (a `strict:f=`/`lenient:f=` teacher at about {:.3} models it)", (fail_max + success_min) / 2.0)]
    Separated {
        /// Largest `x` of a failure.
        fail_max: f64,
        /// Smallest `x` of a success.
        success_min: f64,
    },
    /// Every success is at a smaller mass than every failure: the teacher
    /// rewards less food, which no increasing logistic model explains.
    #[error("the verdicts are reversed: every success is at a mass fraction <= {success_max:.4} and every failure at >= {fail_min:.4} (more food, more failures)")]
    Reversed {
        /// Largest `x` of a success.
        success_max: f64,
        /// Smallest `x` of a failure.
        fail_min: f64,
    },
    /// Newton's method did not converge.
    #[error("the logistic fit did not converge in {0} iterations")]
    NoConvergence(usize),
}

/// The standard logistic function.
pub fn logistic(t: f64) -> f64 {
    if t >= 0.0 {
        1.0 / (1.0 + (-t).exp())
    } else {
        let e = t.exp();
        e / (1.0 + e)
    }
}

const MAX_NEWTON: usize = 100;

/// Fits `P(success | x)` by maximum likelihood to `(x, success)` pairs.
pub fn fit_logistic(samples: &[(f64, bool)]) -> Result<LogisticFit, FitError> {
    let n = samples.len();
    if let Some(i) = samples.iter().position(|(x, _)| !x.is_finite()) {
        return Err(FitError::NotFinite(i));
    }
    if n < 3 {
        return Err(FitError::TooFew(n));
    }
    let successes = samples.iter().filter(|s| s.1).count();
    if successes == 0 || successes == n {
        return Err(FitError::OneAnswer {
            n,
            success: successes == n,
        });
    }
    // The extreme x of one answer.
    let extreme = |answer: bool, pick: fn(f64, f64) -> f64, start: f64| {
        samples
            .iter()
            .filter(|s| s.1 == answer)
            .fold(start, |acc, s| pick(acc, s.0))
    };
    let fail_max = extreme(false, f64::max, f64::NEG_INFINITY);
    let success_min = extreme(true, f64::min, f64::INFINITY);
    if fail_max <= success_min {
        return Err(FitError::Separated {
            fail_max,
            success_min,
        });
    }
    let success_max = extreme(true, f64::max, f64::NEG_INFINITY);
    let fail_min = extreme(false, f64::min, f64::INFINITY);
    if success_max <= fail_min {
        return Err(FitError::Reversed {
            success_max,
            fail_min,
        });
    }
    // Centred and scaled x keeps the Newton steps well conditioned.
    let mean = samples.iter().map(|s| s.0).sum::<f64>() / n as f64;
    let sd = (samples.iter().map(|s| (s.0 - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    let sd = if sd > 0.0 { sd } else { 1.0 };
    let u: Vec<(f64, f64)> = samples
        .iter()
        .map(|&(x, y)| ((x - mean) / sd, f64::from(u8::from(y))))
        .collect();
    let ll = |a: f64, b: f64| -> f64 {
        u.iter()
            .map(|&(z, y)| {
                let t = a + b * z;
                // log p = -log(1 + e^-t), log(1 - p) = -log(1 + e^t)
                -y * softplus(-t) - (1.0 - y) * softplus(t)
            })
            .sum()
    };
    let (mut a, mut b) = (0.0_f64, 0.0_f64);
    let mut cur = ll(a, b);
    let mut converged = false;
    let mut info = [0.0; 3];
    for _ in 0..MAX_NEWTON {
        let (mut ga, mut gb) = (0.0, 0.0);
        let (mut haa, mut hab, mut hbb) = (0.0, 0.0, 0.0);
        for &(z, y) in &u {
            let p = logistic(a + b * z);
            let w = p * (1.0 - p);
            ga += y - p;
            gb += (y - p) * z;
            haa += w;
            hab += w * z;
            hbb += w * z * z;
        }
        info = [haa, hab, hbb];
        let det = haa * hbb - hab * hab;
        if det <= 0.0 || !det.is_finite() {
            return Err(FitError::NoConvergence(MAX_NEWTON));
        }
        let da = (hbb * ga - hab * gb) / det;
        let db = (haa * gb - hab * ga) / det;
        // Step halving keeps every step an ascent.
        let mut step = 1.0;
        let (mut na, mut nb, mut next) = (a, b, cur);
        while step > 1e-10 {
            na = a + step * da;
            nb = b + step * db;
            next = ll(na, nb);
            if next >= cur - 1e-12 {
                break;
            }
            step *= 0.5;
        }
        let moved = (na - a).abs().max((nb - b).abs());
        a = na;
        b = nb;
        cur = next;
        if moved < 1e-10 && ga.abs().max(gb.abs()) < 1e-8 * n as f64 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(FitError::NoConvergence(MAX_NEWTON));
    }
    // Back to x: logit = a + b (x - mean) / sd, so slope = b / sd and
    // midpoint = mean - a sd / b. Covariance of (a, b) is the inverse information.
    let [haa, hab, hbb] = info;
    let det = haa * hbb - hab * hab;
    let (vaa, vab, vbb) = (hbb / det, -hab / det, haa / det);
    let slope = b / sd;
    let midpoint = mean - a * sd / b;
    let slope_se = vbb.sqrt() / sd;
    // d midpoint / d a = -sd / b, d midpoint / d b = a sd / b^2
    let (ga, gb) = (-sd / b, a * sd / (b * b));
    let mid_se = (ga * ga * vaa + 2.0 * ga * gb * vab + gb * gb * vbb).sqrt();
    Ok(LogisticFit {
        midpoint,
        slope,
        midpoint_ci: [midpoint - Z_95 * mid_se, midpoint + Z_95 * mid_se],
        slope_ci: [slope - Z_95 * slope_se, slope + Z_95 * slope_se],
        n,
        successes,
        log_likelihood: cur,
    })
}

/// `log(1 + e^t)` without overflow.
fn softplus(t: f64) -> f64 {
    if t > 0.0 {
        t + (-t).exp().ln_1p()
    } else {
        t.exp().ln_1p()
    }
}

/// Fits the reference's verdicts against the other teacher's masses as a
/// fraction of the demo's (`demo_mass_g` > 0), as `psps compare` pairs them;
/// samples whose mass is not finite are left out.
pub fn fit_mass_samples(
    samples: &[crate::agreement::MassSample],
    demo_mass_g: f64,
) -> Result<LogisticFit, FitError> {
    let xy: Vec<(f64, bool)> = samples
        .iter()
        .filter(|s| s.mass_g.is_finite())
        .map(|s| (s.mass_g / demo_mass_g, s.reference_success))
        .collect();
    fit_logistic(&xy)
}
