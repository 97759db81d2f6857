//! Importance sampling of a failure probability `P(g(U) <= 0)`, `U` standard normal, around
//! given points of the failure region (e.g. the lowest-norm failures of a subset simulation,
//! which lie near the design point).
//!
//! The proposal is a mixture of `K` unit-covariance normals centred at the points,
//! `q(u) = (1/K) sum_k phi_d(u - mu_k)`; `N` draws from it give
//! `P = (1/N) sum_j 1[g(u_j) <= 0] phi_d(u_j) / q(u_j)`, unbiased whatever the centres (the
//! mixture covers the whole space), with its CLT interval from the sample variance of the
//! terms. It is efficient when the centres sit where the failure probability mass is: for a
//! compact failure region; a failure region with several branches, only some of which hold a
//! centre, is underestimated until a draw lands in the others (the subset estimate beside it
//! is the check). Streams are keyed by `(seed, draw)`: the result depends on the seed only.

use crate::UqError;
use crate::ci::Interval;
use crate::rng::{mix_key, realization_rng};
use crate::sampler::open01;
use statrs::distribution::{ContinuousCDF, Normal};

/// What an importance-sampling run gives.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportanceResult {
    /// `P(g <= 0)` with its 95% CLT interval, held within [0, 1].
    pub probability: Interval,
    /// The sum of the weighted terms over `N` when it exceeded 1 (the estimate and interval
    /// are then held at 1): the proposal does not fit the event, and the weights say little.
    pub exceeded_one: Option<f64>,
    /// The estimate's coefficient of variation (sample standard deviation of the terms over
    /// `sqrt(N)`, relative to the estimate).
    pub cov: f64,
    /// Evaluations made (`N`).
    pub evaluations: usize,
    /// Draws that failed.
    pub failures: usize,
    /// The mixture's centres.
    pub centres: Vec<Vec<f64>>,
}

/// `ln phi_d(u)` up to the constant `-d/2 ln(2 pi)`, which cancels in `phi / q`.
fn log_phi(u: &[f64]) -> f64 {
    -0.5 * u.iter().map(|x| x * x).sum::<f64>()
}

/// `ln (phi_d(u) / q(u))` for the mixture of unit normals at `centres` (log-sum-exp).
fn log_weight(u: &[f64], centres: &[Vec<f64>]) -> f64 {
    let terms: Vec<f64> = centres.iter().map(|m| -0.5 * u.iter().zip(m).map(|(a, b)| (a - b) * (a - b)).sum::<f64>()).collect();
    let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let log_q = top + (terms.iter().map(|t| (t - top).exp()).sum::<f64>() / centres.len() as f64).ln();
    log_phi(u) - log_q
}

/// The `k` points of `points` (with values `values`) that fail (`<= 0`) closest to the origin.
pub fn design_points(points: &[Vec<f64>], values: &[f64], k: usize) -> Vec<Vec<f64>> {
    let mut failed: Vec<(f64, usize)> =
        values.iter().enumerate().filter(|(_, v)| **v <= 0.0).map(|(i, _)| (points[i].iter().map(|x| x * x).sum::<f64>(), i)).collect();
    failed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    failed.into_iter().take(k).map(|(_, i)| points[i].clone()).collect()
}

/// Most draws of one run (all are held in memory at once, `dim` numbers each).
pub const MAX_DRAWS: usize = 1_000_000;

/// Whether `n` importance draws can be run: `2..=`[`MAX_DRAWS`] (two for a variance).
/// [`importance_sampling`] calls it first; a caller that flies a subset simulation before the
/// draws can call it up front to refuse the size before any flight.
pub fn check_draws(n: usize) -> Result<(), UqError> {
    if (2..=MAX_DRAWS).contains(&n) {
        Ok(())
    } else {
        Err(UqError::BadSampleSize(format!("importance draws {n}: out of range: 2..={MAX_DRAWS}")))
    }
}

