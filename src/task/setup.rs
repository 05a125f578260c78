//! What every task is made from, whatever its kind: the overrides a command
//! applies to a scene file, where the demonstration came from, the provenance
//! helpers (absolute paths, file hashes), the candidate and the verdict
//! writer.

use std::path::{Path, PathBuf};

use psps::{CandidateFactory, Teacher, Trajectory};
use psps_oracles::provenance::Provenance;
use psps_oracles::verdicts::{RecordingTeacher, VerdictWriter};
use psps_sim::robot::RobotModel;
use serde::Serialize;

use super::error::TaskError;

/// Where a demonstration came from (`summary.json` `demo`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum DemoSource {
    /// Read from a file.
    File {
        /// The path as given.
        path: String,
    },
    /// Drawn by the scene's generator.
    Generated {
        /// The seed.
        seed: u64,
    },
}

impl DemoSource {
    /// The path, or `generated (seed S)`.
    pub fn describe(&self) -> String {
        match self {
            DemoSource::File { path } => path.clone(),
            DemoSource::Generated { seed } => format!("generated (seed {seed})"),
        }
    }
}

/// What a command changes about a scene file's setup. `None` everywhere
/// (the default) is the scene as written.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// The demonstration file instead of the scene's `demo` (`--demo`).
    pub demo: Option<PathBuf>,
    /// feeding-2d: draw the demonstration from the scene's generator with
    /// this seed (`--demo-seed`).
    pub demo_seed: Option<u64>,
    /// rice-serving: a robot model instead of the scene's `urdf` (`--urdf`).
    pub urdf: Option<UrdfOverride>,
    /// rice-serving: the whole physics section (a recorded setup), applied
    /// before `physics_rate_hz` and `solver_iterations`.
    pub physics: Option<psps_sim::rice::config::PhysicsConfig>,
    /// rice-serving: physics steps per second (Hz, `--physics-rate`).
    pub physics_rate_hz: Option<f64>,
    /// rice-serving: rapier solver iterations per step (`--solver-iterations`).
    pub solver_iterations: Option<usize>,
    /// rice-serving: the food preset (a key of the scene's `food_presets`, `--food`).
    pub food: Option<String>,
    /// rice-serving: success iff the target bowl holds at least this
    /// fraction of the demo's mass (in (0, 1]; default 0.5, `--threshold`).
    pub threshold: Option<f64>,
    /// rice-serving: the pile seed (0, the default: the scene's settled pile;
    /// K: pile K, see the scene's `settle.seeds`; `--seed`).
    pub seed: Option<u64>,
}

/// A user's robot description (`--urdf`): the resolved model and its file.
#[derive(Debug, Clone)]
pub struct UrdfOverride {
    /// The URDF file (meshes resolved from it).
    pub path: PathBuf,
    /// The model, with the spoon mount added if it had none.
    pub model: RobotModel,
}

/// What every task has, whatever its kind: its name, scene file, the
/// demonstration and where it came from, the one candidate factory and the
/// provenance its records carry. Each task holds one and derefs to it, so
/// `task.demo()`, `task.candidate(delta)`, `task.recorder(..)` are the same
/// on both kinds.
#[derive(Debug, Clone)]
pub struct TaskBase {
    pub(super) name: String,
    pub(super) scene_file: PathBuf,
    pub(super) demo: Trajectory,
    pub(super) demo_source: DemoSource,
    pub(super) factory: CandidateFactory,
    pub(super) provenance: Provenance,
}

impl TaskBase {
    /// The scene's name (the file stem, e.g. `rice-serving`), used in records.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The scene file.
    pub fn scene_file(&self) -> &Path {
        &self.scene_file
    }

    /// The demonstration (channels in the task's unit, px or rad; times in s).
    pub fn demo(&self) -> &Trajectory {
        &self.demo
    }

    /// Where the demonstration came from.
    pub fn demo_source(&self) -> &DemoSource {
        &self.demo_source
    }

    /// The one candidate factory: search, pre-check, sweep and compare use it.
    pub fn factory(&self) -> &CandidateFactory {
        &self.factory
    }

    /// The candidate for `delta` (the task's unit, >= 0) with the base weights.
    pub fn candidate(&self, delta: f64) -> Result<Trajectory, TaskError> {
        candidate(&self.factory, &self.demo, delta)
    }

    /// `traj` drives this task's channels (the demo's, in order), else bad
    /// input: "`what` has channels [..], but the KIND scene FILE drives [..]".
    /// Checked before any physics (a 2D path given to a rice-serving scene).
    pub fn check_channels(&self, traj: &Trajectory, what: &str) -> Result<(), TaskError> {
        let want = self.demo.names();
        if traj.names() == want {
            return Ok(());
        }
        Err(TaskError::Input(format!(
            "{what} has channels [{}], but the {} scene {} drives [{}]",
            traj.names().join(", "),
            self.provenance.kind,
            self.scene_file.display(),
            want.join(", ")
        )))
    }

