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
    /// A correlation matrix no set of inputs can have.
    #[error("correlation: {0}")]
    BadCorrelation(String),
    /// Statistics of incompatible shapes cannot be merged.
    #[error("cannot merge statistics of shape {left:?} with {right:?}")]
    ShapeMismatch {
        /// (times, variables) of the left operand.
        left: (usize, usize),
        /// (times, variables) of the right operand.
        right: (usize, usize),
    },
    /// Statistics folded or merged out of index order.
    #[error("realizations {next}.. do not continue the statistics of {}..{}", have.0, have.1)]
    NotContiguous {
        /// Index range already covered.
        have: (u64, u64),
        /// First index offered.
        next: u64,
    },
    /// Realizations beyond the study size a sketch was built for.
    #[error("realization {end} is beyond the {horizon} realizations the sketch was built for")]
    BeyondHorizon {
        /// End of the offered range.
        end: u64,
        /// The sketch's horizon.
        horizon: u64,
    },
    /// Serialised statistics that cannot be read back.
    #[error("corrupt statistics data: {0}")]
    Corrupt(String),
    /// A sample size outside the sampler's range.
    #[error("{0}")]
    BadSampleSize(String),
    /// Subset-simulation options that cannot run, and which option (or pair) is at fault.
    #[error("{message}")]
    BadSubsetOption {
        /// The option the message is about.
        option: crate::subset::SubsetOption,
        /// The value and its allowed range.
        message: String,
    },
    /// A sensitivity design over no inputs.
    #[error("no inputs: a sensitivity design needs at least one")]
    NoInputs,
    /// A sensitivity design of fewer than two base points (a variance needs two).
    #[error("{base} base points: out of range: at least 2")]
    TooFewBasePoints {
        /// The base points asked for.
        base: usize,
    },
    /// A sensitivity design that cannot be built or evaluated: a group that is empty or names
    /// an input beyond the dimension, a level outside (0, 1), or a model whose outputs do not
    /// match its points.
    #[error("{0}")]
    BadDesign(String),
    /// A Saltelli design with more points than one run may hold: `base x (groups + 2)` points
    /// (None when the product overflows) against the bound.
    #[error("a design of {base} base points and {groups} groups has {} points, more than the {most} one run may hold", points.map_or("too many".to_string(), |p| p.to_string()))]
    DesignTooLarge {
        /// Base points `n`.
        base: usize,
        /// Groups of inputs.
        groups: usize,
        /// `n (groups + 2)`, None when it overflows.
        points: Option<usize>,
        /// The bound ([`crate::sensitivity::MAX_DESIGN_POINTS`]).
        most: usize,
    },
    /// Too few bootstrap resamples for percentile intervals at the level
    /// ([`crate::sensitivity::least_resamples`]).
    #[error(
        "{resamples} bootstrap resamples are too few for {level} percentile intervals: at least {least}, so that a resample lies beyond each end"
    )]
    TooFewResamples {
        /// Bootstrap resamples asked for.
        resamples: usize,
        /// The intervals' level.
        level: f64,
        /// The fewest that give intervals at that level.
        least: usize,
    },
    /// A bootstrap with more resampled rows than one run may hold: `resamples x base` (None
    /// when the product overflows) against the bound.
    #[error("{resamples} bootstrap resamples of {base} rows are {} rows, more than the {most} one run may hold", rows.map_or("too many".to_string(), |r| r.to_string()))]
    BootstrapTooLarge {
        /// Bootstrap resamples.
        resamples: usize,
        /// Rows of each (the base points `n`).
        base: usize,
        /// `resamples x base`, None when it overflows.
        rows: Option<usize>,
        /// The bound ([`crate::sensitivity::MAX_BOOTSTRAP_ROWS`]).
        most: usize,
    },
}