/// `P(g(U) <= 0)` by `n` draws from the mixture of unit normals at `centres` (in `dim`
/// dimensions), `g(batch)` giving each point's value; one batch of all `n` draws.
pub fn importance_sampling(
    dim: usize,
    centres: &[Vec<f64>],
    n: usize,
    seed: u64,
    mut g: impl FnMut(&[Vec<f64>]) -> Vec<f64>,
) -> Result<ImportanceResult, UqError> {
    if centres.is_empty() || centres.iter().any(|c| c.len() != dim) {
        return Err(UqError::BadSampleSize(format!("importance sampling needs centres of dimension {dim} (none failed?)")));
    }
    check_draws(n)?;
    let normal = Normal::standard();
    let key = mix_key(&[seed, 0x4953]);
    let draws: Vec<Vec<f64>> = (0..n)
        .map(|j| {
            let mut rng = realization_rng(key, j as u64);
            let k = ((open01(&mut rng) * centres.len() as f64) as usize).min(centres.len() - 1);
            centres[k].iter().map(|m| m + normal.inverse_cdf(open01(&mut rng))).collect()
        })
        .collect();
    let values = g(&draws);
    let terms: Vec<f64> = draws.iter().zip(&values).map(|(u, &v)| if v <= 0.0 { log_weight(u, centres).exp() } else { 0.0 }).collect();
    let failures = values.iter().filter(|&&v| v <= 0.0).count();
    let nf = n as f64;
    let p = terms.iter().sum::<f64>() / nf;
    let var = terms.iter().map(|t| (t - p).powi(2)).sum::<f64>() / (nf - 1.0);
    let se = (var / nf).sqrt();
    let z = normal.inverse_cdf(0.975);
    Ok(ImportanceResult {
        probability: Interval { estimate: p.min(1.0), lo: (p - z * se).clamp(0.0, 1.0), hi: (p + z * se).min(1.0), level: 0.95 },
        exceeded_one: (p > 1.0).then_some(p),
        cov: if p > 0.0 { se / p } else { f64::INFINITY },
        evaluations: n,
        failures,
        centres: centres.to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weight of a single centre is the closed form `exp(-mu.u + |mu|^2 / 2)`.
    #[test]
    fn the_weight_of_one_centre_is_its_closed_form() {
        let mu: Vec<f64> = vec![1.5, -0.5];
        for u in [[0.0f64, 0.0], [2.0, 1.0], [-1.0, 3.0]] {
            let closed = (-(mu[0] * u[0] + mu[1] * u[1]) + 0.5 * (mu[0] * mu[0] + mu[1] * mu[1])).exp();
            assert!((log_weight(&u, std::slice::from_ref(&mu)).exp() / closed - 1.0).abs() < 1e-12);
        }
    }

    /// An event of probability 1 sampled from a proposal far from the prior's centre: the raw
    /// weighted mean overshoots 1 (the weights `exp(-mu.u + |mu|^2/2)` are heavy-tailed), and
    /// the result is held at 1 and says so.
    #[test]
    fn an_estimate_above_one_is_held_at_one_and_flagged() {
        let centre = vec![vec![2.0, 2.0, 2.0]];
        let over = (1..40u64)
            .find_map(|seed| {
                let r = importance_sampling(3, &centre, 50, seed, |b| vec![-1.0; b.len()]).unwrap();
                r.exceeded_one.map(|raw| (raw, r))
            })
            .expect("a seed whose raw estimate exceeds 1");
        let (raw, r) = over;
        assert!(raw > 1.0 && r.probability.estimate == 1.0 && r.probability.hi == 1.0 && r.probability.lo <= 1.0, "{raw} {r:?}");
        // and a fitting proposal (the prior itself) gives exactly 1 with no flag
        let r = importance_sampling(3, &[vec![0.0; 3]], 50, 1, |b| vec![-1.0; b.len()]).unwrap();
        assert_eq!((r.probability.estimate, r.exceeded_one), (1.0, None));
    }

    #[test]
    fn design_points_are_the_nearest_failures() {
        let pts = vec![vec![3.0, 0.0], vec![5.0, 0.0], vec![0.1, 0.0], vec![4.0, 0.0]];
        let vals = [-1.0, -2.0, 1.0, -0.5];
        assert_eq!(design_points(&pts, &vals, 2), vec![vec![3.0, 0.0], vec![4.0, 0.0]]);
    }
}
