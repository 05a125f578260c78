//! The rice-serving world in rapier3d 0.36: Pepper's left arm (kinematic
//! links driven by forward kinematics of a joint trajectory) holding a
//! spoon, a table, a rice container full of grains and a target bowl.
//!
//! Flow: [`RiceScene::from_file`] (scene TOML, URDF, demo) ->
//! [`RiceScene::settle`] (pour and settle once per seed; cache it) ->
//! [`rollout`] (restore the snapshot, play the trajectory, settle, record)
//! -> [`RolloutRecord`] / [`RolloutSummary`].
//!
//! Units: m, s, g, rad. World frame: Z up, floor at z = 0, the robot base
//! at the origin facing +X, its left side toward +Y.

pub mod calibrate;
pub mod config;
pub(crate) mod drive;
pub mod geometry;
pub(crate) mod particles;
pub mod record;
pub mod regions;
pub(crate) mod robot_driver;
pub mod rolling;
pub mod rollout;
pub mod spoon;
pub mod world;

pub use config::{FoodConfig, PileSeeds, SceneConfig, SceneError};
pub use record::{RegionMasses, RolloutRecord, RolloutSummary};
pub use regions::Region;
pub use rollout::{
    plain_rapier_wall_s, rollout, rollout_observed, rollout_spoon_path,
    rollout_spoon_path_observed, Motion, NoObserver, RolloutError, RolloutFrame, RolloutObserver,
    RolloutOptions, RolloutStart,
};
pub use spoon::{SpoonKey, SpoonPath};
pub use world::{RiceScene, SettleReport, SettledScene};
