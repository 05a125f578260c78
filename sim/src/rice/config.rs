//! The rice-serving scene file (TOML): plain data, parsed with
//! `deny_unknown_fields`, then validated. Every length in m, time in s,
//! density in kg/m³, mass in g, rate in Hz, angle in rad.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The highest physics rate a scene may ask for (Hz): the bundled scene runs
/// at 120 Hz, convergence studies go to 480 Hz.
pub const MAX_RATE_HZ: f64 = 10_000.0;

/// What is wrong with a scene file. Every variant names the file and, where
/// it applies, the field.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read scene file: {error}")]
    Io {
        /// The scene file.
        file: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// The TOML does not parse or does not match the schema (unknown field,
    /// wrong type, missing field); toml's message names the field and line.
    #[error("{file}: {message}")]
    Parse {
        /// The scene file.
        file: PathBuf,
        /// toml's message.
        message: String,
    },
    /// A value is out of range or inconsistent with another.
    #[error("{file}: field `{field}`: {message}")]
    Invalid {
        /// The scene file (or `<memory>`).
        file: PathBuf,
        /// Dotted path of the field, e.g. `particles.count`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The robot model (URDF) could not be loaded.
    #[error("{file}: field `urdf`: {message}")]
    Robot {
        /// The scene file.
        file: PathBuf,
        /// The loader's message (names the URDF file).
        message: String,
    },
    /// The demonstration could not be read.
    #[error("{file}: field `demo`: {message}")]
    Demo {
        /// The scene file.
        file: PathBuf,
        /// The reader's message (names the CSV file and line).
        message: String,
    },
}

/// The default initial delta of the rice-serving task (rad), the paper's.
pub const DEFAULT_DELTA0: f64 = 0.1;

/// The whole scene file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Must be `"rice-serving"`.
    pub kind: String,
    /// The base scene file this one lays its keys over (relative to this
    /// file's folder): its tables merge key by key with this file's, see
    /// [`SceneConfig::from_toml_str`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extends: Option<PathBuf>,
    /// Pepper URDF, relative to the scene file's folder.
    pub urdf: PathBuf,
    /// Demonstration CSV, relative to the scene file's folder.
    pub demo: PathBuf,
    /// Initial delta of the search (rad, RMS deviation per waypoint; > 0)
    /// [default: [`DEFAULT_DELTA0`], the paper's 0.1 rad].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta0: Option<f64>,
    /// Name of the food preset used (a key of `food`).
    pub food: String,
    /// Physics stepping.
    pub physics: PhysicsConfig,
    /// Particle count and pouring.
    pub particles: ParticlesConfig,
    /// Food presets (material of the grains), by name.
    pub food_presets: std::collections::BTreeMap<String, FoodConfig>,
    /// The table (a static box).
    pub table: TableConfig,
    /// The rice container the spoon scoops from.
    pub source: BowlConfig,
    /// The bowl the rice is served into.
    pub target: BowlConfig,
    /// The spoon, in the `spoon_mount` frame of the left hand.
    pub spoon: SpoonConfig,
    /// Settling after the trajectory and after pouring.
    pub settle: SettleConfig,
    /// Freezing grains far from the robot (a speed-up; bias-checked).
    pub freeze: FreezeConfig,
    /// Bounds of the world: a particle beyond them flew off.
    pub bounds: BoundsConfig,
}

/// Physics stepping parameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Physics steps per second (Hz).
    pub rate_hz: f64,
    /// rapier solver iterations (substeps) per step.
    pub solver_iterations: usize,
    /// rapier `length_unit` (m): the typical size of a moving object; set to
    /// the grain scale, not 1.
    pub length_unit: f64,
    /// Gravitational acceleration (m/s², pointing down -Z).
    pub gravity: f64,
    /// A body sleeps after moving slower than this (m/s) ...
    pub sleep_speed: f64,
    /// ... for this long (s).
    pub sleep_time: f64,
    /// Rate at which the record samples poses and masses (Hz).
    pub record_rate_hz: f64,
    /// rapier stabilization iterations per solver iteration (rapier's default 1).
    #[serde(default = "one")]
    pub stabilization_iterations: usize,
    /// rapier's normalized prediction distance (x length_unit, m) within
    /// which contacts are generated ahead of touching (rapier's default 0.02).
    #[serde(default = "default_prediction")]
    pub prediction_distance: f64,
    /// Natural frequency (Hz) of rapier's contact constraints between two
    /// moving bodies (`IntegrationParameters::contact_softness`); contacts
    /// with a fixed body get twice it (`static_contact_softness`), as in
    /// rapier's defaults. Higher is stiffer: grains overlap less under load.
    /// Absent: rapier's defaults (30 Hz, 60 Hz against fixed bodies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_natural_frequency: Option<f64>,
    /// Damping ratio of those contact constraints (both kinds). Absent:
    /// rapier's default 10.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_damping_ratio: Option<f64>,
}

