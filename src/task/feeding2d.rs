//! The feeding-2d task: the paper's 2D world, a demonstration (the scene's
//! file, `--demo`, or drawn from the scene's generator), the geometric oracle.

use std::path::PathBuf;

use psps::{CandidateFactory, Trajectory};
use psps_oracles::geometric::GeometricOracle;
use psps_oracles::provenance::Provenance;
use psps_sim::feeding2d::{self, Scene2d, World2d};

use super::error::TaskError;
use super::setup::{absolute, file_hash, DemoSource, Overrides, TaskBase};

/// The feeding-2d task (units: px, s).
pub struct Feeding2dTask {
    base: TaskBase,
    scene: Scene2d,
}

impl std::ops::Deref for Feeding2dTask {
    type Target = TaskBase;

    /// The name, scene file, demo, factory and provenance every task has.
    fn deref(&self) -> &TaskBase {
        &self.base
    }
}

impl Feeding2dTask {
    /// Builds the task; the rice-serving overrides (URDF, physics, food) are refused.
    pub(super) fn load(
        name: &str,
        scene: Scene2d,
        o: &Overrides,
        factory: CandidateFactory,
    ) -> Result<Self, TaskError> {
        if o.urdf.is_some() {
            return Err(TaskError::Input(format!(
                "--urdf: the 2D scene {name} has no robot; --urdf is for rice-serving"
            )));
        }
        if o.physics.is_some() || o.physics_rate_hz.is_some() || o.solver_iterations.is_some() {
            return Err(TaskError::Input(format!(
                "--physics-rate / --solver-iterations: the 2D scene {name} has no physics; they are for rice-serving"
            )));
        }
        if o.food.is_some() {
            return Err(TaskError::Input(
                "--food: only rice-serving scenes have food presets".into(),
            ));
        }
        let scene_file = PathBuf::from(&scene.source);
        let (demo, demo_source, demo_file) = if let Some(seed) = o.demo_seed {
            (
                feeding2d::generate_demo(&scene, seed),
                DemoSource::Generated { seed },
                None,
            )
        } else {
            let path = match (&o.demo, &scene.demo) {
                (Some(p), _) => p.clone(),
                (None, Some(p)) => p.clone(),
                (None, None) => {
                    return Err(TaskError::Input(format!(
                    "{}: the scene has no `demo`; give one with --demo FILE or --demo-seed SEED",
                    scene.source
                )))
                }
            };
            let demo = Trajectory::read(&path).map_err(|e| TaskError::input(&e))?;
            let shown = path.display().to_string();
            (
                demo,
                DemoSource::File { path: shown },
                Some(absolute(&path)),
            )
        };
        World2d::xy(&demo)
            .map_err(|e| TaskError::Input(format!("{}: {e}", demo_source.describe())))?;
        let provenance = Provenance {
            kind: feeding2d::KIND.into(),
            scene_file: absolute(&scene_file),
            scene_hash: file_hash(&scene_file, "the scene file")?,
            demo_file,
            demo_given: o.demo.is_some() && o.demo_seed.is_none(),
            demo_seed: o.demo_seed,
            demo_hash: demo.content_hash(),
            urdf_file: None,
            urdf_hash: None,
            urdf_given: false,
            physics: None,
            food: None,
            food_preset: None,
            threshold: None,
            pile_seed: None,
        };
        Ok(Self {
            base: TaskBase {
                name: name.to_string(),
                scene_file,
                demo,
                demo_source,
                factory,
                provenance,
            },
            scene,
        })
    }

    /// The parsed scene (world, bundled demo, generator, delta0 in px).
    pub fn scene(&self) -> &Scene2d {
        &self.scene
    }

    /// The world: map, table, bowls, regions (px).
    pub fn world(&self) -> &World2d {
        &self.scene.world
    }

    /// The task's geometric oracle (success: the path enters the rice, then
    /// the target, and never crosses the table or a bowl wall).
    pub fn oracle(&self) -> GeometricOracle {
        GeometricOracle::new(self.scene.world.clone())
    }
}
