//! `psps precheck`: the safety pre-check of a candidate trajectory before a
//! real-robot run (see `psps_oracles::precheck` for what each check does).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use psps::Trajectory;
use psps_oracles::precheck::{self, PrecheckLimits};

use crate::exit::{self, bad_input};

/// The long help of `psps precheck` (use it as the subcommand's
/// `long_about` in main.rs).
pub const LONG_ABOUT: &str = "\
Safety pre-check of a candidate trajectory before a real-robot run (no particles).

The trajectory (the candidate for --delta, or --traj FILE) is played through the natural cubic \
spline of its waypoints, as the rollout plays it, and checked over its whole duration: joint \
positions (URDF limits with --position-margin), joint velocities (URDF limits) and accelerations \
(--accel-limit), exactly on the spline; self-collision of the robot, collisions of the arm and \
spoon with the table/floor and with the bowls' walls and floors (--max-penetration; the rice \
itself is allowed), the spoon bowl centre's deviation from the demo at equal times \
(--max-tip-deviation) and its speed (--max-tip-speed), at samples dense enough that no point \
moves more than half the thinnest shape between two of them.

--find-max bisects delta between 0 and the straight-line limit and reports the largest delta \
whose candidate passes every check (to --resolution).

Output: one line per check (PASS/FAIL, worst value, its time, the limit), or a JSON report with \
--json.

Exit codes:
  0  safe: every check passes (--find-max: the search ran)
  1  unsafe: at least one check fails (--find-max: even the demo fails)
  2  bad input: a flag, the scene file, the URDF, the demo or the trajectory file";

/// `psps precheck`'s flags.
#[derive(Debug, Clone, Args)]
#[command(long_about = LONG_ABOUT, allow_negative_numbers = true)]
pub struct PrecheckArgs {
    /// Scene: a name in scenes/ or a path to a rice-serving scene file.
    #[arg(long, default_value = "rice-serving", value_name = "NAME|PATH")]
    pub scene: String,

    /// Check the PSPS candidate for this delta (rad).
    #[arg(long, value_name = "RAD", conflicts_with_all = ["traj", "find_max"])]
    pub delta: Option<f64>,

    /// Check this trajectory (CSV `t,<joints>` or .json).
    #[arg(long, value_name = "FILE", conflicts_with = "find_max")]
    pub traj: Option<PathBuf>,

    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,

    /// Distance kept from the URDF joint limits (rad).
    #[arg(long, value_name = "RAD", default_value_t = 0.0)]
    pub position_margin: f64,

    /// Largest joint acceleration (rad/s^2).
    #[arg(long, value_name = "RAD/S2", default_value_t = precheck::DEFAULT_ACCELERATION_LIMIT)]
    pub accel_limit: f64,

    /// Deepest allowed penetration into the table, floor or bowls (m).
    #[arg(long, value_name = "M", default_value_t = precheck::DEFAULT_MAX_PENETRATION)]
    pub max_penetration: f64,

    /// Largest distance of the spoon bowl centre from the demo's at the same time (cm).
    #[arg(long, value_name = "CM", default_value_t = precheck::DEFAULT_MAX_TIP_DEVIATION_CM)]
    pub max_tip_deviation: f64,

    /// Largest speed of the spoon bowl centre (m/s).
    #[arg(long, value_name = "M/S", default_value_t = precheck::DEFAULT_MAX_TIP_SPEED)]
    pub max_tip_speed: f64,

    /// Least sampling rate of the sampled checks (Hz).
    #[arg(long, value_name = "HZ", default_value_t = precheck::DEFAULT_SAMPLE_RATE_HZ)]
    pub sample_rate: f64,

    /// Report the largest delta whose candidate passes every check.
    #[arg(long)]
    pub find_max: bool,

    /// Resolution of --find-max (rad).
    #[arg(long, value_name = "RAD", default_value_t = precheck::DEFAULT_FIND_MAX_RESOLUTION, requires = "find_max")]
    pub resolution: f64,

    /// How the candidate of --delta (and of --find-max) is made: the same flags as `psps run`,
    /// so that the pre-check sees the candidate that run executes.
    #[command(flatten)]
    pub candidate: crate::run::CandidateArgs,

    /// Bring your own URDF (instead of the scene's).
    #[command(flatten)]
    pub urdf: crate::bridge::UrdfArgs,
}

