//! # airship-uq — uncertainty propagation through any model
//!
//! A model here is any `Fn(&[f64]) -> outputs`: this crate knows no airship, no
//! plant, no controller. It provides
//! - [`prior`]: random inputs built by the maximum-entropy principle from what is known
//!   (support -> uniform; support and mean -> truncated exponential; mean and variance -> normal;
//!   all three -> truncated normal; positive with mean and mean log -> gamma) or named laws;
//!   [`copula`]: dependence between them through a Gaussian copula;
//! - [`sampler`]: plain Monte Carlo, Latin hypercube and scrambled Sobol designs, where
//!   realization `i` depends only on `(seed, i)` (and `n` for LHS), never on threads;
//! - [`ensemble`]: a parallel runner (rayon) that hands results over in index order, so
//!   statistics are bit-identical whatever the thread count;
//! - [`stats`]: mergeable per-time statistics (count, mean, variance, min, max;
//!   exact quantiles within a memory budget, beyond it a mergeable sketch whose compactions
//!   are fixed by the realization index, so it too is shard- and thread-independent);
//! - [`ci`]: CLT confidence intervals; [`replicate`]: Student-t intervals over independent
//!   replicates of a randomized design (LHS, scrambled Sobol'); [`sensitivity`]: Sobol indices with bootstrap;
//!   [`convergence`]: the running mean-square metrics of Santos–Cunha eqs. (61)-(62);
//! - [`subset`]: subset simulation (Au & Beck 2001) for rare failure probabilities of any
//!   limit state in standard-normal space, with adaptive conditional sampling; [`importance`]:
//!   importance sampling around design points (e.g. the subset levels' nearest failures);
//!   [`risk`]: risk measures of a loss (mean, value at risk, CVaR) with intervals, and chance
//!   constraints as margins an optimizer can follow.

#![deny(missing_docs)]

pub mod ci;
pub mod codec;
pub mod convergence;
pub mod copula;
pub mod ensemble;
pub mod error;
pub mod importance;
pub mod prior;
pub mod replicate;
pub mod risk;
pub mod rng;
pub mod sampler;
pub mod sensitivity;
pub mod sketch;
pub mod sobol;
pub mod stats;
pub mod subset;

pub use ci::{Interval, mean_interval, std_interval};
pub use copula::{GaussianCopula, JointPrior};
pub use ensemble::run_chunked;
pub use error::UqError;
pub use importance::{ImportanceResult, design_points, importance_sampling};
pub use prior::{Knowledge, Named, Prior};
pub use replicate::{IntervalMethod, Replicates, block_range};
pub use risk::{RiskMeasure, chance_margin, violation_probability};
pub use rng::{RNG_ALGORITHM, realization_rng};
pub use sampler::{Design, SamplerKind};
pub use stats::{Moments, QuantileMode, TimeSeriesStats};
pub use subset::{SubsetEnd, SubsetInterval, SubsetLevel, SubsetOption, SubsetOptions, SubsetResult, subset_simulation};