fn one() -> usize {
    1
}

fn default_prediction() -> f64 {
    0.02
}

/// Particle count and how they are poured.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticlesConfig {
    /// Number of grains (spheres or clumps) of the scene's own `food`; give
    /// it or `fill_mass_g`, not both. With another food (`--food`, a sweep's
    /// food axis: [`SceneConfig::set_food`]) the count follows the same mass.
    /// After reading, always the count in use.
    #[serde(default)]
    pub count: usize,
    /// The mass of grains to pour (g): the count is the nearest whole number
    /// of grains of the selected food (at least 1). Instead of `count`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fill_mass_g: Option<f64>,
    /// Fill fraction of the loose pile, used to check that `count` grains fit
    /// the container (random loose packing of spheres is about 0.55-0.6).
    pub packing: f64,
    /// Horizontal jitter of the pouring grid, as a fraction of the radius;
    /// drawn from the settle seed.
    pub pour_jitter: f64,
    /// How the grains are poured: `"grid"` (a jittered grid, dropped at
    /// once: packs densely, in rows) or `"rain"` (a few at a time from
    /// random seeded positions just above the growing pile: a random loose
    /// pile).
    #[serde(default)]
    pub pour: Pour,
}

/// How the pile is poured.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Pour {
    /// A jittered grid, dropped at once.
    #[default]
    Grid,
    /// Rain from random positions above the pile.
    Rain,
}

/// The shape of a grain: one ball, or a rigid clump of balls of the food's
/// radius in a row, each touching the next (the usual DEM model of an
/// elongated grain such as rice). A clump resists rolling by its shape.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GrainShape {
    /// One ball.
    #[default]
    Sphere,
    /// Two balls: a grain 4 r long and 2 r wide (aspect 2).
    Clump2,
    /// Three balls: a grain 6 r long and 2 r wide (aspect 3; dry rice
    /// measures 7.43 x 2.75 x 2.53 mm, aspect 2.8).
    Clump3,
}

impl GrainShape {
    /// Whether the freeze speed-up can take this grain: freezing removes a
    /// grain's body and keeps its one collider static, so a sphere only.
    pub fn can_freeze(self) -> bool {
        self == GrainShape::Sphere
    }

    /// Number of balls.
    pub fn balls(self) -> usize {
        match self {
            GrainShape::Sphere => 1,
            GrainShape::Clump2 => 2,
            GrainShape::Clump3 => 3,
        }
    }

    /// The balls' centres along the grain's own X axis (m), for balls of
    /// radius `r`; the grain's centre (and centre of mass) at 0. The first
    /// is the middle ball of a clump of three.
    pub fn offsets(self, r: f64) -> Vec<f64> {
        match self {
            GrainShape::Sphere => vec![0.0],
            GrainShape::Clump2 => vec![-r, r],
            GrainShape::Clump3 => vec![0.0, -2.0 * r, 2.0 * r],
        }
    }

    /// Radius of the smallest sphere around the grain's centre that holds
    /// it (m), for balls of radius `r`: `r` for a sphere.
    pub fn bounding_radius(self, r: f64) -> f64 {
        match self {
            GrainShape::Sphere => r,
            GrainShape::Clump2 => 2.0 * r,
            GrainShape::Clump3 => 3.0 * r,
        }
    }

    /// Whether this is the default (one ball), for `skip_serializing_if`.
    pub fn is_sphere(&self) -> bool {
        *self == GrainShape::Sphere
    }
}

/// The material of the grains.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoodConfig {
    /// Ball radius (m). A spherical grain stands for a small clump of rice;
    /// a clump's balls each have this radius.
    pub radius: f64,
    /// The grain's shape [default: `"sphere"`].
    #[serde(default, skip_serializing_if = "GrainShape::is_sphere")]
    pub shape: GrainShape,
    /// Grain density (kg/m³).
    pub density: f64,
    /// Coulomb friction coefficient (grain-grain and grain-wall).
    pub friction: f64,
    /// Restitution coefficient.
    pub restitution: f64,
    /// Angular damping (1/s): rapier has no rolling resistance; this stands
    /// in for it (sticky rice rolls less). Must be 0 with `rolling_friction`.
    pub angular_damping: f64,
    /// Rolling-friction coefficient mu_r of the contact law (constant
    /// directional torque: mu_r x rolling radius x normal force per contact,
    /// see `rice::rolling`); absent: no rolling resistance but the damping.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_friction: Option<f64>,
    /// Linear damping (1/s) (air drag; keep 0 for free fall).
    pub linear_damping: f64,
    /// RGB colour for visualization.
    pub color: [u8; 3],
}