impl PrecheckArgs {
    fn limits(&self) -> PrecheckLimits {
        PrecheckLimits {
            position_margin: self.position_margin,
            acceleration_limit: self.accel_limit,
            max_penetration: self.max_penetration,
            max_tip_deviation_cm: self.max_tip_deviation,
            max_tip_speed: self.max_tip_speed,
            sample_rate_hz: self.sample_rate,
            ..PrecheckLimits::default()
        }
    }
}

/// The `psps precheck` flag of a [`PrecheckLimits`] field.
fn limit_flag(field: &str) -> String {
    match field {
        "acceleration_limit" => "--accel-limit".into(),
        "max_tip_deviation_cm" => "--max-tip-deviation".into(),
        "sample_rate_hz" => "--sample-rate".into(),
        f => format!("--{}", f.replace('_', "-")),
    }
}

/// `psps precheck`: 0 safe, 1 unsafe; bad input is an error (exit 2).
pub fn execute(args: &PrecheckArgs) -> Result<u8> {
    if args.delta.is_none() && args.traj.is_none() && !args.find_max {
        return Err(bad_input(
            "psps precheck: give --delta D, --traj FILE or --find-max",
        ));
    }
    // The limits before any work, blamed on their flags (not on the scene).
    if let Err(precheck::PrecheckError::BadLimit { field, message }) = args.limits().validate() {
        return Err(bad_input(format!("{}: {message}", limit_flag(field))));
    }
    if !(args.resolution.is_finite() && args.resolution > 0.0) {
        return Err(bad_input(format!(
            "--resolution: must be a finite number > 0 (rad), got {}",
            args.resolution
        )));
    }
    let factory = args.candidate.factory()?;
    let (loc, task) = crate::run_rice::load_task(
        &args.scene,
        &args.urdf,
        &crate::run_rice::PhysicsArgs::default(),
        0,
        factory,
        "precheck",
    )?;
    if !args.json {
        println!(
            "psps precheck: scene {} with {} (robot `{}`)",
            loc.name,
            args.urdf.describe(),
            task.robot()?.name()
        );
    }
    let pc = task
        .prechecker(&args.limits())
        .map_err(|e| bad_input(format!("--scene {}: {e}", args.scene)))?;
    if args.find_max {
        let f = pc
            .find_max_delta(&factory, args.resolution)
            .map_err(|e| bad_input(e.to_string()))?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&f)?);
        } else {
            for p in &f.probes {
                let failed: Vec<&str> = p.failed.iter().map(|c| c.name()).collect();
                println!(
                    "delta {:.5} rad: {}{}",
                    p.delta,
                    if p.safe { "safe" } else { "UNSAFE" },
                    if failed.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", failed.join(", "))
                    }
                );
            }
            match (f.max_safe_delta, f.min_unsafe_delta) {
                (Some(lo), Some(hi)) => println!(
                    "largest safe delta: {lo:.5} rad (first unsafe {hi:.5} rad, resolution {} rad; straight line at {:.5} rad)",
                    f.resolution, f.line_delta
                ),
                (Some(lo), None) => println!(
                    "every delta is safe up to the straight-line limit {lo:.5} rad"
                ),
                _ => println!("the demo itself (delta 0) fails the pre-check"),
            }
        }
        return Ok(if f.max_safe_delta.is_some() {
            exit::OK
        } else {
            exit::FAILURE
        });
    }
    let cand = match (&args.traj, args.delta) {
        (Some(path), _) => Trajectory::read(path)?,
        (None, Some(d)) => task
            .candidate(d)
            .map_err(|e| bad_input(format!("--delta {d}: {e}")))?,
        (None, None) => {
            return Err(bad_input(
                "psps precheck: give --delta D, --traj FILE or --find-max",
            ))
        }
    };
    let r = pc.check(&cand).map_err(|e| bad_input(e.to_string()))?;
    if args.json {
        println!("{}", r.to_json_string());
    } else {
        for l in r.lines() {
            println!("{l}");
        }
    }
    Ok(if r.safe { exit::OK } else { exit::FAILURE })
}

#[cfg(test)]
mod tests {
    use clap::{Args, Command};

    use super::*;

    #[test]
    fn help_documents_the_exit_codes() {
        let mut cmd = PrecheckArgs::augment_args(Command::new("precheck"));
        let help = cmd.render_long_help().to_string();
        assert!(help.contains("0  safe"), "{help}");
        assert!(help.contains("1  unsafe"));
        assert!(help.contains("2  bad input"));
        assert_eq!((exit::OK, exit::FAILURE, exit::BAD_INPUT), (0, 1, 2));
    }
}
