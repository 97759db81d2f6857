//! Honest error bars for randomized designs: independent replicates and Student-t intervals.
//!
//! The points of one Latin hypercube or one scrambled Sobol' sequence are not independent, so
//! the CLT interval `xbar ± z s / sqrt(n)` of plain Monte Carlo does not measure the error of
//! their mean (for a smooth integrand it is far too wide; for a rough one it can be too narrow).
//! The standard remedy (Owen 1997, "Monte Carlo variance of scrambled net quadrature"; L'Ecuyer &
//! Lemieux 2002) is to split the `n` points into `R` independent randomizations of the design,
//! each of about `n / R` points: the `R` replicate means are i.i.d., so
//!
//! `ybar ± t_{R-1, (1+level)/2} s_R / sqrt(R)`, with `s_R` the standard deviation of the
//! replicate means,
//!
//! is an interval with the stated coverage (exactly so for normal replicate means, and close
//! to it for `R >= 8` replicate means of a few dozen points each). The replicates here are
//! contiguous blocks of the realization index (`[floor(k n / R), floor((k+1) n / R))`), so a
//! study keeps its index order and its sharding. The point estimate is the pooled mean of all
//! points (with equal replicate sizes it is the mean of the replicate means).

use crate::ci::{Interval, clopper_pearson};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Realizations `[floor(i n / k), floor((i+1) n / k))` of block `i` of `k`: contiguous,
/// tiling `[0, n)`, sizes differing by at most one; with `n` and `k` powers of two every block is
/// a power-of-two-aligned run.
pub fn block_range(i: usize, k: usize, n: usize) -> std::ops::Range<usize> {
    let edge = |j: usize| ((j as u128 * n as u128) / k as u128) as usize;
    edge(i)..edge(i + 1)
}

/// How the `n` points of a design split into `R` independent replicates (contiguous blocks).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Replicates {
    n: usize,
    r: usize,
}

impl Replicates {
    /// `r` replicates of `n` points (`r` is held to `1..=max(n, 1)`).
    pub fn new(n: usize, r: usize) -> Self {
        Replicates { n, r: r.clamp(1, n.max(1)) }
    }
    /// Number of replicates `R`.
    pub fn count(&self) -> usize {
        self.r
    }
    /// Number of points `n`.
    pub fn points(&self) -> usize {
        self.n
    }
    /// The points of replicate `k`.
    pub fn range(&self, k: usize) -> std::ops::Range<usize> {
        block_range(k, self.r, self.n)
    }
    /// The replicate of point `i` (`i < n`).
    pub fn of(&self, i: usize) -> usize {
        // the largest k with floor(k n / R) <= i
        let mut k = ((i as u128 * self.r as u128) / self.n.max(1) as u128) as usize;
        while k + 1 < self.r && self.range(k + 1).start <= i {
            k += 1;
        }
        while k > 0 && self.range(k).start > i {
            k -= 1;
        }
        k
    }
    /// True if every replicate holds exactly as many points (`R` divides `n`).
    pub fn equal_sizes(&self) -> bool {
        self.n.is_multiple_of(self.r)
    }

    /// Per-replicate sums and counts of `items` (`(point index, value)`; indices `>= n` are
    /// ignored), for the replicates that hold at least one item.
    fn replicate_means(&self, items: impl Iterator<Item = (usize, f64)>) -> (Vec<f64>, f64, usize) {
        let mut sum = vec![0.0; self.r];
        let mut count = vec![0usize; self.r];
        let (mut total, mut m) = (0.0, 0usize);
        for (i, v) in items.filter(|&(i, _)| i < self.n) {
            let k = self.of(i);
            sum[k] += v;
            count[k] += 1;
            total += v;
            m += 1;
        }
        let means = sum.iter().zip(&count).filter(|(_, c)| **c > 0).map(|(s, &c)| s / c as f64).collect();
        (means, if m > 0 { total / m as f64 } else { f64::NAN }, m)
    }

    /// The pooled mean of `items` with the Student-t interval of the replicate means (see the
    /// module), and the method (how many replicates held an item). `None` when fewer than two do.
    pub fn mean_interval(&self, items: impl Iterator<Item = (usize, f64)>, level: f64) -> Option<(Interval, IntervalMethod)> {
        let (means, pooled, _) = self.replicate_means(items);
        (means.len() >= 2).then(|| {
            let h = student_t_half_width(&means, level);
            (Interval { estimate: pooled, lo: pooled - h, hi: pooled + h, level }, IntervalMethod::StudentT { replicates: means.len() })
        })
    }

    /// The pooled proportion of `items` (`(point index, event happened)`) with its interval: the
    /// Student-t interval of the replicates' proportions (held to `[0, 1]`), or, when the
    /// replicates all agree (no event at all, or every point an event, where the replicate
    /// spread says nothing) or fewer than two replicates hold an item, the Clopper–Pearson
    /// interval of the pooled count, which is what the method says.
    pub fn proportion_interval(&self, items: impl Iterator<Item = (usize, bool)>, level: f64) -> (Interval, IntervalMethod) {
        let items: Vec<(usize, f64)> = items.map(|(i, e)| (i, e as u8 as f64)).collect();
        let (means, pooled, m) = self.replicate_means(items.iter().copied());
        let spread = means.iter().any(|&p| p != means[0]);
        if means.len() >= 2 && spread {
            let h = student_t_half_width(&means, level);
            (
                Interval { estimate: pooled, lo: (pooled - h).max(0.0), hi: (pooled + h).min(1.0), level },
                IntervalMethod::StudentT { replicates: means.len() },
            )
        } else {
            let k = items.iter().filter(|(_, v)| *v > 0.5).count();
            (clopper_pearson(k as u64, m as u64, level), IntervalMethod::ClopperPearson)
        }
    }
}

