//! Safety pre-check of a candidate trajectory before a real-robot run
//! (`psps precheck`, and `psps run` before its first attempt). Geometry and
//! kinematics only: no particles, no physics.
//!
//! The trajectory is played as the rollout plays it: each channel through
//! the natural cubic spline of its waypoints ([`psps::CubicSpline`]), every
//! joint not in the trajectory at the stand posture
//! ([`psps_sim::robot::stand_posture`]), the spoon (the scene's pieces) on
//! the left hand's `spoon_mount` frame. Times are the trajectory's own clock
//! (the CSV column `t`, s).
//!
//! # Checks ([`Check`])
//! - `joint_position`: every channel within its URDF limits shrunk by
//!   [`PrecheckLimits::position_margin`] (rad; `LHand` in its opening
//!   fraction). Exact: the extrema of each cubic piece are found
//!   analytically.
//! - `joint_velocity`: |dq/dt| within the URDF `velocity` of each joint
//!   (Pepper's published maxima, fact sheet §7). Exact (quadratic pieces).
//! - `joint_acceleration`: |d²q/dt²| within
//!   [`PrecheckLimits::acceleration_limit`] (Pepper publishes none). Exact
//!   (linear pieces: the extrema are at the knots).
//! - `self_collision`: the moving bodies (the links below a driven joint,
//!   and the spoon) against every other robot body: torso, head, neck, hip,
//!   pelvis, base (`Tibia`), wheels, the other arm, and the non-adjacent links
//!   of the same arm. Excluded pairs, listed in
//!   [`PrecheckReport::excluded_pairs`]: (a) adjacent bodies: a body and its
//!   collision parent (the nearest ancestor link with shapes; the spoon's is
//!   `l_wrist`, which holds it), and two bodies joined through a zero-length
//!   link (two joints meeting at one point, Pepper's shoulder and elbow:
//!   `torso`–`LBicep`, `LBicep`–`LForeArm`), whose primitive shapes overlap by
//!   construction; (b) pairs already touching or overlapping at the demo's
//!   first waypoint (the demonstration was taught on the real robot, so the
//!   overlap is an artefact of the primitive shapes). Fails when any pair's
//!   signed distance goes below `-max_self_penetration` (default 0: any
//!   contact).
//! - `table`: the moving bodies against the table (top and legs) and the
//!   floor; `bowls`: against the rice container's and the target bowl's walls
//!   and floors. Fail when a penetration exceeds
//!   [`PrecheckLimits::max_penetration`]. The spoon's contact with the rice
//!   is allowed by construction: the grains are not part of this geometry,
//!   only the containers' walls and floors are, so the spoon may dip into the
//!   container's inner volume but not into its walls or floor.
//! - `tip_deviation`: the spoon bowl's centre (`spoon_bowl` frame) against
//!   the demo's at the same time (cm; the demo is held at its end values
//!   outside its time span).
//! - `tip_speed`: the spoon bowl centre's speed (m/s), from the joint
//!   velocities through the arm's Jacobian (exact at each sample).
//!
//! # Between samples
//! The collision and tip checks are evaluated at samples chosen so that no
//! point of any moving body moves more than `step_fraction` times the
//! thinnest shape in the scene (the spoon's 3 mm plates: 1.5 mm by default)
//! from one sample to the next. The displacement is bounded, per interval
//! between waypoints, by `sum_j max|dq_j/dt| * R_j * dt`, with `R_j` a
//! configuration-independent bound on the distance from joint `j`'s axis to
//! any point it moves (the sum of the joint offsets down the chain plus the
//! shape's extent). So a shape cannot jump through another between two
//! samples, and a penetration between samples is at most one step deeper
//! than the deepest one sampled. The samples are also at least
//! `sample_rate_hz` apart in time.
//!
//! Clearances are reported up to [`CLEARANCE_HORIZON`] (a pair farther
//! apart is reported as that).

mod bodies;
#[cfg(test)]
mod mesh_tests;
mod spline;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{Isometry3, Point3, Vector3};
use psps::{CubicSpline, Trajectory};
use psps_sim::rice::geometry::SceneGeometry;
use psps_sim::rice::SceneConfig;
use psps_sim::robot::{stand_posture, JointKind, RobotError, RobotModel, SPOON_BOWL};
use serde::Serialize;

use bodies::{Body, EnvGroup, EnvPiece};

/// Clearances (signed distances, m) are computed up to this distance; a pair
/// farther apart is reported at this value.
pub const CLEARANCE_HORIZON: f64 = 0.03;

/// Default [`PrecheckLimits::acceleration_limit`] (rad/s²). Pepper publishes
/// no acceleration limits (fact sheet §7: MoveIt's `has_acceleration_limits:
/// false`); this is well above what a kinesthetic demonstration and its
/// smoothed candidates need, and catches jumps.
pub const DEFAULT_ACCELERATION_LIMIT: f64 = 20.0;
/// Default [`PrecheckLimits::max_penetration`] (m): 2 mm.
pub const DEFAULT_MAX_PENETRATION: f64 = 0.002;
/// Default [`PrecheckLimits::max_tip_deviation_cm`] (cm).
pub const DEFAULT_MAX_TIP_DEVIATION_CM: f64 = 10.0;
/// Default [`PrecheckLimits::max_tip_speed`] (m/s).
pub const DEFAULT_MAX_TIP_SPEED: f64 = 1.0;
/// Default [`PrecheckLimits::sample_rate_hz`] (Hz).
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 100.0;
/// Default [`PrecheckLimits::step_fraction`].
pub const DEFAULT_STEP_FRACTION: f64 = 0.5;
/// Default resolution of [`Prechecker::find_max_delta`] (rad).
pub const DEFAULT_FIND_MAX_RESOLUTION: f64 = 0.005;

/// Most samples in one interval between waypoints; beyond it the
/// between-samples guarantee does not hold and the report says so
/// ([`PrecheckReport::sampling_capped`], which makes it unsafe).
const MAX_SAMPLES_PER_INTERVAL: usize = 20_000;

