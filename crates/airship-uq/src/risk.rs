//! Risk measures of a loss `X` (larger is worse) from a sample, with confidence intervals:
//! the mean, the upper quantile (value at risk) and the conditional value at risk.
//!
//! With the sample sorted, `x_(1) <= ... <= x_(n)`, and `k = ceil(p n)`:
//! - `VaR_p = x_(k)`, the empirical p-quantile; its interval is distribution-free, between the
//!   order statistics whose ranks are the binomial `Bin(n, p)` quantiles at `(1 -/+ level)/2`;
//! - `CVaR_p = VaR_p + sum_i (x_i - VaR_p)_+ / ((1 - p) n)` (Rockafellar & Uryasev 2000, eq. 3
//!   at its minimiser), the mean of the worst `1 - p` of the distribution; its interval is the
//!   asymptotic normal one, standard error `sd((X - VaR_p)_+) / ((1 - p) sqrt(n))` (the
//!   influence function of CVaR at a continuous distribution; e.g. Hong & Liu 2009, sec. 4.1).
//!
//! An infinite loss (a flight that diverged) is the worst there is: it enters the measures as
//! `+inf`, so a CVaR whose tail holds one is infinite. NaN is refused.

use crate::ci::{Interval, clopper_pearson, mean_interval};
use serde::{Deserialize, Serialize};
use statrs::distribution::{Binomial, ContinuousCDF, DiscreteCDF, Normal};

/// Which summary of a loss distribution to take.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum RiskMeasure {
    /// The expected loss.
    Mean,
    /// The upper `level`-quantile (value at risk), `level` in (0, 1).
    Quantile {
        /// The probability level, in (0, 1).
        level: f64,
    },
    /// The conditional value at risk: the mean of the worst `1 - level` of the losses.
    Cvar {
        /// The probability level, in (0, 1).
        level: f64,
    },
}

impl RiskMeasure {
    /// Its name in tables: `mean`, `quantile_0.9`, `cvar_0.9`.
    pub fn label(&self) -> String {
        match self {
            RiskMeasure::Mean => "mean".into(),
            RiskMeasure::Quantile { level } => format!("quantile_{level}"),
            RiskMeasure::Cvar { level } => format!("cvar_{level}"),
        }
    }

    /// Checks the level: `Err(allowed range)` when it is not in (0, 1).
    pub fn check(&self) -> Result<(), &'static str> {
        match self {
            RiskMeasure::Mean => Ok(()),
            RiskMeasure::Quantile { level } | RiskMeasure::Cvar { level } if *level > 0.0 && *level < 1.0 => Ok(()),
            _ => Err("a level in (0, 1)"),
        }
    }

    /// The measure of `losses` (any order), without an interval: what an optimizer compares.
    /// NaN for an empty sample or one holding NaN.
    pub fn of(&self, losses: &[f64]) -> f64 {
        let Some(sorted) = sorted(losses) else { return f64::NAN };
        match *self {
            RiskMeasure::Mean => sorted.iter().sum::<f64>() / sorted.len() as f64,
            RiskMeasure::Quantile { level } => sorted[rank(level, sorted.len()) - 1],
            RiskMeasure::Cvar { level } => cvar_sorted(&sorted, level).0,
        }
    }

    /// The measure of `losses` with its `confidence` interval (module docs). Every field NaN for
    /// an empty sample or one holding NaN.
    pub fn estimate(&self, losses: &[f64], confidence: f64) -> Interval {
        let nan = Interval { estimate: f64::NAN, lo: f64::NAN, hi: f64::NAN, level: confidence };
        let Some(sorted) = sorted(losses) else { return nan };
        let n = sorted.len();
        match *self {
            RiskMeasure::Mean if sorted.iter().all(|x| x.is_finite()) => mean_interval(&sorted, confidence),
            RiskMeasure::Mean => Interval { estimate: f64::INFINITY, lo: f64::INFINITY, hi: f64::INFINITY, level: confidence },
            RiskMeasure::Quantile { level } => {
                let (lo, hi) = quantile_ranks(level, n, confidence);
                Interval { estimate: sorted[rank(level, n) - 1], lo: sorted[lo - 1], hi: sorted[hi - 1], level: confidence }
            }
            RiskMeasure::Cvar { level } => {
                let (cvar, var) = cvar_sorted(&sorted, level);
                if !cvar.is_finite() {
                    return Interval { estimate: cvar, lo: cvar, hi: cvar, level: confidence };
                }
                let excess: Vec<f64> = sorted.iter().map(|&x| (x - var).max(0.0)).collect();
                let m = excess.iter().sum::<f64>() / n as f64;
                let var_excess = excess.iter().map(|e| (e - m).powi(2)).sum::<f64>() / (n as f64 - 1.0).max(1.0);
                let se = var_excess.sqrt() / ((1.0 - level) * (n as f64).sqrt());
                let h = Normal::standard().inverse_cdf(0.5 + confidence / 2.0) * se;
                Interval { estimate: cvar, lo: cvar - h, hi: cvar + h, level: confidence }
            }
        }
    }
}

