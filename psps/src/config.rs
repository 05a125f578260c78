//! [`ConfigError`], the configuration error every piece of the search
//! (schedule, distance, feedback, trials, the loop) reports: below them all.

/// A configuration value out of range. `parameter` is the field's name
/// (`delta0`, `growth`, `split`, `iterations`, `endpoint_weight`, `window_s`,
/// `gain`, `delta_max`, `p`, `k`, `quorum`, ...), which the CLI maps to its flag.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{parameter}: {message}")]
pub struct ConfigError {
    /// The parameter's name.
    pub parameter: &'static str,
    /// What is wrong, with the value found.
    pub message: String,
}

impl ConfigError {
    /// An error about `parameter`.
    pub fn new(parameter: &'static str, message: impl Into<String>) -> Self {
        Self {
            parameter,
            message: message.into(),
        }
    }
}
