//! `psps judge`: asks a scene's oracle about one trajectory. Exit code 0 if
//! it succeeds, 1 if it fails (see `exit`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use psps::{Query, Teacher, Trajectory};

use crate::exit::{self, bad_input};
use crate::scene;
use crate::task::{Overrides, Task};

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

/// `psps judge`: the scene's task judges the trajectory with its oracle
/// (feeding-2d: the geometric oracle; rice-serving: the scale oracle on the
/// settled pile against the scene's demo, threshold 0.5).
pub fn execute(args: &JudgeArgs) -> Result<u8> {
    let loc = scene::locate(&args.scene)?;
    let scene = scene::load(&loc)?;
    let traj = Trajectory::read(&args.trajectory)?;
    let shown = args.trajectory.display().to_string();
    let task = Task::from_scene(
        &loc.name,
        scene,
        &Overrides::default(),
        psps::CandidateFactory::default(),
    )?;
    let v = match &task {
        Task::Feeding2d(t) => t
            .oracle()
            .verdict(&traj)
            .map_err(|e| bad_input(format!("{shown}: {e}")))?,
        Task::RiceServing(t) => {
            t.check_channels(&traj, &shown)?;
            let mut oracle = t.oracle()?;
            oracle
                .demo_mass_g(t.perturb_seed())
                .map_err(|e| bad_input(format!("{}: the demo: {e}", loc.path.display())))?;
            oracle
                .judge(&Query {
                    iteration: 0,
                    delta: 0.0,
                    candidate: &traj,
                    demo: t.demo(),
                })
                .map_err(|e| bad_input(format!("{shown}: {e}")))?
        }
    };
    println!(
        "{shown}: {}: {}",
        if v.success { "success" } else { "FAILURE" },
        v.reason
    );
    for (k, x) in &v.measurements {
        println!("  {k} = {x}");
    }
    Ok(if v.success { exit::OK } else { exit::FAILURE })
}
