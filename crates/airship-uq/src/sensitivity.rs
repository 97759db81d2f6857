//! Variance-based sensitivity: Sobol' first-order and total indices of a scalar
//! output, with percentile-bootstrap intervals.
//!
//! Design of Saltelli (2002): two independent `n x d` matrices A and B (here the two
//! halves of a scrambled Sobol' point in 2d dimensions), and for each input `i` the
//! matrix `A_B^i` (A with column i from B). Estimators (Saltelli et al. 2010, table 2):
//! first order `S_i = mean((f(B) - fbar) (f(A_B^i) - f(A))) / V` (centred: the same expectation
//! with a smaller variance); total (Jansen 1999)
//! `ST_i = mean((f(A) - f(A_B^i))^2) / (2 V)`; `V` the variance of `f(A) ∪ f(B)`.
//! Cost: `n (d + 2)` model evaluations.

use crate::ci::Interval;
use crate::error::UqError;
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
    /// Bootstrap resamples in which the indices are undefined: the output does not vary over
    /// the resampled rows (zero variance; a violation indicator seen in few flights is the
    /// usual case). The intervals are percentiles of the other resamples; when those are
    /// fewer than `level` of all resamples, the intervals are undefined too (NaN bounds):
    /// [`SobolIndices::intervals_defined`].
    pub undefined_resamples: usize,
    /// The output's variance over the base points of A and B (the indices' denominator): zero
    /// when it takes one value over the design (the estimates are then NaN), NaN when some
    /// value is not finite.
    pub variance: f64,
}

impl SobolIndices {
    /// Whether the bootstrap gave intervals: enough resamples had a varying output.
    pub fn intervals_defined(&self) -> bool {
        self.first.iter().chain(&self.total).all(|i| i.lo.is_finite() && i.hi.is_finite())
    }
}

/// The variance of `f(A) ∪ f(B)` over `rows` (denominator `2 n - 1`) and its mean.
fn variance(fa: &[f64], fb: &[f64], rows: &[usize]) -> (f64, f64) {
    let n = rows.len() as f64;
    let mean = rows.iter().map(|&j| fa[j] + fb[j]).sum::<f64>() / (2.0 * n);
    (rows.iter().map(|&j| (fa[j] - mean).powi(2) + (fb[j] - mean).powi(2)).sum::<f64>() / (2.0 * n - 1.0), mean)
}

/// First-order and total indices of each group over `rows`, and the variance they divide by.
fn estimate(fa: &[f64], fb: &[f64], fab: &[Vec<f64>], rows: &[usize]) -> (Vec<f64>, Vec<f64>, f64) {
    let n = rows.len() as f64;
    let (var, mean) = variance(fa, fb, rows);
    // f(B) centred on the mean: the same expectation (E f(A_B^i) = E f(A)), a smaller variance
    let first = fab.iter().map(|f| rows.iter().map(|&j| (fb[j] - mean) * (f[j] - fa[j])).sum::<f64>() / n / var).collect();
    let total = fab.iter().map(|f| rows.iter().map(|&j| (fa[j] - f[j]).powi(2)).sum::<f64>() / (2.0 * n) / var).collect();
    (first, total, var)
}

/// Sobol' indices of `model` over the unit cube `[0,1)^dim` (map to your priors inside
/// `model`), from `n` base points, with `bootstrap` resamples for intervals at `level`.
/// `dim <= 8` (the Sobol' design uses 2 dim dimensions); the other limits are those of
/// [`check_design`].
pub fn sobol_indices(
    dim: usize,
    n: usize,
    seed: u64,
    bootstrap: usize,
    level: f64,
    model: impl Fn(&[f64]) -> f64 + Sync,
) -> Result<SobolIndices, UqError> {
    if 2 * dim > MAX_DIM {
        return Err(UqError::BadDesign(format!("{dim} inputs: out of range: 1..={} for the Sobol' design", MAX_DIM / 2)));
    }
    let groups: Vec<Vec<usize>> = (0..dim).map(|i| vec![i]).collect();
    let mut all = sobol_indices_of_groups(dim, &groups, n, seed, bootstrap, level, |pts| pts.par_iter().map(|x| vec![model(x)]).collect())?;
    all.pop().ok_or_else(|| UqError::BadDesign("the model returned no output".into()))
}

