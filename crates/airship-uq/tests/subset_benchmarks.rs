//! Subset simulation against analytic benchmarks of the structural-reliability literature,
//! each over 400 independent seeds (50 would leave the coverage uncertain by +-4%): the mean of the estimates within 10% of the truth, the 95%
//! intervals covering it in at least 85% of the seeds, and the mean estimated c.o.v. within 30%
//! of the empirical spread of the estimates.

use airship_uq::{SubsetEnd, SubsetOptions, design_points, importance_sampling, subset_simulation};
use statrs::distribution::{Continuous, ContinuousCDF, Normal};

const SEEDS: u64 = 400;

fn phi(x: f64) -> f64 {
    Normal::standard().cdf(x)
}

/// Composite Simpson rule of `f` on `[a, b]` with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let s: f64 = (0..=n)
        .map(|i| {
            f(a + i as f64 * h)
                * if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                }
        })
        .sum();
    s * h / 3.0
}

struct Summary {
    mean: f64,
    coverage: f64,
    empirical_cov: f64,
    mean_estimated_cov: f64,
    mean_evaluations: f64,
}

fn run(dim: usize, per_level: usize, truth: f64, g: impl Fn(&[f64]) -> f64) -> Summary {
    let mut estimates = Vec::new();
    let mut covered = 0;
    let mut covs = Vec::new();
    let mut evals = 0usize;
    for seed in 0..SEEDS {
        let o = SubsetOptions { per_level, seed: 1000 + seed, ..SubsetOptions::default() };
        let r = subset_simulation(dim, &o, |batch| batch.iter().map(|u| g(u)).collect()).unwrap();
        assert_eq!(r.end, SubsetEnd::Converged);
        estimates.push(r.probability.estimate);
        covered += r.probability.contains(truth) as usize;
        covs.push(r.cov);
        evals += r.evaluations;
    }
    let n = estimates.len() as f64;
    let mean = estimates.iter().sum::<f64>() / n;
    let sd = (estimates.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    Summary {
        mean,
        coverage: covered as f64 / n,
        empirical_cov: sd / mean,
        mean_estimated_cov: covs.iter().sum::<f64>() / n,
        mean_evaluations: evals as f64 / n,
    }
}

fn check(name: &str, s: &Summary, truth: f64) {
    eprintln!(
        "{name}: truth {truth:.4e}, mean {:.4e} ({:+.1}%), coverage {:.2}, c.o.v. empirical {:.3} estimated {:.3}, {:.0} evaluations",
        s.mean,
        100.0 * (s.mean / truth - 1.0),
        s.coverage,
        s.empirical_cov,
        s.mean_estimated_cov,
        s.mean_evaluations
    );
    assert!((s.mean / truth - 1.0).abs() <= 0.10, "{name}: mean {} vs truth {truth}", s.mean);
    assert!(s.coverage >= 0.85, "{name}: coverage {}", s.coverage);
    assert!((s.mean_estimated_cov / s.empirical_cov - 1.0).abs() <= 0.30, "{name}: c.o.v. {} vs {}", s.mean_estimated_cov, s.empirical_cov);
}

/// `g = beta - a.u` with `|a| = 1`: `P = Phi(-beta)`, 1.017e-6 at beta = 4.75, whatever `d`.
fn linear(d: usize) {
    let beta = 4.75;
    let truth = phi(-beta);
    assert!((truth / 1.017e-6 - 1.0).abs() < 1e-3);
    let a = 1.0 / (d as f64).sqrt();
    let s = run(d, 1000, truth, |u| beta - a * u.iter().sum::<f64>());
    check(&format!("linear d = {d}"), &s, truth);
}

#[test]
fn linear_limit_state_in_two_dimensions() {
    linear(2);
}

#[test]
fn linear_limit_state_in_ten_dimensions() {
    linear(10);
}

/// `g = beta - u1 - kappa u2^2`: `P = int phi(x) Phi(kappa x^2 - beta) dx`, by quadrature.
#[test]
fn parabolic_limit_state() {
    let (beta, kappa) = (4.0, 0.15);
    let n = Normal::standard();
    let truth = simpson(|x| n.pdf(x) * phi(kappa * x * x - beta), -12.0, 12.0, 24_000);
    assert!(truth > 1e-5 && truth < 1e-3, "{truth}");
    let s = run(2, 1000, truth, |u| beta - u[0] - kappa * u[1] * u[1]);
    check("parabolic", &s, truth);
}

/// The four-branch series system (Waarts 2000; Au & Beck 2001), `k = 7`:
/// `g = min(3 + (x1-x2)^2/10 -+ (x1+x2)/sqrt2, +-(x1-x2) + k/sqrt2)`. In the rotated
/// coordinates `y1 = (x1+x2)/sqrt2`, `y2 = (x1-x2)/sqrt2` (again independent standard normals)
/// it fails when `|y2| >= k/2` or `|y1| >= 3 + y2^2/5`, so
/// `P = 2 Phi(-k/2) + int_{|y2| < k/2} phi(y2) 2 Phi(-(3 + y2^2/5)) dy2`.
#[test]
fn four_branch_series_system() {
    let k = 7.0;
    let r2 = std::f64::consts::SQRT_2;
    let n = Normal::standard();
    let truth = 2.0 * phi(-k / 2.0) + simpson(|y| n.pdf(y) * 2.0 * phi(-(3.0 + y * y / 5.0)), -k / 2.0, k / 2.0, 20_000);
    assert!((truth / 2.2e-3 - 1.0).abs() < 0.05, "{truth}");
    let s = run(2, 1000, truth, |x| {
        let (a, b) = (x[0] - x[1], x[0] + x[1]);
        let q = 3.0 + a * a / 10.0;
        (q - b / r2).min(q + b / r2).min(a + k / r2).min(-a + k / r2)
    });
    check("four-branch", &s, truth);
}

/// The same seed gives the same bits however the batches are evaluated (here: in reverse
/// order, as a parallel caller might finish them).
#[test]
fn the_result_depends_on_the_seed_only() {
    let o = SubsetOptions { per_level: 500, seed: 9, ..SubsetOptions::default() };
    let g = |u: &[f64]| 4.0 - (u[0] + u[1] + u[2]) / 3f64.sqrt();
    let a = subset_simulation(3, &o, |b| b.iter().map(|u| g(u)).collect()).unwrap();
    let b = subset_simulation(3, &o, |b| {
        let mut v: Vec<(usize, f64)> = b.iter().enumerate().rev().map(|(i, u)| (i, g(u))).collect();
        v.sort_by_key(|x| x.0);
        v.into_iter().map(|x| x.1).collect()
    })
    .unwrap();
    // (Debug text: level 0's acceptance is NaN, which == would call unequal)
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    let c = subset_simulation(3, &SubsetOptions { seed: 10, ..o }, |b| b.iter().map(|u| g(u)).collect()).unwrap();
    assert_ne!(a.probability.estimate, c.probability.estimate);
}

/// Importance sampling around the nearest failures of a subset simulation (10 centres, 1 000
/// draws) on the linear cases: the same three criteria, over the same seeds.
fn linear_importance(d: usize) {
    let beta = 4.75;
    let truth = phi(-beta);
    let a = 1.0 / (d as f64).sqrt();
    let g = |u: &[f64]| beta - a * u.iter().sum::<f64>();
    let (mut est, mut covs, mut covered) = (Vec::new(), Vec::new(), 0usize);
    for seed in 0..SEEDS {
        let o = SubsetOptions { per_level: 1000, seed: 1000 + seed, ..SubsetOptions::default() };
        let r = subset_simulation(d, &o, |b| b.iter().map(|u| g(u)).collect()).unwrap();
        let last = r.levels.last().unwrap();
        let centres = design_points(&last.points, &last.values, 10);
        let is = importance_sampling(d, &centres, 1000, 7000 + seed, |b| b.iter().map(|u| g(u)).collect()).unwrap();
        est.push(is.probability.estimate);
        covs.push(is.cov);
        covered += is.probability.contains(truth) as usize;
    }
    let n = est.len() as f64;
    let mean = est.iter().sum::<f64>() / n;
    let sd = (est.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let s = Summary {
        mean,
        coverage: covered as f64 / n,
        empirical_cov: sd / mean,
        mean_estimated_cov: covs.iter().sum::<f64>() / n,
        mean_evaluations: 1000.0,
    };
    check(&format!("importance sampling, linear d = {d}"), &s, truth);
}

#[test]
fn importance_sampling_on_the_linear_limit_state_in_two_dimensions() {
    linear_importance(2);
}

#[test]
fn importance_sampling_on_the_linear_limit_state_in_ten_dimensions() {
    linear_importance(10);
}
