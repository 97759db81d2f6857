//! Maximum-entropy priors (Jaynes 1957; Soize 2017, ch. 5).
//!
//! The distribution of largest Shannon entropy given what is known about a scalar:
//! - support `[a, b]` only -> uniform on `[a, b]` (Santos–Cunha eqs. 57-60);
//! - support `[a, b]` and mean `m` -> truncated exponential `p(x) ∝ exp(lambda x)` on `[a, b]`,
//!   `lambda` solving `E[x] = m`;
//! - mean `m` and standard deviation `s` on the real line -> normal `N(m, s^2)`.

use crate::UqError;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal};

/// What is known about an uncertain input (the JSON form of a prior).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Knowledge {
    /// Support `[min, max]`, in the input's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<[f64; 2]>,
    /// Mean, in the input's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// Standard deviation, in the input's unit (only with `mean` and no `support`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<f64>,
}

/// A scalar prior, sampled by its inverse CDF so that any unit-cube design maps onto it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Prior {
    /// Uniform on `[lo, hi]`.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// `p(x) ∝ exp(s (x - lo)/(hi - lo))` on `[lo, hi]` (`s = lambda (hi - lo)`, dimensionless).
    TruncatedExponential {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// Dimensionless rate `s`.
        s: f64,
    },
    /// Normal with mean and standard deviation.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation > 0.
        std: f64,
    },
}

/// `E[(x - lo)/(hi - lo)]` of the truncated exponential with rate `s`: `1/(1 - e^{-s}) - 1/s`.
fn texp_scaled_mean(s: f64) -> f64 {
    if s.abs() < 1e-4 { 0.5 + s / 12.0 - s.powi(3) / 720.0 } else { 1.0 / (-(-s).exp_m1()) - 1.0 / s }
}