/// The bounds the pre-check holds a trajectory to. `Default` gives the
/// documented defaults.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrecheckLimits {
    /// Distance kept from each joint's URDF position limits (rad; for `LHand`
    /// the same number in its opening fraction). Default 0.
    pub position_margin: f64,
    /// Largest |d²q/dt²| of any channel (rad/s²). Default
    /// [`DEFAULT_ACCELERATION_LIMIT`].
    pub acceleration_limit: f64,
    /// Deepest allowed penetration of the arm or spoon into the table, the
    /// floor or a bowl's walls and floor (m). Default
    /// [`DEFAULT_MAX_PENETRATION`].
    pub max_penetration: f64,
    /// Deepest allowed penetration between two robot bodies (m). Default 0.
    pub max_self_penetration: f64,
    /// Largest distance of the spoon bowl's centre from the demo's at the same
    /// time (cm). Default [`DEFAULT_MAX_TIP_DEVIATION_CM`].
    pub max_tip_deviation_cm: f64,
    /// Largest speed of the spoon bowl's centre (m/s). Default
    /// [`DEFAULT_MAX_TIP_SPEED`].
    pub max_tip_speed: f64,
    /// Least sampling rate of the sampled checks (Hz). Default
    /// [`DEFAULT_SAMPLE_RATE_HZ`].
    pub sample_rate_hz: f64,
    /// Largest motion of any point between samples, as a fraction of the
    /// thinnest shape (dimensionless, in (0, 1]). Default
    /// [`DEFAULT_STEP_FRACTION`].
    pub step_fraction: f64,
}

impl Default for PrecheckLimits {
    fn default() -> Self {
        Self {
            position_margin: 0.0,
            acceleration_limit: DEFAULT_ACCELERATION_LIMIT,
            max_penetration: DEFAULT_MAX_PENETRATION,
            max_self_penetration: 0.0,
            max_tip_deviation_cm: DEFAULT_MAX_TIP_DEVIATION_CM,
            max_tip_speed: DEFAULT_MAX_TIP_SPEED,
            sample_rate_hz: DEFAULT_SAMPLE_RATE_HZ,
            step_fraction: DEFAULT_STEP_FRACTION,
        }
    }
}

impl PrecheckLimits {
    /// Checks every field's range; the error names the field.
    pub fn validate(&self) -> Result<(), PrecheckError> {
        let bad =
            |field: &'static str, message: String| Err(PrecheckError::BadLimit { field, message });
        let nonneg = [
            ("position_margin", self.position_margin),
            ("max_penetration", self.max_penetration),
            ("max_self_penetration", self.max_self_penetration),
        ];
        for (f, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return bad(f, format!("must be a finite number >= 0, got {v}"));
            }
        }
        let pos = [
            ("acceleration_limit", self.acceleration_limit),
            ("max_tip_deviation_cm", self.max_tip_deviation_cm),
            ("max_tip_speed", self.max_tip_speed),
            ("sample_rate_hz", self.sample_rate_hz),
        ];
        for (f, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return bad(f, format!("must be a finite number > 0, got {v}"));
            }
        }
        if !(self.step_fraction > 0.0 && self.step_fraction <= 1.0) {
            return bad(
                "step_fraction",
                format!("must be in (0, 1], got {}", self.step_fraction),
            );
        }
        Ok(())
    }
}

/// What went wrong setting up or running a pre-check (all bad input).
#[derive(Debug, thiserror::Error)]
pub enum PrecheckError {
    /// The scene file is missing or invalid.
    #[error(transparent)]
    Scene(#[from] psps_sim::rice::SceneError),
    /// The robot model could not be loaded or evaluated.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The scene's demonstration could not be read.
    #[error("{scene}: field `demo`: {source}")]
    Demo {
        /// The scene file.
        scene: PathBuf,
        /// The reader's error (names the CSV file and line).
        source: psps::TrajectoryError,
    },
    /// A trajectory channel is not a moving joint of the robot.
    #[error("{trajectory}: channel `{channel}` is not a moving joint of robot `{robot}` (known: {known})")]
    UnknownJoint {
        /// Which trajectory (`candidate` or `demo`).
        trajectory: String,
        /// The channel name.
        channel: String,
        /// The robot's name.
        robot: String,
        /// The moving joints.
        known: String,
    },
    /// A trajectory channel names a mimic joint (it follows its driver).
    #[error("{trajectory}: channel `{channel}` is a mimic joint; give its driver instead")]
    MimicChannel {
        /// Which trajectory.
        trajectory: String,
        /// The channel name.
        channel: String,
    },
    /// The robot has no `spoon_mount` or `spoon_bowl` frame.
    #[error("robot `{robot}` ({file}): no `{frame}` frame for the spoon")]
    NoSpoonFrame {
        /// The robot's name.
        robot: String,
        /// The URDF file.
        file: String,
        /// The missing frame.
        frame: String,
    },
    /// A mesh collision shape could not be made into a convex hull.
    #[error("{message}")]
    Mesh {
        /// Names the URDF, the link and the mesh file.
        message: String,
    },
    /// A limit is out of range.
    #[error("pre-check limit `{field}`: {message}")]
    BadLimit {
        /// The field of [`PrecheckLimits`].
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The candidate for a delta could not be computed.
    #[error("candidate for delta = {delta} rad: {message}")]
    Candidate {
        /// The delta (rad).
        delta: f64,
        /// The smoother's message.
        message: String,
    },
}

/// One check of the pre-check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Check {
    /// Joint positions within the URDF limits (with the margin).
    JointPosition,
    /// Joint speeds within the URDF velocity limits.
    JointVelocity,
    /// Joint accelerations within the configured limit.
    JointAcceleration,
    /// No contact between robot bodies (moving against any other).
    SelfCollision,
    /// Arm and spoon against the table and the floor.
    Table,
    /// Arm and spoon against the bowls' walls and floors.
    Bowls,
    /// Spoon bowl centre's distance from the demo's at the same time.
    TipDeviation,
    /// Spoon bowl centre's speed.
    TipSpeed,
}

impl Check {
    /// Every check, in report order.
    pub const ALL: [Check; 8] = [
        Check::JointPosition,
        Check::JointVelocity,
        Check::JointAcceleration,
        Check::SelfCollision,
        Check::Table,
        Check::Bowls,
        Check::TipDeviation,
        Check::TipSpeed,
    ];

    /// The check's name in reports (snake case).
    pub fn name(self) -> &'static str {
        match self {
            Check::JointPosition => "joint_position",
            Check::JointVelocity => "joint_velocity",
            Check::JointAcceleration => "joint_acceleration",
            Check::SelfCollision => "self_collision",
            Check::Table => "table",
            Check::Bowls => "bowls",
            Check::TipDeviation => "tip_deviation",
            Check::TipSpeed => "tip_speed",
        }
    }
}

/// A failing item of a check: one joint or one pair of bodies.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// The joint, or the pair `a vs b`.
    pub what: String,
    /// Its worst value (the check's unit).
    pub worst: f64,
    /// When (s, trajectory clock).
    pub at_s: f64,
}

