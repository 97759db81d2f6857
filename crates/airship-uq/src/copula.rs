//! Dependence between inputs: the Gaussian copula (Nelsen, *An Introduction to Copulas*, 2006,
//! sec. 2.3), and the joint prior it makes of scalar marginals.
//!
//! A design point `u` in the unit cube becomes correlated uniforms by
//! `z = Phi^-1(u)`, `z' = L z` (`L L^T = R`, the user's correlation matrix of the normal scores),
//! `u' = Phi(z')`; each input is then its marginal's inverse CDF at `u'`. Inputs outside the
//! copula keep their uniform. Realization `i` still depends only on `(seed, i)`.
//!
//! The rank correlation this gives two inputs is Spearman's `rho_S = (6/pi) asin(rho/2)`
//! whatever their marginals (a closed form the tests check).

use crate::UqError;
use crate::prior::{Prior, U_EXTREMES};
use nalgebra::DMatrix;
use statrs::distribution::{ContinuousCDF, Normal};

/// A Gaussian copula on some of a design's inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianCopula {
    /// The design coordinates it correlates, in the matrix's order.
    members: Vec<usize>,
    /// The lower Cholesky factor of the correlation matrix, row-major.
    chol: Vec<f64>,
}

impl GaussianCopula {
    /// The copula of correlation matrix `matrix` (rows, in the order of `members`: design
    /// coordinates, distinct). Refused unless square, symmetric (within 1e-12), with unit
    /// diagonal, entries in [-1, 1], and positive definite.
    pub fn try_new(members: Vec<usize>, matrix: &[Vec<f64>]) -> Result<Self, UqError> {
        let k = members.len();
        let bad = |message: String| Err(UqError::BadCorrelation(message));
        if k < 2 {
            return bad(format!("{k} inputs: a correlation needs at least two"));
        }
        if let Some(i) = (0..k).find(|&i| members[..i].contains(&members[i])) {
            return bad(format!("input {} is named twice", i + 1));
        }
        if matrix.len() != k || matrix.iter().any(|r| r.len() != k) {
            return bad(format!("the matrix must be {k} x {k}, one row and column per input"));
        }
        for i in 0..k {
            if matrix[i][i] != 1.0 {
                return bad(format!("diagonal entry [{i}][{i}] = {}: must be 1", matrix[i][i]));
            }
            for j in 0..k {
                let (a, b) = (matrix[i][j], matrix[j][i]);
                if !(a.is_finite() && (-1.0..=1.0).contains(&a)) {
                    return bad(format!("entry [{i}][{j}] = {a}: a correlation in [-1, 1]"));
                }
                if (a - b).abs() > 1e-12 {
                    return bad(format!("not symmetric: entry [{i}][{j}] = {a} but [{j}][{i}] = {b}"));
                }
            }
        }
        let r = DMatrix::from_fn(k, k, |i, j| 0.5 * (matrix[i][j] + matrix[j][i]));
        let eig_min = r.clone().symmetric_eigenvalues().min();
        let chol = match (eig_min > 1e-10).then(|| r.cholesky()).flatten() {
            Some(c) => c.l(),
            None => {
                return bad(format!(
                    "not positive definite (smallest eigenvalue {eig_min:.3e}): no set of inputs can have these correlations"
                ));
            }
        };
        Ok(GaussianCopula { members, chol: (0..k * k).map(|n| chol[(n / k, n % k)]).collect() })
    }

    /// The design coordinates it correlates.
    pub fn members(&self) -> &[usize] {
        &self.members
    }

    /// Replaces the members' uniforms in `u` (a design point) by the copula's correlated uniforms,
    /// kept within [`U_EXTREMES`].
    pub fn correlate(&self, u: &mut [f64]) {
        let n = Normal::standard();
        let k = self.members.len();
        let z: Vec<f64> = self.members.iter().map(|&m| n.inverse_cdf(u[m])).collect();
        for (i, &m) in self.members.iter().enumerate() {
            let zi: f64 = (0..=i).map(|j| self.chol[i * k + j] * z[j]).sum();
            u[m] = n.cdf(zi).clamp(U_EXTREMES[0], U_EXTREMES[1]);
        }
    }
}

