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
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build().expect("thread pool");
    let chunk = chunk.max(1);
    let mut start = range.start;
    while start < range.end {
        if should_stop() {
            return start;
        }
        let end = (start + chunk).min(range.end);
        let results: Vec<R> = pool.install(|| (start..end).into_par_iter().map(&model).collect());
        for (i, r) in (start..end).zip(results) {
            consume(i, r);
        }
        start = end;
    }
    range.end
}

#[cfg(test)]
mod tests {
    use super::*;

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
