//! A mergeable quantile sketch whose every compaction is fixed by the realization **index**,
//! so the sketch of a study is the same bits whatever the thread count, the order in which
//! pieces are folded, and however the study is cut into shards and merged back.
//!
//! **How.** A compactor hierarchy in the manner of KLL (Karnin, Lang & Liberty, "Optimal
//! quantile approximation in streams", FOCS 2016): level `h` holds items of weight `2^h`, and a
//! full level is sorted and halved (every other item kept, weight doubled). Here, unlike KLL, a
//! level compacts when an index **span** is complete, not when a buffer is full: level `h` has
//! capacity `c_h` and its spans are the aligned index ranges `[s S_h, (s+1) S_h)` with
//! `S_h = c_h 2^h`. Capacities are powers of two that at most double from one level to the next,
//! so `S_{h+1} / S_h` is 2 or 4 and spans nest. Whether a span's realizations arrive in one run
//! or in pieces from several shards, it is compacted once, when all of them are in, from the
//! multiset of its items (sorted first), with an offset (keep the odd or the even items) drawn
//! from a hash of `(h, s)`: the result depends on nothing else. The levels are fixed from the
//! study's size (the *horizon*, its total number of realizations) and the size parameter `k`:
//! the top compacting level has capacity `k`, each level below half the one above (at least
//! [`MIN_CAPACITY`]), and the top level, which never compacts, takes the rest (at most `2k` items).
//!
//! **Error.** A compaction at level `h` moves the weighted rank of any value by 0 or `±2^h`,
//! with a sign given by the offset, which behaves as a fair coin. The rank error of a query is
//! then a sum of independent terms of variance at most `4^h` per compaction, and
//! [`Schedule::rank_error`] states its 99% bound (2.576 standard deviations) as a fraction of
//! the count: with the default `k = 256`, 0.45% of `n` at `n = 10^3`, 0.9% at `10^4`, 1.5% at
//! `10^5` and `10^6`. Horizons up to `2k` keep every value (no compaction: the quantiles are exact). Items
//! are stored as `f32` (relative precision 6e-8 of the value), far below that rank error, in
//! the integer form of their total order, and spans of up to 1 024 items (every span of the
//! default `k`) are sorted by a sorting network, over whole rows of cells up to 32 items and in
//! tiles of 16 cells beyond, eight cells to an AVX2 instruction where the CPU has it.
//! Memory: [`Schedule::items_per_cell`] items of 4 bytes per cell, e.g. 904 at `10^5` (3.6 KB).
//! A shard whose first index is not on a span boundary holds up to twice that (the partial
//! spans at both of its ends, completed when shards are merged).

use crate::UqError;
use crate::codec::{Reader, Writer};

/// Smallest capacity of a level.
pub const MIN_CAPACITY: usize = 8;
/// Largest size parameter `k` accepted (far beyond any useful accuracy).
pub const MAX_K: usize = 1 << 12;
/// Largest horizon (realizations of a study) a schedule is built for.
pub const MAX_HORIZON: u64 = 1 << 48;

/// A decoded size parameter `k`, checked to be a power of two in `MIN_CAPACITY..=MAX_K`.
pub(crate) fn checked_k(k: u64) -> Result<usize, UqError> {
    if (MIN_CAPACITY as u64..=MAX_K as u64).contains(&k) && k.is_power_of_two() {
        Ok(k as usize)
    } else {
        Err(UqError::Corrupt(format!("sketch size parameter k = {k} (a power of two in {MIN_CAPACITY}..={MAX_K})")))
    }
}

/// The levels of a sketch: capacities and spans, fixed by `k` and the horizon.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Schedule {
    k: usize,
    horizon: u64,
    /// Capacity of each compacting level `0..H` (items per cell).
    caps: Vec<usize>,
    /// Realizations per span of each compacting level: `caps[h] << h`.
    spans: Vec<u64>,
}

impl Schedule {
    /// The schedule for a study of `horizon` realizations and size parameter `k` (rounded down
    /// to a power of two and clamped to `MIN_CAPACITY..=MAX_K`; `horizon` clamped to `1..=MAX_HORIZON`).
    pub fn new(k: usize, horizon: u64) -> Schedule {
        let k = prev_power_of_two(k.clamp(MIN_CAPACITY, MAX_K));
        let horizon = horizon.clamp(1, MAX_HORIZON);
        let mut levels = 0usize;
        loop {
            let s = Self::with_levels(k, horizon, levels);
            if s.top_capacity() <= 2 * k as u64 {
                return s;
            }
            levels += 1;
        }
    }

