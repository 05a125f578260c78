//! The rice-serving demonstration generator: what a caretaker would teach
//! Pepper by moving its left arm (kinesthetic teaching), made reproducible.
//!
//! 1. Task-space keyframes for the spoon's bowl centre and tilt, derived from
//!    the scene geometry ([`DemoParams`]): start at the side, raise the arm,
//!    swing over the rims to above the container, approach the
//!    rice container, dip the bowl under the pile surface nearly level (tip
//!    slightly down), drag it forward (tip first), level it while rising,
//!    lift, carry over the target bowl, roll it over to dump, come back up
//!    and hold.
//! 2. Inverse kinematics per keyframe ([`crate::ik`]) with `LElbowYaw` held
//!    at one value (the paper's teacher hardly moved it) and every other
//!    joint at Pepper's standing posture; each keyframe seeds the next, so the
//!    arm stays in one IK branch.
//! 3. Humanizing. Free-space moves with the empty spoon (start -> above the
//!    container, after the dump -> hold) are taught joint by joint: one or
//!    two joints at a time, in slightly overlapping moves with skewed
//!    minimum-jerk profiles, the others flat (held by friction). The task
//!    moves (dip, drag, level, lift, carry, dump, turn back) are taught by
//!    guiding the hand along the IK path ([`Style::Guided`]): all joints
//!    follow with one uneven speed profile and small per-joint lags.
//!    `LElbowYaw` and `LHand` only drift by a few mrad. Moving joints get a
//!    smooth tremor (< 3 mrad, 0.3-1.2 Hz); segment durations vary by ±30%
//!    and short pauses (the teacher regripping) separate them. All draws
//!    come from `ChaCha8Rng::seed_from_u64(seed)`.
//! 4. Sampled at [`DemoParams::waypoints`] evenly spaced times (a steady
//!    joint-state recording), and checked against the joint limits.
//!
//! Bits: the same seed and params give the same trajectory in a release
//! build (`assets/demos/rice-serving.csv` was made so); a debug build
//! differs in the last bits (about 1e-15 rad; cause not pinned down). The
//! linear algebra avoids nalgebra's CPU-dispatched dynamic products, so
//! that machines with different SIMD units agree.
//!
//! Units: m, rad, s.

use std::path::Path;

