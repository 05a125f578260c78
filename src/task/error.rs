//! [`TaskError`]: why a task cannot be built or used, and whether that is
//! the input's fault (exit 2) or the bench's (exit 3). A leaf: the exit-code
//! mapping (`crate::exit::classify`) reads it without depending on the task.

/// Why a task cannot be built or used. Every message names the file, field
/// or override (by its `psps` flag) that is wrong.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    /// An input is wrong: the scene file, the demonstration, the URDF, an
    /// override (exit code 2 in the CLI).
    #[error("{0}")]
    Input(String),
    /// A recorded setup cannot be re-created (a file is missing or its
    /// content changed; exit code 2 in the CLI).
    #[error("the recorded setup cannot be re-created: field `provenance.{field}`: {message}")]
    Provenance {
        /// The provenance field (`demo_hash`, `urdf_file`, `physics.rate_hz`, ...).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The bench itself failed (exit code 3 in the CLI).
    #[error("{context}: {message}")]
    Internal {
        /// What the task was doing.
        context: String,
        /// Why it failed.
        message: String,
    },
}

impl TaskError {
    /// An input error from any error, its whole chain of causes in the message.
    pub fn input(e: &dyn std::error::Error) -> Self {
        TaskError::Input(chain(e))
    }

    /// An internal error with context.
    pub fn internal(context: impl Into<String>, e: &dyn std::error::Error) -> Self {
        TaskError::Internal {
            context: context.into(),
            message: chain(e),
        }
    }

    /// Whether the error is the user's input (`Input`, `Provenance`), not the bench's.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, TaskError::Internal { .. })
    }
}

/// `e: cause: cause ...`, as `anyhow` prints `{:#}`.
fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s
}
