//! `psps judge`: asks a scene's oracle about one trajectory. Exit code 0 if
//! it succeeds, 1 if it fails (see `exit`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use psps::Trajectory;
use psps_oracles::geometric::GeometricOracle;

use crate::exit::{self, bad_input, internal};
use crate::scene::{self, Scene};

/// `psps judge`'s flags.
#[derive(Debug, Clone, Args)]
pub struct JudgeArgs {
    /// Scene: a name in scenes/ or a path to a scene file.
    #[arg(long, default_value = "feeding-2d", value_name = "NAME|PATH")]
    pub scene: String,

    /// The trajectory to judge (CSV `t,<channels>` or .json).
    #[arg(long, value_name = "FILE")]
    pub trajectory: PathBuf,
}

/// `psps judge`.
pub fn execute(args: &JudgeArgs) -> Result<u8> {
    let loc = scene::locate(&args.scene)?;
    match scene::load(&loc)? {
        Scene::Feeding2d(s) => {
            let traj = Trajectory::read(&args.trajectory)?;
            let v = GeometricOracle::new(s.world.clone())
                .verdict(&traj)
                .map_err(|e| bad_input(format!("{}: {e}", args.trajectory.display())))?;
            println!(
                "{}: {}: {}",
                args.trajectory.display(),
                if v.success { "success" } else { "FAILURE" },
                v.reason
            );
            for (k, x) in &v.measurements {
                println!("  {k} = {x}");
            }
            Ok(if v.success { exit::OK } else { exit::FAILURE })
        }
        Scene::RiceServing { path, .. } => Err(internal(
            format!("--scene {}", path.display()),
            anyhow::anyhow!("judging rice-serving trajectories is not wired into this build yet"),
        )),
    }
}
