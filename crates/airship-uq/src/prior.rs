//! Priors of scalar inputs: by the maximum-entropy principle from what is known (Jaynes 1957;
//! Soize 2017, ch. 5), or a named distribution when the law itself is known.
//!
//! The distribution of largest Shannon entropy given what is known about a scalar
//! (derivations in `docs/priors.md`):
//! - support `[a, b]` only -> uniform on `[a, b]` (Santos–Cunha eqs. 57-60);
//! - support `[a, b]` and mean `m` -> truncated exponential `p(x) ∝ exp(lambda x)` on `[a, b]`,
//!   `lambda` solving `E[x] = m`;
//! - mean `m` and standard deviation `s` on the real line -> normal `N(m, s^2)`;
//! - support `[a, b]`, mean and standard deviation -> the normal truncated to `[a, b]` whose
//!   mean and standard deviation (after truncation) are the stated ones;
//! - positive, with mean `m` and mean of the logarithm `l` -> gamma, shape `k` solving
//!   `ln k - digamma(k) = ln m - l`, scale `m / k` (Soize's choice for positive parameters).
//!
//! Named laws: uniform, normal, truncated normal, lognormal, beta (on any interval), gamma,
//! Weibull, discrete. Every prior is sampled by its inverse CDF, so any design on the unit cube
//! (and the Gaussian copula of [`crate::copula`]) maps onto it.

use crate::UqError;
use serde::{Deserialize, Serialize};
use statrs::distribution::{Beta, ContinuousCDF, Gamma, LogNormal, Normal, Weibull};
use statrs::function::gamma::digamma;

/// The smallest and largest uniform a Monte Carlo design produces ([`crate::sampler::open01`]:
/// 2^-54, and the largest double below 1): every such draw of a prior lies between its inverse
/// CDF at these two. (A Latin hypercube's first stratum can reach below, by a factor n.)
pub const U_EXTREMES: [f64; 2] = [1.0 / 18_014_398_509_481_984.0, 1.0 - f64::EPSILON / 2.0];

/// A named law (`distribution` in JSON).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Named {
    /// On `support`.
    Uniform,
    /// `mean`, `std`.
    Normal,
    /// The normal of parameters `mu`, `sigma` truncated to `support`.
    TruncatedNormal,
    /// `ln x` normal with parameters `mu`, `sigma`.
    Lognormal,
    /// Beta with shapes `alpha`, `beta`, scaled to `support` (default `[0, 1]`).
    Beta,
    /// Gamma with `shape` and `scale`.
    Gamma,
    /// Weibull with `shape` and `scale`.
    Weibull,
    /// The `values`, with `probabilities` (default: equally likely).
    Discrete,
}

impl Named {
    fn name(self) -> &'static str {
        match self {
            Named::Uniform => "uniform",
            Named::Normal => "normal",
            Named::TruncatedNormal => "truncated_normal",
            Named::Lognormal => "lognormal",
            Named::Beta => "beta",
            Named::Gamma => "gamma",
            Named::Weibull => "weibull",
            Named::Discrete => "discrete",
        }
    }
}

/// What is known about an uncertain input (the JSON form of a prior): either information for the
/// maximum-entropy principle (`support`, `mean`, `std`, `mean_log`), or a `distribution` by name
/// with its parameters. Values are in the input's unit.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Knowledge {
    /// Support `[min, max]`, in the input's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<[f64; 2]>,
    /// Mean, in the input's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// Standard deviation, in the input's unit (with `mean`; with a `support` too, of the
    /// truncated law).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<f64>,
    /// Mean of the natural logarithm (with `mean`, for a positive input: gamma).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_log: Option<f64>,
    /// A named law instead of maximum-entropy information.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distribution: Option<Named>,
    /// Location of a lognormal's logarithm, or of a truncated normal before truncation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// Scale of a lognormal's logarithm, or of a truncated normal before truncation (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    /// First shape of a beta (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Second shape of a beta (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// Shape of a gamma or Weibull (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<f64>,
    /// Scale of a gamma or Weibull (> 0), in the input's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// The values of a discrete law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
    /// Their probabilities (>= 0, summing to 1 within 1e-9; default equal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probabilities: Option<Vec<f64>>,
}

