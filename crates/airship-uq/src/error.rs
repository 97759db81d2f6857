//! Errors of the UQ layer.

/// Impossible UQ input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UqError {
    /// A prior that cannot be built from what is stated.
    #[error("{field}: {message}")]
    BadPrior {
        /// Which field (JSON key).
        field: String,
        /// What is wrong, with the allowed range.
        message: String,
    },
    /// Statistics of incompatible shapes cannot be merged.
    #[error("cannot merge statistics of shape {left:?} with {right:?}")]
    ShapeMismatch {
        /// (times, variables) of the left operand.
        left: (usize, usize),
        /// (times, variables) of the right operand.
        right: (usize, usize),
    },
    /// Serialised statistics that cannot be read back.
    #[error("corrupt statistics data: {0}")]
    Corrupt(String),
    /// A sample size outside the sampler's range.
    #[error("{0}")]
    BadSampleSize(String),
}
