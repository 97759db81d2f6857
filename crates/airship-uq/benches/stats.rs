//! The statistics fold alone, at the paper study's shape (6 001 output times x 14 variables =
//! 84 014 cells per realization): folding a chunk of 64 realizations' records into the exact
//! store and into the sketch, and the quantile table of every cell. Divide by 64 for the cost
//! per realization, to compare with the flight's (`study/` and `closed_loop/` benchmarks).

use airship_uq::{QuantileMode, TimeSeriesStats};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

const TIMES: usize = 6001;
const VARS: usize = 14;
const CHUNK: usize = 64;

/// Records shaped like a study's: per variable a magnitude from 1e-17 (a coordinate that stays
/// at zero but for rounding) to 60 (the lift, in N), varying smoothly in time and between records.
fn records(n: usize, seed: usize) -> Vec<Vec<f64>> {
    let scale = [5.0, 1e-17, 0.2, 5.0, 1e-3, 2e-3, 1e-4, 1e-3, 2e-3, 1e-4, 40.0, 1.0, 2.0, 60.0];
    (0..n)
        .map(|r| {
            let u = ((r + seed) as f64 * 0.618_033_988_75).fract();
            (0..TIMES * VARS).map(|c| scale[c % VARS] * (1.0 + 0.01 * u) * ((c / VARS) as f64 * 1e-3 + u).sin()).collect()
        })
        .collect()
}

/// Folds the same chunk of records `chunks` times, as realizations `0..chunks * CHUNK`.
fn fold_chunks(st: &mut TimeSeriesStats, view: &[Option<&[f64]>], chunks: usize) {
    for k in 0..chunks {
        st.fold((k * CHUNK) as u64, view).unwrap();
    }
}

fn benches(c: &mut Criterion) {
    let quick = std::env::var_os("AIRSHIP_BENCH_QUICK").is_some();
    let recs = records(CHUNK, 0);
    let view: Vec<Option<&[f64]>> = recs.iter().map(|r| Some(r.as_slice())).collect();
    let mut g = c.benchmark_group("stats");
    g.sample_size(10);
    g.bench_function("fold_exact_64records", |b| {
        b.iter_batched(
            || {
                let mut st = TimeSeriesStats::new(TIMES, VARS, QuantileMode::Exact);
                st.reserve(CHUNK);
                st
            },
            |mut st| {
                st.fold(0, &view).unwrap();
                st
            },
            BatchSize::PerIteration,
        )
    });
    // the sketch of a 1 000-realization study (one compacting level of 256): its first 256
    // realizations, whose level is sorted and halved once
    g.bench_function("fold_sketch_256records_horizon1000", |b| {
        b.iter_batched(
            || TimeSeriesStats::new(TIMES, VARS, QuantileMode::Sketch { k: 256, horizon: 1000 }),
            |mut st| {
                fold_chunks(&mut st, &view, 4);
                st
            },
            BatchSize::PerIteration,
        )
    });
    // the sketch in its steady state: 1 024 realizations already in, then chunk after chunk
    let mut st = TimeSeriesStats::new(TIMES, VARS, QuantileMode::Sketch { k: 256, horizon: 1 << 24 });
    let warm = if quick { 64 } else { 1024 };
    fold_chunks(&mut st, &view, warm / CHUNK);
    let mut next = warm as u64;
    g.bench_function("fold_sketch_64records", |b| {
        b.iter(|| {
            st.fold(next, &view).unwrap();
            next += CHUNK as u64;
        })
    });
    // the quantile table of a 1 000-study's sketch near its end (960 realizations in): a state
    // of its own, not the one above, whose size depends on how many iterations criterion ran
    let mut end = TimeSeriesStats::new(TIMES, VARS, QuantileMode::Sketch { k: 256, horizon: 1000 });
    fold_chunks(&mut end, &view, if quick { 1 } else { 15 });
    g.bench_function("quantile_table_sketch_960records_horizon1000", |b| b.iter(|| end.quantile_table(&[0.025, 0.975])));
    let mut ex = TimeSeriesStats::new(TIMES, VARS, QuantileMode::Exact);
    ex.fold(0, &view).unwrap();
    let more = records(100 - CHUNK, CHUNK);
    ex.fold(CHUNK as u64, &more.iter().map(|r| Some(r.as_slice())).collect::<Vec<_>>()).unwrap();
    g.bench_function("quantile_table_exact_100records", |b| b.iter(|| ex.quantile_table(&[0.025, 0.975])));
    g.finish();
}

criterion_group!(stats, benches);
criterion_main!(stats);
