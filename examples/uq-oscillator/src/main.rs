//! The UQ engine alone, on a model that knows nothing of airships: a damped oscillator
//! `x'' + 2 zeta w x' + w^2 x = 0`, `x(0) = 1`, `x'(0) = 0`, `w = 2 pi rad/s`, with an uncertain
//! damping ratio `zeta` known only by its support [0.05, 0.3] and mean 0.12 (maximum entropy:
//! a truncated exponential). Per-time statistics of x(t) over 2 000 realizations, on both
//! cores, bit-identical whatever the thread count; and Sobol' indices of the peak overshoot
//! over (zeta, w) to show which input matters.

use airship_uq::sensitivity::sobol_indices;
use airship_uq::{Design, Knowledge, Prior, QuantileMode, SamplerKind, TimeSeriesStats, run_chunked};

fn trajectory(zeta: f64, w: f64, n: usize, dt: f64) -> Vec<f64> {
    // exact solution of the underdamped oscillator
    let wd = w * (1.0 - zeta * zeta).sqrt();
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin())
        })
        .collect()
}

fn main() {
    let prior = Prior::from_knowledge("zeta", &Knowledge { support: Some([0.05, 0.3]), mean: Some(0.12), ..Knowledge::default() })
        .expect("consistent knowledge");
    println!("zeta ~ {}", prior.describe());
    let (n, steps, dt) = (2000, 301, 0.01);
    let design = Design::try_new(SamplerKind::Sobol, 7, n, 1).expect("valid design");
    let mut stats = TimeSeriesStats::new(steps, 1, QuantileMode::Exact);
    let mut rejected = 0;
    run_chunked(
        0..n,
        2,
        256,
        |i| {
            let mut u = [0.0];
            design.point(i, &mut u);
            trajectory(prior.inverse_cdf(u[0]), 2.0 * std::f64::consts::PI, steps, dt)
        },
        |pool, chunk, xs| {
            // the chunk folded in index order, the cells in parallel on the same workers
            let records: Vec<Option<&[f64]>> = xs.iter().map(|x| Some(x.as_slice())).collect();
            let folded = pool.install(|| stats.fold(chunk.start as u64, &records)).expect("chunks in order");
            rejected += folded.iter().filter(|f| !**f).count();
        },
        || false,
    );
    for k in [0, 50, 100, 200, 300] {
        let m = stats.moments(k, 0);
        let q = stats.quantiles(k, 0, &[0.025, 0.975]);
        println!("  t = {:.2} s: mean {:+.4}, std {:.4}, 95% band [{:+.4}, {:+.4}]", k as f64 * dt, m.mean(), m.std(), q[0], q[1]);
    }
    assert_eq!(rejected, 0);
    // at t = 0 every realization starts at 1: zero spread
    assert_eq!(stats.moments(0, 0).std(), 0.0);
    // Sobol' indices of x(0.5 s) over zeta in [0.05, 0.3] and w in [5, 8] rad/s (uniform): which
    // input drives the spread of the first undershoot? (the damping, mostly: S_zeta ~ 0.86)
    let s = sobol_indices(2, 1 << 12, 3, 50, 0.95, |u| {
        let (zeta, w) = (0.05 + 0.25 * u[0], 5.0 + 3.0 * u[1]);
        trajectory(zeta, w, 51, 0.01)[50]
    })
    .expect("dimension supported");
    println!(
        "  Sobol first-order: zeta {:.3} [{:.3}, {:.3}], w {:.3} [{:.3}, {:.3}]",
        s.first[0].estimate, s.first[0].lo, s.first[0].hi, s.first[1].estimate, s.first[1].lo, s.first[1].hi
    );
    println!("  Sobol total:       zeta {:.3}, w {:.3}", s.total[0].estimate, s.total[1].estimate);
}