/// The table: a static box whose top is at `top_z`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableConfig {
    /// Height of the table top above the floor (m).
    pub top_z: f64,
    /// Extent along X (m): [min, max].
    pub x: [f64; 2],
    /// Extent along Y (m): [min, max].
    pub y: [f64; 2],
    /// Thickness of the top slab (m).
    pub thickness: f64,
}

/// A bowl: a regular polygonal prism made of thick static boxes (a floor
/// and `sides` walls), standing on the table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BowlConfig {
    /// Centre on the table (m): [x, y].
    pub center: [f64; 2],
    /// Inner width across flats (m): twice the distance from the centre to a
    /// wall's inner face.
    pub inner_diameter: f64,
    /// Inner depth, from the floor's top to the rim (m).
    pub depth: f64,
    /// Wall thickness (m).
    pub wall_thickness: f64,
    /// Floor thickness (m): thick, so that a kinematic spoon cannot push
    /// grains through it.
    pub floor_thickness: f64,
    /// Number of walls (a regular polygon), >= 4.
    pub sides: usize,
    /// RGB colour for visualization.
    pub color: [u8; 3],
}

/// The one check of a scene's `kind`: before the schema is applied (another kind of scene would fail on
/// its first unknown field) and in [`SceneConfig::validate`].
fn check_kind(kind: &str, file: &Path) -> Result<(), SceneError> {
    if kind == "rice-serving" {
        return Ok(());
    }
    Err(SceneError::Invalid {
        file: file.to_path_buf(),
        field: "kind".into(),
        message: format!(
            "this is a `{kind}` scene; this needs a rice-serving scene \
             (kind = \"rice-serving\", e.g. --scene rice-serving)"
        ),
    })
}

impl BowlConfig {
    /// The radius of a circle around the bowl's outside (m): the inner polygon's corner radius plus
    /// the wall. What must fit on the table and clear the other bowl.
    pub fn outer_radius(&self) -> f64 {
        self.inner_diameter / 2.0 / (std::f64::consts::PI / self.sides as f64).cos()
            + self.wall_thickness
    }
}

/// The spoon, in the `spoon_mount` frame: the handle along +X from the grip
/// at the origin, the bowl opening toward +Z when level.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpoonConfig {
    /// Centre of the bowl's inner volume in the mount frame (m): [x, y, z].
    pub bowl_center: [f64; 3],
    /// Inner length of the bowl along X (m).
    pub bowl_length: f64,
    /// Inner width of the bowl along Y (m).
    pub bowl_width: f64,
    /// Inner depth of the bowl (m), floor top to rim.
    pub bowl_depth: f64,
    /// Height of the tip wall (the +X end) (m): lower than the rim, so
    /// grains enter over it when the spoon moves tip first.
    pub tip_height: f64,
    /// Thickness of the floor plate and the walls (m).
    pub thickness: f64,
    /// Handle width (m).
    pub handle_width: f64,
    /// Handle thickness (m).
    pub handle_thickness: f64,
    /// How far the handle reaches behind the grip (into the hand) (m).
    pub handle_back: f64,
    /// Height above the bowl's rim counted as "in the spoon" (a heap) (m).
    pub heap_height: f64,
    /// RGB colour for visualization.
    pub color: [u8; 3],
}

/// Settling: after the trajectory ends (and after pouring), the world is
/// stepped until every grain is slower than `max_speed`, or `cap_time`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleConfig {
    /// Every grain slower than this is at rest (m/s); ManiSkill's Fill rule.
    pub max_speed: f64,
    /// Least settling time after the trajectory (s).
    pub min_time: f64,
    /// Most settling time after the trajectory (s); reaching it marks the
    /// rollout unsettled.
    pub cap_time: f64,
    /// Most time for the initial pour to come to rest (s).
    pub pour_cap_time: f64,
    /// What a pile seed K > 0 is [default: `"pour"`].
    #[serde(default)]
    pub seeds: PileSeeds,
    /// `seeds = "perturb"`: how long the jittered pile re-settles (s).
    #[serde(default = "default_perturb_time")]
    pub perturb_time: f64,
    /// `seeds = "perturb"`: position jitter, as a fraction of the radius.
    #[serde(default = "default_perturb_jitter")]
    pub perturb_jitter: f64,
}

