//! The parallel ensemble runner.

use rayon::prelude::*;

/// Evaluates `model(i)` for `i` in `range` on a pool of `threads` workers, a chunk of `chunk`
/// consecutive indices at a time, and hands each chunk's results **in index order** to
/// `consume(pool, chunk_range, results)`. Whatever `threads` is, `consume` sees the same
/// sequence, so anything it accumulates is bit-identical; it gets the pool so that it can fold
/// the results in parallel on the same workers (`pool.install`).
///
/// The chunks are pipelined: while the calling thread hands chunk k to `consume`, the workers
/// already evaluate chunk k + 1, so no worker idles at a chunk's end waiting for the other's
/// last piece or for the fold (whose parallel work the workers pick up as they free). Only the
/// last chunk's consumption has nothing to overlap, so the range's last `threads` indices (one
/// per worker) are a chunk of their own, cut from the one before. Memory: two chunks of results.
///
/// `should_stop` is polled before each chunk is started (for interruption); a chunk started is
/// also consumed. The index of the first realization not run is returned (`range.end` if all
/// ran).
pub fn run_chunked<R: Send>(
    range: std::ops::Range<usize>,
    threads: usize,
    chunk: usize,
    model: impl Fn(usize) -> R + Sync,
    mut consume: impl FnMut(&rayon::ThreadPool, std::ops::Range<usize>, Vec<R>),
    should_stop: impl Fn() -> bool,
) -> usize {
    // if the OS refuses that many threads, one worker does it all (the same results: see above);
    // only a process that cannot start a single thread stops here
    let build = |n: usize| rayon::ThreadPoolBuilder::new().num_threads(n).build();
    let pool = build(threads.max(1)).or_else(|_| build(1)).expect("the OS refused to start even one worker thread");
    let chunk = chunk.max(1);
    let next_chunk = |start: usize| tail_cut(start..(start + chunk).min(range.end), range.end, threads.max(1));
    // one index per task: realizations differ in cost, so none waits behind a long piece
    let evaluate = |r: std::ops::Range<usize>| -> Vec<R> { pool.install(|| r.into_par_iter().with_max_len(1).map(&model).collect()) };
    if range.is_empty() || should_stop() {
        return range.start;
    }
    let mut current = next_chunk(range.start);
    let mut results = evaluate(current.clone());
    loop {
        let next = next_chunk(current.end);
        let go_on = !next.is_empty() && !should_stop();
        let mut ahead = None;
        pool.in_place_scope(|scope| {
            if go_on {
                let (ahead, next, evaluate) = (&mut ahead, next.clone(), &evaluate);
                scope.spawn(move |_| *ahead = Some(evaluate(next)));
            }
            consume(&pool, current.clone(), std::mem::take(&mut results));
        });
        match ahead {
            Some(r) => (current, results) = (next, r),
            None => return current.end,
        }
    }
}

/// The chunk `c` as run: the last chunk of a range ending at `end`, if longer than `tail`, is cut
/// in two, its last `tail` indices (one per worker) run apart. No evaluation can hide the
/// consumption of the last chunk, so it is kept as short as it can be with every worker busy;
/// the part before it is consumed while the last `tail` are evaluated.
fn tail_cut(c: std::ops::Range<usize>, end: usize, tail: usize) -> std::ops::Range<usize> {
    if c.end == end && c.len() > tail { c.start..end - tail } else { c }
}

/// `f` of each piece of `items` cut in pieces of `piece` (the last shorter), on `threads`
/// workers, the results concatenated in the items' order: the same whatever the thread count.
pub fn par_map_pieces<T: Sync, R: Send>(items: &[T], piece: usize, threads: usize, f: impl Fn(&[T]) -> Vec<R> + Sync) -> Vec<R> {
    let build = |n: usize| rayon::ThreadPoolBuilder::new().num_threads(n).build();
    match build(threads.max(1)).or_else(|_| build(1)) {
        Ok(pool) => pool.install(|| items.par_chunks(piece.max(1)).with_max_len(1).flat_map_iter(&f).collect()),
        // no thread at all: the calling thread does it
        Err(_) => items.chunks(piece.max(1)).flat_map(&f).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every worker gets work from an odd-sized chunk (a piece of 12 of 25 items once stayed
    /// unsplit behind a minimum length of 13, leaving one core idle).
    #[test]
    fn chunks_use_every_worker() {
        let ids = std::sync::Mutex::new(std::collections::HashSet::new());
        run_chunked(
            0..25,
            2,
            25,
            |_| {
                std::thread::sleep(std::time::Duration::from_millis(2));
                ids.lock().unwrap().insert(std::thread::current().id());
            },
            |_, _, _| {},
            || false,
        );
        assert_eq!(ids.lock().unwrap().len(), 2);
    }

    #[test]
    fn order_is_index_order_for_any_thread_count() {
        let stopped = run_chunked(0..100, 2, 10, |i| i, |_, _, _| {}, || true);
        assert_eq!(stopped, 0);
        for threads in [1, 2, 3] {
            let mut seen = Vec::new();
            let end = run_chunked(5..105, threads, 16, |i| i * i, |_, r, out| seen.extend(r.zip(out)), || false);
            assert_eq!(end, 105);
            assert_eq!(seen, (5..105).map(|i| (i, i * i)).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_stop_returns_the_first_index_not_consumed() {
        assert_eq!(run_chunked(7..7, 2, 4, |i| i, |_, _, _| panic!("nothing to consume"), || false), 7);
        // the stop is asked for at the k-th poll: chunks started before it are all consumed, in
        // order, none after it, and the index returned is where the consumed ones end
        for polls_before_stop in 1..6 {
            for threads in [1, 2] {
                let polls = std::sync::atomic::AtomicUsize::new(0);
                let stop = || polls.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1 > polls_before_stop;
                let mut consumed = Vec::new();
                let end = run_chunked(3..40, threads, 10, |i| i + 1, |_, r, out| consumed.push((r, out)), stop);
                // chunks of 10 from 3, the last (33..40) cut before its last `threads` indices
                let bounds = [3, 13, 23, 33, 40 - threads, 40];
                let chunks = polls_before_stop.min(5);
                assert_eq!(end, bounds[chunks], "stop at poll {polls_before_stop}, {threads} threads");
                assert_eq!(consumed.len(), chunks);
                for (k, (r, out)) in consumed.iter().enumerate() {
                    assert_eq!(*r, bounds[k]..bounds[k + 1]);
                    assert_eq!(*out, r.clone().map(|i| i + 1).collect::<Vec<_>>());
                }
            }
        }
    }
}
