//! A rice-serving scene file loaded for the pre-check.

use std::path::{Path, PathBuf};

use psps::Trajectory;
use psps_sim::rice::geometry::SceneGeometry;
use psps_sim::rice::SceneConfig;
use psps_sim::robot::RobotModel;

use super::error::PrecheckError;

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