/// A scalar prior, sampled by its inverse CDF so that any unit-cube design maps onto it.
#[derive(Clone, Debug, PartialEq)]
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
    /// `N(mu, sigma^2)` conditioned on `[lo, hi]`.
    TruncatedNormal {
        /// Location before truncation.
        mu: f64,
        /// Scale before truncation, > 0.
        sigma: f64,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// `ln x ~ N(mu, sigma^2)`.
    LogNormal {
        /// Mean of `ln x`.
        mu: f64,
        /// Standard deviation of `ln x`, > 0.
        sigma: f64,
    },
    /// `lo + (hi - lo) B` with `B ~ Beta(alpha, beta)`.
    Beta {
        /// First shape, > 0.
        alpha: f64,
        /// Second shape, > 0.
        beta: f64,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Gamma, density `x^(k-1) e^(-x/theta)`.
    Gamma {
        /// Shape `k` > 0.
        shape: f64,
        /// Scale `theta` > 0.
        scale: f64,
    },
    /// Weibull, CDF `1 - exp(-(x/lambda)^k)`.
    Weibull {
        /// Shape `k` > 0.
        shape: f64,
        /// Scale `lambda` > 0.
        scale: f64,
    },
    /// Finitely many values.
    Discrete {
        /// The values, in the order given.
        values: Vec<f64>,
        /// Cumulative probabilities (the last is exactly 1).
        cdf: Vec<f64>,
    },
}

/// `E[(x - lo)/(hi - lo)]` of the truncated exponential with rate `s`: `1/(1 - e^{-s}) - 1/s`.
fn texp_scaled_mean(s: f64) -> f64 {
    if s.abs() < 1e-4 { 0.5 + s / 12.0 - s.powi(3) / 720.0 } else { 1.0 / (-(-s).exp_m1()) - 1.0 / s }
}

/// `Var[(x - lo)/(hi - lo)]` of the truncated exponential with rate `s`: `1/s^2 - e^s/(e^s - 1)^2`.
fn texp_scaled_var(s: f64) -> f64 {
    if s.abs() < 1e-3 {
        1.0 / 12.0 - s * s / 720.0
    } else {
        let e = (-s.abs()).exp();
        1.0 / (s * s) - e / ((1.0 - e) * (1.0 - e))
    }
}

/// The rate `s` of the truncated exponential on [0, 1] with mean `target` in (0, 1).
fn texp_rate_for_mean(target: f64) -> Option<f64> {
    let (mut a, mut b) = (-1.0e6, 1.0e6);
    if target <= texp_scaled_mean(a) || target >= texp_scaled_mean(b) {
        return None;
    }
    for _ in 0..200 {
        let c = 0.5 * (a + b);
        if texp_scaled_mean(c) < target { a = c } else { b = c }
    }
    Some(0.5 * (a + b))
}

/// `x <= floor`, or `x` NaN.
fn nan_or_at_most(x: f64, floor: f64) -> bool {
    x.is_nan() || x <= floor
}

fn std_normal() -> Normal {
    Normal::standard()
}

/// Probability of the standard normal on `[a, b]`, accurate in either tail.
fn normal_mass(a: f64, b: f64) -> f64 {
    let n = std_normal();
    if a > 0.0 { n.cdf(-a) - n.cdf(-b) } else { n.cdf(b) - n.cdf(a) }
}

fn normal_pdf(x: f64) -> f64 {
    if x.is_infinite() { 0.0 } else { (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt() }
}

/// Mean and standard deviation of `N(mu, sigma^2)` truncated to `[lo, hi]`.
fn truncated_normal_moments(mu: f64, sigma: f64, lo: f64, hi: f64) -> (f64, f64) {
    let (a, b) = ((lo - mu) / sigma, (hi - mu) / sigma);
    let z = normal_mass(a, b);
    let (pa, pb) = (normal_pdf(a), normal_pdf(b));
    let d = (pa - pb) / z;
    let var = 1.0 + (a * pa - b * pb) / z - d * d;
    (mu + sigma * d, sigma * var.max(0.0).sqrt())
}

/// The `(mu, sigma)` of the normal truncated to `[lo, hi]` with mean `m` and standard deviation
/// `s` (Newton in `(mu, ln sigma)` with a finite-difference Jacobian, damped).
fn truncated_normal_for_moments(m: f64, s: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    let w = hi - lo;
    let (mut mu, mut ls) = (m, s.ln());
    let residual = |mu: f64, ls: f64| {
        let (mm, ss) = truncated_normal_moments(mu, ls.exp(), lo, hi);
        [(mm - m) / w, (ss - s) / w]
    };
    let mut r = residual(mu, ls);
    for _ in 0..200 {
        let norm = r[0].hypot(r[1]);
        if norm < 1e-13 {
            return Some((mu, ls.exp()));
        }
        let (hm, hl) = (1e-7 * w, 1e-7);
        let rm = residual(mu + hm, ls);
        let rl = residual(mu, ls + hl);
        let j = [[(rm[0] - r[0]) / hm, (rl[0] - r[0]) / hl], [(rm[1] - r[1]) / hm, (rl[1] - r[1]) / hl]];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if !(det.is_finite() && det != 0.0) {
            return None;
        }
        let dmu = -(j[1][1] * r[0] - j[0][1] * r[1]) / det;
        let dls = -(-j[1][0] * r[0] + j[0][0] * r[1]) / det;
        // halve the step until the residual decreases
        let mut t = 1.0;
        loop {
            let (nmu, nls) = (mu + t * dmu, ls + (t * dls).clamp(-2.0, 2.0));
            let nr = residual(nmu, nls);
            if nr[0].hypot(nr[1]) < norm && nr.iter().all(|x| x.is_finite()) {
                (mu, ls, r) = (nmu, nls, nr);
                break;
            }
            t *= 0.5;
            if t < 1e-12 {
                return None;
            }
        }
    }
    None
}

/// The gamma shape `k` with `ln k - digamma(k) = c` (`c > 0`; the left side decreases from
/// infinity to 0), by bisection on `ln k`.
fn gamma_shape_for(c: f64) -> f64 {
    let (mut a, mut b) = ((1e-12f64).ln(), (1e15f64).ln());
    let f = |lk: f64| lk - digamma(lk.exp()) - c;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(m) > 0.0 { a = m } else { b = m }
    }
    (0.5 * (a + b)).exp()
}

/// Which fields of a [`Knowledge`] are given, by JSON name.
fn given(k: &Knowledge) -> Vec<&'static str> {
    let mut g = Vec::new();
    let mut push = |present: bool, name: &'static str| {
        if present {
            g.push(name)
        }
    };
    push(k.support.is_some(), "support");
    push(k.mean.is_some(), "mean");
    push(k.std.is_some(), "std");
    push(k.mean_log.is_some(), "mean_log");
    push(k.mu.is_some(), "mu");
    push(k.sigma.is_some(), "sigma");
    push(k.alpha.is_some(), "alpha");
    push(k.beta.is_some(), "beta");
    push(k.shape.is_some(), "shape");
    push(k.scale.is_some(), "scale");
    push(k.values.is_some(), "values");
    push(k.probabilities.is_some(), "probabilities");
    g
}