use nalgebra::{Point3, Vector3};
use psps::{Trajectory, TrajectoryError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::ik::{ArmIk, IkError, IkOptions, IkTarget, Tilt};
use crate::rice::{SceneConfig, SceneError};
use crate::robot::{
    stand_posture, JointPositions, RobotError, RobotModel, LEFT_ARM, LEFT_ARM_IK, SPOON_MOUNT,
};

/// The seed that made `assets/demos/rice-serving.csv`.
pub const DEFAULT_SEED: u64 = 2018;

/// Index of `LElbowYaw` in [`LEFT_ARM`].
const ELBOW_YAW: usize = 2;

/// What can go wrong generating the demonstration.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// The robot model lacks a joint or link the generator needs.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// A keyframe is out of the arm's reach (or blocked by a joint limit).
    #[error("keyframe `{keyframe}`: {error}")]
    Ik {
        /// The keyframe's name.
        keyframe: String,
        /// The solver's report.
        error: Box<IkError>,
    },
    /// A keyframe was reached in position but its tilt is off by more than
    /// [`DemoParams::max_tilt_error`].
    #[error("keyframe `{keyframe}`: tilt off by {tilt_error:.3} rad (limit {limit:.3} rad): move the bowls or change the spoon mount")]
    Tilt {
        /// The keyframe's name.
        keyframe: String,
        /// Tilt error (rad).
        tilt_error: f64,
        /// The limit (rad).
        limit: f64,
    },
    /// A generated value is outside its joint's limits.
    #[error("joint `{joint}` at t = {t:.3} s: {value} rad is outside [{lower}, {upper}]")]
    OutOfLimits {
        /// The joint.
        joint: String,
        /// Time (s).
        t: f64,
        /// The value (rad).
        value: f64,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
    /// A parameter is unusable.
    #[error("demo parameter `{field}`: {message}")]
    Param {
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The scene file could not be read, parsed or validated (the message
    /// names the file and the field).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The trajectory could not be built.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
}

/// Scene geometry and the teacher's habits. Defaults (in brackets) are those
/// of `scenes/rice-serving.toml`; [`DemoParams::from_scene_file`] reads the
/// geometry from a scene file instead.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoParams {
    /// Table top height (m) [0.58].
    pub table_top_z: f64,
    /// Table extent along x (m) [0.22, 0.70].
    pub table_x: [f64; 2],
    /// Table extent along y (m) [-0.40, 0.50].
    pub table_y: [f64; 2],
    /// Rice container centre (x, y) (m) [0.36, 0.22].
    pub source_center: [f64; 2],
    /// Rice container inner radius (m) [0.075].
    pub source_inner_radius: f64,
    /// Rice container wall thickness (m) [0.012].
    pub source_wall: f64,
    /// Height of the container's floor top (m) [0.600].
    pub source_floor_z: f64,
    /// Height of the container's rim (m) [0.660].
    pub source_rim_z: f64,
    /// Height of the settled pile's surface (m) [0.638].
    pub pile_surface_z: f64,
    /// Target bowl centre (x, y) (m) [0.34, 0.00].
    pub target_center: [f64; 2],
    /// Height of the target bowl's rim (m) [0.660].
    pub target_rim_z: f64,
    /// Target bowl inner radius (m) [0.07].
    pub target_inner_radius: f64,
    /// Spoon bowl centre in the `spoon_mount` frame (m) [0.15, 0, -0.03].
    pub bowl_point: [f64; 3],
    /// Spoon bowl inner length along the handle (m) [0.065].
    pub bowl_length: f64,
    /// Spoon bowl inner depth (m) [0.014].
    pub bowl_depth: f64,
    /// Spoon plate and wall thickness (m) [0.003].
    pub spoon_thickness: f64,
    /// Spoon handle: from this point in `spoon_mount` (m) [-0.03, 0, 0] ...
    pub handle_start: [f64; 3],
    /// ... to this one, the bowl's back rim (m) [0.1145, 0, -0.0255].
    pub handle_end: [f64; 3],
    /// How far the bowl centre goes under the pile surface at the end of the
    /// drag (m) [0.0145]: deeper fills the spoon more (0.010 delivered ~14 g,
    /// 0.0145 ~20 g), bounded by the handle and hand passing over the rim.
    pub dip_depth: f64,
    /// Tip-down pitch of the spoon while dipping and dragging (rad) [0.314 = 18°]:
    /// lifts the handle over the container's rim.
    pub scoop_pitch: f64,
    /// Where the bowl enters and how far it is dragged, along the spoon's
    /// horizontal heading from the container centre (m) [0.005, 0.027]
    /// (farther puts the hand into the container wall).
    pub drag: [f64; 2],
    /// Height of the bowl centre after the lift (m) [0.76].
    pub lift_z: f64,
    /// Tip-down pitch at the end of the drag (rad) [0.314 = 18°, as `scoop_pitch`].
    pub drag_end_pitch: f64,
    /// Height above the pile surface where the spoon is level again (m) [0.04].
    pub level_rise: f64,
    /// Pitch when levelled and lifted (rad; negative = tip up) [0].
    pub level_pitch: f64,
    /// Where the level keyframe is along the heading (m) [0.027, straight above
    /// the drag's end].
    pub level_along: f64,
    /// Height of the dip keyframe (where the bowl enters) above the drag's
    /// depth (m) [0.004]: the bowl goes deeper while dragged forward.
    pub dip_above: f64,
    /// Height of the bowl centre above the target rim when carried (m) [0.06].
    pub carry_above_rim: f64,
    /// Roll of the spoon to dump (rad) [-1.92 = -110°].
    pub dump_roll: f64,
    /// The value `LElbowYaw` is held at (rad) [-0.1]: with the yaw held, the
    /// other four joints cannot reach every tilt; -0.1 lets the spoon tip
    /// down ~1.5° more in the rice than -0.3 (more handle clearance over the
    /// rim for the same depth).
    pub elbow_yaw: f64,
    /// `LHand` opening while holding the spoon (0 closed .. 1 open) [0.3].
    pub hand: f64,
    /// The arm at the start (a joint-space pose: the teacher takes the arm
    /// from rest), `LShoulderPitch, LShoulderRoll, LElbowRoll, LWristYaw`
    /// (rad) [0.8, 0.7, -1.4, 0.3] (hand 16 mm clear of the torso): spoon in front of the belly, 9 cm above
    /// the table.
    pub start: [f64; 4],
    /// How far `LShoulderPitch` is first raised (decreased) from `start`
    /// before the arm swings over to the container (rad) [0.25].
    pub raise_pitch: f64,
    /// The arm at the end hold, same joints (rad) [0.7, 0.5, -1.1, 0.3]
    /// (hand >= 3 cm from the torso, spoon clear of the target bowl);
    /// `LWristYaw` is left where the half-way turn back after the dump put it.
    pub end: [f64; 4],
    /// Total duration (s) [14.0]: the paper's demo ran about 14 s.
    pub duration: f64,
    /// Number of waypoints [91] (the paper's n).
    pub waypoints: usize,
    /// Amplitude of the tremor on moving joints (rad) [0.003].
    pub tremor: f64,
    /// Relative spread of segment durations [0.3] (each scaled by 1 ± this).
    pub timing_spread: f64,
    /// Largest accepted tilt error at a keyframe (rad) [0.16 ≈ 9°]; points
    /// along a guided segment may be off by twice as much.
    pub max_tilt_error: f64,
}

impl Default for DemoParams {
    fn default() -> Self {
        Self {
            table_top_z: 0.58,
            table_x: [0.22, 0.70],
            table_y: [-0.40, 0.50],
            source_center: [0.36, 0.22],
            source_inner_radius: 0.075,
            source_wall: 0.012,
            source_floor_z: 0.600,
            source_rim_z: 0.660,
            pile_surface_z: 0.638,
            target_center: [0.34, 0.0],
            target_rim_z: 0.660,
            target_inner_radius: 0.07,
            bowl_point: [0.15, 0.0, -0.03],
            bowl_length: 0.065,
            bowl_depth: 0.014,
            spoon_thickness: 0.003,
            handle_start: [-0.03, 0.0, 0.0],
            handle_end: [0.1145, 0.0, -0.0255],
            dip_depth: 0.0145,
            scoop_pitch: 18f64.to_radians(),
            drag: [0.005, 0.027],
            lift_z: 0.76,
            drag_end_pitch: 18f64.to_radians(),
            level_rise: 0.04,
            level_pitch: 0.0,
            level_along: 0.027,
            dip_above: 0.004,
            carry_above_rim: 0.06,
            dump_roll: -110f64.to_radians(),
            elbow_yaw: -0.1,
            hand: 0.3,
            start: [0.8, 0.7, -1.4, 0.3],
            raise_pitch: 0.25,
            end: [0.7, 0.5, -1.1, 0.3],
            duration: 14.0,
            waypoints: 91,
            tremor: 0.003,
            timing_spread: 0.3,
            max_tilt_error: 0.16,
        }
    }
}

/// Pile surface height above the container floor for the default 1500
/// grains (m), from the physics helper's notes (notes/geometry.md).
pub const DEFAULT_PILE_HEIGHT: f64 = 0.038;

impl DemoParams {
    /// Defaults with the geometry of a rice-serving scene file: `[table]`
    /// `top_z`, `x`, `y`; `[source]` and `[target]` `center`,
    /// `inner_diameter`, `depth`, `floor_thickness`, `wall_thickness`;
    /// `[spoon]` `bowl_center`, `bowl_length`, `bowl_depth`, `thickness`,
    /// `handle_back`, `handle_thickness`. The pile surface is [`DEFAULT_PILE_HEIGHT`] above the
    /// source floor. The file is read by the scene's one reader
    /// ([`SceneConfig::from_file`]).
    pub fn from_scene_file(path: &Path) -> Result<Self, DemoError> {
        let cfg = SceneConfig::from_file(path)?;
        Ok(Self::from_scene_config(&cfg))
    }

    /// [`Self::from_scene_file`] on text already read; `path` labels errors.
    pub fn from_scene_str(text: &str, path: &Path) -> Result<Self, DemoError> {
        let cfg = SceneConfig::from_toml_str(text, path)?;
        Ok(Self::from_scene_config(&cfg))
    }

    /// Defaults with the geometry of a parsed, validated scene (see
    /// [`Self::from_scene_file`] for the fields used; lengths in m).
    // One field per scene key: clearer than one big struct literal whose
    // fields depend on each other.
    #[allow(clippy::field_reassign_with_default)]
    pub fn from_scene_config(c: &SceneConfig) -> Self {
        let mut p = Self::default();
        p.table_top_z = c.table.top_z;
        p.table_x = c.table.x;
        p.table_y = c.table.y;
        p.source_center = c.source.center;
        p.source_inner_radius = c.source.inner_diameter / 2.0;
        p.source_wall = c.source.wall_thickness;
        p.source_floor_z = p.table_top_z + c.source.floor_thickness;
        p.source_rim_z = p.source_floor_z + c.source.depth;
        p.pile_surface_z = p.source_floor_z + DEFAULT_PILE_HEIGHT;
        p.target_center = c.target.center;
        p.target_inner_radius = c.target.inner_diameter / 2.0;
        p.target_rim_z = p.table_top_z + c.target.floor_thickness + c.target.depth;
        let s = &c.spoon;
        let b = s.bowl_center;
        p.bowl_point = b;
        p.bowl_length = s.bowl_length;
        p.bowl_depth = s.bowl_depth;
        p.spoon_thickness = s.thickness;
        p.handle_start = [-s.handle_back, 0.0, 0.0];
        p.handle_end = [
            b[0] - p.bowl_length / 2.0 - p.spoon_thickness,
            0.0,
            b[2] + p.bowl_depth / 2.0 - s.handle_thickness / 2.0,
        ];
        p
    }

    fn validate(&self) -> Result<(), DemoError> {
        let bad = |field, message: &str| {
            Err(DemoError::Param {
                field,
                message: message.to_string(),
            })
        };
        if self.waypoints < psps::MIN_WAYPOINTS {
            return bad("waypoints", "too few waypoints");
        }
        if !(self.duration.is_finite() && self.duration > 1.0) {
            return bad("duration", "must be a finite number of seconds > 1");
        }
        if !(0.0..0.9).contains(&self.timing_spread) {
            return bad("timing_spread", "must be in [0, 0.9)");
        }
        if !(self.tremor.is_finite() && self.tremor >= 0.0) {
            return bad("tremor", "must be finite and >= 0");
        }
        if !(0.02..=0.98).contains(&self.hand) {
            return bad("hand", "must be within LHand's limits [0.02, 0.98]");
        }
        Ok(())
    }
}

/// One task-space keyframe: where the bowl centre goes and how it is tilted.
#[derive(Debug, Clone, PartialEq)]
pub struct Keyframe {
    /// Short name (`start`, `dip`, `dump`, ...).
    pub name: String,
    /// Bowl centre in the world (m).
    pub position: Point3<f64>,
    /// Tilt relative to level.
    pub tilt: Tilt,
    /// Share of the total duration spent reaching it from the previous one
    /// (before the timing spread); 0 for the first.
    pub weight: f64,
    /// The IK solution: [`LEFT_ARM`] order (rad; `LHand` opening).
    pub q: [f64; 6],
    /// Remaining tilt error (rad).
    pub tilt_error: f64,
    /// How the teacher takes the arm here from the previous keyframe.
    pub style: Style,
    /// For [`Style::Guided`]: the IK solutions along the straight task-space
    /// path from the previous keyframe (excluding it, ending with `q`), in
    /// [`LEFT_ARM`] order; empty for [`Style::Sequential`].
    pub path: Vec<[f64; 6]>,
}

/// How the teacher moves the arm between two keyframes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Joint by joint, one or two at a time (free-space moves with an empty
    /// spoon: the teacher bends each joint to where it should be).
    Sequential,
    /// Holding the hand and guiding the spoon along the task (dipping,
    /// scooping, carrying rice, dumping): all joints follow, each with its
    /// own small lag and the teacher's uneven speed.
    Guided,
}

/// Number of IK points along a guided segment.
const GUIDED_STEPS: usize = 8;

/// A joint that changes less than this over a guided segment is left still
/// (rad).
const GUIDED_HOLD: f64 = 0.015;

/// The spoon's horizontal heading (rad, atan2 of the handle's +X projection).
fn heading(ik: &ArmIk<'_>, q: &[f64]) -> Result<f64, IkError> {
    let (pose, _) = ik.tool(q)?;
    let x = pose.rotation * Vector3::x();
    Ok(x.y.atan2(x.x))
}

/// Solves the task-space keyframes (step 2 above) for `model` (Pepper with
/// the `spoon_mount` frame).
pub fn keyframes(model: &RobotModel, params: &DemoParams) -> Result<Vec<Keyframe>, DemoError> {
    params.validate()?;
    let mut base: JointPositions = stand_posture();
    base.insert("LElbowYaw".into(), params.elbow_yaw);
    base.insert("LHand".into(), params.hand);
    let joints = [
        LEFT_ARM_IK[0],
        LEFT_ARM_IK[1],
        LEFT_ARM_IK[3],
        LEFT_ARM_IK[4],
    ];
    let bp = params.bowl_point;
    let ik = ArmIk::new(
        model,
        &base,
        SPOON_MOUNT,
        Point3::new(bp[0], bp[1], bp[2]),
        &joints,
    )
    .map_err(|error| DemoError::Ik {
        keyframe: "setup".into(),
        error: Box::new(error),
    })?;
    let opts = IkOptions {
        limit_margin: 0.02,
        ..IkOptions::default()
    };
    let c = params.source_center;
    let scoop_z = params.pile_surface_z - params.dip_depth;
    let scoop = Tilt {
        pitch: params.scoop_pitch,
        roll: 0.0,
    };
    let solve = |name: &str, p: Point3<f64>, tilt: Tilt, seed: &[f64], limit: f64| {
        let s = ik
            .solve(
                &IkTarget {
                    position: p,
                    tilt: Some(tilt),
                },
                seed,
                &opts,
            )
            .map_err(|error| DemoError::Ik {
                keyframe: name.to_string(),
                error: Box::new(error),
            })?;
        if s.tilt_error > limit {
            return Err(DemoError::Tilt {
                keyframe: name.to_string(),
                tilt_error: s.tilt_error,
                limit,
            });
        }
        Ok(s)
    };
    // The heading the spoon takes in the container decides where "forward"
    // (tip first) is for the drag.
    let seed0 = [0.8, 0.6, -0.7, 0.4];
    let probe = solve(
        "probe",
        Point3::new(c[0], c[1], scoop_z),
        scoop,
        &seed0,
        params.max_tilt_error,
    )?;
    let h = heading(&ik, &probe.q).map_err(|error| DemoError::Ik {
        keyframe: "probe".into(),
        error: Box::new(error),
    })?;
    let along = |d: f64, z: f64| Point3::new(c[0] + d * h.cos(), c[1] + d * h.sin(), z);
    let t = params.target_center;
    let carry_z = params.target_rim_z + params.carry_above_rim;
    let level = Tilt::LEVEL;
    let drag_end = Tilt {
        pitch: params.drag_end_pitch,
        roll: 0.0,
    };
    let lifted = Tilt {
        pitch: params.level_pitch,
        roll: 0.0,
    };
    enum Aim {
        Task(Point3<f64>, Tilt),
        Joints([f64; 4]),
        /// Joint-space, with `LWristYaw` left where it was.
        JointsKeepWrist([f64; 4]),
    }
    use Style::{Guided, Sequential};
    let dump = Tilt {
        pitch: 0.0,
        roll: params.dump_roll,
    };
    // Above the container the spoon is only half tipped (the arm cannot
    // tip it fully that high with LElbowYaw held).
    let half_scoop = Tilt {
        pitch: 0.5 * params.scoop_pitch,
        roll: 0.0,
    };
    let half_back = Tilt {
        pitch: 0.0,
        roll: 0.5 * params.dump_roll,
    };
    let plan: Vec<(&str, Aim, f64, Style)> = vec![
        ("start", Aim::Joints(params.start), 0.0, Sequential),
        // First raise the arm (LShoulderPitch only), so that the spoon
        // swings over the target bowl's and the container's rims on its
        // way to the container instead of through them.
        (
            "raise",
            Aim::Joints([
                params.start[0] - params.raise_pitch,
                params.start[1],
                params.start[2],
                params.start[3],
            ]),
            0.8,
            Sequential,
        ),
        (
            "approach",
            Aim::Task(
                along(params.drag[0], params.source_rim_z + 0.06),
                half_scoop,
            ),
            1.6,
            Sequential,
        ),
        (
            "dip",
            Aim::Task(along(params.drag[0], scoop_z + params.dip_above), scoop),
            1.2,
            Guided,
        ),
        (
            "drag",
            Aim::Task(along(params.drag[1], scoop_z), drag_end),
            1.3,
            Guided,
        ),
        (
            "level",
            Aim::Task(
                along(
                    params.level_along,
                    params.pile_surface_z + params.level_rise,
                ),
                lifted,
            ),
            1.0,
            Guided,
        ),
        (
            "lift",
            Aim::Task(along(0.5 * params.drag[1], params.lift_z), lifted),
            1.3,
            Guided,
        ),
        (
            "carry",
            Aim::Task(Point3::new(t[0], t[1], carry_z), level),
            1.9,
            Guided,
        ),
        (
            "dump",
            Aim::Task(Point3::new(t[0], t[1], carry_z), dump),
            2.2,
            Guided,
        ),
        // The spoon is empty: the teacher turns it only half way back.
        (
            "back",
            Aim::Task(Point3::new(t[0], t[1], carry_z + 0.03), half_back),
            1.6,
            Guided,
        ),
        ("end", Aim::JointsKeepWrist(params.end), 1.3, Sequential),
    ];
    let full = |q: &[f64]| [q[0], q[1], params.elbow_yaw, q[2], q[3], params.hand];
    let mut out: Vec<Keyframe> = Vec::with_capacity(plan.len());
    let mut seed = probe.q.clone();
    for (name, aim, weight, style) in plan {
        let (q, position, tilt, tilt_error, path) = match aim {
            Aim::Task(p, tilt) => {
                let mut path = Vec::new();
                if let (Guided, Some(prev)) = (style, out.last()) {
                    for k in 1..GUIDED_STEPS {
                        let f = k as f64 / GUIDED_STEPS as f64;
                        let pk = prev.position + (p - prev.position) * f;
                        let tk = Tilt {
                            pitch: prev.tilt.pitch + (tilt.pitch - prev.tilt.pitch) * f,
                            roll: prev.tilt.roll + (tilt.roll - prev.tilt.roll) * f,
                        };
                        // Points on the way may be off by twice as much.
                        let limit = if name == "back" {
                            f64::INFINITY
                        } else {
                            2.0 * params.max_tilt_error
                        };
                        let s = solve(name, pk, tk, &seed, limit)?;
                        seed = s.q.clone();
                        path.push(full(&s.q));
                    }
                }
                // After the dump the spoon is empty: its tilt is a wish only.
                let limit = if name == "back" {
                    f64::INFINITY
                } else {
                    params.max_tilt_error
                };
                let s = solve(name, p, tilt, &seed, limit)?;
                seed = s.q.clone();
                if style == Guided {
                    path.push(full(&s.q));
                }
                (s.q, p, tilt, s.tilt_error, path)
            }
            Aim::Joints(_) | Aim::JointsKeepWrist(_) => {
                let q = match aim {
                    Aim::JointsKeepWrist(mut q) => {
                        q[3] = seed[3];
                        q
                    }
                    Aim::Joints(q) => q,
                    Aim::Task(..) => unreachable!("matched above"),
                };
                let (pose, p) = ik.tool(&q).map_err(|error| DemoError::Ik {
                    keyframe: name.to_string(),
                    error: Box::new(error),
                })?;
                (
                    q.to_vec(),
                    p,
                    Tilt::of_rotation(&pose.rotation),
                    0.0,
                    Vec::new(),
                )
            }
        };
        out.push(Keyframe {
            name: name.to_string(),
            position,
            tilt,
            weight,
            q: full(&q),
            tilt_error,
            style: if path.is_empty() { Sequential } else { style },
            path,
        });
    }
    Ok(out)
}

/// A stretch of one joint's motion: from `path[0]` through `path[1..]`
/// (evenly spaced in the path parameter) over `[t0, t1]` (s), timed by a
/// skewed minimum-jerk profile, with tremor while the hand is on it.
#[derive(Debug, Clone)]
struct Piece {
    j: usize,
    t0: f64,
    t1: f64,
    path: Vec<f64>,
    skew: f64,
    tremor: [(f64, f64, f64); 3],
}

/// Three random sinusoids (amplitude rad, frequency Hz, phase rad) whose
/// amplitudes add up to at most `amp`.
fn tremor(rng: &mut ChaCha8Rng, amp: f64) -> [(f64, f64, f64); 3] {
    let mut out = [(0.0, 0.0, 0.0); 3];
    for tr in &mut out {
        *tr = (
            amp * rng.random_range(0.3..1.0) / 3.0,
            rng.random_range(0.3..1.2),
            rng.random_range(0.0..std::f64::consts::TAU),
        );
    }
    out
}

impl Piece {
    fn value(&self, t: f64) -> f64 {
        let s = ((t - self.t0) / (self.t1 - self.t0)).clamp(0.0, 1.0);
        let s = s.powf(self.skew);
        let m = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        // Piecewise linear along the path (its points are close together).
        let segs = (self.path.len() - 1) as f64;
        let x = m * segs;
        let k = (x.floor() as usize).min(self.path.len() - 2);
        let f = x - k as f64;
        let q = self.path[k] + (self.path[k + 1] - self.path[k]) * f;
        let env = (std::f64::consts::PI * s).sin().powi(2);
        let tr: f64 = self
            .tremor
            .iter()
            .map(|&(a, fr, ph)| a * (std::f64::consts::TAU * fr * (t - self.t0) + ph).sin())
            .sum();
        q + env * tr
    }
}

/// The rice-serving demonstration: keyframes ([`keyframes`]) humanized with
/// draws from `seed` and sampled at `params.waypoints` times evenly spread
/// over `params.duration`. Columns [`LEFT_ARM`] (rad; `LHand` opening).
/// Same model, params and seed give the same bits.
pub fn generate_demo(
    model: &RobotModel,
    params: &DemoParams,
    seed: u64,
) -> Result<Trajectory, DemoError> {
    let kf = keyframes(model, params)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Uneven segment durations and pauses (the teacher regripping), scaled
    // to leave a still start and end.
    let hold_start = 0.5;
    let hold_end = 0.7;
    let mut w: Vec<f64> = kf
        .iter()
        .skip(1)
        .map(|k| k.weight * (1.0 + params.timing_spread * rng.random_range(-1.0..1.0)))
        .collect();
    let pauses: Vec<f64> = (0..w.len())
        .map(|i| {
            if i == 0 {
                0.0
            } else {
                rng.random_range(0.05..0.35)
            }
        })
        .collect();
    let total: f64 = w.iter().sum();
    let span = params.duration - hold_start - hold_end - pauses.iter().sum::<f64>();
    if span <= 1.0 {
        return Err(DemoError::Param {
            field: "duration",
            message: format!("{} s leaves no time to move", params.duration),
        });
    }
    for x in &mut w {
        *x *= span / total;
    }
    let mut pieces: Vec<Piece> = Vec::new();
    let mut cur = kf[0].q;
    let mut t = hold_start;
    for (seg, dur) in w.iter().enumerate() {
        t += pauses[seg];
        let b = &kf[seg + 1];
        match b.style {
            Style::Guided => {
                // All joints follow the IK path with one (skewed) speed
                // profile; each joint lags a little.
                let skew = rng.random_range(0.8..1.25);
                for j in 0..LEFT_ARM.len() {
                    // Joints that barely change stay where friction holds them.
                    if j == ELBOW_YAW || j == 5 || (b.q[j] - cur[j]).abs() < GUIDED_HOLD {
                        continue;
                    }
                    let mut pts = vec![cur[j]];
                    pts.extend(b.path.iter().map(|q| q[j]));
                    let lag = rng.random_range(0.0..0.04) * dur;
                    pieces.push(Piece {
                        j,
                        t0: t + lag,
                        t1: t + dur,
                        path: pts,
                        skew,
                        tremor: tremor(&mut rng, params.tremor),
                    });
                    cur[j] = b.q[j];
                }
            }
            Style::Sequential => {
                // The joints the teacher must move, largest change first;
                // LElbowYaw and LHand are held.
                let mut js: Vec<usize> = (0..LEFT_ARM.len())
                    .filter(|&j| j != ELBOW_YAW && j != 5 && (b.q[j] - cur[j]).abs() > 0.005)
                    .collect();
                js.sort_by(|&x, &y| {
                    (b.q[y] - cur[y])
                        .abs()
                        .total_cmp(&(b.q[x] - cur[x]).abs())
                        .then(x.cmp(&y))
                });
                let mut groups: Vec<Vec<usize>> = Vec::new();
                let mut k = 0;
                while k < js.len() {
                    let two = k + 1 < js.len() && rng.random_bool(0.55);
                    let n = if two { 2 } else { 1 };
                    groups.push(js[k..k + n].to_vec());
                    k += n;
                }
                // Share the segment by the size of each group's change;
                // consecutive moves overlap by up to a third.
                let sizes: Vec<f64> = groups
                    .iter()
                    .map(|g| {
                        g.iter()
                            .map(|&j| (b.q[j] - cur[j]).abs())
                            .fold(0.0, f64::max)
                            .sqrt()
                            + 0.15
                    })
                    .collect();
                let sum: f64 = sizes.iter().sum();
                let mut start = t;
                for (g, size) in groups.iter().zip(&sizes) {
                    let len = dur * size / sum * 1.3;
                    let overlap = len * rng.random_range(0.15..0.35);
                    let t0 = (start - overlap).max(t);
                    let t1 = (t0 + len).min(t + dur);
                    let skew = rng.random_range(0.8..1.25);
                    for &j in g {
                        let lag = rng.random_range(0.0..0.08) * (t1 - t0);
                        pieces.push(Piece {
                            j,
                            t0: t0 + lag,
                            t1,
                            path: vec![cur[j], b.q[j]],
                            skew,
                            tremor: tremor(&mut rng, params.tremor),
                        });
                        cur[j] = b.q[j];
                    }
                    start = t1;
                }
            }
        }
        t += dur;
    }
    // Evaluate: each joint is its last started piece's value (the pieces of
    // one joint are sequential and chained from keyframe to keyframe).
    let n = params.waypoints;
    let dt = params.duration / (n - 1) as f64;
    let times: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let mut channels = vec![vec![0.0; n]; LEFT_ARM.len()];
    for (j, ch) in channels.iter_mut().enumerate() {
        let mine: Vec<&Piece> = pieces.iter().filter(|m| m.j == j).collect();
        for (i, &ti) in times.iter().enumerate() {
            ch[i] = match mine.iter().rev().find(|m| m.t0 <= ti) {
                Some(m) => m.value(ti),
                None => kf[0].q[j],
            };
        }
    }
    // LElbowYaw and LHand: held, with a slow drift of a few milliradians
    // (the teacher's other hand brushing them).
    for &j in &[ELBOW_YAW, 5] {
        let amp = if j == ELBOW_YAW { 0.006 } else { 0.004 };
        let f = rng.random_range(0.03..0.08);
        let ph = rng.random_range(0.0..std::f64::consts::TAU);
        for (i, &ti) in times.iter().enumerate() {
            channels[j][i] += amp * ((std::f64::consts::TAU * f * ti + ph).sin() - ph.sin());
        }
    }
    for (j, name) in LEFT_ARM.iter().enumerate() {
        let joint = model.joint(name).ok_or_else(|| RobotError::UnknownJoint {
            robot: model.name().to_string(),
            joint: name.to_string(),
        })?;
        for (i, &v) in channels[j].iter().enumerate() {
            if !joint.within_limits(v) {
                return Err(DemoError::OutOfLimits {
                    joint: name.to_string(),
                    t: times[i],
                    value: v,
                    lower: joint.lower,
                    upper: joint.upper,
                });
            }
        }
    }
    Ok(Trajectory::from_columns(
        times,
        LEFT_ARM.iter().map(|s| s.to_string()).collect(),
        channels,
        "<demo_rice>",
    )?)
}

/// Measurements of a left-arm trajectory in the rice-serving scene, from
/// forward kinematics (no physics): how rough it is and how close the arm and
/// spoon come to the furniture. Lengths in m, angles in rad.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoMeasures {
    /// Finite-difference roughness of the waypoints (rad²/s⁴, the paper's
    /// measure: demo 9.78, learned 0.461).
    pub fd_roughness: f64,
    /// Lowest point of the forearm, elbow and hand collision shapes above the
    /// table top, where they are over the table (m).
    pub min_arm_table_clearance: f64,
    /// Lowest point of those shapes above the rice container's rim, where
    /// they are over the container (m; `+inf` if never).
    pub min_arm_rim_clearance: f64,
    /// Lowest point of the spoon handle's centre line, less half its
    /// thickness, above the container rim where the handle crosses the wall
    /// ring (m; `+inf` if never).
    pub min_handle_rim_clearance: f64,
    /// Lowest point of the bowl's plate above the container floor while the
    /// bowl is inside the container (m; `+inf` if never).
    pub min_bowl_floor_clearance: f64,
    /// How far the bowl centre went below the pile surface inside the
    /// container (m; negative if it never did).
    pub max_dip_depth: f64,
    /// Largest tilt of the spoon while carrying: after the deepest dip, until
    /// the bowl centre first comes within the target bowl's radius (rad).
    pub max_carry_tilt: f64,
    /// Largest tilt over the target bowl (rad): the dump.
    pub max_dump_tilt: f64,
    /// Range of `LElbowYaw` over the trajectory (rad).
    pub elbow_yaw_range: f64,
    /// Largest joint speed as a fraction of the URDF velocity limit.
    pub max_speed_fraction: f64,
}

