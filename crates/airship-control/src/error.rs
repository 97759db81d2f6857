//! Errors of the control layer.

/// A controller that cannot be built from its configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// The allocation matrix cannot allocate.
    #[error(transparent)]
    Allocation(#[from] airship_model::AllocationError),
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