/// Marginal priors and an optional copula: maps a design point to the inputs' values.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointPrior {
    /// One prior per design coordinate.
    pub marginals: Vec<Prior>,
    /// The dependence, if any.
    pub copula: Option<GaussianCopula>,
}

impl JointPrior {
    /// Independent inputs.
    pub fn independent(marginals: Vec<Prior>) -> Self {
        JointPrior { marginals, copula: None }
    }
    /// Number of inputs.
    pub fn len(&self) -> usize {
        self.marginals.len()
    }
    /// True without inputs.
    pub fn is_empty(&self) -> bool {
        self.marginals.is_empty()
    }
    /// The inputs' values at design point `u` (overwritten with them).
    pub fn values_at(&self, u: &mut [f64]) {
        if let Some(c) = &self.copula {
            c.correlate(u);
        }
        for (x, p) in u.iter_mut().zip(&self.marginals) {
            *x = p.inverse_cdf(*x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::realization_rng;
    use crate::sampler::open01;

    /// Spearman's rank correlation of paired samples (no ties among continuous draws).
    fn spearman(a: &[f64], b: &[f64]) -> f64 {
        let rank = |x: &[f64]| {
            let mut idx: Vec<usize> = (0..x.len()).collect();
            idx.sort_by(|&i, &j| x[i].total_cmp(&x[j]));
            let mut r = vec![0.0; x.len()];
            for (k, &i) in idx.iter().enumerate() {
                r[i] = k as f64;
            }
            r
        };
        let (ra, rb) = (rank(a), rank(b));
        let n = a.len() as f64;
        let m = (n - 1.0) / 2.0;
        let cov: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - m) * (y - m)).sum();
        let var: f64 = ra.iter().map(|x| (x - m) * (x - m)).sum();
        cov / var
    }

    #[test]
    fn the_rank_correlation_is_the_gaussian_copula_s_closed_form() {
        for rho in [0.5, -0.8, 0.95, 0.2] {
            // a lognormal and a uniform, with an independent third input in between
            let joint = JointPrior {
                marginals: vec![
                    Prior::LogNormal { mu: 0.0, sigma: 0.5 },
                    Prior::Uniform { lo: 0.0, hi: 1.0 },
                    Prior::Uniform { lo: 5.0, hi: 6.0 },
                ],
                copula: Some(GaussianCopula::try_new(vec![0, 2], &[vec![1.0, rho], vec![rho, 1.0]]).unwrap()),
            };
            let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
            for i in 0..100_000u64 {
                let mut rng = realization_rng(99, i);
                let mut u = [open01(&mut rng), open01(&mut rng), open01(&mut rng)];
                joint.values_at(&mut u);
                a.push(u[0]);
                c.push(u[1]);
                b.push(u[2]);
            }
            let expected = 6.0 / std::f64::consts::PI * (rho / 2.0f64).asin();
            let got = spearman(&a, &b);
            assert!((got - expected).abs() < 0.01, "rho {rho}: Spearman {got} vs (6/pi) asin(rho/2) = {expected}");
            assert!(spearman(&a, &c).abs() < 0.01, "the input outside the copula stays independent");
        }
    }

    #[test]
    fn impossible_correlation_matrices_are_refused() {
        let e = |m: &[Vec<f64>]| GaussianCopula::try_new((0..m.len()).collect(), m).unwrap_err().to_string();
        assert!(e(&[vec![1.0, 0.9, 0.9], vec![0.9, 1.0, -0.9], vec![0.9, -0.9, 1.0]]).contains("not positive definite"));
        assert!(e(&[vec![1.0, 0.5], vec![0.4, 1.0]]).contains("not symmetric"));
        assert!(e(&[vec![2.0, 0.5], vec![0.5, 1.0]]).contains("must be 1"));
        assert!(e(&[vec![1.0, 1.0], vec![1.0, 1.0]]).contains("not positive definite"));
        assert!(GaussianCopula::try_new(vec![0, 1], &[vec![1.0, 0.5]]).unwrap_err().to_string().contains("2 x 2"));
        assert!(GaussianCopula::try_new(vec![1, 1], &[vec![1.0, 0.5], vec![0.5, 1.0]]).is_err());
    }
}
