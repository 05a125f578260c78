//! What can go wrong setting up or running a pre-check.

use std::path::PathBuf;

use psps_sim::robot::RobotError;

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
        /// The field of [`super::PrecheckLimits`].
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
