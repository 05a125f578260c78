//! What drives the kinematic parts of a rollout (the robot's links and the
//! spoon), and why a rollout could not run: the types the rollout, the
//! robot binding and the scene share, below all three.

use rapier3d::na::Isometry3;

use super::geometry::Piece;
use super::record::JointLimitFlag;

/// Why a rollout could not run (bad input; a blow-up is not an error but
/// an invalid record).
#[derive(Debug, thiserror::Error)]
pub enum RolloutError {
    /// The scene has no robot model (built with `RiceScene::spoon_only`).
    #[error("the scene has no robot model: a joint trajectory needs one")]
    NoRobot,
    /// The trajectory names a joint the robot lacks. (The message leaves the
    /// trajectory's file to the caller, which knows it.)
    #[error("channel `{joint}` is not a moving joint of the robot (known: {known})")]
    UnknownJoint {
        /// The channel name.
        joint: String,
        /// The robot's movable joints.
        known: String,
    },
    /// Too few waypoints to interpolate. (The caller names the file.)
    #[error("{found} waypoints, at least {min} are needed")]
    TooShort {
        /// Waypoints found.
        found: usize,
        /// Least number.
        min: usize,
    },
    /// Forward kinematics failed.
    #[error("forward kinematics: {0}")]
    Kinematics(String),
}

/// A kinematic part (a robot link, or the spoon) and its pieces in its own frame.
pub struct KinPart {
    /// The link's name (`"spoon"` for the spoon).
    pub name: String,
    /// Collision pieces in the part's frame.
    pub pieces: Vec<Piece>,
    /// Index of the parent part in the kinematic tree (self-contacts between
    /// a part and its parent are not reported).
    pub parent: Option<usize>,
}

/// What drives the kinematic parts.
pub(crate) trait Driver {
    /// The parts; the spoon is part `spoon_index()`.
    fn parts(&self) -> Vec<KinPart>;
    /// Index of the spoon (its frame is the spoon mount).
    fn spoon_index(&self) -> usize;
    /// Start time (s).
    fn t0(&self) -> f64;
    /// End time (s).
    fn t_end(&self) -> f64;
    /// Poses of every part at time `t` (world); records limit flags.
    fn poses(&mut self, t: f64, out: &mut Vec<Isometry3<f64>>) -> Result<(), RolloutError>;
    /// Joint-limit excursions seen so far, closed at `t_end`.
    fn limit_flags(&mut self) -> Vec<JointLimitFlag> {
        Vec::new()
    }
}