    fn with_levels(k: usize, horizon: u64, levels: usize) -> Schedule {
        // level levels-1 has capacity k, each one below half of it, never below MIN_CAPACITY
        let caps: Vec<usize> = (0..levels).map(|h| (k >> (levels - 1 - h).min(63)).max(MIN_CAPACITY)).collect();
        let spans = caps.iter().enumerate().map(|(h, &c)| (c as u64) << h).collect();
        Schedule { k, horizon, caps, spans }
    }

    /// The size parameter.
    pub fn k(&self) -> usize {
        self.k
    }
    /// The horizon (total realizations) the schedule is built for.
    pub fn horizon(&self) -> u64 {
        self.horizon
    }
    /// Levels, the top (non-compacting) one included.
    pub fn levels(&self) -> usize {
        self.caps.len() + 1
    }
    fn top(&self) -> usize {
        self.caps.len()
    }

    /// Most items the top level can receive over the horizon.
    fn top_capacity(&self) -> u64 {
        match self.caps.last() {
            None => self.horizon,
            Some(&c) => (self.horizon / self.spans[self.top() - 1]) * (c as u64 / 2),
        }
    }

    /// Capacity of level `h` (items per cell).
    fn capacity(&self, h: usize) -> u64 {
        if h < self.top() { self.caps[h] as u64 } else { self.top_capacity() }
    }

    /// Largest number of items a cell holds (one run from index 0).
    pub fn items_per_cell(&self) -> usize {
        self.caps.iter().sum::<usize>() + self.top_capacity() as usize
    }

    /// The index range of span `s` of level `h` (the top level has one span, the whole horizon).
    fn span_range(&self, h: usize, s: u64) -> (u64, u64) {
        if h < self.top() {
            let w = self.spans[h];
            (s * w, (s + 1) * w)
        } else {
            (0, self.horizon)
        }
    }

    /// The span of level `h` holding realization `i`.
    fn span_of(&self, h: usize, i: u64) -> u64 {
        if h < self.top() { i / self.spans[h] } else { 0 }
    }

    /// Number of spans of level `h` that can exist over the horizon.
    fn spans_at(&self, h: usize) -> u64 {
        if h < self.top() { self.horizon.div_ceil(self.spans[h]) } else { 1 }
    }

    /// 99% bound on the normalised rank error of a quantile after `n` realizations from index
    /// 0: `2.576 sqrt(sum_h m_h 4^h) / n`, `m_h = floor(n / S_h)` compactions at level `h`
    /// (each moving a rank by 0 or `±2^h` with a fair-coin sign). Zero while nothing compacts.
    pub fn rank_error(&self, n: u64) -> f64 {
        if n == 0 {
            return 0.0;
        }
        let var: f64 = self.spans.iter().enumerate().map(|(h, &s)| (n / s) as f64 * 4f64.powi(h as i32)).sum();
        2.576 * var.sqrt() / n as f64
    }

    /// The offset (0: keep items 0, 2, 4...; 1: keep 1, 3, 5...) of the compaction of span `s`
    /// of level `h`: one bit of a SplitMix64 hash, the same in every run and shard.
    fn offset(h: usize, s: u64) -> usize {
        let mut z = s ^ ((h as u64) << 56) ^ 0x9e37_79b9_7f4a_7c15;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) & 1) as usize
    }
}

fn prev_power_of_two(x: usize) -> usize {
    if x.is_power_of_two() { x } else { x.next_power_of_two() >> 1 }
}

/// The items of one span of one level for a group of cells, item-major: item `j` of cell `c`
/// at `items[j * width + c]`, as [`key`]s. Every cell of the group holds the same number of
/// items (a realization enters all of them or none).
#[derive(Clone, Debug, PartialEq)]
struct OpenSpan {
    span: u64,
    count: usize,
    items: Vec<u32>,
}

/// An `f32` as an unsigned integer in the same order as `f32::total_cmp` (sign bit flipped for
/// positives, all bits for negatives), so that sorting and comparing are integer operations.
#[inline]
fn key(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 1 { !b } else { b | 0x8000_0000 }
}

/// The `f32` of a [`key`].
#[inline]
fn value(k: u32) -> f32 {
    f32::from_bits(if k >> 31 == 1 { k & 0x7fff_ffff } else { !k })
}

