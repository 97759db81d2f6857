//! Subset simulation (Au & Beck 2001) for small failure probabilities `P(g(U) <= 0)`, `U`
//! standard normal in `d` dimensions, with conditional sampling by the adaptive
//! conditional-sampling Metropolis of Papaioannou, Betz, Zwirglmaier & Straub (2015).
//!
//! The engine knows no airship: the caller maps a standard-normal point to its inputs (through
//! the inverse CDFs and a copula, for instance) and returns the limit-state value `g` of each
//! point of a batch; `g <= 0` is the failure event. Every point of a batch is independent of
//! the others, so the caller may evaluate a batch in parallel (the flights of a level fly in
//! SIMD lanes on every core). All randomness is drawn from streams keyed by
//! `(seed, level, chain)`, so the result depends on the seed only, never on how the caller
//! evaluates a batch.
//!
//! The algorithm, level `i = 0, 1, ...`:
//! 1. Level 0: `N` independent standard-normal points (plain Monte Carlo).
//! 2. The threshold `b_i` is the `p0`-quantile of the level's values (the mean of the
//!    `N p0`-th and `N p0 + 1`-th smallest). If `b_i <= 0`, stop: `P = p0^i * #{g <= 0} / N`.
//! 3. Otherwise the `Nc = N p0` points with the smallest values seed `Nc` Markov chains of
//!    `Ns = N / Nc` states each (the seed is the first state), whose stationary law is the
//!    standard normal conditioned on `g <= b_i`. A step proposes, per component,
//!    `v_j = rho_j u_j + s_j xi_j` with `s_j = min(1, lambda sigma_j)`, `rho_j = sqrt(1 - s_j^2)`,
//!    `sigma_j` the seeds' standard deviation in component `j` and `xi_j` standard normal: the
//!    proposal keeps the standard normal invariant, so the candidate is accepted exactly when
//!    `g(v) <= b_i`. After each step of all chains, `log lambda` moves by
//!    `(a - 0.44) / sqrt(t)` (`a` the step's acceptance rate, `t` the step number), so the
//!    acceptance settles near the 0.44 that the authors recommend (0.3-0.5 works).
//!
//! Error: the coefficient of variation of each level's conditional probability is Au & Beck's
//! `delta_i^2 = (1 - p_i) / (N p_i) (1 + gamma_i)` (eq. 29 of the paper), where
//! `gamma_i = 2 sum_{k=1}^{Ns-1} (1 - k/Ns) rho_i(k)` accounts for the correlation of the
//! failure indicator along the chains (`rho_i(k)` its lag-`k` autocorrelation, estimated over
//! all chains; `gamma_0 = 0` for the independent level 0), and `delta_AB = sqrt(sum delta_i^2)`
//! takes the levels as uncorrelated, as Au & Beck do. That misses the correlation between
//! levels (a level's seeds descend from few chains of the one before), and on the benchmarks
//! of `tests/subset_benchmarks.rs` it is 20-35% below the spread of the estimates over seeds. A
//! second estimate sees that clustering: the final failures grouped by their level-0 ancestor
//! (the lineage every chain inherits from its seed), `delta_L^2 = N/(N-1) sum_r (c_r - P/N)^2 / P^2`
//! with `c_r` ancestor `r`'s share of the estimate. The reported c.o.v. is the larger of the two
//! (each misses part of the variance: the lineage one the randomness of the thresholds), and
//! the interval is that of a lognormal estimate with it: `P exp(+-z sqrt(ln(1 + delta^2)))`,
//! its upper end held at 1. When level 0 already reaches `g <= 0` (the event is not rare:
//! `P >= p0`), the estimate is plain Monte Carlo, `k` failures of `N` independent points, and
//! the interval is Clopper–Pearson's exact binomial one ([`SubsetInterval`]).
//! Measured over 400 seeds (N = 1000, p0 = 0.1): the reported c.o.v. is 0.87, 0.89 and 0.78 of
//! the empirical one on the linear (d = 2, 10) and parabolic cases, and the 95% interval covers
//! the truth in 92%, 92% and 89% of the seeds.

use crate::UqError;
use crate::ci::{self, Interval};
use crate::rng::{mix_key, realization_rng};
use crate::sampler::open01;
use statrs::distribution::{ContinuousCDF, Normal};

