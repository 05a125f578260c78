//! The rice-serving task: Pepper (the scene's URDF or the user's) holding a
//! spoon in rapier3d, each pile settled once and shared, the scale oracle.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use psps::{CandidateFactory, Trajectory};
use psps_oracles::precheck::{PrecheckLimits, Prechecker};
use psps_oracles::provenance::Provenance;
use psps_oracles::scale::{ScaleConfig, ScaleOracle};
use psps_sim::rice::{RiceScene, SceneConfig, SettledScene};
use psps_sim::robot::RobotModel;

use super::error::TaskError;
use super::setup::{absolute, file_hash, scene_hash, DemoSource, Overrides, TaskBase};
use crate::exit::bad_input;
use crate::scene::{Located, Scene};

/// The oracle's default success threshold: half the demo's mass (the paper's).
pub const DEFAULT_THRESHOLD: f64 = 0.5;

/// The rice-serving scene a `--scene` value names, read by the one scene
/// reader ([`crate::scene::load`]) and not yet built: for commands that need
/// only its configuration (food presets, physics; `psps calibrate`) or build
/// the task from it ([`crate::run_rice::load_task`]). A 2D scene is bad input
/// naming `psps COMMAND` and the field `kind`.
pub fn rice_scene(scene_arg: &str, command: &str) -> anyhow::Result<(Located, SceneConfig)> {
    let loc = crate::scene::locate(scene_arg)?;
    match crate::scene::load(&loc)? {
        Scene::RiceServing { config, .. } => Ok((loc, *config)),
        Scene::Feeding2d(_) => Err(bad_input(format!(
            "--scene {scene_arg}: `psps {command}` needs a rice-serving scene (kind = \"rice-serving\", \
             e.g. --scene rice-serving); {} is a `feeding-2d` scene (field `kind`)",
            loc.path.display()
        ))),
    }
}

/// `threshold` if it is a fraction in (0, 1], else bad input naming `--threshold`.
fn check_threshold(threshold: f64) -> Result<f64, TaskError> {
    if threshold > 0.0 && threshold <= 1.0 {
        Ok(threshold)
    } else {
        Err(TaskError::Input(format!(
            "--threshold: expected a fraction in (0, 1], found {threshold}"
        )))
    }
}

/// The settled pile every rollout of the task starts from.
#[derive(Clone)]
pub struct Pile {
    /// The snapshot (grains at rest in the source container).
    pub settled: SettledScene,
    /// Wall time the settling took (s).
    pub wall_time_s: f64,
}

/// The rice-serving task (units: rad, s, m, g).
#[derive(Clone)]
pub struct RiceTask {
    base: TaskBase,
    scene: RiceScene,
    urdf: PathBuf,
    threshold: f64,
    seed: u64,
    /// Settled on first use, then shared by every clone ([`RiceTask::with_seed`]).
    pile: Arc<Mutex<Option<Pile>>>,
}

impl std::ops::Deref for RiceTask {
    type Target = TaskBase;

    /// The name, scene file, demo, factory and provenance every task has.
    fn deref(&self) -> &TaskBase {
        &self.base
    }
}

impl RiceTask {
    /// Builds the task named `name` from the configuration of the scene file
    /// `path` (read by [`rice_scene`] or [`crate::scene::load`]) and the
    /// overrides, candidates made by `factory`; errors name the file, field
    /// or flag.
    pub fn from_config(
        name: &str,
        path: &Path,
        mut config: SceneConfig,
        o: &Overrides,
        factory: CandidateFactory,
    ) -> Result<Self, TaskError> {
        super::setup::check_factory(&factory)?;
        if o.demo_seed.is_some() {
            return Err(TaskError::Input(
                "--demo-seed: only feeding-2d draws demonstrations; give rice-serving a --demo FILE"
                    .into(),
            ));
        }
        let threshold = check_threshold(o.threshold.unwrap_or(DEFAULT_THRESHOLD))?;
        if let Some(p) = &o.physics {
            config.physics = p.clone();
        }
        if let Some(r) = o.physics_rate_hz {
            config.physics.rate_hz = r;
        }
        if let Some(n) = o.solver_iterations {
            config.physics.solver_iterations = n;
        }
        if let Some(f) = &o.food {
            config.set_food(f);
        }
        let flagged = o.physics_rate_hz.is_some() || o.solver_iterations.is_some();
        let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let urdf = match &o.urdf {
            Some(u) => u.path.clone(),
            None => base.join(&config.urdf),
        };
        let scene_demo = base.join(&config.demo);
        let scene = RiceScene::from_config_with_robot(
            config,
            path,
            o.urdf.as_ref().map(|u| u.model.clone()),
        )
        .map_err(|e| {
            TaskError::Input(if flagged {
                format!("{e} (with --physics-rate / --solver-iterations applied)")
            } else {
                e.to_string()
            })
        })?;
        let (demo, demo_file) = match &o.demo {
            Some(p) => (
                Trajectory::read(p).map_err(|e| TaskError::input(&e))?,
                p.clone(),
            ),
            None => {
                let d = scene.demo().cloned().ok_or_else(|| {
                    TaskError::Input(format!(
                        "{}: the scene has no `demo`; give one with --demo FILE",
                        path.display()
                    ))
                })?;
                (d, scene_demo)
            }
        };
        let seed = o.seed.unwrap_or(0);
        let c = scene.config();
        let provenance = Provenance {
            kind: crate::scene::RICE_SERVING.into(),
            scene_file: absolute(path),
            scene_hash: scene_hash(path, c.extends.as_deref())?,
            demo_file: Some(absolute(&demo_file)),
            demo_given: o.demo.is_some(),
            demo_seed: None,
            demo_hash: demo.content_hash(),
            urdf_file: Some(absolute(&urdf)),
            urdf_hash: Some(file_hash(&urdf, "the URDF")?),
            urdf_given: o.urdf.is_some(),
            physics: Some(c.physics.clone()),
            food: Some(c.food.clone()),
            food_preset: Some(c.food().clone()),
            threshold: Some(threshold),
            pile_seed: Some(seed),
        };
        Ok(Self {
            base: TaskBase {
                name: name.to_string(),
                scene_file: path.to_path_buf(),
                demo,
                demo_source: DemoSource::File {
                    path: demo_file.display().to_string(),
                },
                factory,
                provenance,
            },
            scene,
            urdf,
            threshold,
            seed,
            pile: Arc::new(Mutex::new(None)),
        })
    }

