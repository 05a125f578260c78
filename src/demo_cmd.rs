//! `psps demo-2d`: draws a mouse-like demonstration for a feeding-2d scene
//! from a seed (the generator that made `assets/demos/feeding-2d.csv`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use psps_sim::feeding2d;

use crate::exit::{self, bad_input, internal};
use crate::scene::{self, Scene};

/// `psps demo-2d`'s flags.
#[derive(Debug, Clone, Args)]
pub struct DemoArgs {
    /// Scene: a name in scenes/ or a path to a feeding-2d scene file.
    #[arg(long, default_value = "feeding-2d", value_name = "NAME|PATH")]
    pub scene: String,

    /// Seed of the draw [default: the scene's `demo_generator.seed`, which made the bundled demo].
    #[arg(long, value_name = "SEED")]
    pub seed: Option<u64>,

    /// Where to write the demonstration (CSV `t,x,y`; s, px).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `psps demo-2d`.
pub fn execute(args: &DemoArgs) -> Result<u8> {
    exit::check_output_file("--out", &args.out)?;
    let loc = scene::locate(&args.scene)?;
    let Scene::Feeding2d(s) = scene::load(&loc)? else {
        return Err(bad_input(format!(
            "--scene {}: `psps demo-2d` needs a `kind = \"{}\"` scene",
            args.scene,
            feeding2d::KIND
        )));
    };
    let seed = args.seed.unwrap_or_else(|| s.generator.seed());
    let demo = feeding2d::generate_demo(&s, seed);
    demo.write_csv(&args.out)
        .map_err(|e| exit::write_failed("--out", &args.out, e))?;
    let report = s
        .world
        .check_trajectory(&demo)
        .map_err(|e| internal("checking the generated demo", e))?;
    println!(
        "wrote {} ({} waypoints, {:.3} s, seed {seed}): {}: {}",
        args.out.display(),
        demo.len(),
        demo.duration(),
        if report.success { "success" } else { "FAILURE" },
        report.reason
    );
    Ok(exit::OK)
}
