//! Exit codes of the `psps` binary, and the mapping from errors to them.
//!
//! | code | name          | meaning |
//! |------|---------------|---------|
//! | 0    | [`OK`]        | the command did what was asked |
//! | 1    | [`FAILURE`]   | it ran, and the answer is "no": a trajectory judged a failure, a check found it unsafe |
//! | 2    | [`BAD_INPUT`] | an input is wrong: a flag's value, a CSV or TOML file, a demo the scene cannot use; the message names the flag, file, line or field |
//! | 3    | [`INTERNAL`]  | the bench itself failed: an output could not be written, a computation went wrong, a feature not built yet, a bug |
//!
//! clap's own usage errors also exit with 2. The mapping is deliberate: an
//! error is bad input only if it is (or wraps, outermost first) one of the
//! typed input errors listed in [`classify`]; everything else is internal.

use std::fmt;
use std::path::Path;

use psps_sim::feeding2d::{ChannelsError, SceneError};

/// Success.
pub const OK: u8 = 0;
/// The command ran and the verdict is a failure (or a check found the input unsafe).
pub const FAILURE: u8 = 1;
/// Bad input: flag, file, line or field named in the message.
pub const BAD_INPUT: u8 = 2;
/// Internal error: the bench failed (I/O on outputs, numerics, not implemented, bug).
pub const INTERNAL: u8 = 3;

/// An input error with a message that already names the flag, file or line.
#[derive(Debug)]
pub struct BadInput(pub String);

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// A failure of the bench itself (wraps the cause, which may be of a type
/// that would otherwise count as bad input, e.g. a `TrajectoryError::Io`
/// while writing an output file).
#[derive(Debug)]
pub struct Internal {
    /// What the bench was doing.
    pub context: String,
    /// Why it failed.
    pub source: anyhow::Error,
}

impl fmt::Display for Internal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {:#}", self.context, self.source)
    }
}

impl std::error::Error for Internal {}

/// A [`BadInput`] error.
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    BadInput(message.into()).into()
}

/// An [`Internal`] error with context.
pub fn internal(context: impl Into<String>, source: impl Into<anyhow::Error>) -> anyhow::Error {
    Internal {
        context: context.into(),
        source: source.into(),
    }
    .into()
}

/// Checks, before any work, that `path` (given by `flag`) can be an output
/// file: it is not a folder, and its folder exists and is a folder. A
/// [`BadInput`] naming the flag otherwise.
pub fn check_output_file(flag: &str, path: &Path) -> anyhow::Result<()> {
    let shown = path.display();
    if path.is_dir() {
        return Err(bad_input(format!(
            "{flag} {shown}: is a folder; expected a file path"
        )));
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        let what = if parent.exists() {
            "is not a folder"
        } else {
            "does not exist"
        };
        return Err(bad_input(format!(
            "{flag} {shown}: {} {what}; give a file in an existing folder",
            parent.display()
        )));
    }
    Ok(())
}

/// The error for an output file named by `flag` that could not be written:
/// bad input when the path is at fault (a missing folder, a folder in the
/// way, no permission, a read-only file system), internal otherwise (a full
/// disk, a failing device).
pub fn write_failed(flag: &str, path: &Path, e: impl Into<anyhow::Error>) -> anyhow::Error {
    use std::io::ErrorKind as K;
    let e = e.into();
    let kind = e.chain().find_map(|c| {
        c.downcast_ref::<std::io::Error>()
            .map(std::io::Error::kind)
            .or_else(|| match c.downcast_ref::<psps::TrajectoryError>() {
                Some(psps::TrajectoryError::Io { error, .. }) => Some(error.kind()),
                _ => None,
            })
    });
    match kind {
        Some(
            K::NotFound
            | K::PermissionDenied
            | K::NotADirectory
            | K::IsADirectory
            | K::ReadOnlyFilesystem
            | K::AlreadyExists,
        ) => bad_input(format!("{flag} {}: cannot write: {e:#}", path.display())),
        _ => internal(format!("writing {} ({flag})", path.display()), e),
    }
}

/// A `--teacher replay:FILE` that cannot answer a query (the file lacks the
/// candidate, or holds it under other seeds: a file from another scene or
/// setup): the file is the bad input.
fn is_replay_miss(cause: &(dyn std::error::Error + 'static)) -> bool {
    matches!(
        cause.downcast_ref::<psps::SearchError>(),
        Some(psps::SearchError::Teacher {
            teacher,
            source: psps::TeacherError::Failed(_),
            ..
        }) if teacher.starts_with("replay")
    )
}

/// The exit code for an error: the first error in the chain (outermost
/// first) that is one of the known types decides. Bad input: [`BadInput`],
/// `psps::TrajectoryError` (a demo file), `psps::ConfigError` (a search
/// parameter), `psps_sim::feeding2d::SceneError` and `psps_sim::rice::SceneError` (a scene file),
/// `ChannelsError` (a demo the scene cannot use), a replay file that lacks
/// a candidate asked for, a `TaskError` that is the input's
/// ([`crate::task::TaskError::is_bad_input`]). Internal: [`Internal`] and
/// anything else.
pub fn classify(err: &anyhow::Error) -> u8 {
    for cause in err.chain() {
        if cause.is::<Internal>() {
            return INTERNAL;
        }
        if let Some(t) = cause.downcast_ref::<crate::task::TaskError>() {
            return if t.is_bad_input() {
                BAD_INPUT
            } else {
                INTERNAL
            };
        }
        if cause.is::<BadInput>()
            || cause.is::<psps::TrajectoryError>()
            || cause.is::<psps::ConfigError>()
            || cause.is::<SceneError>()
            || cause.is::<psps_sim::rice::SceneError>()
            || cause.is::<ChannelsError>()
            || is_replay_miss(cause)
        {
            return BAD_INPUT;
        }
    }
    INTERNAL
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outermost_known_type_decides() {
        let e = bad_input("--delta0 must be positive");
        assert_eq!(classify(&e), BAD_INPUT);
        let io = std::io::Error::other("disk full");
        let e = internal("writing out/learned.csv", anyhow::Error::new(io));
        assert_eq!(classify(&e), INTERNAL);
        let e = anyhow::anyhow!("something odd");
        assert_eq!(classify(&e), INTERNAL);
        let missing = std::io::Error::from(std::io::ErrorKind::NotFound);
        let e = write_failed("--out", Path::new("no/such/x.csv"), missing);
        assert_eq!(classify(&e), BAD_INPUT);
        assert!(e.to_string().contains("--out no/such/x.csv"), "{e}");
        let full = std::io::Error::from(std::io::ErrorKind::StorageFull);
        assert_eq!(
            classify(&write_failed("--out", Path::new("x"), full)),
            INTERNAL
        );
        let e = anyhow::Error::new(psps::ConfigError::new("growth", "must be > 1"))
            .context("configuring");
        assert_eq!(classify(&e), BAD_INPUT);
    }
}