/// The outcome of one check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckResult {
    /// Which check.
    pub check: Check,
    /// Whether the trajectory passes it.
    pub passed: bool,
    /// The worst value over the trajectory (in `unit`): the value closest to
    /// (or farthest past) the limit.
    pub worst: f64,
    /// When the worst value occurs (s, trajectory clock).
    pub at_s: f64,
    /// The limit it is compared with (in `unit`).
    pub limit: f64,
    /// `"<="` (the value must not exceed the limit) or `">="`.
    pub comparison: &'static str,
    /// Unit of `worst` and `limit` (`rad`, `rad/s`, `rad/s^2`, `m`, `cm`, `m/s`).
    pub unit: &'static str,
    /// What the worst value belongs to (joint, or pair of bodies) and how to read it.
    pub what: String,
    /// Every joint or pair that fails, worst first.
    pub violations: Vec<Violation>,
}

impl CheckResult {
    /// One line: `PASS|FAIL name worst ... at t ... limit ...`.
    pub fn line(&self) -> String {
        format!(
            "{} {:<18} worst {:>10.4} {:<7} at t = {:>7.3} s   limit {} {:.4} {}   ({})",
            if self.passed { "PASS" } else { "FAIL" },
            self.check.name(),
            self.worst,
            self.unit,
            self.at_s,
            self.comparison,
            self.limit,
            self.unit,
            self.what
        )
    }
}

/// A pair of bodies the self-collision check skips, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExcludedPair {
    /// First body (link name or `spoon`).
    pub a: String,
    /// Second body.
    pub b: String,
    /// `adjacent` or `touching at the demo's start`.
    pub reason: String,
}

/// The full outcome of a pre-check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrecheckReport {
    /// True when every check passes and the sampling was not capped.
    pub safe: bool,
    /// The checked trajectory's id ([`Trajectory::content_hash`]): a run
    /// records it, so that anyone can see the pre-checked candidate is the
    /// one executed.
    pub candidate_id: String,
    /// One result per check, in [`Check::ALL`] order.
    pub checks: Vec<CheckResult>,
    /// The trajectory's channels.
    pub channels: Vec<String>,
    /// Number of waypoints.
    pub waypoints: usize,
    /// First and last waypoint time (s).
    pub span_s: [f64; 2],
    /// Number of poses sampled for the collision and tip checks.
    pub samples: usize,
    /// Bound on the motion of any point between two samples (m).
    pub max_point_step_m: f64,
    /// The thinnest shape (m) that bound is derived from.
    pub thinnest_shape_m: f64,
    /// True if an interval needed more than the sample cap: the
    /// between-samples guarantee does not hold (the report is then unsafe).
    pub sampling_capped: bool,
    /// Self-collision pairs skipped.
    pub excluded_pairs: Vec<ExcludedPair>,
    /// The limits used.
    pub limits: PrecheckLimits,
    /// Wall time of the check (s).
    pub elapsed_s: f64,
}

impl PrecheckReport {
    /// The checks that fail.
    pub fn failed(&self) -> Vec<Check> {
        self.checks
            .iter()
            .filter(|c| !c.passed)
            .map(|c| c.check)
            .collect()
    }

    /// The result of one check.
    pub fn result(&self, check: Check) -> Option<&CheckResult> {
        self.checks.iter().find(|c| c.check == check)
    }

    /// One line per check, then a verdict line.
    pub fn lines(&self) -> Vec<String> {
        let mut v: Vec<String> = self.checks.iter().map(CheckResult::line).collect();
        for c in self.checks.iter().filter(|c| !c.passed) {
            for x in c.violations.iter().take(5) {
                v.push(format!(
                    "     {}: {} = {:.4} {} at t = {:.3} s",
                    c.check.name(),
                    x.what,
                    x.worst,
                    c.unit,
                    x.at_s
                ));
            }
        }
        if self.sampling_capped {
            v.push("sampling capped: motion between samples not bounded; treated as unsafe".into());
        }
        v.push(format!(
            "{}: {} samples over {:.3}..{:.3} s (max point step {:.2} mm), {:.3} s",
            if self.safe { "SAFE" } else { "UNSAFE" },
            self.samples,
            self.span_s[0],
            self.span_s[1],
            self.max_point_step_m * 1000.0,
            self.elapsed_s
        ));
        v
    }

    /// The report as pretty JSON.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self).expect("report serializes")
    }
}

/// One evaluation of [`Prechecker::find_max_delta`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeltaProbe {
    /// The delta tried (rad).
    pub delta: f64,
    /// Whether its candidate passed every check.
    pub safe: bool,
    /// The checks it failed (the first found; the search stops early).
    pub failed: Vec<Check>,
}

/// The outcome of [`Prechecker::find_max_delta`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FindMaxReport {
    /// Largest delta found whose candidate passes every check (rad); `None`
    /// if the demo itself (delta 0) fails.
    pub max_safe_delta: Option<f64>,
    /// Smallest delta found that fails (rad); `None` if even the straight-line
    /// limit passes.
    pub min_unsafe_delta: Option<f64>,
    /// Resolution of the bisection (rad): `min_unsafe - max_safe <= resolution`.
    pub resolution: f64,
    /// The delta beyond which the candidate is the least-squares straight line (rad).
    pub line_delta: f64,
    /// Every delta tried, in order.
    pub probes: Vec<DeltaProbe>,
    /// Wall time (s).
    pub elapsed_s: f64,
}

/// Robot model, scene geometry and demonstration of a rice-serving scene
/// file, loaded for the pre-check.
pub struct PrecheckScene {
    /// The robot (the scene's URDF, or the model given to
    /// [`PrecheckScene::load_with_robot`]).
    pub robot: RobotModel,
    /// The static geometry and the spoon.
    pub geometry: SceneGeometry,
    /// The demonstration.
    pub demo: Trajectory,
    /// The scene file.
    pub file: PathBuf,
}

impl PrecheckScene {
    /// Loads a rice-serving scene file, its URDF and its demo (paths relative
    /// to the scene file's folder).
    pub fn load(scene_file: &Path) -> Result<Self, PrecheckError> {
        Self::load_with_robot(scene_file, None)
    }

    /// [`Self::load`] with a given robot model instead of the scene's `urdf`
    /// field (`None`: the scene's URDF), e.g. a user's URDF (`--urdf`).
    pub fn load_with_robot(
        scene_file: &Path,
        robot: Option<RobotModel>,
    ) -> Result<Self, PrecheckError> {
        let cfg = SceneConfig::from_file(scene_file)?;
        let base = scene_file
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let robot = match robot {
            Some(r) => r,
            None => RobotModel::from_urdf_file(base.join(&cfg.urdf))?,
        };
        let demo =
            Trajectory::read(&base.join(&cfg.demo)).map_err(|source| PrecheckError::Demo {
                scene: scene_file.to_path_buf(),
                source,
            })?;
        Ok(Self {
            robot,
            geometry: SceneGeometry::build(&cfg),
            demo,
            file: scene_file.to_path_buf(),
        })
    }
}

