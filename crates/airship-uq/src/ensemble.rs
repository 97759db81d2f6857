//! The parallel ensemble runner.

use rayon::prelude::*;

/// Evaluates `model(i)` for `i` in `range` on a pool of `threads` workers, in chunks of
/// `chunk` realizations, and hands each result to `consume(i, result)` **in index
/// order**. Whatever `threads` is, `consume` sees the same sequence, so anything it
/// accumulates is bit-identical. Memory: one chunk of results at a time.
///
/// `should_stop` is polled between chunks (for interruption); the index of the first
/// realization not run is returned (`range.end` if all ran).
pub fn run_ordered<R: Send>(
    range: std::ops::Range<usize>,
    threads: usize,
    chunk: usize,
    model: impl Fn(usize) -> R + Sync,
    mut consume: impl FnMut(usize, R),
    should_stop: impl Fn() -> bool,
) -> usize {
    for_each_batch(range, threads, chunk, should_stop, |pool, batch| {
        let results: Vec<R> = pool.install(|| batch.clone().into_par_iter().map(&model).collect());
        for (i, r) in batch.zip(results) {
            consume(i, r);
        }
    })
}

/// The batch loop shared by both runners: a pool of `threads` workers, batches of `chunk`
/// consecutive indices handed to `run_batch` in order, `should_stop` polled between batches.
/// Returns the index of the first realization not run.
fn for_each_batch(
    range: std::ops::Range<usize>,
    threads: usize,
    chunk: usize,
    should_stop: impl Fn() -> bool,
    mut run_batch: impl FnMut(&rayon::ThreadPool, std::ops::Range<usize>),
) -> usize {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build().expect("thread pool");
    let chunk = chunk.max(1);
    let mut start = range.start;
    while start < range.end {
        if should_stop() {
            return start;
        }
        let end = (start + chunk).min(range.end);
        run_batch(&pool, start..end);
        start = end;
    }
    range.end
}

/// Like [`run_ordered`], but each worker folds its realizations into its own accumulator
/// (`init`, `fold`) and the accumulators of a batch are merged (`merge`) before `consume_batch`
/// gets them, with the batch's range. Use it when the accumulation is order-independent (exact
/// sums, sorted value stores): nothing is serialised in index order, so the workers never wait
/// for a single-threaded fold. Returns the index of the first realization not run.
pub fn run_folded<A: Send>(
    range: std::ops::Range<usize>,
    threads: usize,
    chunk: usize,
    init: impl Fn() -> A + Sync + Send,
    fold: impl Fn(&mut A, usize) + Sync + Send,
    merge: impl Fn(&mut A, A) + Sync + Send,
    mut consume_batch: impl FnMut(A, std::ops::Range<usize>),
    should_stop: impl Fn() -> bool,
) -> usize {
    let threads = threads.max(1);
    for_each_batch(range, threads, chunk, should_stop, |pool, batch| {
        let (start, end) = (batch.start, batch.end);
        // one contiguous piece per worker (sizes differ by at most one), each folded into its own
        // accumulator; a piece is never split further, so every worker gets its share
        let n = end - start;
        let pieces: Vec<std::ops::Range<usize>> =
            (0..threads).map(|w| start + w * n / threads..start + (w + 1) * n / threads).filter(|r| !r.is_empty()).collect();
        let acc = pool.install(|| {
            pieces
                .into_par_iter()
                .with_max_len(1)
                .map(|r| {
                    let mut a = init();
                    r.for_each(|i| fold(&mut a, i));
                    a
                })
                .reduce_with(|mut a, b| {
                    merge(&mut a, b);
                    a
                })
        });
        consume_batch(acc.unwrap_or_else(&init), start..end);
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folded_sums_cover_every_index_once() {
        for threads in [1, 2, 3] {
            let mut total = 0u64;
            let mut seen = 0usize;
            let end = run_folded(
                3..1003,
                threads,
                128,
                || (0u64, 0usize),
                |a, i| {
                    a.0 += i as u64;
                    a.1 += 1;
                },
                |a, b| {
                    a.0 += b.0;
                    a.1 += b.1;
                },
                |a, r| {
                    assert_eq!(a.1, r.len());
                    total += a.0;
                    seen += a.1;
                },
                || false,
            );
            assert_eq!(end, 1003);
            assert_eq!(seen, 1000);
            assert_eq!(total, (3..1003u64).sum::<u64>());
        }
    }

    /// Every worker gets a share of an odd-sized batch (a piece of 12 of 25 items once stayed
    /// unsplit behind a minimum length of 13, leaving one core idle).
    #[test]
    fn folded_batches_use_every_worker() {
        let ids = std::sync::Mutex::new(std::collections::HashSet::new());
        run_folded(
            0..25,
            2,
            25,
            || (),
            |_, _| {
                std::thread::sleep(std::time::Duration::from_millis(2));
                ids.lock().unwrap().insert(std::thread::current().id());
            },
            |_, _| {},
            |_, _| {},
            || false,
        );
        assert_eq!(ids.lock().unwrap().len(), 2);
    }

    #[test]
    fn order_is_index_order_for_any_thread_count() {
        for threads in [1, 2, 3] {
            let mut seen = Vec::new();
            let end = run_ordered(5..105, threads, 16, |i| i * i, |i, r| seen.push((i, r)), || false);
            assert_eq!(end, 105);
            assert_eq!(seen, (5..105).map(|i| (i, i * i)).collect::<Vec<_>>());
        }
    }
}