/// Sample points (link frame) of a collision shape: corners and rims.
fn shape_points(s: &crate::robot::Shape) -> Vec<Point3<f64>> {
    use crate::robot::ShapeKind;
    let mut pts = Vec::new();
    match &s.kind {
        ShapeKind::Box { half_extents: h } => {
            for i in 0..8 {
                let sx = if i & 1 == 0 { -h.x } else { h.x };
                let sy = if i & 2 == 0 { -h.y } else { h.y };
                let sz = if i & 4 == 0 { -h.z } else { h.z };
                pts.push(Point3::new(sx, sy, sz));
            }
        }
        ShapeKind::Cylinder {
            radius,
            half_length,
        }
        | ShapeKind::Capsule {
            radius,
            half_length,
        } => {
            for k in 0..16 {
                let a = k as f64 * std::f64::consts::TAU / 16.0;
                for z in [-*half_length, *half_length] {
                    pts.push(Point3::new(radius * a.cos(), radius * a.sin(), z));
                }
            }
        }
        ShapeKind::Sphere { radius } => {
            for k in 0..16 {
                let a = k as f64 * std::f64::consts::TAU / 16.0;
                pts.push(Point3::new(radius * a.cos(), radius * a.sin(), 0.0));
                pts.push(Point3::new(radius * a.cos(), 0.0, radius * a.sin()));
            }
        }
        ShapeKind::Mesh { .. } => {}
    }
    pts.into_iter().map(|p| s.origin * p).collect()
}