/// A driven channel.
struct Channel {
    joint: usize,
    spline: CubicSpline,
    name: String,
    lower: f64,
    upper: f64,
    velocity: f64,
    /// Bound on the speed (m/s) of any point per unit joint speed (rad/s): m.
    lever: f64,
}

/// A joint on the path to the spoon bowl, and the channel that drives it.
struct TipJoint {
    joint: usize,
    channel: usize,
    gain: f64,
}

/// The set-up pre-check: robot bodies, scene pieces, excluded pairs and the
/// demo's spoon path. Build once, check many trajectories.
pub struct Prechecker {
    model: RobotModel,
    limits: PrecheckLimits,
    base: Vec<f64>,
    bodies: Vec<Body>,
    env: Vec<EnvPiece>,
    /// Self pairs (i < j) skipped, with the reason.
    excluded: BTreeMap<(usize, usize), &'static str>,
    bowl_link: usize,
    thinnest: f64,
    demo: Trajectory,
    demo_channels: Vec<Channel>,
}

/// Best value of one item (pair or joint) seen so far.
#[derive(Clone, Copy)]
struct Acc {
    value: f64,
    t: f64,
}

impl Prechecker {
    /// Sets up the pre-check for a robot holding the scene's spoon, the
    /// scene's static geometry and the demonstration (the reference for the
    /// tip deviation; its first waypoint decides which pairs of robot bodies
    /// already touch).
    pub fn new(
        model: &RobotModel,
        geometry: &SceneGeometry,
        demo: &Trajectory,
        limits: &PrecheckLimits,
    ) -> Result<Self, PrecheckError> {
        limits.validate()?;
        let no_frame = |frame: &str| PrecheckError::NoSpoonFrame {
            robot: model.name().to_string(),
            file: model.source_name().to_string(),
            frame: frame.to_string(),
        };
        let bowl_link = model
            .link_index(SPOON_BOWL)
            .ok_or_else(|| no_frame(SPOON_BOWL))?;
        let bodies = bodies::robot_bodies(model, geometry)
            .map_err(|message| PrecheckError::Mesh { message })?
            .ok_or_else(|| no_frame(psps_sim::robot::SPOON_MOUNT))?;
        let env = bodies::env_pieces(geometry);
        let thinnest = bodies
            .iter()
            .flat_map(|b| b.pieces.iter().map(|p| p.thickness))
            .chain(env.iter().map(|p| p.thickness))
            .fold(f64::INFINITY, f64::min);
        let base = model.positions_from_map(&stand_posture())?;
        let mut pc = Prechecker {
            model: model.clone(),
            limits: limits.clone(),
            base,
            bodies,
            env,
            excluded: BTreeMap::new(),
            bowl_link,
            thinnest,
            demo: demo.clone(),
            demo_channels: Vec::new(),
        };
        pc.demo_channels = pc.channels(demo, "demo")?;
        // adjacency
        let n = pc.bodies.len();
        for a in 0..n {
            for b in a + 1..n {
                if pc.adjacent(a, b) {
                    pc.excluded.insert((a, b), "adjacent");
                }
            }
        }
        // touching at the demo's first waypoint
        let mut q = pc.base.clone();
        for c in &pc.demo_channels {
            q[c.joint] = demo.channel_by_name(&c.name).map(|v| v[0]).unwrap_or(0.0);
        }
        let poses = pc.model.fk_slice(&q)?;
        let world = pc.world_pieces(poses.as_slice());
        for a in 0..n {
            for b in a + 1..n {
                if pc.excluded.contains_key(&(a, b)) {
                    continue;
                }
                if pc.body_distance(&world, a, b, 0.01) <= 0.0 {
                    pc.excluded.insert((a, b), "touching at the demo's start");
                }
            }
        }
        Ok(pc)
    }

    /// The limits in use.
    pub fn limits(&self) -> &PrecheckLimits {
        &self.limits
    }

    /// The demonstration.
    pub fn demo(&self) -> &Trajectory {
        &self.demo
    }

    /// The pairs of robot bodies the self-collision check skips.
    pub fn excluded_pairs(&self) -> Vec<ExcludedPair> {
        self.excluded
            .iter()
            .map(|(&(a, b), r)| ExcludedPair {
                a: self.bodies[a].name.clone(),
                b: self.bodies[b].name.clone(),
                reason: r.to_string(),
            })
            .collect()
    }

    fn adjacent(&self, a: usize, b: usize) -> bool {
        let direct = |x: usize, y: usize| self.bodies[x].parent == Some(y);
        if direct(a, b) || direct(b, a) {
            return true;
        }
        // x -> m -> y with m of zero length toward x (two joints at one point)
        let through = |x: usize, y: usize| match self.bodies[x].parent {
            Some(m) if self.bodies[m].parent == Some(y) => {
                bodies::chain_length(&self.model, self.bodies[m].link, self.bodies[x].link)
                    .is_some_and(|l| l < 1e-9)
            }
            _ => false,
        };
        through(a, b) || through(b, a)
    }

