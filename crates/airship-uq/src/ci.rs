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
    mean_interval_of(mean, s, xs.len() as u64, level)
}

/// The same CLT interval from a sample's mean, standard deviation `s` (n - 1) and size `n`
/// (for statistics folded elsewhere, e.g. a `Moments`).
pub fn mean_interval_of(mean: f64, s: f64, n: u64, level: f64) -> Interval {
    let h = z(level) * s / (n as f64).sqrt();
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

/// Clopper–Pearson (exact binomial) interval on a probability from `k` successes in `n` trials.
/// More successes than trials (`k > n`) have no interval: every field is NaN.
pub fn clopper_pearson(k: u64, n: u64, level: f64) -> Interval {
    use statrs::distribution::Beta;
    if k > n {
        return Interval { estimate: f64::NAN, lo: f64::NAN, hi: f64::NAN, level };
    }
    let a = 1.0 - level;
    let (kf, nf) = (k as f64, n as f64);
    // both shape parameters are >= 1 here, so `Beta::new` cannot refuse them
    let quantile = |alpha: f64, beta: f64, p: f64| Beta::new(alpha, beta).map_or(f64::NAN, |d| d.inverse_cdf(p));
    let lo = if k == 0 { 0.0 } else { quantile(kf, nf - kf + 1.0, a / 2.0) };
    let hi = if k == n { 1.0 } else { quantile(kf + 1.0, nf - kf, 1.0 - a / 2.0) };
    Interval { estimate: if n == 0 { f64::NAN } else { kf / nf }, lo, hi, level }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `k > n` reached `Beta::new(.., negative).expect` (a panic from the public API): now an
    /// interval of NaNs. The edge cases `k = 0`, `k = n` and `n = 0` keep their closed forms.
    #[test]
    fn clopper_pearson_refuses_more_successes_than_trials_without_a_panic() {
        let i = clopper_pearson(5, 3, 0.95);
        assert!(i.estimate.is_nan() && i.lo.is_nan() && i.hi.is_nan());
        // k = 0 of n: [0, 1 - (a/2)^(1/n)]; k = n: [(a/2)^(1/n), 1]
        let (n, a) = (10u64, 0.05f64);
        let z = clopper_pearson(0, n, 0.95);
        assert!(z.lo == 0.0 && (z.hi - (1.0 - (a / 2.0).powf(1.0 / n as f64))).abs() < 1e-12);
        let f = clopper_pearson(n, n, 0.95);
        assert!(f.hi == 1.0 && (f.lo - (a / 2.0).powf(1.0 / n as f64)).abs() < 1e-12);
        let e = clopper_pearson(0, 0, 0.95);
        assert!(e.estimate.is_nan() && e.lo == 0.0 && e.hi == 1.0);
    }
    use crate::realization_rng;
    use crate::sampler::open01;

    /// Closed forms: with k = 0 the upper end is 1 - (alpha/2)^(1/n); with k = n the lower end is (alpha/2)^(1/n).
    #[test]
    fn clopper_pearson_edges_are_closed_form() {
        let i = clopper_pearson(0, 20, 0.95);
        assert_eq!(i.lo, 0.0);
        assert!((i.hi - (1.0 - 0.025f64.powf(1.0 / 20.0))).abs() < 1e-9);
        let j = clopper_pearson(20, 20, 0.95);
        assert!((j.lo - 0.025f64.powf(1.0 / 20.0)).abs() < 1e-9 && j.hi == 1.0);
        let m = clopper_pearson(7, 20, 0.95);
        assert!(m.lo < 0.35 && 0.35 < m.hi);
    }

    /// The 95% half-width is the normal quantile 1.959963984540054 (to 15 digits) times the
    /// standard error, from a sample or from its moments alike.
    #[test]
    fn the_clt_half_width_is_z_times_the_standard_error() {
        let i = mean_interval_of(3.0, 2.0, 25, 0.95);
        assert!((i.hi - 3.0 - 1.959963984540054 * 2.0 / 5.0).abs() < 1e-14 && (3.0 - i.lo - (i.hi - 3.0)).abs() < 1e-15);
        let xs = [1.0, 4.0, 2.5, 7.0, -1.0];
        let m = xs.iter().sum::<f64>() / 5.0;
        let s = (xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / 4.0).sqrt();
        assert_eq!(mean_interval(&xs, 0.9), mean_interval_of(m, s, 5, 0.9));
    }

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
