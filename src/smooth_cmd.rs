//! `psps smooth`: the inner step alone — the smoothest trajectory within
//! delta of a demonstration (`D <= delta² n`), written as CSV.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use psps::{Cost, FdRoughness, SplineRoughness, Trajectory};

use crate::exit::{self, bad_input, internal};
use crate::run::{flag_error, SmootherArg};

/// `psps smooth`'s flags.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct SmoothArgs {
    /// Demonstration file (CSV `t,<channels>` or .json).
    #[arg(long, value_name = "FILE")]
    pub demo: PathBuf,

    /// RMS deviation per waypoint allowed (the channels' unit, px or rad; finite, >= 0; 0 returns
    /// the demo).
    #[arg(long, value_name = "DELTA")]
    pub delta: f64,

    /// Inner-step minimizer.
    #[arg(long, value_enum, default_value_t = SmootherArg::Spline)]
    pub smoother: SmootherArg,

    /// Weight of the first and last waypoint in the distance D (> 0).
    #[arg(long, default_value_t = psps::distance::DEFAULT_ENDPOINT_WEIGHT, value_name = "W")]
    pub endpoint_weight: f64,

    /// Where to write the smoothed trajectory (CSV with the demo's header).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// The delta and endpoint weight of `psps smooth`, checked (bad input naming `--delta` or
/// `--endpoint-weight`); the distance weights' configuration.
pub fn check_args(delta: f64, endpoint_weight: f64) -> Result<psps::DistanceConfig> {
    if !(delta.is_finite() && delta >= 0.0) {
        return Err(bad_input(format!(
            "--delta: must be a finite number >= 0 (px or rad), got {delta}"
        )));
    }
    let dcfg = psps::DistanceConfig {
        endpoint_weight,
        ..psps::DistanceConfig::default()
    };
    dcfg.validate().map_err(flag_error)?;
    Ok(dcfg)
}

/// What `psps smooth` computes: the candidate and the smoother's result.
#[derive(Debug, Clone)]
pub struct Smoothing {
    /// The smoothest trajectory with `D <= delta² n` (the demo's times and names).
    pub candidate: Trajectory,
    /// The smoother's multiplier, distance D (unit²), activity and evaluations.
    pub smoothed: psps::Smoothed,
    /// The budget `delta² n` (unit²).
    pub budget: f64,
    /// The demo's spline roughness (unit²/s³) and finite-difference roughness (unit²/s⁴).
    pub demo_costs: [f64; 2],
    /// The candidate's spline and finite-difference roughness (unit²/s³, unit²/s⁴).
    pub candidate_costs: [f64; 2],
    /// Set when the smoother missed the budget ([`psps::Smoothed::budget_miss`]).
    pub budget_miss: Option<String>,
}

/// The inner step as `psps smooth` runs it, with its checks: `delta` (rad or px, finite, >= 0),
/// `endpoint_weight` (> 0), a demo whose roughness is finite (`source` names it in messages), a
/// finite result. The Python package's `smooth` calls this too.
pub fn smooth(
    demo: &Trajectory,
    source: &str,
    delta: f64,
    smoother: psps::SmootherKind,
    endpoint_weight: f64,
) -> Result<Smoothing> {
    let dcfg = check_args(delta, endpoint_weight)?;
    let demo_costs = [SplineRoughness.cost(demo), FdRoughness.cost(demo)];
    if demo_costs.iter().any(|c| !c.is_finite()) {
        let peak = demo
            .channels()
            .iter()
            .flatten()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        return Err(bad_input(format!(
            "{source}: the values are too large to smooth in double precision (largest |value| {peak:e}; \
             the roughness overflows to {:e}): rescale the channels",
            demo_costs[1]
        )));
    }
    // The one candidate factory, as run, precheck, sweep and scan make candidates.
    let factory = psps::CandidateFactory::new(smoother, dcfg)
        .map_err(|e| bad_input(format!("--endpoint-weight: {}", e.message)))?;
    let (cand, sm) = factory
        .candidate_with(demo, delta, &factory.weights(demo))
        .map_err(|e| internal(format!("smoothing {source}"), e))?;
    let budget = psps::budget(delta, demo.len());
    let cand_costs = [SplineRoughness.cost(&cand), FdRoughness.cost(&cand)];
    if !sm.distance.is_finite() || cand_costs.iter().any(|c| !c.is_finite()) {
        return Err(internal(
            format!("smoothing {source}"),
            anyhow::anyhow!(
                "the result is not finite (D = {}, roughness {:e}, fd roughness {:e}); nothing written",
                sm.distance,
                cand_costs[0],
                cand_costs[1]
            ),
        ));
    }
    Ok(Smoothing {
        candidate: cand,
        budget_miss: sm.budget_miss(budget),
        smoothed: sm,
        budget,
        demo_costs,
        candidate_costs: cand_costs,
    })
}

/// `psps smooth`.
pub fn execute(args: &SmoothArgs) -> Result<u8> {
    check_args(args.delta, args.endpoint_weight)?;
    exit::check_output_file("--out", &args.out)?;
    let demo = Trajectory::read(&args.demo)?;
    let source = args.demo.display().to_string();
    let s = smooth(
        &demo,
        &source,
        args.delta,
        args.smoother.into(),
        args.endpoint_weight,
    )?;
    if let Some(miss) = &s.budget_miss {
        eprintln!("psps smooth: warning: {miss}");
    }
    let (cand, sm, demo_costs, cand_costs) =
        (&s.candidate, &s.smoothed, s.demo_costs, s.candidate_costs);
    cand.write_csv(&args.out)
        .map_err(|e| exit::write_failed("--out", &args.out, e))?;
    println!(
        "{}: {} waypoints x {} channels, delta = {} -> D = {:.6e} (budget {:.6e}, {}), lambda = {:.6e}, {} evaluations",
        args.demo.display(),
        demo.len(),
        demo.dim(),
        args.delta,
        sm.distance,
        s.budget,
        if sm.active { "active" } else { "inactive: the straight line" },
        sm.lambda,
        sm.evaluations
    );
    println!(
        "  spline roughness {:.6e} -> {:.6e}, fd roughness {:.6e} -> {:.6e}; wrote {}",
        demo_costs[0],
        cand_costs[0],
        demo_costs[1],
        cand_costs[1],
        args.out.display()
    );
    Ok(exit::OK)
}