fn default_perturb_time() -> f64 {
    0.3
}

fn default_perturb_jitter() -> f64 {
    0.1
}

/// What a pile seed K > 0 (`psps run --seed K`, a sweep's or a scan's
/// seeds, a teacher's trials) starts the rollouts from; seed 0 is the
/// scene's settled pile either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PileSeeds {
    /// A pile of its own, poured from seed K as pile 0 is from 0 (the
    /// rain's drop points, or the grid's jitter): the piles are independent
    /// draws of one pour. Poured on first use, once per process.
    #[default]
    Pour,
    /// Pile 0 with its grains jittered by `perturb_jitter` radii (drawn
    /// from K) and re-settled for `perturb_time` s: cheaper, but such piles
    /// are near copies of one another (the bundled demo on the clumps: 34.2
    /// to 34.7 g on perturbed piles 1-3, 31.6 to 36.4 g on poured piles 1-4).
    Perturb,
}

impl PileSeeds {
    /// The pile a rollout asking for pile seed `seed` starts from, given the
    /// settled pile `base` it was handed: (the pile's seed, the perturbation
    /// of it, if any). `None` is `base` as it is.
    pub fn resolve(self, base: u64, seed: Option<u64>) -> (u64, Option<u64>) {
        match (self, seed) {
            (PileSeeds::Pour, Some(k)) => (k, None),
            (PileSeeds::Pour | PileSeeds::Perturb, p) => (base, p),
        }
    }
}

/// Freezing grains far from the robot: a frozen grain's body is removed and
/// its collider stays as a static one; it is thawed (a new dynamic body) when
/// the robot or a moving grain comes near.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreezeConfig {
    /// Whether freezing is on.
    pub enabled: bool,
    /// Margin around the robot's and spoon's colliders that thaws grains (m).
    pub robot_margin: f64,
    /// A grain moving faster than this thaws its frozen neighbours (m/s).
    pub wake_speed: f64,
    /// A grain slower than this ...(m/s)
    pub freeze_speed: f64,
    /// ... for this long, away from the robot, is frozen (s).
    pub freeze_time: f64,
}

/// Bounds of the world (m). A particle outside is lost (flew off: the
/// rollout is invalid); a particle below `min_z` fell through the floor.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsConfig {
    /// [min, max] along X.
    pub x: [f64; 2],
    /// [min, max] along Y.
    pub y: [f64; 2],
    /// Below this a particle fell through the floor (m).
    pub min_z: f64,
    /// Above this a particle flew off (m).
    pub max_z: f64,
    /// Half-size of the static floor slab (m) around the origin.
    pub floor_half_size: f64,
}

