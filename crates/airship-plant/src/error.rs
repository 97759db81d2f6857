//! Errors of the plant layer.

/// A physically impossible parameter set.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// A parameter outside its allowed range.
    #[error("{field} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// Field name (as in the JSON key).
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The combined rigid-body plus added mass matrix is not positive definite.
    #[error("the 6x6 mass matrix (rigid body + added mass) is not positive definite")]
    MassMatrixNotPositiveDefinite,
}