/// The base matrices A and B (`n` rows of `dim` each): the two halves of a scrambled Sobol'
/// point in `2 dim` dimensions when that fits the generator ([`MAX_DIM`]), else independent
/// uniform draws (plain Monte Carlo, from `(seed, row)` streams).
fn base_design(dim: usize, n: usize, seed: u64) -> Option<Vec<(Vec<f64>, Vec<f64>)>> {
    if 2 * dim <= MAX_DIM {
        let sob = Sobol::scrambled(2 * dim, seed)?;
        Some(
            (0..n)
                .map(|j| {
                    let a = (0..dim).map(|d| sob.coordinate(j as u64, d)).collect();
                    let b = (0..dim).map(|d| sob.coordinate(j as u64, dim + d)).collect();
                    (a, b)
                })
                .collect(),
        )
    } else {
        let key = crate::rng::mix_key(&[seed, 0x5A17]);
        Some(
            (0..n)
                .map(|j| {
                    let mut rng = crate::rng::realization_rng(key, j as u64);
                    let a = (0..dim).map(|_| crate::sampler::open01(&mut rng)).collect();
                    let b = (0..dim).map(|_| crate::sampler::open01(&mut rng)).collect();
                    (a, b)
                })
                .collect(),
        )
    }
}

/// Most points of a Saltelli design, `n (groups + 2)` (all are held in memory at once).
pub const MAX_DESIGN_POINTS: usize = 10_000_000;
/// Most resampled rows, `bootstrap n` (all are held in memory at once).
pub const MAX_BOOTSTRAP_ROWS: usize = 100_000_000;

/// The fewest bootstrap resamples for percentile intervals at `level`: `ceil(2 / (1 - level))`
/// (40 at 95%), so that at least one resample lies beyond each end; with fewer, the interval's
/// ends are the resamples' extremes whatever the level (one resample: a point).
pub fn least_resamples(level: f64) -> usize {
    (2.0 / (1.0 - level) - 1e-9).ceil() as usize
}

/// The first checks of [`check_design`], for a caller that resolves its groups after them: at
/// least one input ([`UqError::NoInputs`]) and two base points
/// ([`UqError::TooFewBasePoints`]).
pub fn check_base(dim: usize, n: usize) -> Result<(), UqError> {
    if dim == 0 {
        return Err(UqError::NoInputs);
    }
    if n < 2 {
        return Err(UqError::TooFewBasePoints { base: n });
    }
    Ok(())
}

/// Whether a Saltelli design of `n` base points over `[0,1)^dim`, with these groups of input
/// indices and `bootstrap` resamples for intervals at `level`, can be run: at least one input
/// and two base points, every group non-empty and within `0..dim`, at most
/// [`MAX_DESIGN_POINTS`] points and [`MAX_BOOTSTRAP_ROWS`] resampled rows, `level` in (0, 1)
/// and at least [`least_resamples`]. [`sobol_indices_of_groups`] calls it before anything is
/// built; a caller that flies each point can call it first to refuse a design unflown.
pub fn check_design(dim: usize, groups: &[Vec<usize>], n: usize, bootstrap: usize, level: f64) -> Result<(), UqError> {
    check_base(dim, n)?;
    if groups.is_empty() {
        return Err(UqError::BadDesign("no groups of inputs".into()));
    }
    if let Some((g, members)) = groups.iter().enumerate().find(|(_, g)| g.is_empty() || g.iter().any(|&i| i >= dim)) {
        return Err(UqError::BadDesign(format!("group {g} {members:?}: every group needs inputs in 0..{dim}")));
    }
    let points = n.checked_mul(groups.len() + 2);
    if points.is_none_or(|p| p > MAX_DESIGN_POINTS) {
        return Err(UqError::DesignTooLarge { base: n, groups: groups.len(), points, most: MAX_DESIGN_POINTS });
    }
    let rows = bootstrap.checked_mul(n);
    if rows.is_none_or(|r| r > MAX_BOOTSTRAP_ROWS) {
        return Err(UqError::BootstrapTooLarge { resamples: bootstrap, base: n, rows, most: MAX_BOOTSTRAP_ROWS });
    }
    if !(level > 0.0 && level < 1.0) {
        return Err(UqError::BadDesign(format!("interval level {level}: out of range: (0, 1)")));
    }
    let least = least_resamples(level);
    if bootstrap < least {
        return Err(UqError::TooFewResamples { resamples: bootstrap, level, least });
    }
    Ok(())
}