impl SceneConfig {
    /// Parses a scene from TOML text; `file` labels errors and locates an
    /// `extends = "BASE.toml"` base: the base file's tables with this
    /// file's keys laid over them, key by key (a table merges into the
    /// base's table, any other value replaces the base's); a
    /// `particles.count` or `particles.fill_mass_g` replaces the base's
    /// either. The base's relative paths (`urdf`, `demo`) keep pointing
    /// where they pointed from the base's folder. One level only.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, SceneError> {
        // Another kind of scene (feeding-2d) would otherwise fail on its first unknown field, which
        // says nothing of the real mistake.
        if let Ok(table) = text.parse::<toml::Table>() {
            if let Some(kind) = table.get("kind").and_then(|k| k.as_str()) {
                check_kind(kind, file)?;
            }
        }
        let parse = |e: toml::de::Error| SceneError::Parse {
            file: file.to_path_buf(),
            message: e.to_string(),
        };
        let table: toml::Table = text.parse().map_err(parse)?;
        let mut cfg: SceneConfig = match table.get("extends") {
            None => toml::from_str(text).map_err(parse)?,
            Some(base) => {
                let merged = extend(table.clone(), base, file)?;
                let mut c: SceneConfig = merged.try_into().map_err(parse)?;
                c.extends = base.as_str().map(PathBuf::from);
                c
            }
        };
        cfg.resolve_count(file)?;
        cfg.validate(file)?;
        Ok(cfg)
    }

    /// Turns `particles.fill_mass_g` into `particles.count` (the nearest
    /// whole number of grains of the selected food, at least 1); a file
    /// that gives both, or neither, is refused.
    fn resolve_count(&mut self, file: &Path) -> Result<(), SceneError> {
        let bad = |message: String| SceneError::Invalid {
            file: file.to_path_buf(),
            field: "particles.fill_mass_g".into(),
            message,
        };
        match (self.particles.count, self.particles.fill_mass_g) {
            (0, None) => Err(SceneError::Invalid {
                file: file.to_path_buf(),
                field: "particles.count".into(),
                message: "give the number of grains (`count`, >= 1) or their mass (`fill_mass_g`)"
                    .into(),
            }),
            (n, Some(_)) if n > 0 => Err(bad(format!(
                "give `count` ({n}) or `fill_mass_g`, not both"
            ))),
            (_, Some(m)) => {
                if !(m.is_finite() && m > 0.0) {
                    return Err(bad(format!("must be a finite mass > 0 (g), found {m}")));
                }
                let Some(food) = self.food_presets.get(&self.food) else {
                    // validate() names the missing preset
                    self.particles.count = 1;
                    return Ok(());
                };
                if !(food.radius.is_finite() && food.radius > 0.0) {
                    // validate() names the radius
                    self.particles.count = 1;
                    return Ok(());
                }
                self.particles.count = grains_of_mass(m, grain_mass_g(food));
                Ok(())
            }
            (_, None) => Ok(()),
        }
    }

    /// Selects another food preset (a key of `food_presets`; validate()
    /// refuses an unknown one) keeping the scene's fill mass: the grain count
    /// becomes the nearest whole number of the new food's grains in
    /// `fill_mass_g`, or, for a scene that gives `count`, in the mass of that
    /// many grains of its own food. The same food keeps the count as it is.
    pub fn set_food(&mut self, name: &str) {
        if name == self.food {
            return;
        }
        let (Some(old), Some(new)) = (
            self.food_presets.get(&self.food),
            self.food_presets.get(name),
        ) else {
            self.food = name.to_string();
            return;
        };
        let mass = self
            .particles
            .fill_mass_g
            .unwrap_or(self.particles.count as f64 * grain_mass_g(old));
        let m_new = grain_mass_g(new);
        if m_new.is_finite() && m_new > 0.0 && mass.is_finite() {
            self.particles.count = grains_of_mass(mass, m_new);
        }
        self.food = name.to_string();
    }

    /// Reads and validates a scene file.
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|error| SceneError::Io {
            file: path.to_path_buf(),
            error,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// The initial delta of the search (rad): the file's `delta0`, else [`DEFAULT_DELTA0`].
    pub fn delta0(&self) -> f64 {
        self.delta0.unwrap_or(DEFAULT_DELTA0)
    }

    /// The selected food preset.
    pub fn food(&self) -> &FoodConfig {
        // validate() guarantees the key exists
        &self.food_presets[&self.food]
    }

    /// Total particle mass (g).
    pub fn total_mass_g(&self) -> f64 {
        self.particles.count as f64 * grain_mass_g(self.food())
    }

    /// Checks ranges and consistency; errors name the field.
    pub fn validate(&self, file: &Path) -> Result<(), SceneError> {
        let bad = |field: &str, message: String| SceneError::Invalid {
            file: file.to_path_buf(),
            field: field.to_string(),
            message,
        };
        let pos = |field: &str, v: f64| -> Result<(), SceneError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(
                    field,
                    format!("must be a finite number > 0, found {v}"),
                ))
            }
        };
        let nonneg = |field: &str, v: f64| -> Result<(), SceneError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(bad(
                    field,
                    format!("must be a finite number >= 0, found {v}"),
                ))
            }
        };
        check_kind(&self.kind, file)?;
        if let Some(d) = self.delta0 {
            pos("delta0", d)?;
        }
        let p = &self.physics;
        pos("physics.rate_hz", p.rate_hz)?;
        if p.rate_hz > MAX_RATE_HZ {
            return Err(bad(
                "physics.rate_hz",
                format!(
                    "{} Hz is above the limit of {MAX_RATE_HZ} Hz (a rollout would take days)",
                    p.rate_hz
                ),
            ));
        }
        if p.solver_iterations == 0 || p.solver_iterations > 64 {
            return Err(bad(
                "physics.solver_iterations",
                format!("must be 1..=64, found {}", p.solver_iterations),
            ));
        }
        pos("physics.length_unit", p.length_unit)?;
        pos("physics.gravity", p.gravity)?;
        nonneg("physics.sleep_speed", p.sleep_speed)?;
        nonneg("physics.sleep_time", p.sleep_time)?;
        pos("physics.record_rate_hz", p.record_rate_hz)?;
        if p.record_rate_hz > p.rate_hz {
            return Err(bad(
                "physics.record_rate_hz",
                format!(
                    "{} Hz is above the physics rate {} Hz",
                    p.record_rate_hz, p.rate_hz
                ),
            ));
        }
        if let Some(f) = p.contact_natural_frequency {
            pos("physics.contact_natural_frequency", f)?;
            // the constraint's spring must be resolved by a substep: above
            // the substep rate it would only add noise
            let sub = p.rate_hz * p.solver_iterations as f64;
            if f > sub {
                return Err(bad(
                    "physics.contact_natural_frequency",
                    format!(
                        "{f} Hz is above the solver's substep rate {sub} Hz (rate_hz x solver_iterations)"
                    ),
                ));
            }
        }
        if let Some(z) = p.contact_damping_ratio {
            nonneg("physics.contact_damping_ratio", z)?;
        }
        if !self.food_presets.contains_key(&self.food) {
            return Err(bad(
                "food",
                format!(
                    "no preset {:?}; the file defines {:?}",
                    self.food,
                    self.food_presets.keys().collect::<Vec<_>>()
                ),
            ));
        }
        for (name, f) in &self.food_presets {
            let fld = |s: &str| format!("food_presets.{name}.{s}");
            pos(&fld("radius"), f.radius)?;
            pos(&fld("density"), f.density)?;
            nonneg(&fld("friction"), f.friction)?;
            nonneg(&fld("restitution"), f.restitution)?;
            if f.restitution > 1.0 {
                return Err(bad(
                    &fld("restitution"),
                    format!("must be <= 1, found {}", f.restitution),
                ));
            }
            nonneg(&fld("angular_damping"), f.angular_damping)?;
            if f.rolling_friction.is_some() && f.shape != GrainShape::Sphere {
                return Err(bad(
                    &fld("rolling_friction"),
                    format!(
                        "the rolling law is for spheres; a {:?} grain resists rolling by its shape: drop the field",
                        f.shape
                    ),
                ));
            }
            if let Some(mu) = f.rolling_friction {
                nonneg(&fld("rolling_friction"), mu)?;
                if mu > 1.0 {
                    return Err(bad(
                        &fld("rolling_friction"),
                        format!("must be <= 1 (a rolling coefficient), found {mu}"),
                    ));
                }
                if f.angular_damping != 0.0 {
                    return Err(bad(
                        &fld("angular_damping"),
                        format!(
                            "must be 0 when rolling_friction is set (the contact law replaces the damping), found {}",
                            f.angular_damping
                        ),
                    ));
                }
            }
            nonneg(&fld("linear_damping"), f.linear_damping)?;
        }
        let t = &self.table;
        pos("table.top_z", t.top_z)?;
        pos("table.thickness", t.thickness)?;
        if !ordered(t.x) {
            return Err(bad(
                "table.x",
                format!("min must be < max, found {:?}", t.x),
            ));
        }
        if !ordered(t.y) {
            return Err(bad(
                "table.y",
                format!("min must be < max, found {:?}", t.y),
            ));
        }
        for (name, b) in [("source", &self.source), ("target", &self.target)] {
            let fld = |s: &str| format!("{name}.{s}");
            pos(&fld("inner_diameter"), b.inner_diameter)?;
            pos(&fld("depth"), b.depth)?;
            pos(&fld("wall_thickness"), b.wall_thickness)?;
            pos(&fld("floor_thickness"), b.floor_thickness)?;
            if b.sides < 4 || b.sides > 64 {
                return Err(bad(
                    &fld("sides"),
                    format!("must be 4..=64, found {}", b.sides),
                ));
            }
            let r_out = b.outer_radius();
            let on_table = b.center[0] - r_out >= t.x[0]
                && b.center[0] + r_out <= t.x[1]
                && b.center[1] - r_out >= t.y[0]
                && b.center[1] + r_out <= t.y[1];
            if !on_table {
                return Err(bad(
                    &fld("center"),
                    format!(
                        "the bowl (outer radius {r_out:.3} m) at {:?} does not stand on the table",
                        b.center
                    ),
                ));
            }
        }
        let (src, tgt) = (&self.source, &self.target);
        let apart = (src.center[0] - tgt.center[0]).hypot(src.center[1] - tgt.center[1]);
        let needed = src.outer_radius() + tgt.outer_radius();
        if apart < needed {
            return Err(bad(
                "target.center",
                format!(
                    "the target bowl at {:?} overlaps the source container at {:?}: their centres are \
                     {apart:.3} m apart, and their outer radii need {needed:.3} m",
                    tgt.center, src.center
                ),
            ));
        }
        let s = &self.spoon;
        for (f, v) in [
            ("spoon.bowl_length", s.bowl_length),
            ("spoon.bowl_width", s.bowl_width),
            ("spoon.bowl_depth", s.bowl_depth),
            ("spoon.tip_height", s.tip_height),
            ("spoon.thickness", s.thickness),
            ("spoon.handle_width", s.handle_width),
            ("spoon.handle_thickness", s.handle_thickness),
        ] {
            pos(f, v)?;
        }
        nonneg("spoon.handle_back", s.handle_back)?;
        nonneg("spoon.heap_height", s.heap_height)?;
        if s.tip_height > s.bowl_depth {
            return Err(bad(
                "spoon.tip_height",
                format!(
                    "{} m is above the bowl depth {} m",
                    s.tip_height, s.bowl_depth
                ),
            ));
        }
        if s.bowl_center[0] - s.bowl_length / 2.0 <= 0.0 {
            return Err(bad(
                "spoon.bowl_center",
                "the bowl must lie ahead of the grip (x - bowl_length/2 > 0)".into(),
            ));
        }
        let st = &self.settle;
        pos("settle.max_speed", st.max_speed)?;
        nonneg("settle.min_time", st.min_time)?;
        pos("settle.cap_time", st.cap_time)?;
        if st.min_time > st.cap_time {
            return Err(bad(
                "settle.min_time",
                format!("{} s is above cap_time {} s", st.min_time, st.cap_time),
            ));
        }
        pos("settle.pour_cap_time", st.pour_cap_time)?;
        nonneg("settle.perturb_time", st.perturb_time)?;
        nonneg("settle.perturb_jitter", st.perturb_jitter)?;
        let fr = &self.freeze;
        nonneg("freeze.robot_margin", fr.robot_margin)?;
        nonneg("freeze.wake_speed", fr.wake_speed)?;
        nonneg("freeze.freeze_speed", fr.freeze_speed)?;
        nonneg("freeze.freeze_time", fr.freeze_time)?;
        let bo = &self.bounds;
        if !ordered(bo.x) || !ordered(bo.y) || !ordered([bo.min_z, bo.max_z]) {
            return Err(bad("bounds", "each min must be below its max".into()));
        }
        pos("bounds.floor_half_size", bo.floor_half_size)?;

        // particles
        let pc = &self.particles;
        if pc.count == 0 {
            return Err(bad("particles.count", "must be >= 1".into()));
        }
        if !(pc.packing.is_finite() && pc.packing > 0.05 && pc.packing <= 0.74) {
            return Err(bad(
                "particles.packing",
                format!(
                    "must be in (0.05, 0.74] (0.74 is the densest sphere packing), found {}",
                    pc.packing
                ),
            ));
        }
        nonneg("particles.pour_jitter", pc.pour_jitter)?;
        if pc.pour_jitter > 0.4 {
            return Err(bad(
                "particles.pour_jitter",
                format!(
                    "must be <= 0.4 (grains would overlap), found {}",
                    pc.pour_jitter
                ),
            ));
        }
        let food = self.food();
        let r = food.radius;
        let src = &self.source;
        if !food.shape.can_freeze() && self.freeze.enabled {
            return Err(bad(
                "freeze.enabled",
                format!(
                    "freezing keeps one collider per grain; the food {:?} is a {:?} clump: set it false",
                    self.food, food.shape
                ),
            ));
        }
        if 2.0 * food.shape.bounding_radius(r) >= src.inner_diameter / 2.0 {
            return Err(bad(
                &format!("food_presets.{}.radius", self.food),
                format!(
                    "grains of radius {r} m cannot fit the source container (inner diameter {} m)",
                    src.inner_diameter
                ),
            ));
        }
        let grain_v = match food.shape {
            GrainShape::Sphere => 4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
            _ => grain_volume_m3(food),
        };
        let pile_v = pc.count as f64 * grain_v / pc.packing;
        let area = polygon_area(src.inner_diameter / 2.0, src.sides);
        let pile_h = pile_v / area;
        if pile_h > src.depth {
            return Err(bad(
                "particles.count",
                format!(
                    "{} grains of radius {r} m (food {:?}) make a pile {pile_h:.3} m high at packing {}: more than the source container holds (depth {} m){}",
                    pc.count, self.food, pc.packing, src.depth,
                    if pc.fill_mass_g.is_none() {
                        "; give `particles.fill_mass_g` instead of `count` to pour the same mass of any food"
                    } else {
                        ""
                    }
                ),
            ));
        }
        if 2.0 * r > s.bowl_width.min(s.bowl_length)
            || food.shape.bounding_radius(r) > s.bowl_length
        {
            return Err(bad(
                &format!("food_presets.{}.radius", self.food),
                format!("grains of radius {r} m are wider than the spoon's bowl"),
            ));
        }
        Ok(())
    }
}