impl Prior {
    /// The maximum-entropy prior for `k`; `field` names the input in error messages.
    pub fn from_knowledge(field: &str, k: &Knowledge) -> Result<Prior, UqError> {
        let bad = |message: String| Err(UqError::BadPrior { field: field.to_string(), message });
        match (k.support, k.mean, k.std) {
            (Some([lo, hi]), None, None) => {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return bad(format!("support [{lo}, {hi}] must be finite with min < max"));
                }
                Ok(Prior::Uniform { lo, hi })
            }
            (Some([lo, hi]), Some(m), None) => {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return bad(format!("support [{lo}, {hi}] must be finite with min < max"));
                }
                if !(m > lo && m < hi) {
                    return bad(format!("mean {m} must lie strictly inside the support [{lo}, {hi}]"));
                }
                let target = (m - lo) / (hi - lo);
                let (mut a, mut b) = (-1.0e6, 1.0e6);
                if target <= texp_scaled_mean(a) || target >= texp_scaled_mean(b) {
                    return bad(format!("mean {m} is too close to an end of [{lo}, {hi}] for a truncated exponential"));
                }
                for _ in 0..200 {
                    let c = 0.5 * (a + b);
                    if texp_scaled_mean(c) < target { a = c } else { b = c }
                }
                Ok(Prior::TruncatedExponential { lo, hi, s: 0.5 * (a + b) })
            }
            (None, Some(mean), Some(std)) => {
                if !(mean.is_finite() && std.is_finite() && std > 0.0) {
                    return bad(format!("mean {mean} must be finite and std {std} finite and > 0"));
                }
                Ok(Prior::Normal { mean, std })
            }
            _ => bad("state one of: {support}, {support, mean} or {mean, std}".to_string()),
        }
    }

    /// Inverse CDF at `u` in (0, 1).
    #[inline]
    pub fn inverse_cdf(&self, u: f64) -> f64 {
        match *self {
            Prior::Uniform { lo, hi } => lo + (hi - lo) * u,
            Prior::TruncatedExponential { lo, hi, s } => {
                let y = if s.abs() < 1e-12 {
                    u
                } else if s > 0.0 {
                    1.0 + (u + (1.0 - u) * (-s).exp()).ln() / s
                } else {
                    (u * s.exp_m1()).ln_1p() / s
                };
                lo + (hi - lo) * y
            }
            // a hand-built normal with std <= 0 or NaN (`from_knowledge` never makes one) maps to NaN
            Prior::Normal { mean, std } => Normal::new(mean, std).map_or(f64::NAN, |d| d.inverse_cdf(u)),
        }
    }

    /// The support `[lo, hi]` (the whole real line for a normal prior).
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Prior::Uniform { lo, hi } | Prior::TruncatedExponential { lo, hi, .. } => (lo, hi),
            Prior::Normal { .. } => (f64::NEG_INFINITY, f64::INFINITY),
        }
    }

    /// The distribution's mean.
    pub fn mean(&self) -> f64 {
        match *self {
            Prior::Uniform { lo, hi } => 0.5 * (lo + hi),
            Prior::TruncatedExponential { lo, hi, s } => lo + (hi - lo) * texp_scaled_mean(s),
            Prior::Normal { mean, .. } => mean,
        }
    }

    /// A one-line description, e.g. `uniform on [273.15, 313.15]`.
    pub fn describe(&self) -> String {
        match *self {
            Prior::Uniform { lo, hi } => format!("uniform on [{lo}, {hi}]"),
            Prior::TruncatedExponential { lo, hi, s } => {
                format!("truncated exponential on [{lo}, {hi}], mean {:.6}, rate {:.6}", self.mean(), s / (hi - lo))
            }
            Prior::Normal { mean, std } => format!("normal, mean {mean}, std {std}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A normal prior built by hand with an impossible std reached `expect("std > 0")`: now NaN
    /// draws (which a study refuses as a realization), not a panic.
    #[test]
    fn a_hand_built_normal_with_no_spread_draws_nan_without_a_panic() {
        for std in [0.0, -1.0, f64::NAN] {
            assert!(Prior::Normal { mean: 1.0, std }.inverse_cdf(0.3).is_nan());
        }
        assert!((Prior::Normal { mean: 1.0, std: 2.0 }.inverse_cdf(0.5) - 1.0).abs() < 1e-15);
    }

    fn k(support: Option<[f64; 2]>, mean: Option<f64>, std: Option<f64>) -> Knowledge {
        Knowledge { support, mean, std }
    }

    /// The mean of the inverse-CDF image of a fine midpoint grid equals the stated mean.
    fn grid_mean(p: &Prior) -> f64 {
        let n = 200_000;
        (0..n).map(|i| p.inverse_cdf((i as f64 + 0.5) / n as f64)).sum::<f64>() / n as f64
    }

    #[test]
    fn support_only_is_uniform() {
        let p = Prior::from_knowledge("t", &k(Some([273.15, 313.15]), None, None)).unwrap();
        assert_eq!(p, Prior::Uniform { lo: 273.15, hi: 313.15 });
        assert!((grid_mean(&p) - 293.15).abs() < 1e-9);
    }

    #[test]
    fn support_and_mean_is_truncated_exponential_with_that_mean() {
        for m in [0.2, 0.5, 0.77, 0.999] {
            let p = Prior::from_knowledge("x", &k(Some([0.0, 1.0]), Some(m), None)).unwrap();
            assert!((p.mean() - m).abs() < 1e-9, "{p:?}");
            assert!((grid_mean(&p) - m).abs() < 1e-4, "{p:?}");
            // support respected
            assert!(p.inverse_cdf(1e-12) >= 0.0 && p.inverse_cdf(1.0 - 1e-12) <= 1.0);
        }
    }

    #[test]
    fn mean_and_std_is_normal() {
        let p = Prior::from_knowledge("x", &k(None, Some(3.0), Some(2.0))).unwrap();
        assert!((p.inverse_cdf(0.975) - (3.0 + 2.0 * 1.959963984540054)).abs() < 1e-6);
    }

    #[test]
    fn contradictions_are_refused() {
        assert!(Prior::from_knowledge("x", &k(Some([1.0, 0.0]), None, None)).is_err());
        assert!(Prior::from_knowledge("x", &k(Some([0.0, 1.0]), Some(2.0), None)).is_err());
        assert!(Prior::from_knowledge("x", &k(None, Some(1.0), Some(-1.0))).is_err());
        assert!(Prior::from_knowledge("x", &k(None, None, None)).is_err());
    }
}
