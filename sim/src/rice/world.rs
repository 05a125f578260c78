//! Building the rapier world from a scene, pouring and settling the grains
//! once, and the settled snapshot every rollout starts from.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::na::{Isometry3, Point3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;
use serde::Serialize;

use super::config::{grain_mass_g, Pour, SceneConfig, SceneError};
use super::geometry::{Piece, SceneGeometry, StaticPart};
use super::particles::{GrainMaker, Grains, TAG_STATIC};
use super::regions::Classifier;
use crate::convert;

/// A loaded rice-serving scene: configuration, geometry, robot model and
/// demonstration. Cheap to share; settle it once per seed.
#[derive(Clone)]
pub struct RiceScene {
    pub(crate) inner: Arc<SceneShared>,
}

pub(crate) struct SceneShared {
    pub cfg: SceneConfig,
    pub file: PathBuf,
    pub geom: SceneGeometry,
    pub classifier: Classifier,
    pub robot: Option<super::robot_driver::RobotBinding>,
    pub demo: Option<psps::Trajectory>,
}

/// The rapier state that a snapshot holds (everything but the pipelines'
/// scratch buffers).
#[derive(Clone)]
pub(crate) struct WorldState {
    pub bodies: RigidBodySet,
    pub colliders: ColliderSet,
    pub islands: IslandManager,
    pub broad_phase: BroadPhaseBvh,
    pub narrow_phase: NarrowPhase,
    pub impulse_joints: ImpulseJointSet,
    pub multibody_joints: MultibodyJointSet,
    pub soft_bodies: SoftBodySet,
}

impl WorldState {
    fn take(w: &PhysicsWorld) -> Self {
        WorldState {
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            soft_bodies: w.soft_bodies.clone(),
        }
    }
}

/// How the initial pour went.
#[derive(Debug, Clone, Serialize)]
pub struct SettleReport {
    /// Seed of the pour (grid jitter).
    pub seed: u64,
    /// Simulated pouring time (s).
    pub sim_time_s: f64,
    /// Wall time of the pour (s).
    pub wall_time_s: f64,
    /// Whether every grain fell asleep before the cap.
    pub settled: bool,
    /// Speed of the fastest grain at the end (m/s).
    pub max_speed: f64,
    /// Height of the pile's surface (m): the mean height of the top 10% of
    /// the grains' tops.
    pub surface_z: f64,
    /// Height of the highest grain top (m).
    pub top_z: f64,
    /// Grains poured.
    pub particles: usize,
    /// Fill (solid) fraction of the pile's core: grain volume over volume in
    /// a cylinder of 0.7 x the container's apothem, from two radii above its
    /// floor to three radii below `surface_z` (grains counted by centre);
    /// `None` when the pile is too shallow for such a core.
    pub fill_fraction: Option<f64>,
}

/// The settled pile: a snapshot that each rollout restores (cloning it is
/// far cheaper than settling again).
#[derive(Clone)]
pub struct SettledScene {
    pub(crate) scene: RiceScene,
    pub(crate) state: WorldState,
    pub(crate) grains: Grains,
    pub(crate) statics: Vec<(ColliderHandle, StaticPart)>,
    /// How the pour went.
    pub report: SettleReport,
    /// The piles of other seeds ([`SettledScene::with_seed`]), poured on
    /// first use and shared by every clone.
    others: Arc<Mutex<BTreeMap<u64, Arc<OnceLock<SettledScene>>>>>,
}

