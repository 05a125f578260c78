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
    let demo = Trajectory::read(&args.demo)?;
    let w = psps::weights(demo.times(), &dcfg);
    let (cand, sm) = psps::candidate(&demo, args.delta, &w, args.smoother.into())
        .map_err(|e| internal(format!("smoothing {}", args.demo.display()), e))?;
    cand.write_csv(&args.out)
        .map_err(|e| internal(format!("writing {}", args.out.display()), e))?;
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
        SplineRoughness.cost(&demo),
        SplineRoughness.cost(&cand),
        FdRoughness.cost(&demo),
        FdRoughness.cost(&cand),
        args.out.display()
    );
    Ok(exit::OK)
}