/// The acceptance rate the scaling adapts to (Papaioannou et al. 2015).
pub const TARGET_ACCEPTANCE: f64 = 0.44;

/// How a subset simulation runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubsetOptions {
    /// Points per level, `N` (`N p0` must be a whole number of chains >= 1, and `N / (N p0)`
    /// a whole chain length).
    pub per_level: usize,
    /// Level probability `p0`, in (0, 0.5].
    pub p0: f64,
    /// Largest number of levels (level 0 included); past it the run stops, unconverged.
    pub max_levels: usize,
    /// Seed of every stream.
    pub seed: u64,
    /// Initial scaling `lambda` of the proposal (Papaioannou et al. start at 0.6).
    pub initial_scale: f64,
}

impl Default for SubsetOptions {
    fn default() -> Self {
        SubsetOptions { per_level: 1000, p0: 0.1, max_levels: 20, seed: 0, initial_scale: 0.6 }
    }
}

/// Most points per level (`N`): every level's points are kept (for the report), `d + 1` numbers
/// each.
pub const MAX_PER_LEVEL: usize = 1_000_000;
/// Most levels: `p0^100` is below 1e-30 even at `p0 = 0.5`.
pub const MAX_LEVELS: usize = 100;

/// Which of [`SubsetOptions`] a [`UqError::BadSubsetOption`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SubsetOption {
    /// [`SubsetOptions::per_level`] alone.
    PerLevel,
    /// [`SubsetOptions::p0`] alone.
    P0,
    /// The pair: `N p0` is not a whole number dividing `N`.
    PerLevelAndP0,
    /// [`SubsetOptions::max_levels`].
    MaxLevels,
    /// [`SubsetOptions::initial_scale`].
    InitialScale,
}

impl SubsetOptions {
    /// Chains per level, `N p0`, and their length `N / (N p0)`, or why these options cannot run
    /// ([`UqError::BadSubsetOption`], naming the option).
    pub fn chains(&self) -> Result<(usize, usize), UqError> {
        let bad = |option, message: String| Err(UqError::BadSubsetOption { option, message });
        if !(1..=MAX_PER_LEVEL).contains(&self.per_level) {
            return bad(SubsetOption::PerLevel, format!("per level {}: out of range: 1..={MAX_PER_LEVEL}", self.per_level));
        }
        if !(self.p0 > 0.0 && self.p0 <= 0.5) {
            return bad(SubsetOption::P0, format!("p0 = {:?}: out of range: (0, 0.5]", self.p0));
        }
        let nc = (self.per_level as f64 * self.p0).round() as usize;
        if nc < 1
            || (nc as f64 - self.per_level as f64 * self.p0).abs() > 1e-9 * self.per_level as f64
            || !self.per_level.is_multiple_of(nc)
        {
            return bad(
                SubsetOption::PerLevelAndP0,
                format!(
                    "per level {} with p0 = {:?}: out of range: N p0 must be a whole number >= 1 dividing N (e.g. N = 1000, p0 = 0.1)",
                    self.per_level, self.p0
                ),
            );
        }
        if !(1..=MAX_LEVELS).contains(&self.max_levels) {
            return bad(SubsetOption::MaxLevels, format!("max levels {}: out of range: 1..={MAX_LEVELS}", self.max_levels));
        }
        if !(self.initial_scale > 0.0 && self.initial_scale.is_finite()) {
            return bad(SubsetOption::InitialScale, format!("initial scale {:?}: out of range: a finite number > 0", self.initial_scale));
        }
        Ok((nc, self.per_level / nc))
    }
}

/// One level of a subset simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SubsetLevel {
    /// The points of the level, standard-normal coordinates (`N` of them; from level 1, chain
    /// by chain, each chain's states in order).
    pub points: Vec<Vec<f64>>,
    /// `g` at each point.
    pub values: Vec<f64>,
    /// The threshold this level sets for the next, `b_i` (0 for the last level).
    pub threshold: f64,
    /// `P(g <= b_i | g <= b_{i-1})`, estimated on this level's points.
    pub conditional_probability: f64,
    /// Au & Beck's chain-correlation factor `gamma_i` (0 on level 0).
    pub gamma: f64,
    /// The c.o.v. of the conditional probability, `delta_i`.
    pub cov: f64,
    /// Mean acceptance rate of the chains that made this level (NaN on level 0).
    pub acceptance: f64,
    /// The proposal scaling `lambda` at the end of this level's chains (NaN on level 0).
    pub scale: f64,
}

