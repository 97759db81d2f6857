//! Scenario errors: each names where the problem is.

/// A scenario that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not valid JSON, or a value of the wrong type, or an unknown field.
    #[error("{file}:{line}:{column}: {field}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// Field path where it happened (`.` for the document root).
        field: String,
        /// What serde said.
        message: String,
    },
    /// A value outside its physically possible range.
    #[error("{file}: {field} = {value}: out of range: {allowed}")]
    Invalid {
        /// The file.
        file: String,
        /// Field path, e.g. `plant.semi_minor_axis_m`.
        field: String,
        /// The offending value, as written.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// A valid scenario whose world cannot be built (e.g. its plant at its atmosphere).
    #[error("{file}: {what}: {reason}")]
    Unbuildable {
        /// The file.
        file: String,
        /// What could not be built.
        what: &'static str,
        /// Why.
        reason: String,
    },
    /// No built-in scenario of that name.
    #[error("no built-in scenario named '{0}' (run `airship list`)")]
    UnknownBuiltin(String),
}

impl ScenarioError {
    /// An [`ScenarioError::Invalid`] for `file`.
    pub fn invalid(file: &str, field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        ScenarioError::Invalid { file: file.to_string(), field: field.into(), value: value.to_string(), allowed: allowed.into() }
    }
}