/// Sobol' indices of several outputs at once, with respect to groups of inputs (a group's
/// columns are exchanged together in `A_B^G`; one input per group gives the usual indices):
/// the Saltelli design of `n` base points over `[0,1)^dim` (scrambled Sobol' when `2 dim <= 16`,
/// else plain Monte Carlo), `n (groups + 2)` points handed to `model` in one batch, which
/// returns each point's outputs (the same number for every point). One [`SobolIndices`] per
/// output, its entries per group, with percentile-bootstrap intervals at `level` (the same
/// resampled rows for every output). Errors for a design [`check_design`] refuses (before
/// `model` is called) and for a model whose outputs do not match the points.
pub fn sobol_indices_of_groups(
    dim: usize,
    groups: &[Vec<usize>],
    n: usize,
    seed: u64,
    bootstrap: usize,
    level: f64,
    mut model: impl FnMut(&[Vec<f64>]) -> Vec<Vec<f64>>,
) -> Result<Vec<SobolIndices>, UqError> {
    check_design(dim, groups, n, bootstrap, level)?;
    let rows = base_design(dim, n, seed).ok_or_else(|| UqError::BadDesign(format!("no Sobol' generator of dimension {}", 2 * dim)))?;
    let mut points: Vec<Vec<f64>> = rows.iter().map(|(a, _)| a.clone()).collect();
    points.extend(rows.iter().map(|(_, b)| b.clone()));
    for g in groups {
        points.extend(rows.iter().map(|(a, b)| {
            let mut x = a.clone();
            for &i in g {
                x[i] = b[i];
            }
            x
        }));
    }
    let out = model(&points);
    let m = out.first().map_or(0, |o| o.len());
    if out.len() != points.len() || out.iter().any(|o| o.len() != m) {
        return Err(UqError::BadDesign(format!(
            "the model returned {} rows for {} points, or rows of different lengths",
            out.len(),
            points.len()
        )));
    }
    let column = |k: usize, block: usize| -> Vec<f64> { (0..n).map(|j| out[block * n + j][k]).collect() };
    let all: Vec<usize> = (0..n).collect();
    let mut rng = study_rng(seed, 0xB007);
    let resamples: Vec<Vec<usize>> = (0..bootstrap).map(|_| (0..n).map(|_| rng.random_range(0..n)).collect()).collect();
    // the percentile interval of the resamples in which the indices are defined; undefined
    // (NaN) when fewer than `level` of all resamples are
    let interval = |est: f64, mut b: Vec<f64>| {
        if (b.len() as f64) < level * bootstrap as f64 {
            return Interval { estimate: est, lo: f64::NAN, hi: f64::NAN, level };
        }
        b.sort_by(f64::total_cmp);
        Interval { estimate: est, lo: quantile_sorted(&b, (1.0 - level) / 2.0), hi: quantile_sorted(&b, (1.0 + level) / 2.0), level }
    };
    Ok((0..m)
        .map(|k| {
            let (fa, fb) = (column(k, 0), column(k, 1));
            let fab: Vec<Vec<f64>> = (0..groups.len()).map(|g| column(k, 2 + g)).collect();
            let (s1, st, var) = estimate(&fa, &fb, &fab, &all);
            let mut boot_first = vec![Vec::with_capacity(bootstrap); groups.len()];
            let mut boot_total = vec![Vec::with_capacity(bootstrap); groups.len()];
            let mut undefined = 0;
            for idx in &resamples {
                let (f, t, _) = estimate(&fa, &fb, &fab, idx);
                if f.iter().chain(&t).any(|x| !x.is_finite()) {
                    undefined += 1;
                    continue;
                }
                for g in 0..groups.len() {
                    boot_first[g].push(f[g]);
                    boot_total[g].push(t[g]);
                }
            }
            SobolIndices {
                first: s1.iter().zip(boot_first).map(|(&e, b)| interval(e, b)).collect(),
                total: st.iter().zip(boot_total).map(|(&e, b)| interval(e, b)).collect(),
                undefined_resamples: undefined,
                variance: var,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const ISHIGAMI: (f64, f64) = (7.0, 0.1);

    /// A design or a bootstrap too large to hold is refused before the model is called.
    #[test]
    fn designs_beyond_memory_are_refused_unflown() {
        let groups = [vec![0], vec![1]];
        let fly = |_: &[Vec<f64>]| -> Vec<Vec<f64>> { unreachable!("refused before any flight") };
        let n = MAX_DESIGN_POINTS / 4 + 1;
        assert_eq!(
            sobol_indices_of_groups(2, &groups, n, 1, 10, 0.95, fly),
            Err(UqError::DesignTooLarge { base: n, groups: 2, points: Some(4 * n), most: MAX_DESIGN_POINTS })
        );
        assert_eq!(
            sobol_indices_of_groups(2, &groups, usize::MAX / 2, 1, 10, 0.95, fly),
            Err(UqError::DesignTooLarge { base: usize::MAX / 2, groups: 2, points: None, most: MAX_DESIGN_POINTS })
        );
        let b = MAX_BOOTSTRAP_ROWS / 100 + 1;
        assert_eq!(
            sobol_indices_of_groups(2, &groups, 100, 1, b, 0.95, fly),
            Err(UqError::BootstrapTooLarge { resamples: b, base: 100, rows: Some(100 * b), most: MAX_BOOTSTRAP_ROWS })
        );
        // the bounds themselves are allowed
        assert_eq!(check_design(2, &groups, MAX_DESIGN_POINTS / 4, MAX_BOOTSTRAP_ROWS / (MAX_DESIGN_POINTS / 4), 0.95), Ok(()));
        assert_eq!(check_design(0, &[vec![0]], 100, 40, 0.95), Err(UqError::NoInputs));
        assert_eq!(check_design(2, &[vec![0]], 1, 40, 0.95), Err(UqError::TooFewBasePoints { base: 1 }));
        for gs in [vec![], vec![vec![]], vec![vec![2]]] {
            assert!(matches!(check_design(2, &gs, 100, 40, 0.95), Err(UqError::BadDesign(_))), "{gs:?}");
        }
        let ones = |p: &[Vec<f64>]| p.iter().map(|x| vec![x[0]]).collect();
        assert!(sobol_indices_of_groups(2, &groups, 100, 1, 40, 0.95, ones).is_ok());
        let short = |p: &[Vec<f64>]| p.iter().skip(1).map(|x| vec![x[0]]).collect();
        assert!(matches!(sobol_indices_of_groups(2, &groups, 100, 1, 40, 0.95, short), Err(UqError::BadDesign(_))));
    }

    /// Issue (stop 45): `--bootstrap 0` gave the estimate as both ends of its "interval", and
    /// one resample an interval of one point that need not hold the estimate. A 95% percentile
    /// interval needs a resample beyond each end: 40.
    #[test]
    fn too_few_resamples_for_the_level_are_refused_unflown() {
        let groups = [vec![0], vec![1]];
        let fly = |_: &[Vec<f64>]| -> Vec<Vec<f64>> { unreachable!("refused before any flight") };
        assert_eq!((least_resamples(0.95), least_resamples(0.9), least_resamples(0.99)), (40, 20, 200));
        for b in [0, 1, 39] {
            assert_eq!(
                sobol_indices_of_groups(2, &groups, 100, 1, b, 0.95, fly),
                Err(UqError::TooFewResamples { resamples: b, level: 0.95, least: 40 })
            );
        }
        for level in [0.0, 1.0, f64::NAN] {
            assert!(matches!(check_design(2, &groups, 100, 400, level), Err(UqError::BadDesign(_))), "{level}");
        }
        // at 40 the 2.5% and 97.5% percentiles fall strictly inside the resamples' range
        let f = |p: &[Vec<f64>]| p.iter().map(|x| vec![x[0] + 0.3 * x[1] * x[1]]).collect();
        let s = sobol_indices_of_groups(2, &groups, 64, 3, 40, 0.95, f).unwrap().pop().unwrap();
        assert!(s.intervals_defined() && s.first.iter().chain(&s.total).all(|i| i.lo < i.hi), "{s:?}");
    }

    /// Issue (stop 44): a violation indicator seen in one or two of the design's flights has
    /// zero variance in about a third of the bootstrap resamples (each leaves a given row out
    /// with probability (1 - 1/n)^n), and those NaN estimates sorted to the top: the CLI printed
    /// "total 1.00 [NaN, NaN]" as if it ranked the inputs. Now they are counted, the interval
    /// is over the other resamples, and undefined when those are fewer than `level`.
    #[test]
    fn resamples_without_variation_are_counted_not_sorted_in() {
        let groups = [vec![0], vec![1]];
        let n = 64;
        let rare = |p: &[Vec<f64>]| p.iter().map(|x| vec![if x[0] < 0.01 { 1.0 } else { 0.0 }]).collect();
        let s = sobol_indices_of_groups(2, &groups, n, 9, 400, 0.95, rare).unwrap().pop().unwrap();
        let share = s.undefined_resamples as f64 / 400.0;
        assert!((0.1..0.8).contains(&share), "undefined share {share}");
        assert!(!s.intervals_defined() && s.total.iter().all(|i| i.lo.is_nan() && i.hi.is_nan()), "{s:?}");
        // a common event varies in every resample: f depends on x0 alone, so ST_2 is exactly 0
        // (f(A_B^2) = f(A) row by row) and the intervals are defined
        let common = |p: &[Vec<f64>]| p.iter().map(|x| vec![if x[0] < 0.3 { 1.0 } else { 0.0 }]).collect();
        let s = sobol_indices_of_groups(2, &groups, n, 9, 400, 0.95, common).unwrap().pop().unwrap();
        assert_eq!(s.undefined_resamples, 0);
        assert!(s.intervals_defined());
        assert_eq!((s.total[1].estimate, s.total[1].lo, s.total[1].hi), (0.0, 0.0, 0.0));
        assert!(s.total[0].contains(1.0) && (s.total[0].estimate - 1.0).abs() < 0.2, "{:?}", s.total[0]);
    }

    /// Ishigami's function (a = 7, b = 0.1) of a point of the unit cube (mapped to [-pi, pi)^3).
    fn ishigami(u: &[f64]) -> f64 {
        let (a, b) = ISHIGAMI;
        let x: Vec<f64> = u.iter().map(|v| -PI + 2.0 * PI * v).collect();
        x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
    }

    /// Its analytic variances (Ishigami & Homma 1990; Saltelli et al. 2008 sec. 4.8):
    /// `(V, V1, V2, V13)` with V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2,
    /// V1 = (1 + b pi^4/5)^2 / 2, V2 = a^2/8, V13 = b^2 pi^8 (1/18 - 1/50), V3 = 0.
    fn ishigami_variances() -> (f64, f64, f64, f64) {
        let (a, b) = ISHIGAMI;
        let v = a * a / 8.0 + b * PI.powi(4) / 5.0 + b * b * PI.powi(8) / 18.0 + 0.5;
        (v, (1.0 + b * PI.powi(4) / 5.0).powi(2) / 2.0, a * a / 8.0, b * b * PI.powi(8) * (1.0 / 18.0 - 1.0 / 50.0))
    }

    /// Ishigami's analytic first-order and total indices.
    #[test]
    fn ishigami_indices() {
        let f = ishigami;
        let (v, v1, v2, v13) = ishigami_variances();
        let exact_first = [v1 / v, v2 / v, 0.0];
        let exact_total = [(v1 + v13) / v, v2 / v, v13 / v];
        let s = sobol_indices(3, 1 << 15, 2024, 100, 0.95, f).unwrap();
        for i in 0..3 {
            assert!((s.first[i].estimate - exact_first[i]).abs() < 0.01, "S{} = {:?} vs {}", i + 1, s.first[i], exact_first[i]);
            assert!((s.total[i].estimate - exact_total[i]).abs() < 0.01, "ST{} = {:?} vs {}", i + 1, s.total[i], exact_total[i]);
            assert!(s.first[i].contains(exact_first[i]), "S{} interval {:?} vs {}", i + 1, s.first[i], exact_first[i]);
            assert!(s.total[i].contains(exact_total[i]), "ST{} interval {:?} vs {}", i + 1, s.total[i], exact_total[i]);
        }
    }

    /// Groups: Ishigami's {x1, x3} has first-order and total index `(V1 + V13) / V` (its
    /// interaction with x2 is none); and with ten inputs (past the Sobol' generator's 16/2, so
    /// a plain Monte Carlo design) an additive `f = sum c_i x_i` has `S_i = ST_i = c_i^2 / sum c^2`.
    #[test]
    fn grouped_indices_and_the_monte_carlo_design() {
        let f = ishigami;
        let (v, v1, _, v13) = ishigami_variances();
        let v_group = v1 + v13; // {x1, x3}: V1 + V3 + V13, V3 = 0
        let s =
            sobol_indices_of_groups(3, &[vec![0, 2], vec![1]], 1 << 14, 3, 100, 0.95, |p| p.iter().map(|x| vec![f(x)]).collect()).unwrap();
        assert!(
            (s[0].first[0].estimate - v_group / v).abs() < 0.01 && s[0].first[0].contains(v_group / v),
            "{:?} vs {}",
            s[0].first[0],
            v_group / v
        );
        assert!((s[0].total[0].estimate - v_group / v).abs() < 0.01 && s[0].total[0].contains(v_group / v), "{:?}", s[0].total[0]);
        let c: Vec<f64> = (1..=10).map(|i| i as f64).collect();
        let sum2: f64 = c.iter().map(|x| x * x).sum();
        let groups: Vec<Vec<usize>> = (0..10).map(|i| vec![i]).collect();
        let s = sobol_indices_of_groups(10, &groups, 1 << 14, 5, 100, 0.95, |p| {
            p.iter().map(|x| vec![x.iter().zip(&c).map(|(a, b)| a * b).sum()]).collect()
        })
        .unwrap();
        // the first-order estimator is noisy on a plain Monte Carlo design (+-0.05 here): its 95%
        // intervals must cover the truth for at least 8 of the 10 inputs (all but 1% of the
        // time if they are honest); Jansen's total one is within 0.02
        let mut covered = 0;
        for i in 0..10 {
            let exact = c[i] * c[i] / sum2;
            covered += s[0].first[i].contains(exact) as usize;
            assert!((s[0].first[i].estimate - exact).abs() < 0.08, "S{} {:?} vs {exact}", i + 1, s[0].first[i]);
            assert!((s[0].total[i].estimate - exact).abs() < 0.02, "ST{} {:?} vs {exact}", i + 1, s[0].total[i]);
        }
        assert!(covered >= 8, "{covered} of 10 first-order intervals cover");
    }
}