    /// Channels of a trajectory, with their levers.
    fn channels(&self, traj: &Trajectory, label: &str) -> Result<Vec<Channel>, PrecheckError> {
        let m = &self.model;
        let mut out = Vec::with_capacity(traj.dim());
        for (k, name) in traj.names().iter().enumerate() {
            let ji = m
                .joint_index(name)
                .filter(|&i| m.joints()[i].is_moving())
                .ok_or_else(|| PrecheckError::UnknownJoint {
                    trajectory: label.to_string(),
                    channel: name.clone(),
                    robot: m.name().to_string(),
                    known: m
                        .joints()
                        .iter()
                        .filter(|j| j.is_moving())
                        .map(|j| j.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                })?;
            let j = &m.joints()[ji];
            if j.mimic.is_some() {
                return Err(PrecheckError::MimicChannel {
                    trajectory: label.to_string(),
                    channel: name.clone(),
                });
            }
            // the joint itself and the mimic joints it drives
            let mut lever = self.joint_lever(ji);
            for (mi, mj) in m.joints().iter().enumerate() {
                if let Some(mm) = &mj.mimic {
                    if mm.joint == *name {
                        lever += mm.multiplier.abs() * self.joint_lever(mi);
                    }
                }
            }
            out.push(Channel {
                joint: ji,
                spline: CubicSpline::natural(traj.times(), traj.channel(k)),
                name: name.clone(),
                lower: j.lower,
                upper: j.upper,
                velocity: j.velocity,
                lever,
            });
        }
        Ok(out)
    }

    /// Bound on |d p / d q_j| over every point of every body that joint `ji`
    /// moves (m per rad; 1 for a prismatic joint with bodies below it).
    fn joint_lever(&self, ji: usize) -> f64 {
        let m = &self.model;
        let j = &m.joints()[ji];
        let child = m.link_index(&j.child).expect("child link exists");
        let mut r: f64 = 0.0;
        for b in &self.bodies {
            let d = if b.link == child {
                Some(b.reach)
            } else {
                bodies::chain_length(m, child, b.link).map(|c| c + b.reach)
            };
            if let Some(d) = d {
                r = r.max(if j.kind == JointKind::Prismatic {
                    1.0
                } else {
                    d
                });
            }
        }
        r
    }

    /// World pose (f32) and centre of every piece of every body.
    fn world_pieces(
        &self,
        poses: &[Isometry3<f64>],
    ) -> Vec<Vec<(parry3d::math::Pose, Point3<f64>)>> {
        self.bodies
            .iter()
            .map(|b| {
                let lp = &poses[b.link];
                b.pieces
                    .iter()
                    .map(|p| {
                        let iso = lp * p.local;
                        (
                            psps_sim::convert::pose(&iso),
                            Point3::from(iso.translation.vector),
                        )
                    })
                    .collect()
            })
            .collect()
    }

    /// Least signed distance between two bodies (m), capped at
    /// `horizon` (returned when farther).
    fn body_distance(
        &self,
        world: &[Vec<(parry3d::math::Pose, Point3<f64>)>],
        a: usize,
        b: usize,
        horizon: f64,
    ) -> f64 {
        let mut best = horizon;
        for (pa, wa) in self.bodies[a].pieces.iter().zip(&world[a]) {
            for (pb, wb) in self.bodies[b].pieces.iter().zip(&world[b]) {
                let gap = (wa.1 - wb.1).norm() - pa.radius - pb.radius;
                if gap >= best {
                    continue;
                }
                if let Ok(Some(c)) = parry3d::query::contact(
                    &wa.0,
                    &*pa.shape,
                    &wb.0,
                    &*pb.shape,
                    best.max(0.0) as f32,
                ) {
                    best = best.min(c.dist as f64);
                }
            }
        }
        best
    }

    /// Pre-checks a trajectory (every check, full report).
    pub fn check(&self, candidate: &Trajectory) -> Result<PrecheckReport, PrecheckError> {
        self.run(candidate, false)
    }

    /// Only whether the trajectory is safe (stops at the first failure).
    pub fn is_safe(&self, candidate: &Trajectory) -> Result<(bool, Vec<Check>), PrecheckError> {
        let r = self.run(candidate, true)?;
        Ok((r.safe, r.failed()))
    }

    /// Signed clearances (m) of one pose (channel values in the order of
    /// `names`; other joints at the stand posture), without any motion: the
    /// least self-collision distance, the least distance to the table/floor
    /// and to the bowls, each capped at [`CLEARANCE_HORIZON`], over the same
    /// pairs as [`Self::check`]. For tests and for checking single waypoints.
    pub fn pose_clearances(
        &self,
        names: &[String],
        values: &[f64],
    ) -> Result<PoseClearances, PrecheckError> {
        let traj = Trajectory::from_columns(
            vec![0.0, 1.0, 2.0, 3.0],
            names.to_vec(),
            values.iter().map(|&v| vec![v; 4]).collect(),
            "pose",
        )
        .map_err(|e| PrecheckError::Candidate {
            delta: f64::NAN,
            message: e.to_string(),
        })?;
        let chans = self.channels(&traj, "pose")?;
        let mut q = self.base.clone();
        for (c, &v) in chans.iter().zip(values) {
            q[c.joint] = v;
        }
        let moving = self.moving_bodies(&chans);
        let poses = self.model.fk_slice(&q)?;
        let world = self.world_pieces(poses.as_slice());
        let pairs = self.self_pairs(&moving);
        let mut out = PoseClearances {
            self_collision: CLEARANCE_HORIZON,
            table: CLEARANCE_HORIZON,
            bowls: CLEARANCE_HORIZON,
        };
        for &(a, b) in &pairs {
            out.self_collision =
                out.self_collision
                    .min(self.body_distance(&world, a, b, CLEARANCE_HORIZON));
        }
        for (bi, _) in moving.iter().enumerate().filter(|(_, &m)| m) {
            for e in &self.env {
                let d = self.env_distance(&world, bi, e, CLEARANCE_HORIZON);
                match e.group {
                    EnvGroup::Table | EnvGroup::Floor => out.table = out.table.min(d),
                    _ => out.bowls = out.bowls.min(d),
                }
            }
        }
        Ok(out)
    }

    fn env_distance(
        &self,
        world: &[Vec<(parry3d::math::Pose, Point3<f64>)>],
        bi: usize,
        e: &EnvPiece,
        horizon: f64,
    ) -> f64 {
        let mut best = horizon;
        for (p, w) in self.bodies[bi].pieces.iter().zip(&world[bi]) {
            let gap = (w.1 - e.center).norm() - p.radius - e.radius;
            if gap >= best {
                continue;
            }
            if let Ok(Some(c)) =
                parry3d::query::contact(&w.0, &*p.shape, &e.pose, &*e.shape, best.max(0.0) as f32)
            {
                best = best.min(c.dist as f64);
            }
        }
        best
    }

    fn moving_bodies(&self, chans: &[Channel]) -> Vec<bool> {
        let m = &self.model;
        let mut driven_children: Vec<usize> = Vec::new();
        for c in chans {
            let j = &m.joints()[c.joint];
            driven_children.push(m.link_index(&j.child).expect("child exists"));
            for mj in m.joints() {
                if mj.mimic.as_ref().is_some_and(|mm| mm.joint == c.name) {
                    driven_children.push(m.link_index(&mj.child).expect("child exists"));
                }
            }
        }
        self.bodies
            .iter()
            .map(|b| {
                driven_children
                    .iter()
                    .any(|&ch| bodies::is_ancestor_or_self(m, ch, b.link))
            })
            .collect()
    }

    fn self_pairs(&self, moving: &[bool]) -> Vec<(usize, usize)> {
        let n = self.bodies.len();
        let mut v = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                if (moving[a] || moving[b]) && !self.excluded.contains_key(&(a, b)) {
                    v.push((a, b));
                }
            }
        }
        v
    }

    fn tip_joints(&self, chans: &[Channel]) -> Vec<TipJoint> {
        let m = &self.model;
        let mut v = Vec::new();
        for (ci, c) in chans.iter().enumerate() {
            let mut push = |ji: usize, gain: f64| {
                let child = m.link_index(&m.joints()[ji].child).expect("child exists");
                if bodies::is_ancestor_or_self(m, child, self.bowl_link) {
                    v.push(TipJoint {
                        joint: ji,
                        channel: ci,
                        gain,
                    });
                }
            };
            push(c.joint, 1.0);
            for (mi, mj) in m.joints().iter().enumerate() {
                if let Some(mm) = &mj.mimic {
                    if mm.joint == c.name {
                        push(mi, mm.multiplier);
                    }
                }
            }
        }
        v
    }

    /// The analytic joint checks: (position, velocity, acceleration).
    fn joint_checks(&self, chans: &[Channel]) -> [CheckResult; 3] {
        let margin = self.limits.position_margin;
        let mut cand = Vec::new();
        // position: least room to the (shrunk) limits
        let mut pos_items: Vec<(String, f64, f64, f64, &'static str)> = Vec::new(); // (joint, value, t, bound, cmp)
        let mut vel_items: Vec<(String, f64, f64, f64)> = Vec::new(); // (joint, |v|, t, limit)
        let mut acc_items: Vec<(String, f64, f64)> = Vec::new();
        for c in chans {
            let n = c.spline.knots().len();
            let lo = c.lower + margin;
            let hi = c.upper - margin;
            let mut best_room = f64::INFINITY;
            let mut best = (0.0, 0.0, hi, "<=");
            let mut vbest = (0.0, c.spline.knots()[0]);
            for i in 0..n - 1 {
                cand.clear();
                spline::value_candidates(&c.spline, i, &mut cand);
                for &t in &cand {
                    let v = c.spline.eval(t);
                    if hi - v < best_room {
                        best_room = hi - v;
                        best = (v, t, hi, "<=");
                    }
                    if v - lo < best_room {
                        best_room = v - lo;
                        best = (v, t, lo, ">=");
                    }
                }
                cand.clear();
                spline::deriv_candidates(&c.spline, i, &mut cand);
                for &t in &cand {
                    let v = c.spline.deriv(t).abs();
                    if v > vbest.0 {
                        vbest = (v, t);
                    }
                }
            }
            if c.lower.is_finite() || c.upper.is_finite() {
                pos_items.push((c.name.clone(), best.0, best.1, best.2, best.3));
            }
            if c.velocity > 0.0 {
                vel_items.push((c.name.clone(), vbest.0, vbest.1, c.velocity));
            }
            let (k, mv) = c
                .spline
                .second_derivatives()
                .iter()
                .enumerate()
                .map(|(k, m)| (k, m.abs()))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            acc_items.push((c.name.clone(), mv, c.spline.knots()[k]));
        }
        let t0 = chans.first().map(|c| c.spline.knots()[0]).unwrap_or(0.0);
        // position
        let room = |x: &(String, f64, f64, f64, &'static str)| {
            if x.4 == "<=" {
                x.3 - x.1
            } else {
                x.1 - x.3
            }
        };
        let mut pos_viol: Vec<Violation> = pos_items
            .iter()
            .filter(|x| room(x) < 0.0)
            .map(|x| Violation {
                what: x.0.clone(),
                worst: x.1,
                at_s: x.2,
            })
            .collect();
        pos_viol.sort_by(|a, b| {
            let ra = pos_items
                .iter()
                .find(|x| x.0 == a.what)
                .map(room)
                .unwrap_or(0.0);
            let rb = pos_items
                .iter()
                .find(|x| x.0 == b.what)
                .map(room)
                .unwrap_or(0.0);
            ra.total_cmp(&rb)
        });
        let pw = pos_items.iter().min_by(|a, b| room(a).total_cmp(&room(b)));
        let position = match pw {
            Some(x) => CheckResult {
                check: Check::JointPosition,
                passed: pos_viol.is_empty(),
                worst: x.1,
                at_s: x.2,
                limit: x.3,
                comparison: x.4,
                unit: "rad",
                what: format!(
                    "{} {} limit, margin {} rad; room {:.4} rad",
                    x.0,
                    if x.4 == "<=" { "upper" } else { "lower" },
                    margin,
                    room(x)
                ),
                violations: pos_viol,
            },
            None => empty_result(Check::JointPosition, "rad", "<=", 0.0, t0),
        };
        // velocity: the joint with the highest fraction of its limit
        let ratio = |x: &(String, f64, f64, f64)| x.1 / x.3;
        let mut vel_viol: Vec<Violation> = vel_items
            .iter()
            .filter(|x| x.1 > x.3)
            .map(|x| Violation {
                what: format!("{} (limit {} rad/s)", x.0, x.3),
                worst: x.1,
                at_s: x.2,
            })
            .collect();
        vel_viol.sort_by(|a, b| b.worst.total_cmp(&a.worst));
        let velocity = match vel_items
            .iter()
            .max_by(|a, b| ratio(a).total_cmp(&ratio(b)))
        {
            Some(x) => CheckResult {
                check: Check::JointVelocity,
                passed: vel_viol.is_empty(),
                worst: x.1,
                at_s: x.2,
                limit: x.3,
                comparison: "<=",
                unit: "rad/s",
                what: format!("{} at {:.0}% of its URDF limit", x.0, 100.0 * ratio(x)),
                violations: vel_viol,
            },
            None => empty_result(Check::JointVelocity, "rad/s", "<=", 0.0, t0),
        };
        let amax = self.limits.acceleration_limit;
        let mut acc_viol: Vec<Violation> = acc_items
            .iter()
            .filter(|x| x.1 > amax)
            .map(|x| Violation {
                what: x.0.clone(),
                worst: x.1,
                at_s: x.2,
            })
            .collect();
        acc_viol.sort_by(|a, b| b.worst.total_cmp(&a.worst));
        let acceleration = match acc_items.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
            Some(x) => CheckResult {
                check: Check::JointAcceleration,
                passed: acc_viol.is_empty(),
                worst: x.1,
                at_s: x.2,
                limit: amax,
                comparison: "<=",
                unit: "rad/s^2",
                what: x.0.clone(),
                violations: acc_viol,
            },
            None => empty_result(Check::JointAcceleration, "rad/s^2", "<=", amax, t0),
        };
        [position, velocity, acceleration]
    }

    fn run(&self, traj: &Trajectory, stop_early: bool) -> Result<PrecheckReport, PrecheckError> {
        let start = Instant::now();
        let chans = self.channels(traj, "candidate")?;
        let mut checks: Vec<CheckResult> = self.joint_checks(&chans).into_iter().collect();
        let joints_ok = checks.iter().all(|c| c.passed);
        let times = traj.times();
        let t0 = times[0];
        let t1 = times[times.len() - 1];
        let step = self.limits.step_fraction * self.thinnest;
        let moving = self.moving_bodies(&chans);
        let pairs = self.self_pairs(&moving);
        let moving_idx: Vec<usize> = (0..self.bodies.len()).filter(|&b| moving[b]).collect();
        let tip = self.tip_joints(&chans);

        let mut self_acc: BTreeMap<(usize, usize), Acc> = BTreeMap::new();
        let mut env_acc: BTreeMap<(usize, EnvGroup), Acc> = BTreeMap::new();
        let mut dev = Acc { value: 0.0, t: t0 };
        let mut speed = Acc { value: 0.0, t: t0 };
        let mut samples = 0usize;
        let mut capped = false;
        let min_self = -self.limits.max_self_penetration;
        let min_env = -self.limits.max_penetration;
        let max_dev = self.limits.max_tip_deviation_cm / 100.0;
        let mut failed_early = stop_early && !joints_ok;

        let mut q = self.base.clone();
        let mut qd = self.base.clone();
        let mut qdot = vec![0.0; chans.len()];
        let mut scratch = Vec::new();
        let mut world = Vec::new();
        let dt_rate = 1.0 / self.limits.sample_rate_hz;
        'outer: for i in 0..times.len() - 1 {
            if failed_early {
                break;
            }
            let h = times[i + 1] - times[i];
            let bound: f64 = chans
                .iter()
                .map(|c| spline::max_abs_deriv(&c.spline, i, &mut scratch) * c.lever)
                .sum();
            let mut k = (h / dt_rate).ceil().max(1.0);
            if bound > 0.0 {
                k = k.max((h * bound / step).ceil());
            }
            let mut k = k as usize;
            if k > MAX_SAMPLES_PER_INTERVAL {
                k = MAX_SAMPLES_PER_INTERVAL;
                capped = true;
            }
            let last = i == times.len() - 2;
            let count = if last { k + 1 } else { k };
            for s in 0..count {
                let t = times[i] + h * s as f64 / k as f64;
                samples += 1;
                for (ci, c) in chans.iter().enumerate() {
                    q[c.joint] = c.spline.eval(t);
                    qdot[ci] = c.spline.deriv(t);
                }
                let poses = self.model.fk_slice(&q)?;
                let p = poses.as_slice();
                // tip speed
                let tipp = p[self.bowl_link].translation.vector;
                let mut v = Vector3::zeros();
                for tj in &tip {
                    let jt = &self.model.joints()[tj.joint];
                    let child = self.model.link_index(&jt.child).expect("child exists");
                    let fr = &p[child];
                    let axis = fr.rotation * jt.axis.into_inner();
                    let rate = tj.gain * qdot[tj.channel];
                    v += match jt.kind {
                        JointKind::Prismatic => axis * rate,
                        _ => axis.cross(&(tipp - fr.translation.vector)) * rate,
                    };
                }
                let sp = v.norm();
                if sp > speed.value {
                    speed = Acc { value: sp, t };
                }
                // tip deviation
                for c in &self.demo_channels {
                    qd[c.joint] = c.spline.eval(t);
                }
                let dposes = self.model.fk_slice(&qd)?;
                let dtip = dposes.by_index(self.bowl_link).translation.vector;
                let d = (tipp - dtip).norm();
                if d > dev.value {
                    dev = Acc { value: d, t };
                }
                // collisions
                world = self.world_pieces_into(p, &moving, world, samples == 1);
                for &(a, b) in &pairs {
                    let dist = self.body_distance(&world, a, b, CLEARANCE_HORIZON);
                    let e = self_acc.entry((a, b)).or_insert(Acc {
                        value: CLEARANCE_HORIZON,
                        t,
                    });
                    if dist < e.value {
                        *e = Acc { value: dist, t };
                    }
                }
                for &bi in &moving_idx {
                    for ep in &self.env {
                        let dist = self.env_distance(&world, bi, ep, CLEARANCE_HORIZON);
                        let e = env_acc.entry((bi, ep.group)).or_insert(Acc {
                            value: CLEARANCE_HORIZON,
                            t,
                        });
                        if dist < e.value {
                            *e = Acc { value: dist, t };
                        }
                    }
                }
                if stop_early {
                    let bad = sp > self.limits.max_tip_speed
                        || d > max_dev
                        || self_acc.values().any(|a| a.value < min_self)
                        || env_acc.values().any(|a| a.value < min_env);
                    if bad {
                        failed_early = true;
                        break 'outer;
                    }
                }
            }
        }

        // self collision
        let name = |b: usize| self.bodies[b].name.as_str();
        let horizon_note = |v: f64| {
            if v >= CLEARANCE_HORIZON {
                format!(" (>= {CLEARANCE_HORIZON} m: nothing nearer)")
            } else {
                String::new()
            }
        };
        {
            let mut viol: Vec<Violation> = self_acc
                .iter()
                .filter(|(_, a)| a.value < min_self)
                .map(|(&(a, b), acc)| Violation {
                    what: format!("{} vs {}", name(a), name(b)),
                    worst: acc.value,
                    at_s: acc.t,
                })
                .collect();
            viol.sort_by(|a, b| a.worst.total_cmp(&b.worst));
            let w = self_acc
                .iter()
                .min_by(|a, b| a.1.value.total_cmp(&b.1.value));
            checks.push(match w {
                Some((&(a, b), acc)) => CheckResult {
                    check: Check::SelfCollision,
                    passed: viol.is_empty(),
                    worst: acc.value,
                    at_s: acc.t,
                    limit: min_self,
                    comparison: ">=",
                    unit: "m",
                    what: format!(
                        "clearance {} vs {}{}",
                        name(a),
                        name(b),
                        horizon_note(acc.value)
                    ),
                    violations: viol,
                },
                None => empty_result(Check::SelfCollision, "m", ">=", min_self, t0),
            });
        }
        for (check, groups) in [
            (Check::Table, [EnvGroup::Table, EnvGroup::Floor]),
            (Check::Bowls, [EnvGroup::Source, EnvGroup::Target]),
        ] {
            let items: Vec<(&(usize, EnvGroup), &Acc)> = env_acc
                .iter()
                .filter(|(k, _)| groups.contains(&k.1))
                .collect();
            let mut viol: Vec<Violation> = items
                .iter()
                .filter(|(_, a)| a.value < min_env)
                .map(|(k, acc)| Violation {
                    what: format!("{} vs {}", name(k.0), k.1.name()),
                    worst: acc.value,
                    at_s: acc.t,
                })
                .collect();
            viol.sort_by(|a, b| a.worst.total_cmp(&b.worst));
            let w = items.iter().min_by(|a, b| a.1.value.total_cmp(&b.1.value));
            checks.push(match w {
                Some((k, acc)) => CheckResult {
                    check,
                    passed: viol.is_empty(),
                    worst: acc.value,
                    at_s: acc.t,
                    limit: min_env,
                    comparison: ">=",
                    unit: "m",
                    what: format!(
                        "clearance {} vs {}{}",
                        name(k.0),
                        k.1.name(),
                        horizon_note(acc.value)
                    ),
                    violations: viol,
                },
                None => empty_result(check, "m", ">=", min_env, t0),
            });
        }
        let dev_cm = dev.value * 100.0;
        checks.push(CheckResult {
            check: Check::TipDeviation,
            passed: dev_cm <= self.limits.max_tip_deviation_cm,
            worst: dev_cm,
            at_s: dev.t,
            limit: self.limits.max_tip_deviation_cm,
            comparison: "<=",
            unit: "cm",
            what: "spoon bowl centre vs the demo's at the same time".into(),
            violations: Vec::new(),
        });
        checks.push(CheckResult {
            check: Check::TipSpeed,
            passed: speed.value <= self.limits.max_tip_speed,
            worst: speed.value,
            at_s: speed.t,
            limit: self.limits.max_tip_speed,
            comparison: "<=",
            unit: "m/s",
            what: "spoon bowl centre".into(),
            violations: Vec::new(),
        });
        let safe = !capped && !failed_early && checks.iter().all(|c| c.passed);
        Ok(PrecheckReport {
            safe,
            candidate_id: traj.content_hash(),
            checks,
            channels: traj.names().to_vec(),
            waypoints: traj.len(),
            span_s: [t0, t1],
            samples,
            max_point_step_m: step,
            thinnest_shape_m: self.thinnest,
            sampling_capped: capped,
            excluded_pairs: self.excluded_pairs(),
            limits: self.limits.clone(),
            elapsed_s: start.elapsed().as_secs_f64(),
        })
    }

    /// Recomputes the world pieces of the moving bodies (all on the first call).
    fn world_pieces_into(
        &self,
        poses: &[Isometry3<f64>],
        moving: &[bool],
        mut world: Vec<Vec<(parry3d::math::Pose, Point3<f64>)>>,
        first: bool,
    ) -> Vec<Vec<(parry3d::math::Pose, Point3<f64>)>> {
        if first || world.len() != self.bodies.len() {
            return self.world_pieces(poses);
        }
        for (bi, b) in self.bodies.iter().enumerate() {
            if !moving[bi] {
                continue;
            }
            let lp = &poses[b.link];
            for (p, w) in b.pieces.iter().zip(world[bi].iter_mut()) {
                let iso = lp * p.local;
                *w = (
                    psps_sim::convert::pose(&iso),
                    Point3::from(iso.translation.vector),
                );
            }
        }
        world
    }

    /// The largest delta (rad) whose candidate passes every check, by
    /// bisection between 0 (the demo) and the straight-line limit, to
    /// `resolution` (rad). Assumes that safety is lost once as delta grows
    /// (the candidates move away from the demo continuously); the probes
    /// are listed so that a researcher can see it. The candidates come from
    /// `factory`, the one the run uses (its smoother and distance weights),
    /// with the base weights.
    pub fn find_max_delta(
        &self,
        factory: &psps::CandidateFactory,
        resolution: f64,
    ) -> Result<FindMaxReport, PrecheckError> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(PrecheckError::BadLimit {
                field: "resolution",
                message: format!("must be a finite number > 0 (rad), got {resolution}"),
            });
        }
        let start = Instant::now();
        let candidate_error = |delta: f64, e: psps::SearchError| PrecheckError::Candidate {
            delta,
            message: e.to_string(),
        };
        let line = factory
            .line_delta(&self.demo)
            .map_err(|e| candidate_error(f64::INFINITY, e))?;
        let mut probes = Vec::new();
        let probe = |delta: f64, probes: &mut Vec<DeltaProbe>| -> Result<bool, PrecheckError> {
            let cand = factory
                .candidate(&self.demo, delta)
                .map_err(|e| candidate_error(delta, e))?;
            let (safe, failed) = self.is_safe(&cand)?;
            probes.push(DeltaProbe {
                delta,
                safe,
                failed,
            });
            Ok(safe)
        };
        let done = |max_safe, min_unsafe, probes| FindMaxReport {
            max_safe_delta: max_safe,
            min_unsafe_delta: min_unsafe,
            resolution,
            line_delta: line,
            probes,
            elapsed_s: start.elapsed().as_secs_f64(),
        };
        if !probe(0.0, &mut probes)? {
            return Ok(done(None, Some(0.0), probes));
        }
        if probe(line, &mut probes)? {
            return Ok(done(Some(line), None, probes));
        }
        let (mut lo, mut hi) = (0.0, line);
        while hi - lo > resolution {
            let mid = 0.5 * (lo + hi);
            if probe(mid, &mut probes)? {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(done(Some(lo), Some(hi), probes))
    }
}