const MAX_ENT_CHOICES: &str = "state one of: {support} (uniform), {support, mean} (truncated exponential), {mean, std} (normal), \
     {support, mean, std} (truncated normal), {mean, mean_log} (gamma), or a named distribution";

impl Prior {
    /// The prior for `k`: maximum entropy from the information given, or the named law;
    /// `field` names the input in error messages, which say what is allowed.
    pub fn from_knowledge(field: &str, k: &Knowledge) -> Result<Prior, UqError> {
        let bad = |message: String| Err(UqError::BadPrior { field: field.to_string(), message });
        let fields = given(k);
        let only = |allowed: &[&str], what: &str| -> Result<(), UqError> {
            match fields.iter().find(|f| !allowed.contains(f)) {
                Some(f) => {
                    Err(UqError::BadPrior { field: field.to_string(), message: format!("{what} takes {}; not '{f}'", allowed.join(", ")) })
                }
                None => Ok(()),
            }
        };
        let finite_support = |s: Option<[f64; 2]>| -> Result<(f64, f64), UqError> {
            match s {
                Some([lo, hi]) if lo.is_finite() && hi.is_finite() && lo < hi => Ok((lo, hi)),
                Some([lo, hi]) => Err(UqError::BadPrior {
                    field: field.to_string(),
                    message: format!("support [{lo}, {hi}] must be finite with min < max"),
                }),
                None => Err(UqError::BadPrior { field: field.to_string(), message: "a support [min, max] is needed".into() }),
            }
        };
        let positive = |name: &str, v: Option<f64>| -> Result<f64, UqError> {
            match v {
                Some(x) if x.is_finite() && x > 0.0 => Ok(x),
                Some(x) => Err(UqError::BadPrior { field: field.to_string(), message: format!("{name} = {x}: a finite number > 0") }),
                None => Err(UqError::BadPrior { field: field.to_string(), message: format!("{name} is needed") }),
            }
        };
        let finite = |name: &str, v: Option<f64>| -> Result<f64, UqError> {
            match v {
                Some(x) if x.is_finite() => Ok(x),
                Some(x) => Err(UqError::BadPrior { field: field.to_string(), message: format!("{name} = {x}: a finite number") }),
                None => Err(UqError::BadPrior { field: field.to_string(), message: format!("{name} is needed") }),
            }
        };
        if let Some(named) = k.distribution {
            let what = format!("distribution '{}'", named.name());
            return match named {
                Named::Uniform => {
                    only(&["support"], &what)?;
                    let (lo, hi) = finite_support(k.support)?;
                    Ok(Prior::Uniform { lo, hi })
                }
                Named::Normal => {
                    only(&["mean", "std"], &what)?;
                    Ok(Prior::Normal { mean: finite("mean", k.mean)?, std: positive("std", k.std)? })
                }
                Named::TruncatedNormal => {
                    only(&["mu", "sigma", "support"], &what)?;
                    let (lo, hi) = finite_support(k.support)?;
                    let (mu, sigma) = (finite("mu", k.mu)?, positive("sigma", k.sigma)?);
                    if nan_or_at_most(normal_mass((lo - mu) / sigma, (hi - mu) / sigma), 1e-300) {
                        return bad(format!("the normal of mu {mu}, sigma {sigma} has no probability on [{lo}, {hi}]"));
                    }
                    Ok(Prior::TruncatedNormal { mu, sigma, lo, hi })
                }
                Named::Lognormal => {
                    only(&["mu", "sigma"], &what)?;
                    Ok(Prior::LogNormal { mu: finite("mu", k.mu)?, sigma: positive("sigma", k.sigma)? })
                }
                Named::Beta => {
                    only(&["alpha", "beta", "support"], &what)?;
                    let (lo, hi) = if k.support.is_some() { finite_support(k.support)? } else { (0.0, 1.0) };
                    Ok(Prior::Beta { alpha: positive("alpha", k.alpha)?, beta: positive("beta", k.beta)?, lo, hi })
                }
                Named::Gamma => {
                    only(&["shape", "scale"], &what)?;
                    Ok(Prior::Gamma { shape: positive("shape", k.shape)?, scale: positive("scale", k.scale)? })
                }
                Named::Weibull => {
                    only(&["shape", "scale"], &what)?;
                    Ok(Prior::Weibull { shape: positive("shape", k.shape)?, scale: positive("scale", k.scale)? })
                }
                Named::Discrete => {
                    only(&["values", "probabilities"], &what)?;
                    let values = k.values.clone().unwrap_or_default();
                    if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
                        return bad("values: a non-empty list of finite numbers".into());
                    }
                    let p = match &k.probabilities {
                        Some(p) => p.clone(),
                        None => vec![1.0 / values.len() as f64; values.len()],
                    };
                    if p.len() != values.len() {
                        return bad(format!("{} probabilities for {} values: one per value", p.len(), values.len()));
                    }
                    if p.iter().any(|x| !(x.is_finite() && *x >= 0.0)) || (p.iter().sum::<f64>() - 1.0).abs() > 1e-9 {
                        return bad(format!("probabilities {p:?}: numbers >= 0 summing to 1"));
                    }
                    let mut acc = 0.0;
                    let mut cdf: Vec<f64> = p
                        .iter()
                        .map(|x| {
                            acc += x;
                            acc
                        })
                        .collect();
                    *cdf.last_mut().expect("non-empty") = 1.0;
                    Ok(Prior::Discrete { values, cdf })
                }
            };
        }
        let shape: Vec<&str> = fields.clone();
        match shape.as_slice() {
            ["support"] => {
                let (lo, hi) = finite_support(k.support)?;
                Ok(Prior::Uniform { lo, hi })
            }
            ["support", "mean"] => {
                let (lo, hi) = finite_support(k.support)?;
                let m = finite("mean", k.mean)?;
                if !(m > lo && m < hi) {
                    return bad(format!("mean {m} must lie strictly inside the support [{lo}, {hi}]"));
                }
                match texp_rate_for_mean((m - lo) / (hi - lo)) {
                    Some(s) => Ok(Prior::TruncatedExponential { lo, hi, s }),
                    None => bad(format!("mean {m} is too close to an end of [{lo}, {hi}] for a truncated exponential")),
                }
            }
            ["mean", "std"] => Ok(Prior::Normal { mean: finite("mean", k.mean)?, std: positive("std", k.std)? }),
            ["support", "mean", "std"] => {
                let (lo, hi) = finite_support(k.support)?;
                let (m, s) = (finite("mean", k.mean)?, positive("std", k.std)?);
                if !(m > lo && m < hi) {
                    return bad(format!("mean {m} must lie strictly inside the support [{lo}, {hi}]"));
                }
                // the density exp(l1 x + l2 x^2) is a truncated normal for l2 < 0; at l2 = 0 it is the
                // truncated exponential of that mean, whose spread is the largest a normal form reaches
                let Some(rate) = texp_rate_for_mean((m - lo) / (hi - lo)) else {
                    return bad(format!(
                        "mean {m} is too close to an end of [{lo}, {hi}] (relative to the support's width) for a maximum-entropy law to be found: move it inward, or, for a support meant unbounded, give mean and std alone (a normal)"
                    ));
                };
                let limit = (hi - lo) * texp_scaled_var(rate).sqrt();
                if s >= limit {
                    let shown = if limit >= 1e-3 { format!("{limit:.6}") } else { format!("{limit:.4e}") };
                    return bad(format!(
                        "std {s} is too large for mean {m} on [{lo}, {hi}]: a truncated normal reaches at most {shown} there"
                    ));
                }
                match truncated_normal_for_moments(m, s, lo, hi) {
                    Some((mu, sigma)) => Ok(Prior::TruncatedNormal { mu, sigma, lo, hi }),
                    None => bad(format!("no truncated normal on [{lo}, {hi}] has mean {m} and std {s}")),
                }
            }
            ["mean", "mean_log"] => {
                let m = positive("mean", k.mean)?;
                let l = finite("mean_log", k.mean_log)?;
                let c = m.ln() - l;
                if nan_or_at_most(c, 0.0) {
                    return bad(format!(
                        "mean_log {l} must be below ln(mean) = {:.9} (Jensen's inequality: E[ln x] < ln E[x] unless x is constant)",
                        m.ln()
                    ));
                }
                let shape = gamma_shape_for(c);
                Ok(Prior::Gamma { shape, scale: m / shape })
            }
            _ => bad(MAX_ENT_CHOICES.to_string()),
        }
    }

    /// Inverse CDF at `u` in (0, 1).
    pub fn inverse_cdf(&self, u: f64) -> f64 {
        match self {
            &Prior::Uniform { lo, hi } => lo + (hi - lo) * u,
            &Prior::TruncatedExponential { lo, hi, s } => {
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
            &Prior::Normal { mean, std } => Normal::new(mean, std).map_or(f64::NAN, |d| d.inverse_cdf(u)),
            &Prior::TruncatedNormal { mu, sigma, lo, hi } => {
                let n = std_normal();
                let (a, b) = ((lo - mu) / sigma, (hi - mu) / sigma);
                // in the upper tail by the survival function, so that a support far right of mu keeps its digits
                let z = if a > 0.0 {
                    let (qa, qb) = (n.cdf(-a), n.cdf(-b));
                    -n.inverse_cdf(qa - u * (qa - qb))
                } else {
                    let (pa, pb) = (n.cdf(a), n.cdf(b));
                    n.inverse_cdf(pa + u * (pb - pa))
                };
                (mu + sigma * z).clamp(lo, hi)
            }
            &Prior::LogNormal { mu, sigma } => LogNormal::new(mu, sigma).map_or(f64::NAN, |d| d.inverse_cdf(u)),
            &Prior::Beta { alpha, beta, lo, hi } => Beta::new(alpha, beta).map_or(f64::NAN, |d| lo + (hi - lo) * d.inverse_cdf(u)),
            &Prior::Gamma { shape, scale } => Gamma::new(shape, 1.0 / scale).map_or(f64::NAN, |d| d.inverse_cdf(u)),
            &Prior::Weibull { shape, scale } => Weibull::new(shape, scale).map_or(f64::NAN, |d| d.inverse_cdf(u)),
            Prior::Discrete { values, cdf } => {
                let k = cdf.partition_point(|&c| c < u).min(values.len() - 1);
                values[k]
            }
        }
    }

    /// The support `[lo, hi]` (infinite ends for unbounded laws; the smallest and largest value
    /// of a discrete law).
    pub fn support(&self) -> (f64, f64) {
        match self {
            &Prior::Uniform { lo, hi }
            | &Prior::TruncatedExponential { lo, hi, .. }
            | &Prior::TruncatedNormal { lo, hi, .. }
            | &Prior::Beta { lo, hi, .. } => (lo, hi),
            Prior::Normal { .. } => (f64::NEG_INFINITY, f64::INFINITY),
            Prior::LogNormal { .. } | Prior::Gamma { .. } | Prior::Weibull { .. } => (0.0, f64::INFINITY),
            Prior::Discrete { values, .. } => values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v))),
        }
    }

    /// The smallest and largest value any design can draw: the inverse CDF at [`U_EXTREMES`]
    /// (the support's ends where they are finite).
    pub fn draw_range(&self) -> (f64, f64) {
        (self.inverse_cdf(U_EXTREMES[0]), self.inverse_cdf(U_EXTREMES[1]))
    }

    /// The two values a field must accept for this prior to be possible there: the ends of a
    /// closed support (uniform, truncated exponential or normal, beta, discrete), else the
    /// lowest and highest value a design can draw ([`Prior::draw_range`]; a lognormal, gamma or
    /// Weibull never draws 0).
    pub fn extremes(&self) -> (f64, f64) {
        match self {
            Prior::Normal { .. } | Prior::LogNormal { .. } | Prior::Gamma { .. } | Prior::Weibull { .. } => self.draw_range(),
            _ => self.support(),
        }
    }

    /// The distribution's mean.
    pub fn mean(&self) -> f64 {
        match self {
            &Prior::Uniform { lo, hi } => 0.5 * (lo + hi),
            &Prior::TruncatedExponential { lo, hi, s } => lo + (hi - lo) * texp_scaled_mean(s),
            &Prior::Normal { mean, .. } => mean,
            &Prior::TruncatedNormal { mu, sigma, lo, hi } => truncated_normal_moments(mu, sigma, lo, hi).0,
            &Prior::LogNormal { mu, sigma } => (mu + 0.5 * sigma * sigma).exp(),
            &Prior::Beta { alpha, beta, lo, hi } => lo + (hi - lo) * alpha / (alpha + beta),
            &Prior::Gamma { shape, scale } => shape * scale,
            &Prior::Weibull { shape, scale } => scale * statrs::function::gamma::gamma(1.0 + 1.0 / shape),
            Prior::Discrete { values, cdf } => values
                .iter()
                .zip(cdf.iter())
                .scan(0.0, |prev, (v, &c)| {
                    let p = c - *prev;
                    *prev = c;
                    Some(v * p)
                })
                .sum(),
        }
    }

    /// A one-line description, e.g. `uniform on [273.15, 313.15]`.
    pub fn describe(&self) -> String {
        match self {
            &Prior::Uniform { lo, hi } => format!("uniform on [{lo}, {hi}]"),
            &Prior::TruncatedExponential { lo, hi, s } => {
                format!("truncated exponential on [{lo}, {hi}], mean {:.6}, rate {:.6}", self.mean(), s / (hi - lo))
            }
            &Prior::Normal { mean, std } => format!("normal, mean {mean}, std {std}"),
            &Prior::TruncatedNormal { mu, sigma, lo, hi } => {
                let (m, s) = truncated_normal_moments(mu, sigma, lo, hi);
                format!("truncated normal on [{lo}, {hi}], mu {mu:.6}, sigma {sigma:.6} (mean {m:.6}, std {s:.6})")
            }
            &Prior::LogNormal { mu, sigma } => format!("lognormal, mu {mu}, sigma {sigma}"),
            &Prior::Beta { alpha, beta, lo, hi } => format!("beta({alpha}, {beta}) on [{lo}, {hi}]"),
            &Prior::Gamma { shape, scale } => format!("gamma, shape {shape:.6}, scale {scale:.6} (mean {:.6})", shape * scale),
            &Prior::Weibull { shape, scale } => format!("weibull, shape {shape}, scale {scale}"),
            Prior::Discrete { values, .. } => format!("discrete on {values:?}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::realization_rng;
    use crate::sampler::open01;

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
        Knowledge { support, mean, std, ..Knowledge::default() }
    }

    /// 10^5 independent draws of `p` (Monte Carlo, fixed seed).
    fn draws(p: &Prior) -> Vec<f64> {
        let mut rng = realization_rng(2024, 7);
        (0..100_000).map(|_| p.inverse_cdf(open01(&mut rng))).collect()
    }

    /// Asserts that the sample mean of `f(x)` is within 3 standard errors of `expected`.
    fn mean_within_3se(x: &[f64], f: impl Fn(f64) -> f64, expected: f64, what: &str) {
        let n = x.len() as f64;
        let y: Vec<f64> = x.iter().map(|&v| f(v)).collect();
        let m = y.iter().sum::<f64>() / n;
        let var = y.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
        let se = (var / n).sqrt();
        assert!((m - expected).abs() <= 3.0 * se, "{what}: sample {m} vs stated {expected} (3 SE = {})", 3.0 * se);
    }

    /// Asserts that the sample standard deviation is within 3 standard errors of `expected`
    /// (SE of the variance `sqrt((m4 - s^4)/n)`, through the delta method).
    fn std_within_3se(x: &[f64], expected: f64, what: &str) {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let m2 = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n;
        let m4 = x.iter().map(|v| (v - m).powi(4)).sum::<f64>() / n;
        let se_var = ((m4 - m2 * m2) / n).sqrt();
        let se_std = se_var / (2.0 * m2.sqrt());
        assert!((m2.sqrt() - expected).abs() <= 3.0 * se_std, "{what}: sample std {} vs stated {expected}", m2.sqrt());
    }

    /// The largest std a truncated normal reaches for the mean at the middle of its support is
    /// the uniform's, width / sqrt(12); the refusal states it, in scientific notation when tiny.
    #[test]
    fn a_std_too_large_is_refused_with_the_uniform_s_spread_at_mid_support() {
        let too_wide = |support: [f64; 2], mean: f64, std: f64| {
            Prior::from_knowledge("x", &k(Some(support), Some(mean), Some(std))).unwrap_err().to_string()
        };
        let e = too_wide([0.0, 1.0], 0.5, 0.9);
        assert!(e.contains(&format!("reaches at most {:.6} there", 1.0 / 12f64.sqrt())), "{e}");
        let e = too_wide([0.0, 1e-6], 5e-7, 1e-6);
        assert!(e.contains(&format!("reaches at most {:.4e} there", 1e-6 / 12f64.sqrt())), "{e}");
        assert!(e.contains("2.8868e-7"), "{e}");
    }

    /// A support so wide that the mean's place in it rounds to an end (f64 keeps 16 digits) was
    /// refused with "a truncated normal reaches at most 0.000000": now the reason, and the way out.
    #[test]
    fn a_mean_lost_in_a_huge_support_is_refused_for_what_it_is() {
        let e = Prior::from_knowledge("x", &k(Some([-1e300, 9.67]), Some(9.392), Some(0.1))).unwrap_err().to_string();
        assert!(e.contains("too close to an end") && e.contains("give mean and std alone"), "{e}");
        // the same knowledge with the end that matters only is a truncated normal
        assert!(matches!(Prior::from_knowledge("x", &k(Some([8.0, 9.67]), Some(9.392), Some(0.1))), Ok(Prior::TruncatedNormal { .. })));
    }

    #[test]
    fn support_only_is_uniform_with_the_support_s_moments() {
        let p = Prior::from_knowledge("t", &k(Some([273.15, 313.15]), None, None)).unwrap();
        assert_eq!(p, Prior::Uniform { lo: 273.15, hi: 313.15 });
        let x = draws(&p);
        assert!(x.iter().all(|v| (273.15..=313.15).contains(v)));
        mean_within_3se(&x, |v| v, 293.15, "uniform mean");
        std_within_3se(&x, 40.0 / 12f64.sqrt(), "uniform std");
    }

    #[test]
    fn support_and_mean_is_truncated_exponential_with_that_mean() {
        for m in [0.2, 0.5, 0.77, 0.999] {
            let p = Prior::from_knowledge("x", &k(Some([0.0, 1.0]), Some(m), None)).unwrap();
            assert!(matches!(p, Prior::TruncatedExponential { .. }));
            assert!((p.mean() - m).abs() < 1e-9, "{p:?}");
            let x = draws(&p);
            assert!(x.iter().all(|v| (0.0..=1.0).contains(v)));
            mean_within_3se(&x, |v| v, m, "truncated exponential mean");
        }
    }

    #[test]
    fn mean_and_std_is_normal_with_those_moments() {
        let p = Prior::from_knowledge("x", &k(None, Some(3.0), Some(2.0))).unwrap();
        assert!((p.inverse_cdf(0.975) - (3.0 + 2.0 * 1.959963984540054)).abs() < 1e-6);
        let x = draws(&p);
        mean_within_3se(&x, |v| v, 3.0, "normal mean");
        std_within_3se(&x, 2.0, "normal std");
    }

    #[test]
    fn support_mean_and_std_is_the_truncated_normal_with_those_moments() {
        for (lo, hi, m, s) in [(0.0, 1.0, 0.5, 0.2), (0.0, 1.0, 0.3, 0.15), (8.0, 11.0, 9.4, 0.3), (0.0, 1.0, 0.9, 0.08)] {
            let p = Prior::from_knowledge("x", &k(Some([lo, hi]), Some(m), Some(s))).unwrap();
            assert!(matches!(p, Prior::TruncatedNormal { .. }), "{p:?}");
            let x = draws(&p);
            assert!(x.iter().all(|v| (lo..=hi).contains(v)));
            mean_within_3se(&x, |v| v, m, "truncated normal mean");
            std_within_3se(&x, s, "truncated normal std");
        }
        // more spread than any normal form reaches on the support: refused, with the limit
        let e = Prior::from_knowledge("x", &k(Some([0.0, 1.0]), Some(0.5), Some(0.3))).unwrap_err();
        assert!(e.to_string().contains("at most 0.288675"), "{e}");
    }

    #[test]
    fn mean_and_mean_of_log_is_the_gamma_with_those_moments() {
        // a gamma of shape 4, scale 0.5: mean 2, E[ln x] = digamma(4) + ln 0.5
        let (m, l) = (2.0, digamma(4.0) + 0.5f64.ln());
        let p = Prior::from_knowledge("x", &Knowledge { mean: Some(m), mean_log: Some(l), ..Knowledge::default() }).unwrap();
        let Prior::Gamma { shape, scale } = p else { panic!("{p:?}") };
        assert!((shape - 4.0).abs() < 1e-9 && (scale - 0.5).abs() < 1e-9, "{p:?}");
        let x = draws(&p);
        mean_within_3se(&x, |v| v, m, "gamma mean");
        mean_within_3se(&x, f64::ln, l, "gamma mean of log");
        // Jensen: E[ln x] >= ln E[x] is impossible
        assert!(Prior::from_knowledge("x", &Knowledge { mean: Some(2.0), mean_log: Some(0.7), ..Knowledge::default() }).is_err());
    }

    fn named(d: Named, f: impl FnOnce(&mut Knowledge)) -> Prior {
        let mut k = Knowledge { distribution: Some(d), ..Knowledge::default() };
        f(&mut k);
        Prior::from_knowledge("x", &k).unwrap()
    }

    /// Each named law: the sample mean and std of 10^5 draws against the closed forms.
    #[test]
    fn named_laws_have_their_closed_form_moments() {
        let g = statrs::function::gamma::gamma;
        let cases: Vec<(Prior, f64, f64)> = vec![
            (named(Named::Uniform, |k| k.support = Some([-1.0, 3.0])), 1.0, 4.0 / 12f64.sqrt()),
            (named(Named::Normal, |k| (k.mean, k.std) = (Some(-2.0), Some(0.5))), -2.0, 0.5),
            (
                named(Named::Lognormal, |k| (k.mu, k.sigma) = (Some(0.3), Some(0.4))),
                (0.3f64 + 0.08).exp(),
                ((0.16f64).exp_m1() * (0.6f64 + 0.16).exp()).sqrt(),
            ),
            (
                named(Named::Beta, |k| (k.alpha, k.beta, k.support) = (Some(2.0), Some(5.0), Some([1.0, 3.0]))),
                1.0 + 2.0 * 2.0 / 7.0,
                2.0 * (10.0f64 / (49.0 * 8.0)).sqrt(),
            ),
            (named(Named::Gamma, |k| (k.shape, k.scale) = (Some(2.5), Some(1.5))), 3.75, 2.5f64.sqrt() * 1.5),
            (named(Named::Weibull, |k| (k.shape, k.scale) = (Some(2.0), Some(2.0))), 2.0 * g(1.5), 2.0 * (g(2.0) - g(1.5) * g(1.5)).sqrt()),
            (
                named(Named::Discrete, |k| (k.values, k.probabilities) = (Some(vec![1.0, 2.0, 6.0]), Some(vec![0.5, 0.25, 0.25]))),
                2.5,
                (0.5f64 * 2.25 + 0.25 * 0.25 + 0.25 * 12.25).sqrt(),
            ),
        ];
        for (p, mean, std) in cases {
            assert!((p.mean() - mean).abs() < 1e-9 * (1.0 + mean.abs()), "{p:?}: mean() {} vs {mean}", p.mean());
            let x = draws(&p);
            mean_within_3se(&x, |v| v, mean, &p.describe());
            std_within_3se(&x, std, &p.describe());
        }
        // a truncated normal by its parameters: the closed-form truncated moments
        let p = named(Named::TruncatedNormal, |k| (k.mu, k.sigma, k.support) = (Some(0.0), Some(1.0), Some([0.0, 10.0])));
        let x = draws(&p);
        let half = (2.0 / std::f64::consts::PI).sqrt();
        mean_within_3se(&x, |v| v, half, "half normal mean");
        std_within_3se(&x, (1.0 - half * half).sqrt(), "half normal std");
    }

    #[test]
    fn a_discrete_law_draws_only_its_values_in_proportion() {
        let p = named(Named::Discrete, |k| k.values = Some(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
        let x = draws(&p);
        for v in 1..=6 {
            let share = x.iter().filter(|&&y| y == v as f64).count() as f64 / x.len() as f64;
            // 3 standard errors of a proportion 1/6 at n = 10^5
            assert!((share - 1.0 / 6.0).abs() < 3.0 * (5.0f64 / 36.0 / 1e5).sqrt(), "{v}: {share}");
        }
        assert!(x.iter().all(|y| (1.0..=6.0).contains(y) && y.fract() == 0.0));
    }

    #[test]
    fn contradictions_and_misplaced_parameters_are_refused_with_the_choices() {
        assert!(Prior::from_knowledge("x", &k(Some([1.0, 0.0]), None, None)).is_err());
        assert!(Prior::from_knowledge("x", &k(Some([0.0, 1.0]), Some(2.0), None)).is_err());
        assert!(Prior::from_knowledge("x", &k(None, Some(1.0), Some(-1.0))).is_err());
        let e = Prior::from_knowledge("x", &k(None, None, None)).unwrap_err().to_string();
        assert!(e.contains("state one of"), "{e}");
        let e = Prior::from_knowledge("x", &Knowledge { distribution: Some(Named::Gamma), mean: Some(1.0), ..Knowledge::default() })
            .unwrap_err()
            .to_string();
        assert!(e.contains("takes shape, scale; not 'mean'"), "{e}");
        let e = Prior::from_knowledge(
            "x",
            &Knowledge {
                distribution: Some(Named::Discrete),
                values: Some(vec![1.0, 2.0]),
                probabilities: Some(vec![0.5, 0.6]),
                ..Knowledge::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("summing to 1"), "{e}");
    }

    #[test]
    fn every_draw_lies_within_the_draw_range() {
        let p = Prior::Normal { mean: 0.0, std: 1.0 };
        let (lo, hi) = p.draw_range();
        assert!(lo < -8.2 && lo > -8.4 && hi > 8.2 && hi < 8.4, "{lo} {hi}");
        let t = Prior::Uniform { lo: 2.0, hi: 3.0 }.draw_range();
        assert!(t.0 >= 2.0 && t.0 - 2.0 < 1e-15 && t.1 <= 3.0);
    }
}