fn ordered(a: [f64; 2]) -> bool {
    a[0].is_finite() && a[1].is_finite() && a[0] < a[1]
}

/// Mass of one grain of this food (g): its balls' volume x the density.
pub fn grain_mass_g(f: &FoodConfig) -> f64 {
    let ball = 4.0 / 3.0 * std::f64::consts::PI * f.radius.powi(3) * f.density * 1000.0;
    match f.shape.balls() {
        1 => ball,
        n => n as f64 * ball,
    }
}

/// Volume of one grain of this food (m^3): its balls' (they do not overlap).
pub fn grain_volume_m3(f: &FoodConfig) -> f64 {
    f.shape.balls() as f64 * 4.0 / 3.0 * std::f64::consts::PI * f.radius.powi(3)
}

/// The merged table of a scene that `extends` a base (see
/// [`SceneConfig::from_toml_str`]).
fn extend(
    mut overlay: toml::Table,
    base: &toml::Value,
    file: &Path,
) -> Result<toml::Table, SceneError> {
    let bad = |message: String| SceneError::Invalid {
        file: file.to_path_buf(),
        field: "extends".into(),
        message,
    };
    let Some(name) = base.as_str() else {
        return Err(bad(format!(
            "must be the path of a scene file (a string), found {base}"
        )));
    };
    let path = file.parent().unwrap_or(Path::new("")).join(name);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        bad(format!(
            "cannot read the base scene {}: {e}",
            path.display()
        ))
    })?;
    let mut merged: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| SceneError::Parse {
            file: path.clone(),
            message: e.to_string(),
        })?;
    if merged.contains_key("extends") {
        return Err(bad(format!(
            "the base scene {} extends another scene itself; one level only",
            path.display()
        )));
    }
    overlay.remove("extends");
    // the base's own relative paths, seen from this file's folder
    let base_dir = Path::new(name).parent().unwrap_or(Path::new(""));
    for key in ["urdf", "demo"] {
        if let Some(toml::Value::String(v)) = merged.get_mut(key) {
            *v = base_dir.join(&*v).to_string_lossy().into_owned();
        }
    }
    if let (Some(toml::Value::Table(over)), Some(toml::Value::Table(under))) =
        (overlay.get("particles"), merged.get_mut("particles"))
    {
        if over.contains_key("count") || over.contains_key("fill_mass_g") {
            under.remove("count");
            under.remove("fill_mass_g");
        }
    }
    lay_over(&mut merged, overlay);
    Ok(merged)
}

