//! The task object: one per scene kind, loaded once from a scene file plus
//! overrides, owning everything downstream of the file (the demonstration,
//! the robot and the settled pile, the oracle, the one candidate factory, the
//! provenance every record carries).
//!
//! Every command is a few lines over it, and so is the Python package:
//!
//! ```text
//! scene file + Overrides --Task::from_scene--> Task
//!   Task::demo / factory / candidate(delta)        the search's inputs (rad or px; TaskBase)
//!   RiceTask::prechecker / pile / oracle           the pre-check, the settled pile, the scale oracle
//!   Feeding2dTask::oracle                          the geometric oracle
//!   Task::provenance / recorder(out)               what every record names, the verdict writer
//! ```
//!
//! Units: delta and the channels in the scene's unit ([`Task::unit`]: `px`
//! for feeding-2d, `rad` for rice-serving), times in s, masses in g.

pub mod error;
pub mod feeding2d;
pub mod recreate;
pub mod rice;
pub mod setup;

use psps::CandidateFactory;

pub use error::TaskError;
pub use feeding2d::Feeding2dTask;
pub use rice::{Pile, RiceTask};
pub use setup::{absolute, file_hash, DemoSource, Overrides, TaskBase, UrdfOverride};

use crate::scene::Scene;

/// A loaded task: the scene, the demonstration and everything built on them.
pub enum Task {
    /// The paper's 2D feeding world with the geometric oracle.
    Feeding2d(Box<Feeding2dTask>),
    /// Pepper serving rice in rapier3d with the scale oracle.
    RiceServing(Box<RiceTask>),
}

impl std::ops::Deref for Task {
    type Target = TaskBase;

    /// The name, scene file, demo, factory and provenance every task has.
    fn deref(&self) -> &TaskBase {
        match self {
            Task::Feeding2d(t) => t,
            Task::RiceServing(t) => t,
        }
    }
}

impl Task {
    /// Builds the task of a scene (read by [`crate::scene::load`]) named
    /// `name` (its file stem), with `overrides` applied and candidates made
    /// by `factory`. Overrides that the scene kind does not have are refused.
    pub fn from_scene(
        name: &str,
        scene: Scene,
        overrides: &Overrides,
        factory: CandidateFactory,
    ) -> Result<Self, TaskError> {
        Ok(match scene {
            Scene::Feeding2d(s) => {
                setup::check_factory(&factory)?;
                Task::Feeding2d(Box::new(Feeding2dTask::load(name, *s, overrides, factory)?))
            }
            Scene::RiceServing { path, config } => Task::RiceServing(Box::new(
                RiceTask::from_config(name, &path, *config, overrides, factory)?,
            )),
        })
    }

    /// The scene kind (`feeding-2d`, `rice-serving`).
    pub fn kind(&self) -> &'static str {
        match self {
            Task::Feeding2d(_) => psps_sim::feeding2d::KIND,
            Task::RiceServing(_) => crate::scene::RICE_SERVING,
        }
    }

    /// The unit of delta and of the channels: `px` or `rad`.
    pub fn unit(&self) -> &'static str {
        match self {
            Task::Feeding2d(_) => "px",
            Task::RiceServing(_) => "rad",
        }
    }

    /// The scene's default initial delta ([`Self::unit`]).
    pub fn delta0(&self) -> f64 {
        match self {
            Task::Feeding2d(t) => t.scene().delta0,
            Task::RiceServing(t) => t.config().delta0(),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::scene::{load, Located};

    /// The bundled rice-serving scene with `extra` lines inserted after
    /// `kind` and its paths made absolute, in a fresh folder.
    fn rice_scene(name: &str, extra: &str) -> Located {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(repo.join("scenes/rice-serving.toml")).unwrap();
        let text = text
            .replace(
                "\"../assets/",
                &format!("\"{}/", repo.join("assets").display()),
            )
            .replacen(
                "kind = \"rice-serving\"\n",
                &format!("kind = \"rice-serving\"\n{extra}"),
                1,
            );
        assert!(text.contains(extra), "the scene's `kind` line moved");
        let dir = std::env::temp_dir().join(format!("psps-task-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("rice.toml");
        std::fs::write(&path, text).unwrap();
        Located {
            path,
            name: "rice".into(),
        }
    }

    fn rice_task(loc: &Located, o: &Overrides) -> Result<Task, TaskError> {
        Task::from_scene(
            &loc.name,
            load(loc).unwrap(),
            o,
            CandidateFactory::default(),
        )
    }

    #[test]
    fn a_rice_serving_scene_sets_delta0() {
        let loc = rice_scene("delta0", "delta0 = 0.05\n");
        let t = rice_task(&loc, &Overrides::default()).unwrap();
        assert_eq!(t.delta0(), 0.05);
        assert_eq!(t.unit(), "rad");
        let bad = rice_scene("delta0-bad", "delta0 = -1.0\n");
        let e = load(&bad).unwrap_err().to_string();
        assert!(e.contains("`delta0`"), "{e}");
    }

    #[test]
    fn the_threshold_is_validated_and_the_provenance_names_the_setup() {
        let loc = rice_scene("provenance", "");
        for t in [0.0, 1.5, f64::NAN] {
            let o = Overrides {
                threshold: Some(t),
                ..Overrides::default()
            };
            let e = rice_task(&loc, &o).err().expect("refused");
            assert!(
                e.is_bad_input() && e.to_string().contains("--threshold"),
                "{e}"
            );
        }
        let o = Overrides {
            threshold: Some(0.4),
            seed: Some(3),
            physics_rate_hz: Some(100.0),
            ..Overrides::default()
        };
        let Task::RiceServing(t) = rice_task(&loc, &o).unwrap() else {
            panic!("a rice task")
        };
        let p = t.provenance();
        assert_eq!((p.threshold, p.pile_seed), (Some(0.4), Some(3)));
        assert_eq!(p.physics.as_ref().unwrap().rate_hz, 100.0);
        assert_eq!(p.demo_hash, t.demo().content_hash());
        let urdf = std::fs::read(t.urdf_file()).unwrap();
        assert_eq!(
            p.urdf_hash.as_deref(),
            Some(psps_oracles::provenance::fnv1a_hex(&urdf).as_str())
        );
        assert!(!p.urdf_given && !p.demo_given);
        assert_eq!(t.with_seed(7).provenance().pile_seed, Some(7));
        assert_eq!(t.perturb_seed(), Some(3));
        assert_eq!(t.with_seed(0).perturb_seed(), None);
    }
}