impl RiceScene {
    /// Loads a scene file, its URDF and its demonstration (paths relative to
    /// the scene file's folder).
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        let cfg = SceneConfig::from_file(path)?;
        Self::from_config(cfg, path)
    }

    /// Builds a scene from a validated configuration; `file` is where it came
    /// from (relative paths resolve against its folder).
    pub fn from_config(cfg: SceneConfig, file: &Path) -> Result<Self, SceneError> {
        Self::from_config_with_robot(cfg, file, None)
    }

    /// [`Self::from_config`] with a given robot model instead of the scene's
    /// `urdf` field (`None`: the scene's URDF, read from its file), e.g. a
    /// user's URDF with its meshes resolved (`--urdf`). The model needs a
    /// `spoon_mount` link; its mesh collision shapes become convex hulls.
    pub fn from_config_with_robot(
        cfg: SceneConfig,
        file: &Path,
        robot: Option<crate::robot::RobotModel>,
    ) -> Result<Self, SceneError> {
        cfg.validate(file)?;
        let base = file.parent().map(Path::to_path_buf).unwrap_or_default();
        let robot =
            match robot {
                // the message names the model's URDF, not the scene's `urdf` field
                Some(model) => super::robot_driver::RobotBinding::new(model).map_err(|message| {
                    SceneError::Parse {
                        file: file.to_path_buf(),
                        message: format!("the given robot model: {message}"),
                    }
                }),
                None => super::robot_driver::RobotBinding::load(&base.join(&cfg.urdf)).map_err(
                    |message| SceneError::Robot {
                        file: file.to_path_buf(),
                        message,
                    },
                ),
            }?;
        if let Some(b) = robot.bowl_offset() {
            let c = cfg.spoon.bowl_center;
            let d = ((b[0] - c[0]).powi(2) + (b[1] - c[1]).powi(2) + (b[2] - c[2]).powi(2)).sqrt();
            if d > 0.002 {
                return Err(SceneError::Invalid {
                    file: file.to_path_buf(),
                    field: "spoon.bowl_center".into(),
                    message: format!(
                        "{c:?} m, but the URDF {} puts `spoon_bowl` at {b:?} m in `spoon_mount`: make them agree",
                        robot.model().source_name()
                    ),
                });
            }
        }
        let demo_path = base.join(&cfg.demo);
        let demo = psps::Trajectory::read(&demo_path).map_err(|e| SceneError::Demo {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        Ok(Self::build(cfg, file, Some(robot), Some(demo)))
    }

    /// A scene without robot or demonstration (for spoon-only rollouts along
    /// a pose path); the `urdf` and `demo` fields are not read.
    pub fn spoon_only(cfg: SceneConfig, file: &Path) -> Result<Self, SceneError> {
        cfg.validate(file)?;
        Ok(Self::build(cfg, file, None, None))
    }

    fn build(
        cfg: SceneConfig,
        file: &Path,
        robot: Option<super::robot_driver::RobotBinding>,
        demo: Option<psps::Trajectory>,
    ) -> Self {
        let geom = SceneGeometry::build(&cfg);
        let classifier = Classifier::new(&geom, cfg.food().radius, &cfg.bounds);
        RiceScene {
            inner: Arc::new(SceneShared {
                cfg,
                file: file.to_path_buf(),
                geom,
                classifier,
                robot,
                demo,
            }),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &SceneConfig {
        &self.inner.cfg
    }

    /// The scene file.
    pub fn file(&self) -> &Path {
        &self.inner.file
    }

    /// The geometry (m).
    pub fn geometry(&self) -> &SceneGeometry {
        &self.inner.geom
    }

    /// The demonstration, if the scene has one.
    pub fn demo(&self) -> Option<&psps::Trajectory> {
        self.inner.demo.as_ref()
    }

    /// Whether the scene has a robot model.
    pub fn has_robot(&self) -> bool {
        self.inner.robot.is_some()
    }

    /// The robot model the rollouts use (the scene's URDF, or the model given
    /// to [`Self::from_config_with_robot`]); `None` for a spoon-only scene.
    pub fn robot_model(&self) -> Option<&crate::robot::RobotModel> {
        self.inner.robot.as_ref().map(|r| r.model())
    }

    /// Mass of one grain (g).
    pub fn grain_mass_g(&self) -> f64 {
        grain_mass_g(self.inner.cfg.food())
    }

    /// Total grain mass (g).
    pub fn total_mass_g(&self) -> f64 {
        self.inner.cfg.total_mass_g()
    }

    pub(crate) fn new_world(&self) -> PhysicsWorld {
        let cfg = &self.inner.cfg;
        let mut w = PhysicsWorld::new();
        w.gravity = Vector::new(0.0, 0.0, -cfg.physics.gravity as f32);
        let ip = &mut w.integration_parameters;
        ip.dt = (1.0 / cfg.physics.rate_hz) as f32;
        ip.length_unit = cfg.physics.length_unit as f32;
        ip.num_solver_iterations = cfg.physics.solver_iterations;
        ip.num_internal_stabilization_iterations = cfg.physics.stabilization_iterations;
        ip.normalized_prediction_distance = cfg.physics.prediction_distance as f32;
        let p = &cfg.physics;
        if p.contact_natural_frequency.is_some() || p.contact_damping_ratio.is_some() {
            let (dyn0, st0) = (ip.contact_softness, ip.static_contact_softness);
            let f = p.contact_natural_frequency.map(|f| f as f32);
            let z = p.contact_damping_ratio.map(|z| z as f32);
            ip.contact_softness = SpringCoefficients::new(
                f.unwrap_or(dyn0.natural_frequency),
                z.unwrap_or(dyn0.damping_ratio),
            );
            ip.static_contact_softness = SpringCoefficients::new(
                f.map_or(st0.natural_frequency, |f| 2.0 * f),
                z.unwrap_or(st0.damping_ratio),
            );
        }
        w
    }

    /// Pours the grains into the source container on a jittered grid (the
    /// jitter drawn from `seed`) and steps until they sleep (or the pour
    /// cap). The result is the starting state of every rollout; cache it.
    pub fn settle(&self, seed: u64) -> SettledScene {
        let start = Instant::now();
        let cfg = &self.inner.cfg;
        let geom = &self.inner.geom;
        let food = cfg.food();
        let mut w = self.new_world();
        let mut statics = Vec::new();
        let friction = food.friction as f32;
        let parts: [(&[Piece], StaticPart); 4] = [
            (&geom.floor, StaticPart::Floor),
            (&geom.table.pieces, StaticPart::Table),
            (&geom.source.pieces, StaticPart::Source),
            (&geom.target.pieces, StaticPart::Target),
        ];
        for (pieces, part) in parts {
            for p in pieces {
                let b = piece_collider(p, &Isometry3::identity())
                    .friction(friction)
                    .restitution(0.0)
                    .user_data(TAG_STATIC | part as u128);
                statics.push((w.insert_collider(b, None), part));
            }
        }
        let r = food.radius;
        let act = Grains::activation(&cfg.physics);
        let mut grains = Grains::new(r, food);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let src = &geom.source;
        let maker = GrainMaker::new(food);
        // the grain's reach: its radius for a sphere, half its length for a clump
        let big = maker.reach();
        let spacing = 2.0 * big * 1.08;
        let lim = src.apothem - big - 0.001;
        let n_side = (lim / spacing).floor() as i64;
        let mut placed = 0usize;
        let mut layer = 0usize;
        while cfg.particles.pour == Pour::Grid && placed < cfg.particles.count {
            let z = src.floor_top_z + big + 0.001 + layer as f64 * spacing;
            let off = if layer % 2 == 1 { spacing / 2.0 } else { 0.0 };
            for ix in -n_side - 1..=n_side {
                for iy in -n_side - 1..=n_side {
                    if placed >= cfg.particles.count {
                        break;
                    }
                    let j = cfg.particles.pour_jitter * r;
                    let dx = ix as f64 * spacing + off + rng.random_range(-j..=j);
                    let dy = iy as f64 * spacing + off + rng.random_range(-j..=j);
                    let p = Point3::new(src.center[0] + dx, src.center[1] + dy, z);
                    // a radius and a millimetre off the walls
                    if src.clearance(&p) < big + 0.001 {
                        continue;
                    }
                    let rot = maker.orientation(&mut rng);
                    grains.insert(&mut w, convert::na_point(&p), rot, &maker, &act);
                    placed += 1;
                }
            }
            layer += 1;
        }
        // fall and settle
        let dt = w.integration_parameters.dt as f64;
        // the cap counts from the last grain dropped (the rain's own time
        // comes first, bounded by ten caps)
        let cap = (cfg.settle.pour_cap_time / dt).ceil() as usize;
        let mut steps = 0;
        let mut raining = 0;
        let mut settled = false;
        let law = super::rolling::RollingLaw::of(food);
        let rain = Rain::new(src, big);
        while steps < cap + raining {
            if cfg.particles.pour == Pour::Rain
                && placed < cfg.particles.count
                && raining < 10 * cap
            {
                let left = cfg.particles.count - placed;
                placed += rain.drop(&mut w, &mut grains, &mut rng, src, &maker, &act, left);
                raining += 1;
            }
            super::rolling::step(&mut w, law.as_ref());
            steps += 1;
            if placed == cfg.particles.count && steps % 10 == 0 && grains.awake_count(&w) == 0 {
                settled = true;
                break;
            }
        }
        let max_speed = (0..grains.len())
            .map(|i| grains.speed(&w, i) as f64)
            .fold(0.0, f64::max);
        let mut tops: Vec<f64> = (0..grains.len())
            .map(|i| grains.position(&w, i).z as f64 + r)
            .collect();
        tops.sort_by(f64::total_cmp);
        let top_z = tops.last().copied().unwrap_or(src.floor_top_z);
        let k = (tops.len() / 10).max(1);
        let surface_z = tops[tops.len() - k..].iter().sum::<f64>() / k as f64;
        let centres: Vec<Vector> = (0..grains.len()).map(|i| grains.position(&w, i)).collect();
        let fill_fraction = core_fill(
            &centres,
            r,
            src,
            surface_z,
            super::config::grain_volume_m3(food),
        );
        if cfg.freeze.enabled {
            grains.freeze_all(&mut w);
            // one zero-length step so the broad phase sees the static colliders
            let dt0 = w.integration_parameters.dt;
            w.integration_parameters.dt = 0.0;
            w.step();
            w.integration_parameters.dt = dt0;
        }
        let report = SettleReport {
            seed,
            sim_time_s: steps as f64 * dt,
            wall_time_s: start.elapsed().as_secs_f64(),
            settled,
            max_speed,
            surface_z,
            top_z,
            particles: grains.len(),
            fill_fraction,
        };
        SettledScene {
            scene: self.clone(),
            state: WorldState::take(&w),
            grains,
            statics,
            report,
            others: Arc::default(),
        }
    }
}

impl SettledScene {
    /// `f` of the pile poured from `seed` in this pile's scene: this pile
    /// if it is that seed's, else a pile poured on the first call for the
    /// seed and kept by every clone of this one (threads asking for
    /// different seeds pour them side by side).
    pub fn with_seed<R>(&self, seed: u64, f: impl FnOnce(&SettledScene) -> R) -> R {
        if seed == self.report.seed {
            return f(self);
        }
        let cell = {
            let mut m = self.others.lock().unwrap_or_else(|e| e.into_inner());
            m.entry(seed).or_default().clone()
        };
        f(cell.get_or_init(|| self.scene.settle(seed)))
    }

    /// The scene this pile belongs to.
    pub fn scene(&self) -> &RiceScene {
        &self.scene
    }

    /// Grain centres (m).
    pub fn grain_positions(&self) -> Vec<[f64; 3]> {
        if self.scene.config().food().shape != super::config::GrainShape::Sphere {
            // a clump's centre is its body's (never frozen)
            return (self.grains.bodies.iter())
                .map(|b| {
                    b.map_or([f64::NAN; 3], |h| {
                        convert::to_arr(self.state.bodies[h].translation())
                    })
                })
                .collect();
        }
        self.grains
            .colliders
            .iter()
            .map(|c| convert::to_arr(self.state.colliders[*c].translation()))
            .collect()
    }

    /// A fresh world holding a copy of the settled state, and its grains.
    pub(crate) fn restore(&self) -> (PhysicsWorld, Grains) {
        let mut w = self.scene.new_world();
        let s = self.state.clone();
        w.bodies = s.bodies;
        w.colliders = s.colliders;
        w.islands = s.islands;
        w.broad_phase = s.broad_phase;
        w.narrow_phase = s.narrow_phase;
        w.impulse_joints = s.impulse_joints;
        w.multibody_joints = s.multibody_joints;
        w.soft_bodies = s.soft_bodies;
        (w, self.grains.clone())
    }
}

/// The rain pour: every step a few grains appear at random (seeded)
/// positions in the container, a few radii above the top of the grains at
/// rest, falling slowly; a new grain never overlaps one just dropped.
struct Rain {
    /// Grains per step at most.
    per_step: usize,
    /// Tries per step (rejected ones overlap a falling grain or a wall).
    tries: usize,
    radius: f64,
}

impl Rain {
    fn new(src: &super::geometry::Bowl, r: f64) -> Self {
        // about a tenth of a layer per step
        let layer = src.inner_area() / (4.0 * r * r);
        let per_step = ((0.1 * layer).round() as usize).max(1);
        Rain {
            per_step,
            tries: 4 * per_step,
            radius: r,
        }
    }

    /// Drops up to `left` grains; returns how many.
    #[allow(clippy::too_many_arguments)]
    fn drop(
        &self,
        w: &mut PhysicsWorld,
        grains: &mut Grains,
        rng: &mut ChaCha8Rng,
        src: &super::geometry::Bowl,
        maker: &GrainMaker,
        act: &RigidBodyActivation,
        left: usize,
    ) -> usize {
        let r = self.radius;
        // the top of the grains at rest (falling ones are faster than 5 cm/s)
        let mut top = src.floor_top_z;
        let mut falling: Vec<Vector> = Vec::new();
        for i in 0..grains.len() {
            let p = grains.position(w, i);
            if grains.speed(w, i) < 0.05 {
                top = top.max(p.z as f64 + r);
            } else {
                falling.push(p);
            }
        }
        let z0 = top + 3.0 * r;
        let reach2 = (2.05 * r).powi(2) as f32;
        let lim = src.apothem;
        let mut placed = 0;
        for _ in 0..self.tries {
            if placed >= self.per_step.min(left) {
                break;
            }
            let p = Point3::new(
                src.center[0] + rng.random_range(-lim..=lim),
                src.center[1] + rng.random_range(-lim..=lim),
                z0 + rng.random_range(0.0..=2.0 * r),
            );
            // a radius and a millimetre off the walls, clear of falling grains
            if src.clearance(&p) < r + 0.001 {
                continue;
            }
            let v = convert::na_point(&p);
            if falling.iter().any(|q| (*q - v).length_squared() < reach2) {
                continue;
            }
            let rot = maker.orientation(rng);
            grains.insert(w, v, rot, maker, act);
            let i = grains.len() - 1;
            if let Some(h) = grains.bodies[i] {
                w.bodies[h].set_linvel(Vector::new(0.0, 0.0, -0.2), true);
            }
            falling.push(v);
            placed += 1;
        }
        placed
    }
}

/// The fill fraction of the pile's core (see [`SettleReport::fill_fraction`]).
fn core_fill(
    centres: &[Vector],
    r: f64,
    src: &super::geometry::Bowl,
    surface_z: f64,
    grain_v: f64,
) -> Option<f64> {
    let rho = 0.7 * src.apothem;
    let (z_lo, z_hi) = (src.floor_top_z + 2.0 * r, surface_z - 3.0 * r);
    if z_hi <= z_lo + 2.0 * r {
        return None;
    }
    let inside = centres
        .iter()
        .filter(|p| {
            let (dx, dy) = (p.x as f64 - src.center[0], p.y as f64 - src.center[1]);
            dx * dx + dy * dy <= rho * rho && (p.z as f64) >= z_lo && (p.z as f64) <= z_hi
        })
        .count();
    let region_v = std::f64::consts::PI * rho * rho * (z_hi - z_lo);
    Some(inside as f64 * grain_v / region_v)
}

/// A rapier collider for a piece, its pose composed with `frame`.
pub(crate) fn piece_collider(p: &Piece, frame: &Isometry3<f64>) -> ColliderBuilder {
    match p {
        Piece::Box { pose, half } => {
            ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32)
                .position(convert::pose(&(frame * pose)))
        }
        Piece::Cylinder {
            pose,
            radius,
            half_height,
        } => {
            // rapier's cylinder runs along its Y axis; ours along Z
            let y_to_z =
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
            let iso = frame * pose * Isometry3::from_parts(Default::default(), y_to_z);
            ColliderBuilder::cylinder(*half_height as f32, *radius as f32)
                .position(convert::pose(&iso))
        }
        Piece::Sphere { pose, radius } => {
            ColliderBuilder::ball(*radius as f32).position(convert::pose(&(frame * pose)))
        }
        Piece::Capsule {
            pose,
            radius,
            half_length,
        } => ColliderBuilder::capsule_z(*half_length as f32, *radius as f32)
            .position(convert::pose(&(frame * pose))),
        Piece::Hull { pose, hull } => {
            ColliderBuilder::new(hull.shape()).position(convert::pose(&(frame * pose)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `physics.contact_natural_frequency` / `contact_damping_ratio` reach
    /// rapier's contact softness (fixed-body contacts twice as stiff, as
    /// rapier's defaults); absent, rapier's defaults stay.
    #[test]
    fn contact_softness_fields_reach_rapier() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml");
        let mut cfg = SceneConfig::from_file(&p).unwrap();
        // the bundled scene sets 120 Hz: without the fields, rapier's defaults
        assert_eq!(cfg.physics.contact_natural_frequency, Some(120.0));
        cfg.physics.contact_natural_frequency = None;
        cfg.physics.contact_damping_ratio = None;
        let plain = RiceScene::spoon_only(cfg.clone(), &p).unwrap().new_world();
        let ip = IntegrationParameters::default();
        assert_eq!(
            plain.integration_parameters.contact_softness,
            ip.contact_softness
        );
        assert_eq!(
            plain.integration_parameters.static_contact_softness,
            ip.static_contact_softness
        );
        cfg.physics.contact_natural_frequency = Some(120.0);
        let w = RiceScene::spoon_only(cfg.clone(), &p).unwrap().new_world();
        let (d, s) = (
            w.integration_parameters.contact_softness,
            w.integration_parameters.static_contact_softness,
        );
        assert_eq!((d.natural_frequency, d.damping_ratio), (120.0, 10.0));
        assert_eq!((s.natural_frequency, s.damping_ratio), (240.0, 10.0));
        cfg.physics.contact_natural_frequency = None;
        cfg.physics.contact_damping_ratio = Some(1.0);
        let w = RiceScene::spoon_only(cfg, &p).unwrap().new_world();
        let (d, s) = (
            w.integration_parameters.contact_softness,
            w.integration_parameters.static_contact_softness,
        );
        assert_eq!((d.natural_frequency, d.damping_ratio), (30.0, 1.0));
        assert_eq!((s.natural_frequency, s.damping_ratio), (60.0, 1.0));
    }
}