/// The compare-exchange pairs of Batcher's odd-even merge sort on `n` (a power of two) items:
/// applying them in order sorts any input (Knuth, TAOCP vol. 3, 5.3.4).
fn batcher_pairs(n: usize) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    let mut p = 1;
    while p < n {
        let mut k = p;
        while k >= 1 {
            let mut j = k % p;
            while j + k < n {
                for i in 0..k.min(n - j - k) {
                    if (i + j) / (2 * p) == (i + j + k) / (2 * p) {
                        pairs.push((i + j, i + j + k));
                    }
                }
                j += 2 * k;
            }
            k /= 2;
        }
        p *= 2;
    }
    pairs
}

/// Largest span count sorted by a network over whole rows (beyond it, in tiles of [`TILE`]
/// cells).
const NETWORK_MAX: usize = 32;

/// Largest span count sorted by a network at all (beyond it, cell by cell by `sort_unstable`).
/// Counts are powers of two (a complete span holds its level's capacity); up to 1 024 the
/// network's `n log^2 n` compare-exchanges, eight cells to an AVX2 instruction and none of them
/// a branch, cost less than sorting each cell: 4 ns against 13 ns per item at 256 on the
/// machine of docs/performance.md.
const TILE_NETWORK_MAX: usize = 1024;

/// Sorts each cell's items in place by applying the network `pairs` to whole rows (`items`
/// holds one row of `width` cells per item): branch-free, every cell at once. Compiled for AVX2
/// as well (eight cells per `vpminud`/`vpmaxud`), chosen at run time; a sort has one result, so
/// the bits are the same either way.
fn sort_rows(items: &mut [u32], width: usize, pairs: &[(usize, usize)]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        #[allow(unsafe_code)]
        return unsafe { sort_rows_avx2(items, width, pairs) };
    }
    sort_rows_any(items, width, pairs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sort_rows_avx2(items: &mut [u32], width: usize, pairs: &[(usize, usize)]) {
    sort_rows_any(items, width, pairs)
}

#[inline(always)]
fn sort_rows_any(items: &mut [u32], width: usize, pairs: &[(usize, usize)]) {
    if width == TILE {
        // a tile: rows of a known length, two vectors each
        for &(a, b) in pairs {
            let (head, tail) = items.split_at_mut(b * TILE);
            let ra: &mut [u32; TILE] = (&mut head[a * TILE..(a + 1) * TILE]).try_into().expect("a row of the tile");
            let rb: &mut [u32; TILE] = (&mut tail[..TILE]).try_into().expect("a row of the tile");
            compare_exchange(ra, rb);
        }
    } else {
        for &(a, b) in pairs {
            let (head, tail) = items.split_at_mut(b * width);
            compare_exchange(&mut head[a * width..(a + 1) * width], &mut tail[..width]);
        }
    }
}

/// Cell by cell, the lesser item into `ra` and the greater into `rb`.
#[inline(always)]
fn compare_exchange(ra: &mut [u32], rb: &mut [u32]) {
    for (x, y) in ra.iter_mut().zip(rb.iter_mut()) {
        let (lo, hi) = ((*x).min(*y), (*x).max(*y));
        *x = lo;
        *y = hi;
    }
}

/// Items a compaction of `count` items keeps: every other one from `offset` (0 or 1).
fn kept_of(count: usize, offset: usize) -> usize {
    (count + 1 - offset.min(count)) / 2
}

/// The compaction of one span: sorts each cell's `count` items of `items` (one row of `width`
/// cells per item) and appends every other item from `offset` (0 or 1), as rows of `width`, to
/// `out`. Powers of two up to [`TILE_NETWORK_MAX`] are sorted by a network (whole rows up to
/// [`NETWORK_MAX`], tiles of [`TILE`] cells beyond), any other count cell by cell.
fn halve_into(items: &mut [u32], count: usize, width: usize, offset: usize, out: &mut Vec<u32>) {
    let base = out.len();
    let kept = kept_of(count, offset);
    if count.is_power_of_two() && count <= NETWORK_MAX {
        // sorted in place, row-wise; the kept items are whole rows
        sort_rows(items, width, &batcher_pairs(count));
        for row in items.chunks_exact(width).skip(offset).step_by(2) {
            out.extend_from_slice(row);
        }
    } else if count.is_power_of_two() && count <= TILE_NETWORK_MAX {
        // TILE cells at a time gathered into a tile (in L1), sorted row-wise there
        out.resize(base + kept * width, 0);
        let pairs = batcher_pairs(count);
        let mut tile = vec![0u32; count * TILE];
        for c0 in (0..width).step_by(TILE) {
            let g = TILE.min(width - c0);
            // in a last, narrower tile the columns from g on hold the previous tile's
            // items: sorted with the rest (each column on its own) and not copied back
            for (t, row) in tile.chunks_exact_mut(TILE).zip(items.chunks_exact(width)) {
                t[..g].copy_from_slice(&row[c0..c0 + g]);
            }
            sort_rows(&mut tile, TILE, &pairs);
            for (m, t) in tile.chunks_exact(TILE).skip(offset).step_by(2).enumerate() {
                out[base + m * width + c0..][..g].copy_from_slice(&t[..g]);
            }
        }
    } else {
        out.resize(base + kept * width, 0);
        let mut column = vec![0u32; count * GATHER];
        for c0 in (0..width).step_by(GATHER) {
            let g = GATHER.min(width - c0);
            for j in 0..count {
                let row = &items[j * width + c0..j * width + c0 + g];
                for (d, &x) in row.iter().enumerate() {
                    column[d * count + j] = x;
                }
            }
            for d in 0..g {
                let col = &mut column[d * count..(d + 1) * count];
                col.sort_unstable();
                for (j, &x) in col.iter().skip(offset).step_by(2).enumerate() {
                    out[base + j * width + c0 + d] = x;
                }
            }
        }
    }
}

/// The sketches of a group of `width` cells: per level, the spans not yet complete.
#[derive(Clone, Debug, PartialEq)]
pub struct SketchGroup {
    width: usize,
    levels: Vec<Vec<OpenSpan>>,
}

/// Cells gathered together when a level is sorted (one cache line of `f32` per item row).
const GATHER: usize = 16;

/// Cells of a tile sorted by a network (two AVX2 vectors per item row; 32 measured no faster).
const TILE: usize = 16;

impl SketchGroup {
    /// Empty sketches of `width` cells.
    pub fn new(width: usize, schedule: &Schedule) -> Self {
        SketchGroup { width, levels: vec![Vec::new(); schedule.levels()] }
    }

    fn span_mut(&mut self, h: usize, s: u64) -> &mut OpenSpan {
        let level = &mut self.levels[h];
        let at = match level.iter().position(|o| o.span == s) {
            Some(at) => at,
            None => {
                level.push(OpenSpan { span: s, count: 0, items: Vec::new() });
                level.sort_by_key(|o| o.span);
                level.iter().position(|o| o.span == s).expect("just added")
            }
        };
        &mut level[at]
    }

    /// Adds realization `i`'s values (`values[c]` for cell `c` of the group).
    pub fn insert(&mut self, schedule: &Schedule, i: u64, values: &[f64]) {
        debug_assert_eq!(values.len(), self.width);
        let o = self.span_mut(0, schedule.span_of(0, i));
        o.items.extend(values.iter().map(|&x| key(x as f32)));
        o.count += 1;
    }

    /// Compacts every open span that `[lo, hi)` now covers entirely, level by level upwards.
    pub fn settle(&mut self, schedule: &Schedule, lo: u64, hi: u64) {
        for h in 0..schedule.top() {
            let mut k = 0;
            while k < self.levels[h].len() {
                let (a, b) = schedule.span_range(h, self.levels[h][k].span);
                if lo <= a && b <= hi {
                    let done = self.levels[h].remove(k);
                    self.compact(schedule, h, done);
                } else {
                    k += 1;
                }
            }
        }
    }

    /// Sorts each cell's items of a complete span of level `h`, keeps every other one (from the
    /// span's offset) and adds them to the parent span of level `h + 1`.
    fn compact(&mut self, schedule: &Schedule, h: usize, mut done: OpenSpan) {
        let offset = Schedule::offset(h, done.span);
        let kept = kept_of(done.count, offset);
        if kept == 0 {
            return;
        }
        let (a, _) = schedule.span_range(h, done.span);
        let width = self.width;
        let parent = self.span_mut(h + 1, schedule.span_of(h + 1, a));
        halve_into(&mut done.items, done.count, width, offset, &mut parent.items);
        parent.count += kept;
    }

    /// Adds the items of `other` (the same cells, the realizations right after this group's),
    /// then compacts what `[lo, hi)`, the union's range, covers entirely.
    pub fn absorb(&mut self, schedule: &Schedule, other: SketchGroup, lo: u64, hi: u64) {
        for (h, spans) in other.levels.into_iter().enumerate() {
            for o in spans {
                let mine = self.span_mut(h, o.span);
                mine.items.extend_from_slice(&o.items);
                mine.count += o.count;
            }
        }
        self.settle(schedule, lo, hi);
    }

    /// Every item of cell `c` as a [`Weighted`] item, for `ps` quantiles.
    fn items_of(&self, c: usize, out: &mut Vec<Weighted>) {
        out.clear();
        for (h, spans) in self.levels.iter().enumerate() {
            for o in spans {
                out.extend((0..o.count).map(|j| Weighted::new(o.items[j * self.width + c], h)));
            }
        }
    }

    /// Quantiles `ps` of cell `c`: numpy's linear rule ("type 7") on the multiset in which each
    /// item is repeated as many times as its weight (so, before any compaction, exactly numpy's).
    pub fn quantiles(&self, c: usize, ps: &[f64], scratch: &mut Vec<Weighted>) -> Vec<f64> {
        self.items_of(c, scratch);
        // by key, then level: one integer comparison (40% faster than sorting pairs)
        scratch.sort_unstable();
        let total: u64 = scratch.iter().map(|w| w.weight()).sum();
        ps.iter()
            .map(|&p| {
                if total == 0 {
                    return f64::NAN;
                }
                let pos = (total - 1) as f64 * p.clamp(0.0, 1.0);
                let lo = pos.floor() as u64;
                let (a, b) = (value_at_rank(scratch, lo), value_at_rank(scratch, (lo + 1).min(total - 1)));
                a + (pos - lo as f64) * (b - a)
            })
            .collect()
    }

    /// Serialises the group (bit-exact round trip with [`SketchGroup::decode`]).
    pub fn encode(&self, w: &mut Writer) {
        for spans in &self.levels {
            w.u64(spans.len() as u64);
            for o in spans {
                w.u64(o.span);
                w.u64(o.count as u64);
                o.items.iter().for_each(|&k| w.f32(value(k)));
            }
        }
    }

    /// Reads a group of `width` cells written by [`SketchGroup::encode`], checking every span
    /// against the schedule (index in range, at most two per level, count within capacity).
    pub fn decode(r: &mut Reader, width: usize, schedule: &Schedule) -> Result<Self, UqError> {
        let mut g = SketchGroup::new(width, schedule);
        for h in 0..schedule.levels() {
            let n = r.u64()?;
            if n > 2 {
                return Err(UqError::Corrupt(format!("{n} open spans at sketch level {h} (at most 2)")));
            }
            for _ in 0..n {
                let span = r.u64()?;
                let count = r.u64()?;
                if span >= schedule.spans_at(h) || count == 0 || count > schedule.capacity(h) {
                    return Err(UqError::Corrupt(format!(
                        "sketch level {h}: span {span} with {count} items (spans 0..{}, 1..={} items)",
                        schedule.spans_at(h),
                        schedule.capacity(h)
                    )));
                }
                if g.levels[h].iter().any(|o| o.span == span) {
                    return Err(UqError::Corrupt(format!("sketch level {h}: span {span} twice")));
                }
                let len = (count as usize).checked_mul(width).filter(|&l| l.saturating_mul(4) <= r.remaining());
                let len =
                    len.ok_or_else(|| UqError::Corrupt(format!("sketch level {h}: {count} items of {width} cells exceed the data")))?;
                let items = (0..len).map(|_| r.f32().map(key)).collect::<Result<Vec<_>, _>>()?;
                g.levels[h].push(OpenSpan { span, count: count as usize, items });
            }
            g.levels[h].sort_by_key(|o| o.span);
        }
        Ok(g)
    }
}

/// An item of a quantile query: its order key (the `f32` as an integer in `total_cmp` order) in
/// the high bits, its level `h` (weight `2^h`) in the low 8, so that sorting the integers sorts
/// by value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Weighted(u64);

impl Weighted {
    fn new(key: u32, level: usize) -> Self {
        debug_assert!(level < 256);
        Weighted(((key as u64) << 8) | level as u64)
    }
    fn key(self) -> u32 {
        (self.0 >> 8) as u32
    }
    fn weight(self) -> u64 {
        1u64 << (self.0 & 0xff)
    }
}

/// The value at 0-based rank `r` of the weighted multiset (`sorted` by value).
fn value_at_rank(sorted: &[Weighted], r: u64) -> f64 {
    let mut cum = 0u64;
    for w in sorted {
        cum += w.weight();
        if cum > r {
            return value(w.key()) as f64;
        }
    }
    sorted.last().map_or(f64::NAN, |w| value(w.key()) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Keys order as `f32::total_cmp` and map back to the same bits; the network sorts every
    /// 0/1 input of 2..=16 items (so, by the 0-1 principle, every input) and random ones of 32.
    #[test]
    fn keys_and_networks_sort() {
        let xs = [f32::NEG_INFINITY, -3.5, -1e-30, -0.0, 0.0, 1e-40, 2.0, f32::MAX, f32::INFINITY];
        for w in xs.windows(2) {
            assert!(key(w[0]) < key(w[1]));
        }
        assert!(xs.iter().all(|&x| value(key(x)).to_bits() == x.to_bits()));
        for n in [2usize, 4, 8, 16] {
            let pairs = batcher_pairs(n);
            for bits in 0u32..(1 << n) {
                let mut v: Vec<u32> = (0..n).map(|i| (bits >> i) & 1).collect();
                for &(a, b) in &pairs {
                    if v[a] > v[b] {
                        v.swap(a, b);
                    }
                }
                assert!(v.windows(2).all(|w| w[0] <= w[1]), "n {n} input {bits:b}");
            }
        }
        let mut x = 12345u32;
        let width = 3;
        let mut rows: Vec<u32> = (0..32 * width)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                x
            })
            .collect();
        let mut expect: Vec<Vec<u32>> = (0..width).map(|c| (0..32).map(|j| rows[j * width + c]).collect()).collect();
        expect.iter_mut().for_each(|e| e.sort());
        let mut portable = rows.clone();
        sort_rows(&mut rows, width, &batcher_pairs(32));
        // the build's baseline code (what a CPU without AVX2 runs) sorts alike
        sort_rows_any(&mut portable, width, &batcher_pairs(32));
        assert_eq!(portable, rows);
        for (c, e) in expect.iter().enumerate() {
            assert_eq!(&(0..32).map(|j| rows[j * width + c]).collect::<Vec<_>>(), e);
        }
    }

    /// A compaction keeps every other item of each cell's sorted items, whichever way it sorts
    /// (network on whole rows, network in tiles with a narrower last tile, or cell by cell):
    /// against `sort` column by column, for widths around the tile's and counts from 1 to 2 048.
    #[test]
    fn halving_keeps_every_other_sorted_item() {
        let mut x = 0x2545_f491u32;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            // few distinct high bits, as the keys of values of one magnitude
            x % 5000 + 0x8000_0000
        };
        for width in [1usize, 15, 16, 37] {
            for count in [1usize, 2, 8, 32, 48, 64, 100, 256, 1024, 2048] {
                let items: Vec<u32> = (0..count * width).map(|_| next()).collect();
                for offset in [0usize, 1] {
                    let mut out = vec![7u32; 3 * width]; // rows already in the parent stay
                    halve_into(&mut items.clone(), count, width, offset, &mut out);
                    let kept = kept_of(count, offset);
                    assert_eq!(out.len(), (3 + kept) * width, "width {width} count {count}");
                    assert!(out[..3 * width].iter().all(|&v| v == 7));
                    for c in 0..width {
                        let mut col: Vec<u32> = (0..count).map(|j| items[j * width + c]).collect();
                        col.sort();
                        let expect: Vec<u32> = col.into_iter().skip(offset).step_by(2).collect();
                        let got: Vec<u32> = (0..kept).map(|m| out[(3 + m) * width + c]).collect();
                        assert_eq!(got, expect, "width {width} count {count} offset {offset} cell {c}");
                    }
                }
            }
        }
    }

    /// Spans nest (each divides the next), capacities are powers of two, and the top level
    /// never receives more than `2k` items, for horizons from 1 to 10^7.
    #[test]
    fn schedules_nest() {
        for k in [8usize, 64, 256, 1000] {
            for horizon in [1u64, 7, 512, 513, 1000, 4096, 10_000, 100_000, 10_000_000] {
                let s = Schedule::new(k, horizon);
                assert!(s.k().is_power_of_two() && s.k() <= k.max(8));
                assert!(s.top_capacity() <= 2 * s.k() as u64, "k {k} horizon {horizon}");
                for h in 1..s.caps.len() {
                    assert!(s.caps[h] == s.caps[h - 1] || s.caps[h] == 2 * s.caps[h - 1]);
                    assert_eq!(s.spans[h] % s.spans[h - 1], 0);
                }
                assert!(s.caps.iter().all(|c| c.is_power_of_two() && *c >= MIN_CAPACITY));
            }
        }
        // the stated memory and error of the default
        let s = Schedule::new(256, 100_000);
        assert_eq!(s.items_per_cell(), 904);
        assert!((s.rank_error(100_000) - 0.015).abs() < 0.001, "{}", s.rank_error(100_000));
    }

    fn sketch_of(schedule: &Schedule, values: &[f64], pieces: &[std::ops::Range<usize>]) -> SketchGroup {
        let mut whole: Option<(SketchGroup, u64, u64)> = None;
        for r in pieces {
            let mut g = SketchGroup::new(1, schedule);
            for i in r.clone() {
                g.insert(schedule, i as u64, &values[i..i + 1]);
                g.settle(schedule, r.start as u64, i as u64 + 1);
            }
            whole = Some(match whole {
                None => (g, r.start as u64, r.end as u64),
                Some((mut w, lo, _)) => {
                    w.absorb(schedule, g, lo, r.end as u64);
                    (w, lo, r.end as u64)
                }
            });
        }
        whole.expect("pieces").0
    }

    /// True rank of `q` in `values` as a fraction: the midpoint of the ranks of values equal to it.
    fn rank(values: &[f64], q: f64) -> f64 {
        let below = values.iter().filter(|&&x| (x as f32 as f64) < q).count();
        let equal = values.iter().filter(|&&x| (x as f32 as f64) == q).count();
        (below as f64 + 0.5 * equal as f64) / values.len() as f64
    }

    /// Against exact ranks: shuffled, sorted, reversed and heavy-tailed streams of 10^5 values;
    /// the error stays within the stated 99% bound, and cutting the stream into uneven pieces
    /// (as shards) gives the same sketch bit for bit.
    #[test]
    fn rank_error_within_statement_and_pieces_change_nothing() {
        let n = 100_000usize;
        let s = Schedule::new(256, n as u64);
        let bound = s.rank_error(n as u64);
        let streams: Vec<(&str, Vec<f64>)> = vec![
            ("shuffled", (0..n).map(|i| ((i * 48271) % n) as f64).collect()),
            ("sorted", (0..n).map(|i| i as f64).collect()),
            ("reversed", (0..n).map(|i| (n - i) as f64).collect()),
            ("cauchy-like", (0..n).map(|i| (std::f64::consts::PI * (((i * 7919) % n) as f64 + 0.5) / n as f64 - 1.5).tan()).collect()),
        ];
        for (name, vals) in &streams {
            let one = sketch_of(&s, vals, std::slice::from_ref(&(0..n)));
            let cut = sketch_of(&s, vals, &[0..1, 1..33_333, 33_333..33_339, 33_339..77_777, 77_777..n]);
            let mut scratch = Vec::new();
            let ps = [0.001, 0.025, 0.1, 0.5, 0.9, 0.975, 0.999];
            let q1 = one.quantiles(0, &ps, &mut scratch);
            assert_eq!(q1, cut.quantiles(0, &ps, &mut scratch), "{name}");
            for (p, q) in ps.iter().zip(q1) {
                let r = rank(vals, q);
                assert!((r - p).abs() <= bound, "{name} p {p}: rank {r} (bound {bound})");
            }
        }
    }

    /// Before anything compacts (horizon <= 2k) the sketch's quantiles are numpy's linear ones.
    #[test]
    fn small_horizon_is_exact() {
        let s = Schedule::new(256, 100);
        assert_eq!(s.levels(), 1);
        let vals: Vec<f64> = (0..100).map(|i| ((i * 37) % 100) as f64 * 0.25).collect();
        let g = sketch_of(&s, &vals, &[0..40, 40..100]);
        let mut sorted = vals.clone();
        sorted.sort_by(f64::total_cmp);
        let q = g.quantiles(0, &[0.025, 0.5, 0.975], &mut Vec::new());
        for (p, q) in [0.025, 0.5, 0.975].iter().zip(q) {
            assert_eq!(q, crate::stats::quantile_sorted(&sorted, *p));
        }
    }
}