/// Why a subset simulation stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SubsetEnd {
    /// The last level reached `g <= 0`: the estimate is complete.
    Converged,
    /// `max_levels` levels without reaching `g <= 0`: the estimate is an upper bound.
    MaxLevels,
    /// The threshold stopped decreasing (too many points share a value: the limit state is flat
    /// there), so no further level can be set: the estimate is an upper bound.
    Stalled,
}

/// How a subset simulation's 95% interval was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SubsetInterval {
    /// Level 0 alone (plain Monte Carlo on independent points): Clopper–Pearson's exact
    /// binomial interval.
    ClopperPearson,
    /// Several levels: lognormal with the reported c.o.v., the upper end held at 1.
    Lognormal,
}

impl SubsetInterval {
    /// The interval's method in words (for reports).
    pub fn describe(self) -> &'static str {
        match self {
            SubsetInterval::ClopperPearson => {
                "95%, Clopper-Pearson (exact binomial): the first level's independent flights reached the violation, so the estimate is plain Monte Carlo"
            }
            SubsetInterval::Lognormal => {
                "95%, lognormal with the reported c.o.v. (the larger of Au & Beck's and the lineage estimate), upper end held at 1"
            }
        }
    }
}

/// What a subset simulation gives.
#[derive(Clone, Debug, PartialEq)]
pub struct SubsetResult {
    /// `P(g <= 0)`, with its 95% interval (made as [`SubsetResult::interval`] says).
    pub probability: Interval,
    /// How the interval was made.
    pub interval: SubsetInterval,
    /// The estimate's coefficient of variation: the larger of Au & Beck's and the lineage one.
    pub cov: f64,
    /// The c.o.v. from the final failures grouped by their level-0 ancestor.
    pub lineage_cov: f64,
    /// Au & Beck's c.o.v. (levels uncorrelated).
    pub au_beck_cov: f64,
    /// Limit-state evaluations made.
    pub evaluations: usize,
    /// The levels, level 0 first.
    pub levels: Vec<SubsetLevel>,
    /// Why it stopped.
    pub end: SubsetEnd,
}

/// The uniform coordinate `Phi(z)` of a standard-normal coordinate `z`, held within
/// [`crate::prior::U_EXTREMES`] (so the inverse CDFs of a design map it to finite values).
pub fn unit_of_normal(z: f64) -> f64 {
    Normal::standard().cdf(z).clamp(crate::prior::U_EXTREMES[0], crate::prior::U_EXTREMES[1])
}

/// A standard-normal draw.
fn normal(rng: &mut impl rand::Rng) -> f64 {
    Normal::standard().inverse_cdf(open01(rng))
}

/// Au & Beck's `gamma` of the indicators `ind` of `nc` chains of length `ns` (chain by chain):
/// `2 sum_{k=1}^{ns-1} (1 - k/ns) R(k)/R(0)`, `R(k)` the indicator's lag-`k` covariance.
pub fn chain_gamma(ind: &[bool], nc: usize, ns: usize) -> f64 {
    let n = (nc * ns) as f64;
    let p = ind.iter().filter(|&&b| b).count() as f64 / n;
    let r0 = p * (1.0 - p);
    if r0 <= 0.0 {
        return 0.0;
    }
    let mut gamma = 0.0;
    for k in 1..ns {
        let mut s = 0.0;
        for c in 0..nc {
            let chain = &ind[c * ns..(c + 1) * ns];
            s += (0..ns - k).filter(|&l| chain[l] && chain[l + k]).count() as f64;
        }
        let rk = s / (n - (k * nc) as f64) - p * p;
        gamma += 2.0 * (1.0 - k as f64 / ns as f64) * rk / r0;
    }
    gamma
}

/// The c.o.v. of a level's conditional probability `p` from `n` points (Au & Beck eq. 29).
fn level_cov(p: f64, n: usize, gamma: f64) -> f64 {
    if p <= 0.0 { f64::INFINITY } else { ((1.0 - p) / (n as f64 * p) * (1.0 + gamma)).sqrt() }
}