/// The sample sorted ascending, or None if it is empty or holds NaN.
fn sorted(xs: &[f64]) -> Option<Vec<f64>> {
    if xs.is_empty() || xs.iter().any(|x| x.is_nan()) {
        return None;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    Some(v)
}

/// `ceil(p n)` clamped to 1..=n: the rank (1-based) of the empirical p-quantile.
fn rank(p: f64, n: usize) -> usize {
    ((p * n as f64).ceil() as usize).clamp(1, n)
}

/// `(CVaR_p, VaR_p)` of an ascending sample.
fn cvar_sorted(sorted: &[f64], p: f64) -> (f64, f64) {
    let n = sorted.len();
    let var = sorted[rank(p, n) - 1];
    if var == f64::INFINITY {
        return (f64::INFINITY, var);
    }
    let tail: f64 = sorted.iter().map(|&x| (x - var).max(0.0)).sum();
    (var + tail / ((1.0 - p) * n as f64), var)
}

/// The ranks (1-based) of the order statistics bracketing the p-quantile with probability at
/// least `confidence`: the `Bin(n, p)` quantiles at `(1 - confidence)/2` and `(1 + confidence)/2`
/// (plus one), clamped to the sample.
fn quantile_ranks(p: f64, n: usize, confidence: f64) -> (usize, usize) {
    let Ok(b) = Binomial::new(p, n as u64) else { return (1, n) };
    let a = (1.0 - confidence) / 2.0;
    let lo = b.inverse_cdf(a) as usize;
    let hi = b.inverse_cdf(1.0 - a) as usize + 1;
    (lo.clamp(1, n), hi.clamp(1, n))
}

/// A chance constraint `P(violation) <= alpha` on a sample of margins (`< 0`: violated) turned
/// into a number an optimizer can follow: the margin of rank `floor(alpha n) + 1` (1-based,
/// ascending). The empirical probability is at most `alpha` exactly when it is `>= 0`, and it
/// moves continuously with the design where the count jumps.
pub fn chance_margin(margins: &[f64], alpha: f64) -> f64 {
    let Some(sorted) = sorted(margins) else { return f64::NAN };
    let allowed = (alpha * sorted.len() as f64).floor() as usize;
    sorted[allowed.min(sorted.len() - 1)]
}

/// The violations among `margins` (`< 0`, NaN not counted) and their Clopper–Pearson interval.
pub fn violation_probability(margins: &[f64], confidence: f64) -> (u64, Interval) {
    let k = margins.iter().filter(|m| **m < 0.0).count() as u64;
    let n = margins.iter().filter(|m| !m.is_nan()).count() as u64;
    (k, clopper_pearson(k, n, confidence))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn exponential(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = crate::realization_rng(seed, 0);
        (0..n).map(|_| -(1.0 - rng.random::<f64>()).ln()).collect()
    }

    #[test]
    fn cvar_of_exponential_matches_closed_form_and_interval_covers() {
        // Exp(1): VaR_p = -ln(1-p), CVaR_p = VaR_p + 1 (memorylessness)
        let p = 0.9;
        let truth = -(1.0f64 - p).ln() + 1.0;
        let m = RiskMeasure::Cvar { level: p };
        let big = exponential(400_000, 1);
        // standard error 0.0069 at this size (module docs): within 4.5 of them
        assert!((m.of(&big) - truth).abs() < 0.031, "{} vs {truth}", m.of(&big));
        // coverage of the 95% interval over 400 samples of 1000: binomial sd about 1.1%
        let covered = (0..400).filter(|&r| m.estimate(&exponential(1000, 100 + r), 0.95).contains(truth)).count();
        assert!((360..=392).contains(&covered), "covered {covered} of 400");
    }

    #[test]
    fn quantile_interval_is_distribution_free() {
        let p = 0.9;
        let truth = -(1.0f64 - p).ln();
        let m = RiskMeasure::Quantile { level: p };
        let covered = (0..400).filter(|&r| m.estimate(&exponential(500, 900 + r), 0.95).contains(truth)).count();
        // the order-statistic interval covers at least 95% (discreteness makes it conservative)
        assert!(covered >= 370, "covered {covered} of 400");
        assert_eq!(m.of(&[3.0, 1.0, 2.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]), 9.0);
    }

    #[test]
    fn cvar_by_hand_and_infinite_tail() {
        // n = 10, p = 0.8: VaR = x_(8) = 8; CVaR = 8 + (1 + 2)/(0.2 * 10) = 9.5, the mean of {9, 10}
        let xs: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(RiskMeasure::Cvar { level: 0.8 }.of(&xs), 9.5);
        let mut bad = xs.clone();
        bad[0] = f64::INFINITY;
        assert_eq!(RiskMeasure::Cvar { level: 0.8 }.of(&bad), f64::INFINITY);
        assert_eq!(RiskMeasure::Mean.estimate(&bad, 0.95).hi, f64::INFINITY);
        assert!(RiskMeasure::Mean.of(&[1.0, f64::NAN]).is_nan());
        assert!(RiskMeasure::Cvar { level: 1.0 }.check().is_err());
    }

    #[test]
    fn chance_margin_agrees_with_the_count() {
        let mut rng = crate::realization_rng(7, 0);
        for _ in 0..200 {
            let n = rng.random_range(1..60usize);
            let alpha = rng.random::<f64>() * 0.3;
            let margins: Vec<f64> = (0..n).map(|_| rng.random::<f64>() - 0.2).collect();
            let (k, _) = violation_probability(&margins, 0.95);
            let ok = (k as f64) <= alpha * n as f64;
            assert_eq!(chance_margin(&margins, alpha) >= 0.0, ok, "n {n} alpha {alpha} k {k}");
        }
    }
}
