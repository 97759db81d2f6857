//! Central-limit confidence intervals on a mean and a standard deviation.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal};

/// A two-sided interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Point estimate.
    pub estimate: f64,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Coverage, e.g. 0.95.
    pub level: f64,
}

impl Interval {
    /// True if `x` lies inside.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

fn z(level: f64) -> f64 {
    Normal::standard().inverse_cdf(0.5 + level / 2.0)
}

/// CLT interval on the mean: `xbar ± z s / sqrt(n)`.
pub fn mean_interval(xs: &[f64], level: f64) -> Interval {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let s = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let h = z(level) * s / n.sqrt();
    Interval { estimate: mean, lo: mean - h, hi: mean + h, level }
}

/// Asymptotic interval on the standard deviation by the delta method, valid for any
/// distribution with a finite fourth moment: `Var(s^2) ≈ (m4 - s^4)/n`, `se(s) = se(s^2)/(2 s)`.
pub fn std_interval(xs: &[f64], level: f64) -> Interval {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let s2 = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let m4 = xs.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
    let s = s2.sqrt();
    let se = ((m4 - s2 * s2).max(0.0) / n).sqrt() / (2.0 * s);
    let h = z(level) * se;
    Interval { estimate: s, lo: (s - h).max(0.0), hi: s + h, level }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::realization_rng;
    use crate::sampler::open01;

    /// Coverage check: over 400 replicates of n = 200 uniforms, the 95% intervals on the
    /// mean (1/2) and std (1/sqrt 12) cover the truth about 95% of the time.
    #[test]
    fn intervals_cover_at_their_level() {
        let (mut cm, mut cs) = (0, 0);
        for r in 0..400u64 {
            let mut rng = realization_rng(r, 0);
            let xs: Vec<f64> = (0..200).map(|_| open01(&mut rng)).collect();
            cm += mean_interval(&xs, 0.95).contains(0.5) as usize;
            cs += std_interval(&xs, 0.95).contains(1.0 / 12f64.sqrt()) as usize;
        }
        for c in [cm, cs] {
            let f = c as f64 / 400.0;
            assert!((0.91..=0.99).contains(&f), "coverage {f}");
        }
    }
}
