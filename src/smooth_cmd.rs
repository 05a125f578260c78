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

/// `psps smooth`.
pub fn execute(args: &SmoothArgs) -> Result<u8> {
    if !(args.delta.is_finite() && args.delta >= 0.0) {
        return Err(bad_input(format!(
            "--delta: must be a finite number >= 0 (px or rad), got {}",
            args.delta
        )));
    }
    let dcfg = psps::DistanceConfig {
        endpoint_weight: args.endpoint_weight,
        ..psps::DistanceConfig::default()
    };
    dcfg.validate().map_err(flag_error)?;
    exit::check_output_file("--out", &args.out)?;
    let demo = Trajectory::read(&args.demo)?;
    let demo_costs = [SplineRoughness.cost(&demo), FdRoughness.cost(&demo)];
    if demo_costs.iter().any(|c| !c.is_finite()) {
        let peak = demo
            .channels()
            .iter()
            .flatten()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        return Err(bad_input(format!(
            "{}: the values are too large to smooth in double precision (largest |value| {peak:e}; \
             the roughness overflows to {:e}): rescale the channels",
            args.demo.display(),
            demo_costs[1]
        )));
    }
    let w = psps::weights(demo.times(), &dcfg);
    let (cand, sm) = psps::candidate(&demo, args.delta, &w, args.smoother.into())
        .map_err(|e| internal(format!("smoothing {}", args.demo.display()), e))?;
    if let Some(miss) = sm.budget_miss(psps::budget(args.delta, demo.len())) {
        eprintln!("psps smooth: warning: {miss}");
    }
    let cand_costs = [SplineRoughness.cost(&cand), FdRoughness.cost(&cand)];
    if !sm.distance.is_finite() || cand_costs.iter().any(|c| !c.is_finite()) {
        return Err(internal(
            format!("smoothing {}", args.demo.display()),
            anyhow::anyhow!(
                "the result is not finite (D = {}, roughness {:e}, fd roughness {:e}); nothing written",
                sm.distance,
                cand_costs[0],
                cand_costs[1]
            ),
        ));
    }
    cand.write_csv(&args.out)
        .map_err(|e| exit::write_failed("--out", &args.out, e))?;
    println!(
        "{}: {} waypoints x {} channels, delta = {} -> D = {:.6e} (budget {:.6e}, {}), lambda = {:.6e}, {} evaluations",
        args.demo.display(),
        demo.len(),
        demo.dim(),
        args.delta,
        sm.distance,
        psps::budget(args.delta, demo.len()),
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
