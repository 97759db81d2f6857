//! Randomized-QMC intervals are honest: over 100 independent repetitions (seeds), the
//! Student-t interval of 16 replicates covers the known mean of a test integrand in 90-98% of
//! them, for scrambled Sobol' and for Latin hypercube designs.
//!
//! The integrand is Sobol's g-function in five dimensions, `g(x) = prod_j (|4 x_j - 2| + a_j) /
//! (1 + a_j)` with `a = (0, 1, 4.5, 9, 99)`: each factor has mean exactly 1 on [0, 1], so
//! `E[g] = 1` (Saltelli et al. 2008, "Global Sensitivity Analysis. The Primer", sec. 3.6). It has
//! kinks (a hard case for quasi-Monte Carlo), and a smooth product `prod_j (1 + (x_j - 1/2)/2^j)`
//! (mean 1 by symmetry) is the easy one.

use airship_uq::replicate::IntervalMethod;
use airship_uq::{Design, SamplerKind};

const A: [f64; 5] = [0.0, 1.0, 4.5, 9.0, 99.0];

fn g_function(x: &[f64]) -> f64 {
    x.iter().zip(A).map(|(&xi, a)| ((4.0 * xi - 2.0).abs() + a) / (1.0 + a)).product()
}

fn smooth(x: &[f64]) -> f64 {
    x.iter().enumerate().map(|(j, &xi)| 1.0 + (xi - 0.5) / 2f64.powi(j as i32 + 1)).product()
}

/// Over 100 seeds: how often the t-interval of a design of `n` points in `replicates` covers
/// the mean 1 of `f`, its mean half-width, and the mean half-width of the CLT interval computed
/// as if the same points were independent.
fn coverage(kind: SamplerKind, n: usize, replicates: usize, f: fn(&[f64]) -> f64) -> (usize, f64, f64) {
    let (mut covered, mut width, mut naive) = (0, 0.0, 0.0);
    for seed in 0..100u64 {
        let d = Design::try_replicated(kind, 1000 + seed, n, 5, replicates).unwrap();
        let mut x = [0.0; 5];
        let values: Vec<(usize, f64)> = (0..n)
            .map(|i| {
                d.point(i, &mut x);
                (i, f(&x))
            })
            .collect();
        let (ci, _) = d.replicates().mean_interval(values.iter().copied(), 0.95).unwrap();
        covered += ci.contains(1.0) as usize;
        width += (ci.hi - ci.lo) / 2.0 / 100.0;
        let v: Vec<f64> = values.iter().map(|p| p.1).collect();
        let clt = airship_uq::mean_interval(&v, 0.95);
        naive += (clt.hi - clt.lo) / 2.0 / 100.0;
    }
    (covered, width, naive)
}

#[test]
fn scrambled_sobol_t_intervals_cover_in_90_to_98_percent() {
    for (name, f) in [("g-function", g_function as fn(&[f64]) -> f64), ("smooth product", smooth)] {
        let (covered, width, naive) = coverage(SamplerKind::Sobol, 16 * 64, 16, f);
        eprintln!("sobol 16 x 64, {name}: covered {covered}/100, mean half-width {width:.2e} (as if independent {naive:.2e})");
        assert!((90..=98).contains(&covered), "{name}: the t-interval covered the mean in {covered} of 100 repetitions");
        // the replicates see the quasi-random gain that the CLT-as-if-independent interval misses
        assert!(width < naive, "{name}: t half-width {width} not below the CLT one {naive}");
    }
}

#[test]
fn latin_hypercube_t_intervals_cover_in_90_to_98_percent() {
    for (name, f) in [("g-function", g_function as fn(&[f64]) -> f64), ("smooth product", smooth)] {
        let (covered, width, naive) = coverage(SamplerKind::Lhs, 16 * 32, 16, f);
        eprintln!("lhs 16 x 32, {name}: covered {covered}/100, mean half-width {width:.2e} (as if independent {naive:.2e})");
        assert!((90..=98).contains(&covered), "{name}: the t-interval covered the mean in {covered} of 100 repetitions");
    }
}

/// Probabilities too: P(x_0 + 0.37 x_1 < 0.4) = 0.4 - 0.37 / 2 = 0.215 exactly (a half-plane cut of
/// the unit square whose edge stays inside it).
#[test]
fn replicated_proportions_cover_a_known_probability() {
    let mut covered = 0;
    for seed in 0..100u64 {
        let d = Design::try_replicated(SamplerKind::Sobol, 7 + seed, 16 * 16, 2, 16).unwrap();
        let mut x = [0.0; 2];
        let events: Vec<(usize, bool)> = (0..d.len())
            .map(|i| {
                d.point(i, &mut x);
                (i, x[0] + 0.37 * x[1] < 0.4)
            })
            .collect();
        let (ci, method) = d.replicates().proportion_interval(events.into_iter(), 0.95);
        assert_eq!(method, IntervalMethod::StudentT { replicates: 16 });
        // P(x0 + 0.37 x1 < 0.4): the area under the line, (0.4 - 0.37/2) = 0.215 (the line stays in [0.03, 0.4])
        covered += ci.contains(0.4 - 0.37 / 2.0) as usize;
    }
    eprintln!("sobol proportions: covered {covered}/100");
    assert!((90..=100).contains(&covered), "covered {covered} of 100");
}
