//! `psps eval`: one rollout of a trajectory in the rice-serving scene, and
//! its record's summary (text, or JSON with `--json`); `--rerun FILE.rrd`
//! writes the rollout for the viewer.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use psps::Trajectory;
use psps_sim::rice::RolloutOptions;

use crate::exit::{bad_input, internal};
use crate::recorder::RerunTarget;

/// `psps eval`'s flags.
#[derive(Debug, Clone, Args)]
pub struct EvalArgs {
    /// A rice-serving scene: a name in scenes/ or a path.
    #[arg(long, default_value = "rice-serving", value_name = "NAME|PATH")]
    pub scene: String,
    /// The joint trajectory (CSV `t,<joints>` or .json) [default: the scene's demonstration].
    #[arg(long, value_name = "FILE")]
    pub traj: Option<PathBuf>,
    /// Pile seed: 0 = the scene's settled pile, K = pile K (poured from seed K, or pile 0
    /// perturbed: the scene's `settle.seeds`).
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Print the summary as JSON (target_mass_g, spoon_mass_g, source_mass_g, spilled_mass_g,
    /// total_mass_g, lost_particles, sim_time_s, wall_time_s, valid, ...).
    #[arg(long)]
    pub json: bool,
    /// Write the rollout to this rerun file.
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
    /// Bring your own URDF (instead of the scene's).
    #[command(flatten)]
    pub urdf: crate::bridge::UrdfArgs,

    #[command(flatten)]
    pub physics: crate::run_rice::PhysicsArgs,
}

/// Runs `psps eval`: exit 0 when the rollout is valid, 1 when it is not (blow-up, grains flying off).
pub fn execute(args: &EvalArgs) -> Result<u8> {
    if let Some(p) = &args.rerun {
        crate::exit::check_output_file("--rerun", p)?;
    }
    let (loc, task) = crate::run_rice::load_task(
        &args.scene,
        &args.urdf,
        &args.physics,
        args.seed,
        psps::CandidateFactory::default(),
        "eval",
    )?;
    let traj = match &args.traj {
        Some(p) => Trajectory::read(p)?,
        None => task.demo().clone(),
    };
    let shown = args.traj.as_ref().map_or_else(
        || "the scene's demo".to_string(),
        |p| p.display().to_string(),
    );
    // Said, not refused: eval is where one looks at what such a trajectory does.
    let warnings = match (&args.traj, task.scene().robot_model()) {
        (Some(_), Some(model)) => {
            let limits = crate::bridge::import::model_limits(model, &args.urdf.describe());
            crate::bridge::export::robot_problems(&traj, &shown, &limits).0
        }
        _ => Vec::new(),
    };
    for w in &warnings {
        eprintln!("psps eval: warning: {w}");
    }
    let settled = task.pile()?.settled;
    let target = args
        .rerun
        .clone()
        .map_or(RerunTarget::Off, RerunTarget::File);
    let rec = crate::recorder::open(&target, "psps_eval")?;
    let opts = RolloutOptions {
        attempt: "eval".into(),
        perturb_seed: task.perturb_seed(),
        ..RolloutOptions::default()
    };
    let mut observer = rec.rollout_observer();
    let record = psps_sim::rice::rollout_observed(&settled, &traj, &opts, observer.as_mut())
        .map_err(|e| bad_input(format!("{shown}: {e}")))?;
    drop(observer);
    rec.close()?;
    let s = record.summary();
    if args.json {
        let mut json =
            serde_json::to_value(&s).map_err(|e| internal("serializing the summary", e))?;
        json["input_warnings"] = serde_json::json!(warnings);
        let text = serde_json::to_string_pretty(&json)
            .map_err(|e| internal("serializing the summary", e))?;
        println!("{text}");
    } else {
        println!(
            "psps eval: {} on {} with {} (seed {})",
            shown,
            loc.name,
            args.urdf.describe(),
            args.seed
        );
        println!(
            "  target {:.2} g (scale {:.2} g), spoon {:.2} g, source {:.2} g, spilled {:.2} g, lost {} grains; total {:.2} g",
            s.target_mass_g, s.scale_target_g, s.spoon_mass_g, s.source_mass_g, s.spilled_mass_g, s.lost_particles, s.total_mass_g
        );
        println!(
            "  {:.2} s simulated in {:.2} s wall ({:.1}x realtime); settled {}; joint-limit excursions {}; {}",
            s.sim_time_s,
            s.wall_time_s,
            s.sim_time_s / s.wall_time_s.max(1e-9),
            s.settled,
            s.joint_limit_flags,
            if s.valid {
                "valid".to_string()
            } else {
                format!("INVALID: {}", s.invalid_reason.clone().unwrap_or_default())
            }
        );
    }
    Ok(if s.valid {
        crate::exit::OK
    } else {
        crate::exit::FAILURE
    })
}