/// Lays `over` on `under`: tables merge key by key, other values replace.
fn lay_over(under: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (under.get_mut(&k), v) {
            (Some(toml::Value::Table(u)), toml::Value::Table(o)) => lay_over(u, o),
            (_, v) => {
                under.insert(k, v);
            }
        }
    }
}

/// The nearest whole number of grains of `grain_g` in `mass_g` (at least 1).
fn grains_of_mass(mass_g: f64, grain_g: f64) -> usize {
    ((mass_g / grain_g).round() as usize).max(1)
}

/// Area of a regular polygon with this apothem (centre-to-flat distance) (m²).
pub fn polygon_area(apothem: f64, sides: usize) -> f64 {
    let n = sides as f64;
    n * apothem * apothem * (std::f64::consts::PI / n).tan()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bundled() -> (String, PathBuf) {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml");
        (std::fs::read_to_string(&p).unwrap(), p)
    }

    /// Issue 12: a rice-serving scene could not set `delta0` (the field was unknown).
    #[test]
    fn a_rice_serving_scene_sets_delta0() {
        let (text, p) = bundled();
        let c = SceneConfig::from_toml_str(&text, &p).unwrap();
        assert_eq!((c.delta0, c.delta0()), (None, DEFAULT_DELTA0));
        let with = text.replacen(
            "kind = \"rice-serving\"\n",
            "kind = \"rice-serving\"\ndelta0 = 0.05\n",
            1,
        );
        assert_ne!(with, text, "the scene's `kind` line moved");
        assert_eq!(
            SceneConfig::from_toml_str(&with, &p).unwrap().delta0(),
            0.05
        );
        let bad = with.replace("delta0 = 0.05", "delta0 = -1.0");
        let e = SceneConfig::from_toml_str(&bad, &p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("field `delta0`"), "{e}");
    }
}