/// Clearances of one pose (m, signed: negative is a penetration), capped at
/// [`CLEARANCE_HORIZON`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseClearances {
    /// Least distance between a moving robot body and any other (not excluded).
    pub self_collision: f64,
    /// Least distance of a moving body to the table or floor.
    pub table: f64,
    /// Least distance of a moving body to a bowl's walls or floor.
    pub bowls: f64,
}

fn empty_result(
    check: Check,
    unit: &'static str,
    cmp: &'static str,
    limit: f64,
    t0: f64,
) -> CheckResult {
    CheckResult {
        check,
        passed: true,
        worst: if cmp == ">=" { CLEARANCE_HORIZON } else { 0.0 },
        at_s: t0,
        limit,
        comparison: cmp,
        unit,
        what: "nothing to check".into(),
        violations: Vec::new(),
    }
}

/// Pre-checks `candidate` for `robot` holding the scene's spoon among the
/// scene's static `geometry`, with `demo` as the reference (tip deviation,
/// pairs touching at its start). For one check; build a [`Prechecker`] to
/// check many trajectories.
pub fn precheck(
    robot: &RobotModel,
    geometry: &SceneGeometry,
    candidate: &Trajectory,
    demo: &Trajectory,
    limits: &PrecheckLimits,
) -> Result<PrecheckReport, PrecheckError> {
    Prechecker::new(robot, geometry, demo, limits)?.check(candidate)
}
