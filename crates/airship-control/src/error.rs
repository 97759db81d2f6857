//! Errors of the control layer.

/// A controller that cannot be built from its configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// `Gamma Gamma^T` is singular: the allocation matrix has rank < 4.
    #[error("the allocation matrix Gamma has rank < 4: Gamma Gamma^T is not invertible")]
    RankDeficientAllocation,
    /// A gain or bound outside its allowed range.
    #[error("{field} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// Field name (JSON key).
        field: String,
        /// The offending value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
}