    /// What every record of this task names: scene, demo, URDF, physics,
    /// food, threshold and pile seed.
    pub fn provenance(&self) -> &Provenance {
        &self.provenance
    }

    /// Wraps `teacher` so that every verdict is appended to `path` (created,
    /// or truncated) as a JSON line with the candidate and this task's
    /// provenance.
    pub fn recorder<'a>(
        &self,
        teacher: Box<dyn Teacher + 'a>,
        path: &Path,
    ) -> Result<Box<dyn Teacher + 'a>, TaskError> {
        recorder(&self.name, &self.provenance, teacher, path)
    }
}

/// `factory`'s distance weights are valid, else bad input naming `--endpoint-weight`.
pub fn check_factory(factory: &CandidateFactory) -> Result<(), TaskError> {
    factory
        .distance
        .validate()
        .map_err(|e| TaskError::Input(format!("--endpoint-weight: {}", e.message)))
}

/// The candidate for `delta` from `factory` (an internal error if the
/// smoother fails).
pub fn candidate(
    factory: &CandidateFactory,
    demo: &Trajectory,
    delta: f64,
) -> Result<Trajectory, TaskError> {
    factory
        .candidate(demo, delta)
        .map_err(|e| TaskError::internal(format!("the candidate for delta = {delta}"), &e))
}

/// `teacher` with every verdict appended to `path` (created, or truncated),
/// stamped with `name` and `provenance`.
pub fn recorder<'a>(
    name: &str,
    provenance: &Provenance,
    teacher: Box<dyn Teacher + 'a>,
    path: &Path,
) -> Result<Box<dyn Teacher + 'a>, TaskError> {
    let w = VerdictWriter::create(path)
        .map_err(|e| TaskError::internal(format!("creating {}", path.display()), &e))?;
    Ok(Box::new(
        RecordingTeacher::new(teacher, w, name).with_provenance(provenance.clone()),
    ))
}

/// A file's absolute path (symbolic links resolved when it exists), for provenance.
pub fn absolute(path: &Path) -> String {
    std::fs::canonicalize(path)
        .or_else(|_| std::path::absolute(path))
        .unwrap_or_else(|_| path.to_path_buf())
        .display()
        .to_string()
}

/// FNV-1a hash of a file's bytes (16 hex digits), for provenance; `what`
/// names the file in the error.
pub fn file_hash(path: &Path, what: &str) -> Result<String, TaskError> {
    Ok(psps_oracles::provenance::fnv1a_hex(&read_input(
        path, what,
    )?))
}

/// A file's bytes; `what` names the file in the error (the input's: exit 2).
fn read_input(path: &Path, what: &str) -> Result<Vec<u8>, TaskError> {
    std::fs::read(path).map_err(|e| TaskError::Input(format!("{what} {}: {e}", path.display())))
}

/// The scene's hash for provenance: its file's bytes, and when it
/// `extends` a base scene (a path relative to its folder), the base's bytes
/// after them, so that an edited base is another setup. A scene without a
/// base hashes as [`file_hash`] does.
pub fn scene_hash(path: &Path, extends: Option<&Path>) -> Result<String, TaskError> {
    let mut bytes = read_input(path, "the scene file")?;
    if let Some(base) = extends {
        let base = path.parent().unwrap_or(Path::new("")).join(base);
        bytes.extend_from_slice(b"\n# extends\n");
        bytes.extend(read_input(&base, "the base scene")?);
    }
    Ok(psps_oracles::provenance::fnv1a_hex(&bytes))
}

#[cfg(test)]
mod scene_hash_tests {
    use super::*;

    #[test]
    fn an_edited_base_scene_is_another_scene_hash() {
        let dir = std::env::temp_dir().join(format!("psps-scene-hash-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (scene, base) = (dir.join("scene.toml"), dir.join("base.toml"));
        std::fs::write(&scene, "extends = \"base.toml\"\n").unwrap();
        std::fs::write(&base, "kind = \"rice-serving\"\n").unwrap();
        let before = scene_hash(&scene, Some(Path::new("base.toml"))).unwrap();
        // without a base, the file's own hash
        assert_eq!(
            scene_hash(&base, None).unwrap(),
            file_hash(&base, "x").unwrap()
        );
        assert_ne!(before, file_hash(&scene, "x").unwrap());
        std::fs::write(&base, "kind = \"rice-serving\"\n# edited\n").unwrap();
        let after = scene_hash(&scene, Some(Path::new("base.toml"))).unwrap();
        assert_ne!(before, after, "the base's edit must change the hash");
        std::fs::remove_file(&base).unwrap();
        let gone = scene_hash(&scene, Some(Path::new("base.toml"))).unwrap_err();
        assert!(gone.to_string().contains("the base scene"), "{gone}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
