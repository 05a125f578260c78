//! [`Prechecker::find_max_delta`]: the largest safe delta, by bisection.

use std::time::Instant;

use super::checker::Prechecker;
use super::error::PrecheckError;
use super::report::{DeltaProbe, FindMaxReport};

impl Prechecker {
    /// The largest delta (rad) whose candidate passes every check, by
    /// bisection between 0 (the demo) and the straight-line limit, to
    /// `resolution` (rad). Assumes that safety is lost once as delta grows
    /// (the candidates move away from the demo continuously); the probes
    /// are listed so that a researcher can see it. The candidates come from
    /// `factory`, the one the run uses (its smoother and distance weights),
    /// with the base weights.
    pub fn find_max_delta(
        &self,
        factory: &psps::CandidateFactory,
        resolution: f64,
    ) -> Result<FindMaxReport, PrecheckError> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(PrecheckError::BadLimit {
                field: "resolution",
                message: format!("must be a finite number > 0 (rad), got {resolution}"),
            });
        }
        let start = Instant::now();
        let candidate_error = |delta: f64, e: psps::SearchError| PrecheckError::Candidate {
            delta,
            message: e.to_string(),
        };
        let line = factory
            .line_delta(self.demo())
            .map_err(|e| candidate_error(f64::INFINITY, e))?;
        let mut probes = Vec::new();
        let probe = |delta: f64, probes: &mut Vec<DeltaProbe>| -> Result<bool, PrecheckError> {
            let cand = factory
                .candidate(self.demo(), delta)
                .map_err(|e| candidate_error(delta, e))?;
            let (safe, failed) = self.is_safe(&cand)?;
            probes.push(DeltaProbe {
                delta,
                safe,
                failed,
            });
            Ok(safe)
        };
        let done = |max_safe, min_unsafe, probes| FindMaxReport {
            max_safe_delta: max_safe,
            min_unsafe_delta: min_unsafe,
            resolution,
            line_delta: line,
            probes,
            elapsed_s: start.elapsed().as_secs_f64(),
        };
        if !probe(0.0, &mut probes)? {
            return Ok(done(None, Some(0.0), probes));
        }
        if probe(line, &mut probes)? {
            return Ok(done(Some(line), None, probes));
        }
        let (mut lo, mut hi) = (0.0, line);
        while hi - lo > resolution {
            let mid = 0.5 * (lo + hi);
            if probe(mid, &mut probes)? {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(done(Some(lo), Some(hi), probes))
    }
}