    /// The same task with another pile seed (0: the scene's settled pile),
    /// sharing the settled piles (settling is the expensive part).
    pub fn with_seed(&self, seed: u64) -> Self {
        let mut t = self.clone();
        t.seed = seed;
        t.base.provenance.pile_seed = Some(seed);
        t
    }

    /// The same task with another success threshold (a fraction of the
    /// demo's mass in (0, 1]), sharing the settled pile.
    pub fn with_threshold(&self, threshold: f64) -> Result<Self, TaskError> {
        let mut t = self.clone();
        t.threshold = check_threshold(threshold)?;
        t.base.provenance.threshold = Some(threshold);
        Ok(t)
    }

    /// The scene with the overrides applied (geometry in m, the robot, the physics).
    pub fn scene(&self) -> &RiceScene {
        &self.scene
    }

    /// Its configuration.
    pub fn config(&self) -> &SceneConfig {
        self.scene.config()
    }

    /// The robot model the rollouts use (the scene's URDF or `--urdf`).
    pub fn robot(&self) -> Result<&RobotModel, TaskError> {
        self.scene.robot_model().ok_or_else(|| TaskError::Internal {
            context: "the robot".into(),
            message: "the scene has no robot".into(),
        })
    }

    /// The URDF file the robot came from, as given.
    pub fn urdf_file(&self) -> &Path {
        &self.urdf
    }

    /// The oracle's success threshold: a fraction of the demo's mass, in (0, 1].
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// The pile seed (0: the scene's settled pile; K: pile K, poured from
    /// seed K or pile 0 perturbed, as the scene's `settle.seeds` says).
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The pile seed of the oracle's rollouts (`None` for seed 0: the settled
    /// pile itself; see `RolloutOptions::perturb_seed`).
    pub fn perturb_seed(&self) -> Option<u64> {
        (self.seed != 0).then_some(self.seed)
    }

    /// The pre-check of this task's robot, spoon and static geometry, with the
    /// demonstration as the reference.
    /// A limit out of range or a robot without the spoon's frames is an input error.
    pub fn prechecker(&self, limits: &PrecheckLimits) -> Result<Prechecker, TaskError> {
        Prechecker::new(self.robot()?, self.scene.geometry(), self.demo(), limits)
            .map_err(|e| TaskError::input(&e))
    }

    /// The settled pile (pile seed 0), settled on the first call and shared
    /// with every clone of the task; the piles of other seeds are poured from
    /// it on their first rollout, and shared too.
    pub fn pile(&self) -> Result<Pile, TaskError> {
        let mut slot = self.pile.lock().map_err(|_| TaskError::Internal {
            context: "the settled pile".into(),
            message: "another thread panicked while settling it".into(),
        })?;
        if let Some(p) = slot.as_ref() {
            return Ok(p.clone());
        }
        let t = Instant::now();
        let settled = self.scene.settle(0);
        let pile = Pile {
            settled,
            wall_time_s: t.elapsed().as_secs_f64(),
        };
        *slot = Some(pile.clone());
        Ok(pile)
    }

    /// The scale oracle on the settled pile: success iff the target bowl
    /// holds at least [`Self::threshold`] x the demo's mass, the rollouts
    /// on the pile of [`Self::perturb_seed`]. The demonstration is weighed on
    /// the first judgement (or [`ScaleOracle::demo_mass_g`]).
    pub fn oracle<'a>(&self) -> Result<ScaleOracle<'a>, TaskError> {
        self.oracle_on(self.pile()?.settled)
    }

    /// [`Self::oracle`] on a pile already in hand (from [`Self::pile`]).
    pub fn oracle_on<'a>(&self, settled: SettledScene) -> Result<ScaleOracle<'a>, TaskError> {
        ScaleOracle::with_settled(
            settled,
            self.demo().clone(),
            ScaleConfig {
                threshold: self.threshold,
                pile_seed: 0,
                perturb_seed: self.perturb_seed(),
            },
        )
        .map_err(|e| TaskError::input(&e))
    }
}
