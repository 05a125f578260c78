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
//!
//! # Modules
//! [`limits`](PrecheckLimits) and the error type at the bottom; the report
//! types over them; the analytic joint checks (`joints`); the sampled checks
//! (`sampling`, over the collision `bodies`); the [`Prechecker`] that runs
//! both (`checker`); [`Prechecker::find_max_delta`] (`find_max`) on top.
//! Each module uses only modules below it.

mod bodies;
mod checker;
mod error;
mod find_max;
mod joints;
mod limits;
#[cfg(test)]
mod mesh_tests;
mod report;
mod sampling;
mod scene;
mod spline;

pub use checker::{precheck, Prechecker};
pub use error::PrecheckError;
pub use limits::{
    PrecheckLimits, CLEARANCE_HORIZON, DEFAULT_ACCELERATION_LIMIT, DEFAULT_FIND_MAX_RESOLUTION,
    DEFAULT_MAX_PENETRATION, DEFAULT_MAX_TIP_DEVIATION_CM, DEFAULT_MAX_TIP_SPEED,
    DEFAULT_SAMPLE_RATE_HZ, DEFAULT_STEP_FRACTION,
};
pub use report::{
    Check, CheckResult, DeltaProbe, ExcludedPair, FindMaxReport, PoseClearances, PrecheckReport,
    Violation,
};
pub use scene::PrecheckScene;