/// `t_{R-1, (1+level)/2} s_R / sqrt(R)` for `R = estimates.len() >= 2` estimates.
fn student_t_half_width(estimates: &[f64], level: f64) -> f64 {
    let r = estimates.len() as f64;
    let mean = estimates.iter().sum::<f64>() / r;
    let s = (estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (r - 1.0)).sqrt();
    // R - 1 >= 1 degrees of freedom: the distribution always exists
    let t = StudentsT::new(0.0, 1.0, r - 1.0).map_or(f64::NAN, |d| d.inverse_cdf(0.5 + level / 2.0));
    t * s / r.sqrt()
}

/// The Student-t interval on the mean of `R >= 2` independent, identically distributed
/// estimates (e.g. replicate means): `mean ± t_{R-1} s / sqrt(R)`. Fewer than two: NaN ends.
pub fn student_t_interval(estimates: &[f64], level: f64) -> Interval {
    let r = estimates.len();
    let mean = estimates.iter().sum::<f64>() / r as f64;
    let h = if r >= 2 { student_t_half_width(estimates, level) } else { f64::NAN };
    Interval { estimate: mean, lo: mean - h, hi: mean + h, level }
}

/// Which interval a reported estimate carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum IntervalMethod {
    /// Central-limit interval over independent draws (plain Monte Carlo).
    Clt,
    /// Clopper–Pearson (exact binomial) interval over independent draws.
    ClopperPearson,
    /// Student-t interval over this many independent replicates of a randomized design.
    StudentT {
        /// Replicates that held a value.
        replicates: usize,
    },
    /// A CLT or Clopper–Pearson interval computed as if the points of one randomized design
    /// were independent draws: not a valid error estimate (a design with a single replicate).
    AsIfIndependent,
}

impl IntervalMethod {
    /// A phrase for tables and captions, e.g. "Student-t over 16 replicates".
    pub fn describe(&self) -> String {
        match self {
            IntervalMethod::Clt => "CLT".into(),
            IntervalMethod::ClopperPearson => "Clopper–Pearson".into(),
            IntervalMethod::StudentT { replicates } => format!("Student-t over {replicates} replicates"),
            IntervalMethod::AsIfIndependent => "as if independent (one design: not an error estimate)".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replicate_of_every_point_is_the_block_holding_it() {
        for (n, r) in [(100, 16), (16, 16), (1024, 16), (7, 3), (5, 5), (3, 1), (1000, 7)] {
            let rep = Replicates::new(n, r);
            let mut seen = 0;
            for k in 0..rep.count() {
                for i in rep.range(k) {
                    assert_eq!(rep.of(i), k, "n {n} r {r} i {i}");
                    seen += 1;
                }
            }
            assert_eq!(seen, n);
        }
        assert_eq!(Replicates::new(4, 16).count(), 4, "no more replicates than points");
        assert_eq!(Replicates::new(4, 0).count(), 1);
    }

    #[test]
    fn student_t_matches_the_tabulated_quantile() {
        // t_{15, 0.975} = 2.131 (any table); two estimates: t_{1, 0.975} = 12.706
        let e: Vec<f64> = (0..16).map(|k| k as f64).collect();
        let s = (e.iter().map(|x| (x - 7.5f64).powi(2)).sum::<f64>() / 15.0).sqrt();
        let i = student_t_interval(&e, 0.95);
        assert!((i.hi - 7.5 - 2.131_4 * s / 4.0).abs() < 1e-3, "{i:?}");
        let j = student_t_interval(&[0.0, 1.0], 0.95);
        assert!((j.hi - 0.5 - 12.706_2 * (0.5f64).sqrt() / 2f64.sqrt()).abs() < 1e-3, "{j:?}");
        assert!(student_t_interval(&[1.0], 0.95).lo.is_nan());
    }

    #[test]
    fn proportions_fall_back_to_clopper_pearson_when_the_replicates_agree() {
        let rep = Replicates::new(64, 16);
        let (i, m) = rep.proportion_interval((0..64).map(|i| (i, false)), 0.95);
        assert_eq!(m, IntervalMethod::ClopperPearson);
        assert_eq!(i, clopper_pearson(0, 64, 0.95));
        let (i, m) = rep.proportion_interval((0..64).map(|i| (i, i % 5 == 0)), 0.95);
        assert_eq!(m, IntervalMethod::StudentT { replicates: 16 });
        assert!((i.estimate - 13.0 / 64.0).abs() < 1e-15 && i.lo >= 0.0 && i.hi <= 1.0 && i.lo < i.estimate);
    }

    #[test]
    fn a_mean_needs_two_replicates_and_is_pooled() {
        let rep = Replicates::new(10, 5);
        assert!(rep.mean_interval([(0, 1.0), (1, 3.0)].into_iter(), 0.95).is_none(), "one replicate only");
        let (i, m) = rep.mean_interval((0..10).map(|i| (i, i as f64)), 0.95).unwrap();
        assert_eq!(m, IntervalMethod::StudentT { replicates: 5 });
        assert_eq!(i.estimate, 4.5);
        // replicate means 0.5, 2.5, ..., 8.5: s = sqrt(10), t_{4} = 2.776
        assert!((i.hi - 4.5 - 2.776_4 * 10f64.sqrt() / 5f64.sqrt()).abs() < 1e-3, "{i:?}");
    }
}