/// The lognormal interval of a probability `p` with c.o.v. `delta` at `level` (e.g. 0.95),
/// its upper end held at 1.
pub fn lognormal_interval(p: f64, delta: f64, level: f64) -> Interval {
    let z = Normal::standard().inverse_cdf(0.5 + level / 2.0);
    let s = (1.0 + delta * delta).ln().sqrt();
    if p > 0.0 && s.is_finite() {
        Interval { estimate: p, lo: p * (-z * s).exp(), hi: (p * (z * s).exp()).min(1.0), level }
    } else {
        Interval { estimate: p, lo: 0.0, hi: if p > 0.0 { 1.0 } else { 0.0 }, level }
    }
}

/// Sorts `values`' indices by value (NaN last), ties by index.
fn order(values: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..values.len()).collect();
    idx.sort_by(|&a, &b| {
        let key = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
        key(values[a]).total_cmp(&key(values[b])).then(a.cmp(&b))
    });
    idx
}

/// `P(g(U) <= 0)` for `U` standard normal in `dim` dimensions, by subset simulation.
/// `g(batch)` returns the limit-state value of each point of `batch` (a NaN counts as safe
/// at every level, i.e. never failed; the caller maps what it cannot evaluate to `-inf` if it is
/// a failure). Errors only for options that cannot run.
pub fn subset_simulation(dim: usize, opts: &SubsetOptions, mut g: impl FnMut(&[Vec<f64>]) -> Vec<f64>) -> Result<SubsetResult, UqError> {
    let (nc, ns) = opts.chains()?;
    let n = opts.per_level;
    let key = |level: u64| mix_key(&[opts.seed, 0x5355_4253_4554, level]);
    // level 0: plain Monte Carlo
    let points: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let mut rng = realization_rng(key(0), k as u64);
            (0..dim).map(|_| normal(&mut rng)).collect()
        })
        .collect();
    let values = g(&points);
    let mut evaluations = n;
    let mut levels: Vec<SubsetLevel> = Vec::new();
    let (mut points, mut values, mut acceptance, mut scale) = (points, values, f64::NAN, f64::NAN);
    // the level-0 ancestor of every point (chains inherit their seed's)
    let mut roots: Vec<usize> = (0..n).collect();
    let mut product = 1.0;
    let mut cov2 = 0.0;
    let mut lambda = opts.initial_scale;
    let mut previous_threshold = f64::INFINITY;
    loop {
        let idx = order(&values);
        let failures = values.iter().filter(|&&v| v <= 0.0).count();
        let b = 0.5 * (values[idx[nc - 1]] + values[idx[nc]]);
        let last = b <= 0.0 || failures >= nc;
        let level_index = levels.len();
        // the level's conditional probability and its indicator along the chains
        let (threshold, p) = if last { (0.0, failures as f64 / n as f64) } else { (b, nc as f64 / n as f64) };
        let indicator: Vec<bool> = values.iter().map(|&v| v <= threshold).collect();
        // level 0's points are independent; later levels' are chains
        let gamma = if level_index == 0 { 0.0 } else { chain_gamma(&indicator, nc, ns) };
        let delta = level_cov(p, n, gamma);
        cov2 += delta * delta;
        product *= p;
        // a NaN threshold (NaN values at the quantile) stalls too
        let stalled = !last && b.partial_cmp(&previous_threshold) != Some(std::cmp::Ordering::Less);
        let full = level_index + 1 >= opts.max_levels;
        levels.push(SubsetLevel {
            points: std::mem::take(&mut points),
            values: values.clone(),
            threshold,
            conditional_probability: p,
            gamma,
            cov: delta,
            acceptance,
            scale,
        });
        if last || stalled || full {
            let end = if last {
                SubsetEnd::Converged
            } else if stalled {
                SubsetEnd::Stalled
            } else {
                SubsetEnd::MaxLevels
            };
            let cov = cov2.sqrt();
            // the lineage estimate: the final failures grouped by level-0 ancestor
            let mut per_root = vec![0usize; n];
            for (v, &r) in levels.last().expect("a level").values.iter().zip(&roots) {
                if *v <= threshold {
                    per_root[r] += 1;
                }
            }
            let scale_p = product / (per_root.iter().sum::<usize>().max(1) as f64);
            let mean_c = product / n as f64;
            let var: f64 = per_root.iter().map(|&c| (c as f64 * scale_p - mean_c).powi(2)).sum::<f64>() * n as f64 / (n as f64 - 1.0);
            let lineage_cov = var.sqrt() / product;
            let cov_used = cov.max(lineage_cov);
            // level 0 alone: `failures` of `n` independent points
            let (probability, interval) = if last && level_index == 0 {
                (ci::clopper_pearson(failures as u64, n as u64, 0.95), SubsetInterval::ClopperPearson)
            } else {
                (lognormal_interval(product, cov_used, 0.95), SubsetInterval::Lognormal)
            };
            return Ok(SubsetResult { probability, interval, cov: cov_used, au_beck_cov: cov, lineage_cov, evaluations, levels, end });
        }
        previous_threshold = b;
        // seeds: the nc points of smallest value, in that order
        let prev = levels.last().expect("a level was pushed");
        let seeds: Vec<Vec<f64>> = idx[..nc].iter().map(|&i| prev.points[i].clone()).collect();
        let seed_roots: Vec<usize> = idx[..nc].iter().map(|&i| roots[i]).collect();
        let seed_values: Vec<f64> = idx[..nc].iter().map(|&i| prev.values[i]).collect();
        let sigma: Vec<f64> = (0..dim)
            .map(|j| {
                let m = seeds.iter().map(|s| s[j]).sum::<f64>() / nc as f64;
                let v = seeds.iter().map(|s| (s[j] - m).powi(2)).sum::<f64>() / (nc.max(2) - 1) as f64;
                v.sqrt().max(1e-12)
            })
            .collect();
        let level_key = key(level_index as u64 + 1);
        let mut rngs: Vec<_> = (0..nc).map(|c| realization_rng(level_key, c as u64)).collect();
        let mut state = seeds.clone();
        let mut state_values = seed_values.clone();
        let mut chains: Vec<Vec<(Vec<f64>, f64)>> = (0..nc).map(|c| vec![(seeds[c].clone(), seed_values[c])]).collect();
        let mut accepted_total = 0usize;
        for step in 1..ns {
            let s: Vec<f64> = sigma.iter().map(|&sj| (lambda * sj).min(1.0)).collect();
            let candidates: Vec<Vec<f64>> = (0..nc)
                .map(|c| {
                    (0..dim)
                        .map(|j| {
                            let rho = (1.0 - s[j] * s[j]).sqrt();
                            rho * state[c][j] + s[j] * normal(&mut rngs[c])
                        })
                        .collect()
                })
                .collect();
            let cand_values = g(&candidates);
            evaluations += nc;
            let mut accepted = 0usize;
            for (c, (v, gv)) in candidates.into_iter().zip(cand_values).enumerate() {
                if gv <= b {
                    state[c] = v;
                    state_values[c] = gv;
                    accepted += 1;
                }
                chains[c].push((state[c].clone(), state_values[c]));
            }
            accepted_total += accepted;
            let a = accepted as f64 / nc as f64;
            lambda = (lambda.ln() + (a - TARGET_ACCEPTANCE) / (step as f64).sqrt()).exp();
        }
        acceptance = accepted_total as f64 / (nc * (ns - 1)).max(1) as f64;
        scale = lambda;
        points = Vec::with_capacity(n);
        values = Vec::with_capacity(n);
        roots = Vec::with_capacity(n);
        for (c, chain) in chains.into_iter().enumerate() {
            for (u, v) in chain {
                roots.push(seed_roots[c]);
                points.push(u);
                values.push(v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The indicator of independent draws has gamma near 0; that of chains that never move is
    /// `ns - 1` (each chain one draw repeated: `2 sum (1 - k/ns) = ns - 1`).
    #[test]
    fn chain_gamma_of_independent_and_frozen_chains() {
        let (nc, ns) = (400, 10);
        let mut rng = realization_rng(1, 2);
        let ind: Vec<bool> = (0..nc * ns).map(|_| open01(&mut rng) < 0.1).collect();
        assert!(chain_gamma(&ind, nc, ns).abs() < 0.15, "{}", chain_gamma(&ind, nc, ns));
        let frozen: Vec<bool> = (0..nc).flat_map(|c| std::iter::repeat_n(c % 10 == 0, ns)).collect();
        assert!((chain_gamma(&frozen, nc, ns) - (ns as f64 - 1.0)).abs() < 1e-9);
    }

    #[test]
    fn options_that_cannot_run_are_refused() {
        use SubsetOption::*;
        let option = |o: SubsetOptions| match o.chains() {
            Err(UqError::BadSubsetOption { option, .. }) => Some(option),
            _ => None,
        };
        for (n, p0, which) in [
            (1000, 0.0, P0),
            (1000, 0.7, P0),
            (999, 0.1, PerLevelAndP0),
            (5, 0.1, PerLevelAndP0),
            (0, 0.1, PerLevel),
            (MAX_PER_LEVEL + 10, 0.1, PerLevel),
            (100_000_000_000, 0.1, PerLevel),
        ] {
            assert_eq!(option(SubsetOptions { per_level: n, p0, ..SubsetOptions::default() }), Some(which), "{n} {p0}");
        }
        assert!(SubsetOptions { per_level: MAX_PER_LEVEL, ..SubsetOptions::default() }.chains().is_ok());
        for levels in [0, MAX_LEVELS + 1] {
            assert_eq!(option(SubsetOptions { max_levels: levels, ..SubsetOptions::default() }), Some(MaxLevels), "{levels}");
        }
        assert_eq!(option(SubsetOptions { initial_scale: f64::NAN, ..SubsetOptions::default() }), Some(InitialScale));
        assert_eq!(SubsetOptions::default().chains().unwrap(), (100, 10));
    }

    /// A failure event of probability above p0 is found on level 0: plain Monte Carlo.
    #[test]
    fn a_likely_event_is_plain_monte_carlo() {
        let o = SubsetOptions { per_level: 1000, seed: 3, ..SubsetOptions::default() };
        let r = subset_simulation(2, &o, |b| b.iter().map(|u| 0.5 - u[0]).collect()).unwrap();
        assert_eq!(r.levels.len(), 1);
        assert_eq!(r.evaluations, 1000);
        let truth = Normal::standard().cdf(-0.5);
        assert!(r.probability.contains(truth), "{:?} vs {truth}", r.probability);
        let failures = r.levels[0].values.iter().filter(|&&v| v <= 0.0).count() as u64;
        assert_eq!(r.interval, SubsetInterval::ClopperPearson);
        assert_eq!(r.probability, ci::clopper_pearson(failures, 1000, 0.95));
        // nearly certain (P = Phi(2.5) = 0.9938) on 10 points: a probability's interval, within
        // [0, 1] (the lognormal one reached 1.12 with 9 of 10)
        let o = SubsetOptions { per_level: 10, seed: 3, ..SubsetOptions::default() };
        let r = subset_simulation(1, &o, |b| b.iter().map(|u| -2.5 - u[0]).collect()).unwrap();
        let p = r.probability;
        assert!(p.estimate >= 0.8 && p.hi <= 1.0 && p.lo > 0.5 && p.contains(Normal::standard().cdf(2.5)), "{p:?}");
    }

    /// The lognormal interval keeps its ends around the estimate and its upper end at most 1.
    #[test]
    fn the_lognormal_interval_stays_a_probability() {
        let small = lognormal_interval(1e-6, 0.3, 0.95);
        let s = (1.0f64 + 0.09).ln().sqrt() * 1.959963984540054;
        assert!((small.hi / 1e-6 - s.exp()).abs() < 1e-9 && (small.lo / 1e-6 - (-s).exp()).abs() < 1e-9, "{small:?}");
        assert_eq!(lognormal_interval(0.5, 0.8, 0.95).hi, 1.0);
        assert_eq!(lognormal_interval(0.05, f64::INFINITY, 0.95).hi, 1.0);
    }

    /// A limit state that is flat below its p0-quantile cannot set a new level.
    #[test]
    fn a_flat_limit_state_stalls_rather_than_loops() {
        let o = SubsetOptions { per_level: 100, seed: 1, ..SubsetOptions::default() };
        let r = subset_simulation(1, &o, |b| b.iter().map(|u| if u[0] > 0.0 { 1.0 } else { 2.0 }).collect()).unwrap();
        assert_eq!(r.end, SubsetEnd::Stalled);
    }
}
