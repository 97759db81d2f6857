//! Variance-based sensitivity: Sobol' first-order and total indices of a scalar
//! output, with percentile-bootstrap intervals.
//!
//! Design of Saltelli (2002): two independent `n x d` matrices A and B (here the two
//! halves of a scrambled Sobol' point in 2d dimensions), and for each input `i` the
//! matrix `A_B^i` (A with column i from B). Estimators (Saltelli et al. 2010, table 2):
//! first order `S_i = mean(f(B) (f(A_B^i) - f(A))) / V`; total (Jansen 1999)
//! `ST_i = mean((f(A) - f(A_B^i))^2) / (2 V)`; `V` the variance of `f(A) ∪ f(B)`.
//! Cost: `n (d + 2)` model evaluations.

use crate::ci::Interval;
use crate::rng::study_rng;
use crate::sobol::{MAX_DIM, Sobol};
use crate::stats::quantile_sorted;
use rand::RngExt;
use rayon::prelude::*;

/// First-order and total indices, one interval per input.
#[derive(Clone, Debug, PartialEq)]
pub struct SobolIndices {
    /// `S_i`.
    pub first: Vec<Interval>,
    /// `ST_i`.
    pub total: Vec<Interval>,
}

fn estimate(fa: &[f64], fb: &[f64], fab: &[Vec<f64>], rows: &[usize]) -> (Vec<f64>, Vec<f64>) {
    let n = rows.len() as f64;
    let mean = rows.iter().map(|&j| fa[j] + fb[j]).sum::<f64>() / (2.0 * n);
    let var = rows.iter().map(|&j| (fa[j] - mean).powi(2) + (fb[j] - mean).powi(2)).sum::<f64>() / (2.0 * n - 1.0);
    let first = fab.iter().map(|f| rows.iter().map(|&j| fb[j] * (f[j] - fa[j])).sum::<f64>() / n / var).collect();
    let total = fab.iter().map(|f| rows.iter().map(|&j| (fa[j] - f[j]).powi(2)).sum::<f64>() / (2.0 * n) / var).collect();
    (first, total)
}

/// Sobol' indices of `model` over the unit cube `[0,1)^dim` (map to your priors inside
/// `model`), from `n` base points, with `bootstrap` resamples for intervals at `level`.
/// `dim <= 8` (the Sobol' design uses 2 dim dimensions).
pub fn sobol_indices(
    dim: usize,
    n: usize,
    seed: u64,
    bootstrap: usize,
    level: f64,
    model: impl Fn(&[f64]) -> f64 + Sync,
) -> Option<SobolIndices> {
    if dim == 0 || 2 * dim > MAX_DIM || n < 2 {
        return None;
    }
    let sob = Sobol::scrambled(2 * dim, seed)?;
    let rows: Vec<(Vec<f64>, Vec<f64>)> = (0..n)
        .map(|j| {
            let a = (0..dim).map(|d| sob.coordinate(j as u64, d)).collect();
            let b = (0..dim).map(|d| sob.coordinate(j as u64, dim + d)).collect();
            (a, b)
        })
        .collect();
    let fa: Vec<f64> = rows.par_iter().map(|(a, _)| model(a)).collect();
    let fb: Vec<f64> = rows.par_iter().map(|(_, b)| model(b)).collect();
    let fab: Vec<Vec<f64>> = (0..dim)
        .map(|i| {
            rows.par_iter()
                .map(|(a, b)| {
                    let mut x = a.clone();
                    x[i] = b[i];
                    model(&x)
                })
                .collect()
        })
        .collect();
    let all: Vec<usize> = (0..n).collect();
    let (s1, st) = estimate(&fa, &fb, &fab, &all);
    let mut rng = study_rng(seed, 0xB007);
    let mut boot_first = vec![Vec::with_capacity(bootstrap); dim];
    let mut boot_total = vec![Vec::with_capacity(bootstrap); dim];
    for _ in 0..bootstrap {
        let idx: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
        let (f, t) = estimate(&fa, &fb, &fab, &idx);
        for i in 0..dim {
            boot_first[i].push(f[i]);
            boot_total[i].push(t[i]);
        }
    }
    let interval = |est: f64, mut b: Vec<f64>| {
        if b.is_empty() {
            return Interval { estimate: est, lo: est, hi: est, level };
        }
        b.sort_by(f64::total_cmp);
        Interval { estimate: est, lo: quantile_sorted(&b, (1.0 - level) / 2.0), hi: quantile_sorted(&b, (1.0 + level) / 2.0), level }
    };
    Some(SobolIndices {
        first: s1.iter().zip(boot_first).map(|(&e, b)| interval(e, b)).collect(),
        total: st.iter().zip(boot_total).map(|(&e, b)| interval(e, b)).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Ishigami function, a = 7, b = 0.1: analytic indices (Ishigami & Homma 1990;
    /// Saltelli et al. 2008 sec. 4.8): V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2,
    /// V1 = (1 + b pi^4/5)^2 / 2, V2 = a^2/8, V13 = b^2 pi^8 (1/18 - 1/50), V3 = 0.
    #[test]
    fn ishigami_indices() {
        let (a, b) = (7.0, 0.1);
        let f = |u: &[f64]| {
            let x: Vec<f64> = u.iter().map(|v| -PI + 2.0 * PI * v).collect();
            x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
        };
        let v = a * a / 8.0 + b * PI.powi(4) / 5.0 + b * b * PI.powi(8) / 18.0 + 0.5;
        let v1 = (1.0 + b * PI.powi(4) / 5.0).powi(2) / 2.0;
        let v2 = a * a / 8.0;
        let v13 = b * b * PI.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
        let exact_first = [v1 / v, v2 / v, 0.0];
        let exact_total = [(v1 + v13) / v, v2 / v, v13 / v];
        let s = sobol_indices(3, 1 << 15, 2024, 100, 0.95, f).unwrap();
        for i in 0..3 {
            assert!((s.first[i].estimate - exact_first[i]).abs() < 0.01, "S{} = {:?} vs {}", i + 1, s.first[i], exact_first[i]);
            assert!((s.total[i].estimate - exact_total[i]).abs() < 0.01, "ST{} = {:?} vs {}", i + 1, s.total[i], exact_total[i]);
            assert!(s.first[i].lo <= s.first[i].hi);
        }
    }
}