/// Measures `traj` (columns named after left-arm joints; other joints at
/// the standing posture) in the scene described by `params`, sampling
/// `substeps` linear interpolants per waypoint interval.
pub fn measure(
    model: &RobotModel,
    params: &DemoParams,
    traj: &Trajectory,
    substeps: usize,
) -> Result<DemoMeasures, DemoError> {
    use psps::Cost;
    let substeps = substeps.max(1);
    let mut base = stand_posture();
    let mut cols = Vec::new();
    for (j, name) in traj.names().iter().enumerate() {
        let ji = model
            .joint_index(name)
            .ok_or_else(|| RobotError::UnknownJoint {
                robot: model.name().to_string(),
                joint: name.clone(),
            })?;
        base.insert(name.clone(), traj.channel(j)[0]);
        cols.push(ji);
    }
    let mut v = model.positions_from_map(&base)?;
    let arm_links = ["LElbow", "LForeArm", "l_wrist"];
    let mut arm_pts = Vec::new();
    for l in arm_links {
        let li = model.link_index(l).ok_or_else(|| RobotError::UnknownLink {
            robot: model.name().to_string(),
            link: l.to_string(),
        })?;
        for s in &model.links()[li].collisions {
            for p in shape_points(s) {
                arm_pts.push((li, p));
            }
        }
    }
    let mount = model
        .link_index(SPOON_MOUNT)
        .ok_or_else(|| RobotError::UnknownLink {
            robot: model.name().to_string(),
            link: SPOON_MOUNT.to_string(),
        })?;
    let bp = Vector3::from(params.bowl_point);
    let below = params.bowl_depth / 2.0 + params.spoon_thickness;
    let plate: Vec<Point3<f64>> = [-0.5, 0.0, 0.5]
        .iter()
        .map(|f| Point3::from(bp + Vector3::new(f * params.bowl_length, 0.0, -below)))
        .collect();
    let hs = Vector3::from(params.handle_start);
    let he = Vector3::from(params.handle_end);
    let handle_half = 0.0025;
    let sc = Vector3::new(params.source_center[0], params.source_center[1], 0.0);
    let tc = Vector3::new(params.target_center[0], params.target_center[1], 0.0);
    let hdist =
        |p: &Point3<f64>, c: &Vector3<f64>| ((p.x - c.x).powi(2) + (p.y - c.y).powi(2)).sqrt();
    let r_in = params.source_inner_radius;
    let r_out = r_in + params.source_wall;
    let over_table = |p: &Point3<f64>| {
        p.x >= params.table_x[0]
            && p.x <= params.table_x[1]
            && p.y >= params.table_y[0]
            && p.y <= params.table_y[1]
    };
    let mut m = DemoMeasures {
        fd_roughness: psps::FdRoughness.cost(traj),
        min_arm_table_clearance: f64::INFINITY,
        min_arm_rim_clearance: f64::INFINITY,
        min_handle_rim_clearance: f64::INFINITY,
        min_bowl_floor_clearance: f64::INFINITY,
        max_dip_depth: f64::NEG_INFINITY,
        max_carry_tilt: 0.0,
        max_dump_tilt: 0.0,
        elbow_yaw_range: 0.0,
        max_speed_fraction: 0.0,
    };
    if let Some(j) = traj.names().iter().position(|n| n == "LElbowYaw") {
        let c = traj.channel(j);
        let (lo, hi) = c
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        m.elbow_yaw_range = hi - lo;
    }
    let times = traj.times();
    for (j, &ji) in cols.iter().enumerate() {
        let vel = model.joints()[ji].velocity;
        let c = traj.channel(j);
        for i in 1..times.len() {
            let s = (c[i] - c[i - 1]).abs() / (times[i] - times[i - 1]);
            if vel > 0.0 {
                m.max_speed_fraction = m.max_speed_fraction.max(s / vel);
            }
        }
    }
    let mut deepest_time = f64::INFINITY;
    let mut samples = Vec::new();
    for i in 0..times.len() - 1 {
        for k in 0..substeps {
            let f = k as f64 / substeps as f64;
            samples.push((i, f));
        }
    }
    samples.push((times.len() - 2, 1.0));
    let mut tilts = Vec::with_capacity(samples.len());
    for &(i, f) in &samples {
        for (j, &ji) in cols.iter().enumerate() {
            let c = traj.channel(j);
            v[ji] = c[i] + f * (c[i + 1] - c[i]);
        }
        let t = times[i] + f * (times[i + 1] - times[i]);
        let poses = model.fk_slice(&v)?;
        for &(li, p) in &arm_pts {
            let w = poses.by_index(li) * p;
            if over_table(&w) {
                m.min_arm_table_clearance = m.min_arm_table_clearance.min(w.z - params.table_top_z);
            }
            if hdist(&w, &sc) <= r_out {
                m.min_arm_rim_clearance = m.min_arm_rim_clearance.min(w.z - params.source_rim_z);
            }
        }
        let mp = poses.by_index(mount);
        for k in 0..=40 {
            let p = mp * Point3::from(hs + (he - hs) * (k as f64 / 40.0));
            let d = hdist(&p, &sc);
            if d >= r_in && d <= r_out {
                m.min_handle_rim_clearance = m
                    .min_handle_rim_clearance
                    .min(p.z - handle_half - params.source_rim_z);
            }
        }
        let centre = mp * Point3::from(bp);
        if hdist(&centre, &sc) < r_in {
            for p in &plate {
                let w = mp * p;
                m.min_bowl_floor_clearance =
                    m.min_bowl_floor_clearance.min(w.z - params.source_floor_z);
            }
            let depth = params.pile_surface_z - centre.z;
            if depth > m.max_dip_depth {
                m.max_dip_depth = depth;
                deepest_time = t;
            }
        }
        let tilt = (mp.rotation * Vector3::z()).angle(&Vector3::z());
        tilts.push((t, tilt, hdist(&centre, &tc)));
    }
    // Carrying: from the deepest dip until the bowl first reaches the target.
    let arrival = tilts
        .iter()
        .find(|&&(t, _, d)| t > deepest_time && d < params.target_inner_radius)
        .map_or(f64::INFINITY, |&(t, _, _)| t);
    for (t, tilt, d) in tilts {
        if d < params.target_inner_radius {
            m.max_dump_tilt = m.max_dump_tilt.max(tilt);
        }
        if t > deepest_time && t < arrival {
            m.max_carry_tilt = m.max_carry_tilt.max(tilt);
        }
    }
    Ok(m)
}
