//! Re-creating a recorded setup from its [`Provenance`] (`psps compare`,
//! `psps run --teacher replay:FILE`), and refusing when it cannot be: a
//! recorded file that is missing, or a content that changed, is a
//! [`TaskError::Provenance`] naming the field.

use std::path::{Path, PathBuf};

use psps_oracles::provenance::{first_difference, Provenance};
use psps_oracles::verdicts::VerdictRecord;

use super::error::TaskError;
use super::setup::Overrides;

/// What re-creates a recorded setup.
#[derive(Debug, Clone)]
pub struct Recreate {
    /// The recorded scene file.
    pub scene_file: PathBuf,
    /// The overrides (demo, physics, food, threshold, seed), all but a user's URDF.
    pub overrides: Overrides,
    /// A user's URDF (`--urdf`) to resolve, at its recorded path; `None`
    /// when the scene's own URDF was used.
    pub urdf: Option<PathBuf>,
}

fn missing(field: &str, path: &str) -> TaskError {
    TaskError::Provenance {
        field: field.into(),
        message: format!("{path}: no such file"),
    }
}

fn existing(field: &str, path: Option<&String>) -> Result<PathBuf, TaskError> {
    let path = path.ok_or_else(|| TaskError::Provenance {
        field: field.into(),
        message: "not recorded".into(),
    })?;
    let p = PathBuf::from(path);
    if p.is_file() {
        Ok(p)
    } else {
        Err(missing(field, path))
    }
}

/// The overrides that re-create `p`. Files the user gave (`--demo`,
/// `--urdf`) are taken from their recorded paths, which must exist; the
/// scene's own files are the scene's (their contents are checked later by
/// [`check`]).
pub fn recreate(p: &Provenance) -> Result<Recreate, TaskError> {
    let scene_file = PathBuf::from(&p.scene_file);
    if !scene_file.is_file() {
        return Err(missing("scene_file", &p.scene_file));
    }
    let demo = if p.demo_given {
        Some(existing("demo_file", p.demo_file.as_ref())?)
    } else {
        None
    };
    let urdf = if p.urdf_given {
        Some(existing("urdf_file", p.urdf_file.as_ref())?)
    } else {
        None
    };
    Ok(Recreate {
        scene_file,
        overrides: Overrides {
            demo,
            demo_seed: p.demo_seed,
            urdf: None,
            physics: p.physics.clone(),
            physics_rate_hz: None,
            solver_iterations: None,
            food: p.food.clone(),
            threshold: p.threshold,
            seed: p.pile_seed,
        },
        urdf,
    })
}

/// `Ok` if `actual` is the setup `recorded` describes (contents, not
/// paths); else the first field that differs.
pub fn check(recorded: &Provenance, actual: &Provenance) -> Result<(), TaskError> {
    match first_difference(recorded, actual) {
        None => Ok(()),
        Some((field, was, now)) => Err(TaskError::Provenance {
            field,
            message: format!("recorded {was}, but this setup has {now}"),
        }),
    }
}

/// The one setup the records of a verdict file (`source`, for messages)
/// were judged against; `None` if none records it (a file written before
/// provenance was recorded). Records from two setups are refused.
pub fn recorded(records: &[VerdictRecord], source: &Path) -> Result<Option<Provenance>, TaskError> {
    let mut with = records.iter().filter_map(|r| r.provenance.as_ref());
    let Some(first) = with.next() else {
        return Ok(None);
    };
    if let Some(other) = with.find(|p| *p != first) {
        let (field, a, b) = first_difference(first, other).unwrap_or_default();
        return Err(TaskError::Provenance {
            field,
            message: format!(
                "{}: the verdicts come from more than one setup ({a} and {b}); split the file",
                source.display()
            ),
        });
    }
    Ok(Some(first.clone()))
}
