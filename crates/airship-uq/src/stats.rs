//! Mergeable statistics.
//!
//! Sums are **exact**: every value is rounded once to a fixed-point grid of 2^-96 and
//! added to a 256-bit integer ([`ExactSum`]), so count, mean, variance, min and max do
//! not depend on the order in which realizations arrive, on the thread count, or on how
//! a study is split into shards and merged: the bits are the same. The only rounding is
//! the per-value quantisation (below 1.3e-29 absolute) and the final conversion, plus, for
//! the variance, the rounding of each square `x*x` to `f64` before it is summed: when the
//! realizations agree to a fraction `r` of their mean, that leaves the standard deviation
//! about `1e-16 / r^2` relative accurate (e.g. 1e-4 at `r = 1e-6`; summing the squares' rounding
//! errors exactly too was measured at 12% of the study's time and left out).
//! Values must satisfy `|x| < 2^50` (about 1.1e15) so that their squares fit; larger or
//! non-finite values are refused (the caller marks that realization as failed).
//!
//! Quantiles are exact (all values kept, sorted on demand) in [`QuantileMode::Exact`];
//! beyond a memory budget [`QuantileMode::Sketch`] keeps a sketch per cell whose compactions
//! are fixed by the realization index ([`crate::sketch`], where its rank error is stated), so
//! it too is the same bits for any thread count and any cut into shards.

use crate::UqError;
use crate::sketch::{Schedule, SketchGroup};
use rayon::prelude::*;

/// Largest magnitude accepted by [`Moments::push`].
pub const MAX_ABS_VALUE: f64 = 1_125_899_906_842_624.0; // 2^50

/// A signed 256-bit fixed-point accumulator with quantum 2^-96 (two's complement, 4 limbs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExactSum {
    limbs: [u64; 4],
}

const FRAC_BITS: i32 = 96;

impl ExactSum {
    /// Adds `x` (rounded to a multiple of 2^-96, ties away from zero) if it is finite and
    /// `|x| < 2^100`; returns false and changes nothing otherwise.
    pub fn add(&mut self, x: f64) -> bool {
        let ok = x.is_finite() && x.abs() < 2f64.powi(100);
        if ok {
            self.add_unchecked(x);
        }
        ok
    }

    /// [`ExactSum::add`] for a value the caller has checked: finite, `|x| < 2^100` (else the
    /// sum's limbs are indexed out of range).
    #[inline]
    pub(crate) fn add_unchecked(&mut self, x: f64) {
        if x == 0.0 {
            return;
        }
        let bits = x.to_bits();
        let neg = bits >> 63 == 1;
        let exp = ((bits >> 52) & 0x7ff) as i32;
        let frac = bits & ((1u64 << 52) - 1);
        let (m, e) = if exp == 0 { (frac, -1074) } else { (frac | (1u64 << 52), exp - 1075) };
        let shift = e + FRAC_BITS;
        // the magnitude occupies two adjacent limbs `li`, `li + 1` (|x| < 2^100 keeps them in range)
        let (li, lo, hi) = if shift >= 0 {
            let (li, b) = ((shift / 64) as usize, (shift % 64) as u32);
            let wide = (m as u128) << b;
            (li, wide as u64, (wide >> 64) as u64)
        } else {
            let s = (-shift) as u32;
            if s >= 54 {
                return; // below half a quantum: rounds to zero
            }
            (0, (m + (1u64 << (s - 1))) >> s, 0)
        };
        if neg { self.sub_at(li, lo, hi) } else { self.add_at(li, lo, hi) }
    }

    /// Adds `lo + 2^64 hi` at limb `li` (modulo 2^256), carrying only as far as needed.
    #[inline]
    fn add_at(&mut self, li: usize, lo: u64, hi: u64) {
        let (s, c) = self.limbs[li].overflowing_add(lo);
        self.limbs[li] = s;
        let mut carry = c;
        let mut j = li + 1;
        if j < 4 {
            let (s1, c1) = self.limbs[j].overflowing_add(hi);
            let (s2, c2) = s1.overflowing_add(carry as u64);
            self.limbs[j] = s2;
            carry = c1 || c2;
            j += 1;
        }
        while carry && j < 4 {
            let (s, c) = self.limbs[j].overflowing_add(1);
            self.limbs[j] = s;
            carry = c;
            j += 1;
        }
    }

    /// Subtracts `lo + 2^64 hi` at limb `li` (modulo 2^256), borrowing only as far as needed.
    #[inline]
    fn sub_at(&mut self, li: usize, lo: u64, hi: u64) {
        let (s, b) = self.limbs[li].overflowing_sub(lo);
        self.limbs[li] = s;
        let mut borrow = b;
        let mut j = li + 1;
        if j < 4 {
            let (s1, b1) = self.limbs[j].overflowing_sub(hi);
            let (s2, b2) = s1.overflowing_sub(borrow as u64);
            self.limbs[j] = s2;
            borrow = b1 || b2;
            j += 1;
        }
        while borrow && j < 4 {
            let (s, b) = self.limbs[j].overflowing_sub(1);
            self.limbs[j] = s;
            borrow = b;
            j += 1;
        }
    }

    #[inline]
    fn add_mag(&mut self, m: &[u64; 4]) {
        let mut carry = false;
        for (l, &v) in self.limbs.iter_mut().zip(m) {
            let (s1, c1) = l.overflowing_add(v);
            let (s2, c2) = s1.overflowing_add(carry as u64);
            *l = s2;
            carry = c1 || c2;
        }
    }

    /// Full-width subtraction (the reference the limb-local [`ExactSum::add`] is tested against).
    #[cfg(test)]
    fn sub_mag(&mut self, m: &[u64; 4]) {
        let mut borrow = false;
        for (l, &v) in self.limbs.iter_mut().zip(m) {
            let (s1, b1) = l.overflowing_sub(v);
            let (s2, b2) = s1.overflowing_sub(borrow as u64);
            *l = s2;
            borrow = b1 || b2;
        }
    }

    /// Adds another accumulator exactly.
    #[inline]
    pub fn merge(&mut self, other: &ExactSum) {
        self.add_mag(&other.limbs);
    }

    /// Adds `q` quanta (2^-96 each), exactly.
    #[inline]
    fn add_quanta(&mut self, q: i128) {
        let ext = if q < 0 { u64::MAX } else { 0 };
        self.add_mag(&[q as u64, (q >> 64) as u64, ext, ext]);
    }

    fn negated(&self) -> [u64; 4] {
        let mut out = [0u64; 4];
        let mut carry = true;
        for (o, &l) in out.iter_mut().zip(&self.limbs) {
            let (s, c) = (!l).overflowing_add(carry as u64);
            *o = s;
            carry = c;
        }
        out
    }

    /// The sum as a double-double `(hi, lo)`, `hi + lo` within ~2^-100 relative of the exact value.
    pub fn to_f64_pair(&self) -> (f64, f64) {
        let approx = |limbs: &[u64; 4], neg: bool| {
            let mut f = 0.0;
            for i in (0..4).rev() {
                f += limbs[i] as f64 * 2f64.powi(64 * i as i32 - FRAC_BITS);
            }
            if neg { -f } else { f }
        };
        let neg = self.limbs[3] >> 63 == 1;
        let mag = if neg { self.negated() } else { self.limbs };
        let hi = approx(&mag, neg);
        let mut rest = *self;
        rest.add_unchecked(-hi);
        let rneg = rest.limbs[3] >> 63 == 1;
        let rmag = if rneg { rest.negated() } else { rest.limbs };
        (hi, approx(&rmag, rneg))
    }

    /// The sum, rounded to `f64`.
    pub fn to_f64(&self) -> f64 {
        let (h, l) = self.to_f64_pair();
        h + l
    }

    /// The raw limbs (for serialisation), least significant first.
    pub fn limbs(&self) -> [u64; 4] {
        self.limbs
    }
    /// From raw limbs.
    pub fn from_limbs(limbs: [u64; 4]) -> Self {
        ExactSum { limbs }
    }
}

/// Folds `rows` (each holding the values of the same cells for one realization, in index
/// order) into those cells' `moments`: the bits of [`Moments::push`] value by value. Compiled
/// for AVX2 as well, chosen at run time (the same operations, so the same bits).
fn fold_moments(moments: &mut [Moments], rows: &[&[f64]]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        #[allow(unsafe_code)]
        return unsafe { fold_moments_avx2(moments, rows) };
    }
    fold_moments_split(moments, rows)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn fold_moments_avx2(moments: &mut [Moments], rows: &[&[f64]]) {
    fold_moments_split(moments, rows)
}

/// Magnitudes below which a value, and its square, are summed by [`fold_moments_split`]'s
/// floating-point path.
const SPLIT_MAX: f64 = 16_777_216.0; // 2^24
/// Magnitudes from which a value has no bit below the quantum 2^-96 (its last bit weighs at
/// least 2^-95), so summing it involves no rounding.
const SPLIT_MIN: f64 = 1.0 / 8_796_093_022_208.0; // 2^-43

/// The fold of [`fold_moments`], cell-wise in the inner loop (so it vectorises). Each value `x`
/// with `2^-43 <= |x| < 2^24` (or 0), whose square is also in that range, is split exactly
/// into three parts on the grids 2^-16, 2^-63 and 2^-96 by adding and subtracting `1.5 2^36`
/// and `1.5 2^-11` (Rump's extraction: round-to-nearest keeps each part exact), and each part
/// is summed in an `f64`, exactly for 64 values (the sums stay below 2^53 grid units). Every 64
/// values the three sums, exact multiples of 2^-96, enter the 256-bit sum without rounding: the
/// sum of the values themselves, which is what [`ExactSum::add`] adds when nothing is rounded.
/// A cell with a value outside the range in a block takes [`Moments::push_admissible_many`]
/// for that block instead.
#[inline(always)]
fn fold_moments_split(moments: &mut [Moments], rows: &[&[f64]]) {
    const S1: f64 = 103_079_215_104.0; // 1.5 2^36: rounds to multiples of 2^-16
    const S2: f64 = 0.000_732_421_875; // 1.5 2^-11: rounds to multiples of 2^-63
    let w = moments.len();
    let zeros = || vec![0f64; w];
    let (mut sx, mut sq) = ([zeros(), zeros(), zeros()], [zeros(), zeros(), zeros()]);
    let mut lo: Vec<f64> = moments.iter().map(|m| m.min).collect();
    let mut hi: Vec<f64> = moments.iter().map(|m| m.max).collect();
    let mut off = vec![0u64; w];
    let split = |x: f64| {
        let a = (x + S1) - S1;
        let r = x - a;
        let b = (r + S2) - S2;
        (a, b, r - b)
    };
    let outside = |x: f64| {
        let ax = x.abs();
        (ax >= SPLIT_MAX) | ((ax < SPLIT_MIN) & (ax != 0.0))
    };
    for block in rows.chunks(64) {
        for part in sx.iter_mut().chain(sq.iter_mut()) {
            part.fill(0.0);
        }
        off.fill(0);
        for row in block {
            let row = &row[..w];
            for c in 0..w {
                let x = row[c];
                lo[c] = lo[c].min(x);
                hi[c] = hi[c].max(x);
                let x2 = x * x;
                off[c] |= (outside(x) | outside(x2)) as u64;
                let (a, b, d) = split(x);
                sx[0][c] += a;
                sx[1][c] += b;
                sx[2][c] += d;
                let (a, b, d) = split(x2);
                sq[0][c] += a;
                sq[1][c] += b;
                sq[2][c] += d;
            }
        }
        for (c, m) in moments.iter_mut().enumerate() {
            if off[c] == 0 {
                m.count += block.len() as u64;
                (m.min, m.max) = (lo[c], hi[c]);
                for k in 0..3 {
                    m.sum.add_unchecked(sx[k][c]);
                    m.sum_sq.add_unchecked(sq[k][c]);
                }
            } else {
                m.push_admissible_many(block.iter().map(|r| r[c]));
                (lo[c], hi[c]) = (m.min, m.max);
            }
        }
    }
}

/// `round(x 2^96)` (ties away from zero: the rounding of [`ExactSum::add`]) if `|x| < 2^24`,
/// where it is below 2^120 in magnitude; `None` for larger values.
#[inline]
fn small_quanta(x: f64) -> Option<i128> {
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32;
    if exp >= 1023 + 24 {
        return None;
    }
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if exp == 0 { (frac, -1074) } else { (frac | (1u64 << 52), exp - 1075) };
    let shift = e + FRAC_BITS;
    let mag = if shift >= 0 {
        (m as i128) << shift
    } else if -shift >= 54 {
        0
    } else {
        let s = (-shift) as u32;
        ((m + (1u64 << (s - 1))) >> s) as i128
    };
    Some(if bits >> 63 == 1 { -mag } else { mag })
}

/// Count, exact sums of `x` and `x^2`, min and max of a scalar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments {
    /// Number of values.
    pub count: u64,
    /// Exact sum of values.
    pub sum: ExactSum,
    /// Exact sum of squares (each square rounded once in f64).
    pub sum_sq: ExactSum,
    /// Smallest value (+inf if none).
    pub min: f64,
    /// Largest value (-inf if none).
    pub max: f64,
}

impl Default for Moments {
    fn default() -> Self {
        Moments { count: 0, sum: ExactSum::default(), sum_sq: ExactSum::default(), min: f64::INFINITY, max: f64::NEG_INFINITY }
    }
}

/// True if `x` can enter the exact statistics.
#[inline]
pub fn admissible(x: f64) -> bool {
    x.is_finite() && x.abs() < MAX_ABS_VALUE
}

impl Moments {
    /// Adds a value if it is [`admissible`] (finite, magnitude below the exact sums' range);
    /// returns false and changes nothing otherwise.
    #[inline]
    pub fn push(&mut self, x: f64) -> bool {
        let ok = admissible(x);
        if ok {
            self.push_admissible(x);
        }
        ok
    }

    /// Adds values the caller has checked with [`admissible`]: the same bits as
    /// [`Moments::push`] one by one, faster. Values below 2^24 in magnitude are rounded to quanta
    /// exactly as [`ExactSum::add`] rounds them ([`small_quanta`]) and summed in a 128-bit
    /// integer, which is added to the 256-bit sum every 64 values.
    #[inline]
    fn push_admissible_many(&mut self, xs: impl Iterator<Item = f64>) {
        const FLUSH: usize = 64; // 64 values below 2^120 quanta each stay below 2^127
        let (mut s1, mut s2, mut k) = (0i128, 0i128, 0usize);
        let (mut lo, mut hi) = (self.min, self.max);
        for x in xs {
            debug_assert!(admissible(x));
            lo = lo.min(x);
            hi = hi.max(x);
            match small_quanta(x) {
                Some(q) => s1 += q,
                None => self.sum.add_unchecked(x),
            }
            let sq = x * x;
            match small_quanta(sq) {
                Some(q) => s2 += q,
                None => self.sum_sq.add_unchecked(sq),
            }
            k += 1;
            if k % FLUSH == 0 {
                self.sum.add_quanta(std::mem::take(&mut s1));
                self.sum_sq.add_quanta(std::mem::take(&mut s2));
            }
        }
        self.sum.add_quanta(s1);
        self.sum_sq.add_quanta(s2);
        self.count += k as u64;
        (self.min, self.max) = (lo, hi);
    }

    /// Adds a value the caller has checked with [`admissible`].
    #[inline]
    fn push_admissible(&mut self, x: f64) {
        debug_assert!(admissible(x));
        self.count += 1;
        self.sum.add_unchecked(x);
        self.sum_sq.add_unchecked(x * x);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Merges another set of moments (exact, order-independent).
    pub fn merge(&mut self, o: &Moments) {
        self.count += o.count;
        self.sum.merge(&o.sum);
        self.sum_sq.merge(&o.sum_sq);
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
    }

    /// Sample mean (NaN if empty).
    pub fn mean(&self) -> f64 {
        let (h, l) = self.sum.to_f64_pair();
        (h + l) / self.count as f64
    }

    /// Sample variance with the n-1 divisor (NaN if count < 2), from the exact sums:
    /// `(n S2 - S1^2) / (n (n-1))` evaluated in double-double arithmetic.
    pub fn variance(&self) -> f64 {
        if self.count < 2 {
            return f64::NAN;
        }
        let n = self.count as f64;
        let (a, al) = self.sum.to_f64_pair();
        let (b, bl) = self.sum_sq.to_f64_pair();
        let p = a * a;
        let pe = a.mul_add(a, -p) + 2.0 * a * al;
        let q = n * b;
        let qe = n.mul_add(b, -q) + n * bl;
        let num = (q - p) + (qe - pe);
        (num / (n * (n - 1.0))).max(0.0)
    }

    /// Sample standard deviation (n-1 divisor).
    pub fn std(&self) -> f64 {
        self.variance().sqrt()
    }
}

/// The sketch's size parameter when a sketch is used (see [`crate::sketch`] for its error).
pub const DEFAULT_SKETCH_K: usize = 256;

/// How per-time quantiles are kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuantileMode {
    /// Keep every value: exact order statistics.
    Exact,
    /// An index-aligned sketch per cell (see [`crate::sketch`]).
    Sketch {
        /// Capacity of the top compacting level (a power of two).
        k: usize,
        /// Realizations in the whole study: fixes the sketch's levels, so that every shard of
        /// a study compacts alike.
        horizon: u64,
    },
}

impl QuantileMode {
    /// Exact if `n_cells * n_realizations * 8` bytes fit in `budget_bytes`, else a sketch with
    /// k = 256 for a study of `n_realizations`.
    pub fn for_budget(n_cells: usize, n_realizations: usize, budget_bytes: usize) -> Self {
        if n_cells.saturating_mul(n_realizations).saturating_mul(8) <= budget_bytes {
            QuantileMode::Exact
        } else {
            QuantileMode::Sketch { k: DEFAULT_SKETCH_K, horizon: n_realizations as u64 }
        }
    }

    fn schedule(&self) -> Option<Schedule> {
        match *self {
            QuantileMode::Exact => None,
            QuantileMode::Sketch { k, horizon } => Some(Schedule::new(k, horizon)),
        }
    }
}

/// Linear-interpolation quantile of sorted data, numpy's default ("linear", type 7):
/// `h = (n - 1) p`, `x[floor h] + (h - floor h)(x[floor h + 1] - x[floor h])`.
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Order statistics this close to either end are found by keeping the extremes, not by selection.
const ORDER_SMALL: usize = 24;

/// [`quantile_sorted`] of unsorted data, by selection (`O(n)` per level, `values` reordered).
pub fn quantile_select(values: &mut [f64], p: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let h = (values.len() - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let (a, b) = order_statistics(values, lo);
    a + (h - lo as f64) * (b - a)
}

/// The order statistics of ranks `r` and `r + 1` (0-based; `r + 1` clamped to the last) under
/// `f64::total_cmp`. Near either end (the 2.5% and 97.5% quantiles of a few hundred values) a
/// small sorted buffer of the extremes does it in one pass; elsewhere, selection.
fn order_statistics(values: &mut [f64], r: usize) -> (f64, f64) {
    let n = values.len();
    let r1 = (r + 1).min(n - 1);
    let extremes = |k: usize, greatest: bool| {
        let mut buf = Vec::with_capacity(k + 1);
        values.iter().for_each(|&x| keep_extreme(&mut buf, k, x, greatest));
        buf
    };
    if r1 < ORDER_SMALL {
        let buf = extremes(r1 + 1, false);
        (buf[r], buf[r1])
    } else if n - r <= ORDER_SMALL {
        // greatest first: rank r is at n - 1 - r
        let buf = extremes(n - r, true);
        (buf[n - 1 - r], buf[n - 1 - r1])
    } else {
        let (_, &mut a, rest) = values.select_nth_unstable_by(r, f64::total_cmp);
        let b = rest.iter().copied().min_by(f64::total_cmp).unwrap_or(a);
        (a, if r1 == r { a } else { b })
    }
}

/// How many least and greatest values of `n` the quantile levels `ps` need, if each level's two
/// order statistics lie among the [`ORDER_SMALL`] least or greatest; `None` if one does not.
fn ends_only(n: usize, ps: &[f64]) -> Option<(usize, usize)> {
    let (mut k_lo, mut k_hi) = (0, 0);
    for &p in ps {
        let r = ((n - 1) as f64 * p.clamp(0.0, 1.0)).floor() as usize;
        let r1 = (r + 1).min(n - 1);
        if r1 < ORDER_SMALL {
            k_lo = k_lo.max(r1 + 1);
        } else if n - r <= ORDER_SMALL {
            k_hi = k_hi.max(n - r);
        } else {
            return None;
        }
    }
    Some((k_lo, k_hi))
}

/// Keeps in `buf` the `k` least values seen (greatest if `greatest`), ordered from the extreme
/// inwards, under `f64::total_cmp`.
#[inline]
fn keep_extreme(buf: &mut Vec<f64>, k: usize, x: f64, greatest: bool) {
    if k == 0 {
        return;
    }
    let before = |a: &f64, b: &f64| if greatest { b.total_cmp(a) } else { a.total_cmp(b) };
    if buf.len() == k && before(&x, &buf[k - 1]).is_ge() {
        return;
    }
    let at = buf.partition_point(|y| before(y, &x).is_le());
    buf.insert(at, x);
    buf.truncate(k);
}

/// The integer whose order is `f64::total_cmp`'s order of `x` (the transformation the standard
/// library's `total_cmp` applies to both sides before comparing).
#[inline]
fn total_key(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    b ^ (((b >> 63) as u64) >> 1) as i64
}

/// The `k_lo` least and `k_hi` greatest values of each of `w` cells over the rows of a
/// row-major table (`rows[r * w + c]`), under `f64::total_cmp`, each cell's least ascending and
/// greatest descending: the values [`keep_extreme`] keeps, for every cell at once. Each cell's
/// current k-th least and greatest are kept apart, side by side, as integer keys, so a row is
/// mostly a pass of two comparisons per cell over contiguous memory; a value inside both is
/// dropped without touching the cell's lists.
struct CellEnds {
    k_lo: usize,
    k_hi: usize,
    /// Values kept per cell (every row gives one value to every cell): `min(rows, k)`.
    len_lo: usize,
    len_hi: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl CellEnds {
    fn of(rows: &[f64], w: usize, k_lo: usize, k_hi: usize) -> CellEnds {
        let mut e = CellEnds { k_lo, k_hi, len_lo: 0, len_hi: 0, lo: vec![0.0; w * k_lo], hi: vec![0.0; w * k_hi] };
        if w == 0 {
            return e;
        }
        let mut rows = rows.chunks_exact(w);
        // the first rows fill the lists (the same length in every cell); a list already full
        // takes a value only if it is past the list's last
        for row in rows.by_ref().take(k_lo.max(k_hi)) {
            for (c, &x) in row.iter().enumerate() {
                Self::offer(&mut e.lo[c * k_lo..(c + 1) * k_lo], e.len_lo, x, false);
                Self::offer(&mut e.hi[c * k_hi..(c + 1) * k_hi], e.len_hi, x, true);
            }
            e.len_lo = (e.len_lo + 1).min(k_lo);
            e.len_hi = (e.len_hi + 1).min(k_hi);
        }
        // then each list is full: a value enters only past its cell's current k-th
        let key_at = |v: &[f64], k: usize| -> Vec<i64> { (0..w).map(|c| if k == 0 { 0 } else { total_key(v[c * k + k - 1]) }).collect() };
        let (mut bound_lo, mut bound_hi) = (key_at(&e.lo, k_lo), key_at(&e.hi, k_hi));
        for row in rows {
            for (c, &x) in row.iter().enumerate() {
                let key = total_key(x);
                if k_lo > 0 && key < bound_lo[c] {
                    let cell = &mut e.lo[c * k_lo..(c + 1) * k_lo];
                    Self::insert(cell, x, false);
                    bound_lo[c] = total_key(cell[k_lo - 1]);
                }
                if k_hi > 0 && key > bound_hi[c] {
                    let cell = &mut e.hi[c * k_hi..(c + 1) * k_hi];
                    Self::insert(cell, x, true);
                    bound_hi[c] = total_key(cell[k_hi - 1]);
                }
            }
        }
        e
    }

    /// Offers `x` to a cell's list of which `len` slots are filled: taken while the list is not
    /// full, then only if it comes before the list's last (which it then pushes out).
    #[inline]
    fn offer(list: &mut [f64], len: usize, x: f64, greatest: bool) {
        let k = list.len();
        if len < k {
            Self::insert(&mut list[..len + 1], x, greatest);
        } else if k > 0 && if greatest { total_key(x) > total_key(list[k - 1]) } else { total_key(x) < total_key(list[k - 1]) } {
            Self::insert(list, x, greatest);
        }
    }

    /// Puts `x` into `cell` (ordered from the extreme inwards, its last slot free or the one to
    /// drop) after the values ordered before it or equal to it, as [`keep_extreme`] does.
    #[inline]
    fn insert(cell: &mut [f64], x: f64, greatest: bool) {
        let key = total_key(x);
        let before = |y: f64| if greatest { total_key(y) >= key } else { total_key(y) <= key };
        let last = cell.len() - 1;
        let at = cell[..last].iter().position(|&y| !before(y)).unwrap_or(last);
        cell.copy_within(at..last, at + 1);
        cell[at] = x;
    }

    /// Cell `c`'s least values (ascending) and greatest (descending).
    fn cell(&self, c: usize) -> (&[f64], &[f64]) {
        (&self.lo[c * self.k_lo..c * self.k_lo + self.len_lo], &self.hi[c * self.k_hi..c * self.k_hi + self.len_hi])
    }
}

/// Cells per group: the statistics are folded group by group, in parallel.
pub const GROUP_CELLS: usize = 2048;

/// The statistics of a group of consecutive cells.
#[derive(Clone, Debug)]
struct Group {
    moments: Vec<Moments>,
    /// Exact mode: the folded records' values of the group's cells, record after record.
    exact: Vec<f64>,
    sketch: Option<SketchGroup>,
}

impl Group {
    fn width(&self) -> usize {
        self.moments.len()
    }

    fn values(&self, c: usize) -> Vec<f64> {
        self.exact.iter().skip(c).step_by(self.width()).copied().collect()
    }

    /// Quantiles `ps` of every cell of the group, cell after cell.
    fn quantile_table(&self, ps: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.width() * ps.len());
        match &self.sketch {
            None if !self.exact.is_empty() && ends_only(self.exact.len() / self.width(), ps).is_some() => {
                // every level near an end (the 2.5% and 97.5% quantiles of up to a few hundred
                // values): one pass over the records keeps each cell's few least and greatest values
                let n = self.exact.len() / self.width();
                let (k_lo, k_hi) = ends_only(n, ps).expect("checked");
                let ends = CellEnds::of(&self.exact, self.width(), k_lo, k_hi);
                for c in 0..self.width() {
                    let (lo, hi) = ends.cell(c);
                    // rank r from the bottom: lo[r] if r < k_lo, else hi[n - 1 - r] (hi is greatest first)
                    let at = |r: usize| if r < lo.len() { lo[r] } else { hi[n - 1 - r] };
                    out.extend(ps.iter().map(|&p| {
                        let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
                        let r = h.floor() as usize;
                        let (a, b) = (at(r), at((r + 1).min(n - 1)));
                        a + (h - r as f64) * (b - a)
                    }));
                }
            }
            None => {
                // gathered a few cells at a time, so each record's row is read once per block
                const BLOCK: usize = 16;
                let (w, n) = (self.width(), self.exact.len() / self.width().max(1));
                let mut columns: Vec<Vec<f64>> = (0..BLOCK).map(|_| Vec::with_capacity(n)).collect();
                for c0 in (0..w).step_by(BLOCK) {
                    let g = BLOCK.min(w - c0);
                    columns.iter_mut().for_each(Vec::clear);
                    for row in self.exact.chunks_exact(w) {
                        for (col, &x) in columns.iter_mut().zip(&row[c0..c0 + g]) {
                            col.push(x);
                        }
                    }
                    for col in &mut columns[..g] {
                        out.extend(ps.iter().map(|&p| quantile_select(col, p)));
                    }
                }
            }
            Some(g) => {
                let mut scratch = Vec::new();
                for c in 0..self.width() {
                    out.extend(g.quantiles(c, ps, &mut scratch));
                }
            }
        }
        out
    }
}

/// Per-time statistics of a multivariate time series: `n_times x n_vars` cells, each
/// with [`Moments`] and a quantile store, over the realizations of an index range.
///
/// Realizations are folded in index order, a batch at a time ([`TimeSeriesStats::fold`]), the
/// cells in groups of [`GROUP_CELLS`] handled in parallel (on the caller's rayon pool); two
/// statistics of consecutive index ranges merge ([`TimeSeriesStats::merge`]). The sums are exact
/// and every cell's quantile store depends only on which realization gave which value, so the
/// result is the same bits whatever the thread count, the batch sizes and the cuts between merged pieces.
#[derive(Clone, Debug)]
pub struct TimeSeriesStats {
    n_times: usize,
    n_vars: usize,
    mode: QuantileMode,
    schedule: Option<Schedule>,
    /// Realization indices accounted for (folded or skipped), `None` before the first.
    covered: Option<(u64, u64)>,
    groups: Vec<Group>,
}

impl TimeSeriesStats {
    /// Empty statistics.
    pub fn new(n_times: usize, n_vars: usize, mode: QuantileMode) -> Self {
        let cells = n_times * n_vars;
        let schedule = mode.schedule();
        let groups = (0..cells.div_ceil(GROUP_CELLS))
            .map(|g| {
                let width = GROUP_CELLS.min(cells - g * GROUP_CELLS);
                Group {
                    moments: vec![Moments::default(); width],
                    exact: Vec::new(),
                    sketch: schedule.as_ref().map(|s| SketchGroup::new(width, s)),
                }
            })
            .collect();
        TimeSeriesStats { n_times, n_vars, mode, schedule, covered: None, groups }
    }

    /// Shape `(n_times, n_vars)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.n_times, self.n_vars)
    }
    /// The quantile mode.
    pub fn mode(&self) -> QuantileMode {
        self.mode
    }
    /// The sketch's levels (sketch mode only).
    pub fn schedule(&self) -> Option<&Schedule> {
        self.schedule.as_ref()
    }
    /// Number of realizations folded in (count of cell 0).
    pub fn count(&self) -> u64 {
        self.groups.first().and_then(|g| g.moments.first()).map_or(0, |m| m.count)
    }
    /// The realization indices accounted for (folded, or skipped as failed), if any.
    pub fn covered(&self) -> Option<std::ops::Range<u64>> {
        self.covered.map(|(a, b)| a..b)
    }

    /// Room for `records` more records in the exact store, so that folding them never copies
    /// the store to grow it (exact mode; nothing otherwise).
    pub fn reserve(&mut self, records: usize) {
        if self.mode == QuantileMode::Exact {
            self.groups.iter_mut().for_each(|g| g.exact.reserve(records.saturating_mul(g.moments.len())));
        }
    }

    /// True if `record` can be folded: `n_times * n_vars` values, all [`admissible`].
    pub fn accepts(&self, record: &[f64]) -> bool {
        record.len() == self.n_times * self.n_vars && record.iter().all(|&x| admissible(x))
    }

    /// Folds one realization, `values[t * n_vars + v]`, as the one after the last accounted
    /// for (index 0 at first). Returns false (and folds nothing, but counts the index) if any
    /// value is not [`admissible`] or the record is not `n_times * n_vars` long.
    pub fn push(&mut self, values: &[f64]) -> bool {
        self.push_batch(&[values])[0]
    }

    /// [`TimeSeriesStats::push`] for consecutive realizations.
    pub fn push_batch(&mut self, records: &[&[f64]]) -> Vec<bool> {
        let next = self.covered.map_or(0, |c| c.1);
        let some: Vec<Option<&[f64]>> = records.iter().map(|&r| Some(r)).collect();
        self.fold(next, &some).expect("the next index")
    }

    /// Folds realizations `first..first + records.len()`: `Some(record)` for one that flew,
    /// `None` for one that failed (its index is accounted for, nothing is folded). A record
    /// that [`TimeSeriesStats::accepts`] refuses is treated as failed; the result says which
    /// records were folded. `first` must continue the range already covered (any value if
    /// none is), and the range must stay within the sketch's horizon (sketch mode).
    pub fn fold(&mut self, first: u64, records: &[Option<&[f64]>]) -> Result<Vec<bool>, UqError> {
        let lo = match self.covered {
            Some((lo, hi)) if hi != first => return Err(UqError::NotContiguous { have: (lo, hi), next: first }),
            Some((lo, _)) => lo,
            None => first,
        };
        let end = first.checked_add(records.len() as u64).ok_or(UqError::NotContiguous { have: (lo, first), next: first })?;
        if let Some(s) = self.schedule.as_ref().filter(|s| end > s.horizon()) {
            return Err(UqError::BeyondHorizon { end, horizon: s.horizon() });
        }
        let folded: Vec<bool> = records.par_iter().map(|r| r.is_some_and(|r| self.accepts(r))).collect();
        let good: Vec<(u64, &[f64])> = records
            .iter()
            .zip(&folded)
            .enumerate()
            .filter(|(_, (_, ok))| **ok)
            .map(|(j, (r, _))| (first + j as u64, r.expect("some")))
            .collect();
        let schedule = self.schedule.as_ref();
        self.groups.par_iter_mut().enumerate().for_each(|(gi, g)| {
            let c0 = gi * GROUP_CELLS;
            let w = g.width();
            let rows: Vec<&[f64]> = good.iter().map(|(_, r)| &r[c0..c0 + w]).collect();
            fold_moments(&mut g.moments, &rows);
            match (&mut g.sketch, schedule) {
                (Some(sk), Some(s)) => {
                    // index by index, so every span completes (and compacts) as soon as it can
                    let mut next = good.iter().peekable();
                    for i in first..end {
                        if let Some((_, r)) = next.next_if(|(j, _)| *j == i) {
                            sk.insert(s, i, &r[c0..c0 + w]);
                        }
                        sk.settle(s, lo, i + 1);
                    }
                }
                _ => {
                    g.exact.reserve(good.len() * w);
                    for (_, r) in &good {
                        g.exact.extend_from_slice(&r[c0..c0 + w]);
                    }
                }
            }
        });
        self.covered = Some((lo, end));
        Ok(folded)
    }

    /// Merges the statistics of the realizations right after these (same shape and mode):
    /// the result is that of folding both ranges into one, bit for bit.
    pub fn merge(&mut self, other: TimeSeriesStats) -> Result<(), UqError> {
        if self.shape() != other.shape() {
            return Err(UqError::ShapeMismatch { left: self.shape(), right: other.shape() });
        }
        if self.mode != other.mode {
            return Err(UqError::Corrupt(format!("cannot merge statistics kept as {:?} with {:?}", self.mode, other.mode)));
        }
        let (lo, hi) = match (self.covered, other.covered) {
            (_, None) => return Ok(()),
            (None, Some(_)) => {
                *self = other;
                return Ok(());
            }
            (Some((a, b)), Some((c, d))) if b == c => (a, d),
            (Some(have), Some((c, _))) => return Err(UqError::NotContiguous { have, next: c }),
        };
        let schedule = self.schedule.as_ref();
        self.groups.par_iter_mut().zip(other.groups.into_par_iter()).for_each(|(a, b)| {
            for (x, y) in a.moments.iter_mut().zip(&b.moments) {
                x.merge(y);
            }
            a.exact.extend_from_slice(&b.exact);
            if let (Some(sa), Some(sb), Some(s)) = (a.sketch.as_mut(), b.sketch, schedule) {
                sa.absorb(s, sb, lo, hi);
            }
        });
        self.covered = Some((lo, hi));
        Ok(())
    }

    /// Serialises the statistics (bit-exact round trip; see [`TimeSeriesStats::decode`]).
    pub fn encode(&self, w: &mut crate::codec::Writer) {
        w.bytes(b"TSS2");
        w.u64(self.n_times as u64);
        w.u64(self.n_vars as u64);
        match self.mode {
            QuantileMode::Exact => w.u64(0),
            QuantileMode::Sketch { k, horizon } => {
                w.u64(1);
                w.u64(k as u64);
                w.u64(horizon);
            }
        }
        match self.covered {
            None => w.u64(0),
            Some((a, b)) => {
                w.u64(1);
                w.u64(a);
                w.u64(b);
            }
        }
        for g in &self.groups {
            for m in &g.moments {
                w.u64(m.count);
                m.sum.limbs().iter().chain(m.sum_sq.limbs().iter()).for_each(|&l| w.u64(l));
                w.f64(m.min);
                w.f64(m.max);
            }
            match &g.sketch {
                None => {
                    w.u64(g.exact.len() as u64);
                    g.exact.iter().for_each(|&x| w.f64(x));
                }
                Some(s) => s.encode(w),
            }
        }
    }

    /// Reads statistics written by [`TimeSeriesStats::encode`], checking that they hold together
    /// (every cell the same count, the exact store that many records, the sketch its schedule).
    pub fn decode(r: &mut crate::codec::Reader) -> Result<Self, UqError> {
        r.expect(b"TSS2")?;
        let n_times = r.u64()? as usize;
        let n_vars = r.u64()? as usize;
        let cells = n_times.checked_mul(n_vars).ok_or_else(|| UqError::Corrupt("shape overflows".into()))?;
        let mode = match r.u64()? {
            0 => QuantileMode::Exact,
            1 => {
                let k = crate::sketch::checked_k(r.u64()?)?;
                let horizon = r.u64()?;
                if !(1..=crate::sketch::MAX_HORIZON).contains(&horizon) {
                    return Err(UqError::Corrupt(format!("sketch horizon {horizon} (1..={})", crate::sketch::MAX_HORIZON)));
                }
                QuantileMode::Sketch { k, horizon }
            }
            t => return Err(UqError::Corrupt(format!("unknown quantile mode {t}"))),
        };
        let covered = match r.u64()? {
            0 => None,
            1 => {
                let (a, b) = (r.u64()?, r.u64()?);
                if a > b || matches!(mode, QuantileMode::Sketch { horizon, .. } if b > horizon) {
                    return Err(UqError::Corrupt(format!("covered realizations {a}..{b}")));
                }
                Some((a, b))
            }
            t => return Err(UqError::Corrupt(format!("unknown coverage tag {t}"))),
        };
        // every cell takes at least its moments' 88 bytes: a shape the data cannot hold is
        // refused before anything is allocated for it
        const CELL_BYTES: usize = 8 * (1 + 8 + 2);
        if cells.saturating_mul(CELL_BYTES) > r.remaining() {
            return Err(UqError::Corrupt(format!("{n_times} x {n_vars} cells exceed the {} bytes left", r.remaining())));
        }
        let mut st = TimeSeriesStats::new(n_times, n_vars, mode);
        st.covered = covered;
        let count = covered.map(|(a, b)| b - a);
        let mut first_count = None;
        let schedule = st.schedule.clone();
        for g in st.groups.iter_mut() {
            for m in g.moments.iter_mut() {
                let n = r.u64()?;
                if *first_count.get_or_insert(n) != n || count.is_some_and(|c| n > c) || (count.is_none() && n != 0) {
                    return Err(UqError::Corrupt(format!("a cell with {n} values where the others have {first_count:?}")));
                }
                let mut l = [0u64; 8];
                for x in l.iter_mut() {
                    *x = r.u64()?;
                }
                let (min, max) = (r.f64()?, r.f64()?);
                *m = Moments {
                    count: n,
                    sum: ExactSum::from_limbs([l[0], l[1], l[2], l[3]]),
                    sum_sq: ExactSum::from_limbs([l[4], l[5], l[6], l[7]]),
                    min,
                    max,
                };
            }
            let width = g.width();
            match &schedule {
                None => {
                    let len = r.len(8)?;
                    if len as u64 != first_count.unwrap_or(0) * width as u64 {
                        return Err(UqError::Corrupt(format!("{len} exact values for {first_count:?} records of {width} cells")));
                    }
                    g.exact = (0..len).map(|_| r.f64()).collect::<Result<Vec<_>, _>>()?;
                }
                Some(s) => g.sketch = Some(SketchGroup::decode(r, width, s)?),
            }
        }
        Ok(st)
    }

    /// Moments of cell `(t, v)`.
    pub fn moments(&self, t: usize, v: usize) -> &Moments {
        let c = t * self.n_vars + v;
        &self.groups[c / GROUP_CELLS].moments[c % GROUP_CELLS]
    }

    /// The kept values of cell `(t, v)` in index order (exact mode only).
    pub fn values(&self, t: usize, v: usize) -> Option<Vec<f64>> {
        let c = t * self.n_vars + v;
        (self.mode == QuantileMode::Exact && t < self.n_times && v < self.n_vars)
            .then(|| self.groups[c / GROUP_CELLS].values(c % GROUP_CELLS))
    }

    /// Quantiles `ps` of cell `(t, v)`: exact (numpy linear) or from the sketch.
    pub fn quantiles(&self, t: usize, v: usize, ps: &[f64]) -> Vec<f64> {
        let c = t * self.n_vars + v;
        let g = &self.groups[c / GROUP_CELLS];
        match &g.sketch {
            None => {
                let mut column = g.values(c % GROUP_CELLS);
                ps.iter().map(|&p| quantile_select(&mut column, p)).collect()
            }
            Some(s) => s.quantiles(c % GROUP_CELLS, ps, &mut Vec::new()),
        }
    }

    /// Quantiles `ps` of every cell at once, in parallel (on the caller's rayon pool):
    /// `table[(t * n_vars + v) * ps.len() + j]` is cell `(t, v)`'s quantile `ps[j]`, the same
    /// bits as [`TimeSeriesStats::quantiles`].
    pub fn quantile_table(&self, ps: &[f64]) -> Vec<f64> {
        let parts: Vec<Vec<f64>> = self.groups.par_iter().map(|g| g.quantile_table(ps)).collect();
        parts.concat()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Library input the CLI never gives: a NaN, an infinity or a huge value pushed into the
    /// moments, a record of the wrong length, are refused (false) and change nothing.
    #[test]
    fn inadmissible_values_are_refused_not_a_panic() {
        let mut m = Moments::default();
        assert!(m.push(1.5));
        for x in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e300] {
            assert!(!m.push(x), "{x}");
        }
        assert_eq!((m.count, m.mean(), m.min, m.max), (1, 1.5, 1.5, 1.5));
        let mut t = TimeSeriesStats::new(2, 3, QuantileMode::Exact);
        assert_eq!(t.push_batch(&[&[1.0; 5], &[1.0; 6], &[1.0; 7]]), vec![false, true, false]);
        assert!(!t.push(&[f64::NAN; 6]));
        assert_eq!(t.count(), 1);
    }

    #[test]
    fn exact_sum_is_order_independent() {
        let xs: Vec<f64> = (0..1000).map(|i| ((i as f64) * 0.7311).sin() * 10f64.powi(i % 9 - 4)).collect();
        let mut a = ExactSum::default();
        xs.iter().for_each(|&x| a.add_unchecked(x));
        let mut b = ExactSum::default();
        xs.iter().rev().for_each(|&x| b.add_unchecked(x));
        let mut c1 = ExactSum::default();
        let mut c2 = ExactSum::default();
        xs[..333].iter().for_each(|&x| c1.add_unchecked(x));
        xs[333..].iter().for_each(|&x| c2.add_unchecked(x));
        c1.merge(&c2);
        assert_eq!(a, b);
        assert_eq!(a, c1);
        let naive: f64 = xs.iter().sum();
        assert!((a.to_f64() - naive).abs() < 1e-9);
    }

    /// The two-limb add/sub equals the full four-limb one on values of every magnitude and sign.
    #[test]
    fn limb_local_add_equals_full_width_add() {
        let mut fast = ExactSum::default();
        let mut full = ExactSum::default();
        for i in 0..5000u64 {
            let x = (((i * 2654435761) % 1000) as f64 - 500.0) * 2f64.powi((i % 140) as i32 - 100);
            fast.add_unchecked(x);
            let mut mag = ExactSum::default();
            mag.add_unchecked(x.abs());
            if x < 0.0 {
                full.sub_mag(&mag.limbs)
            } else {
                full.add_mag(&mag.limbs)
            }
            assert_eq!(fast, full, "after {i} values");
        }
    }

    /// The 128-bit fast path gives the bits of one [`ExactSum::add`] per value, on values of
    /// every magnitude (both sides of 2^12 and 2^24, subnormals, below half a quantum) and sign,
    /// in runs longer than a flush.
    #[test]
    fn many_at_once_equals_one_by_one() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut vals = vec![
            0.0,
            -0.0,
            5e-324,
            -5e-324,
            2f64.powi(-97),
            2f64.powi(-98),
            2f64.powi(12),
            2f64.powi(24),
            -2f64.powi(24),
            2f64.powi(24) - 1.0,
        ];
        for i in 0..5000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let m = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            vals.push(m * 2f64.powi((i % 160) - 110));
        }
        let mut one = Moments::default();
        vals.iter().for_each(|&v| assert!(one.push(v)));
        let mut many = Moments::default();
        many.push_admissible_many(vals[..7].iter().copied());
        many.push_admissible_many(vals[7..].iter().copied());
        assert_eq!(one, many);
        // runs of close values, both signs, zeros, around 2^-44 and 2^24
        for (base, spread) in [(5.0, 0.3), (-3e-3, 1e-4), (2f64.powi(-43), 0.5), (1.6e7, 0.04), (1.0, 30.0), (2f64.powi(-44), 0.9)] {
            let run: Vec<f64> =
                (0..300).map(|i| if i % 17 == 0 { 0.0 } else { base * (1.0 + spread * ((i as f64) * 0.37).sin()) }).collect();
            let mut one = Moments::default();
            run.iter().for_each(|&v| assert!(one.push(v)));
            let mut many = Moments::default();
            many.push_admissible_many(run.iter().copied());
            assert_eq!(one, many, "base {base}");
        }
    }

    /// The cell-wise fold (floating-point splits where they are exact, the integer path where
    /// they are not) gives the bits of [`Moments::push`] value by value, on cells whose values
    /// stay in the split's range, cross its edges (2^-43, 2^24, squares below 2^-43 or from 2^24),
    /// are zero of either sign or huge; the AVX2 build and the portable one agree.
    #[test]
    fn cellwise_fold_equals_push_one_by_one() {
        let cell = |c: usize, r: usize| -> f64 {
            let u = ((r * 7919 + c * 104_729) % 10_007) as f64 / 10_007.0 - 0.5;
            match c % 12 {
                0 => 5.0 + u,
                1 => 3e-3 * u,
                2 => 1e-17 * u,
                3 => 2f64.powi(-43) * (1.0 + u.abs()),
                4 => 2f64.powi(-22) * (1.0 + u),
                5 => 4096.0 * (1.0 + u),
                6 => 1.6e7 * (1.0 + 0.1 * u),
                7 => 3e14 * u,
                8 => [0.0, -0.0][r % 2],
                9 => {
                    if r % 50 == 7 {
                        1e-30
                    } else {
                        60.0 + u
                    }
                }
                10 => -123.456 * (1.0 + u),
                _ => u * 2f64.powi((r % 40) as i32 - 20),
            }
        };
        let (cells, n) = (36, 150);
        let rows: Vec<Vec<f64>> = (0..n).map(|r| (0..cells).map(|c| cell(c, r)).collect()).collect();
        let view: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
        let mut one = vec![Moments::default(); cells];
        for r in &rows {
            for (m, &x) in one.iter_mut().zip(r) {
                assert!(m.push(x));
            }
        }
        let mut fast = vec![Moments::default(); cells];
        fold_moments(&mut fast, &view[..70]);
        fold_moments(&mut fast, &view[70..]);
        let mut portable = vec![Moments::default(); cells];
        fold_moments_split(&mut portable, &view);
        for c in 0..cells {
            assert_eq!(one[c], fast[c], "cell {c}");
            assert_eq!(one[c], portable[c], "cell {c}");
            assert_eq!((one[c].min.to_bits(), one[c].max.to_bits()), (fast[c].min.to_bits(), fast[c].max.to_bits()), "cell {c}");
        }
    }

    #[test]
    fn exact_sum_handles_signs_and_cancellation() {
        let mut s = ExactSum::default();
        assert!(s.add(1e20) && s.add(1.0) && s.add(-1e20));
        assert_eq!(s.to_f64(), 1.0);
        assert!(s.add(-3.5));
        assert_eq!(s.to_f64(), -2.5);
        // outside the exact range: refused, the sum unchanged (it once indexed past its limbs)
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 2f64.powi(100), -1e300] {
            assert!(!s.add(bad), "{bad}");
        }
        assert_eq!(s.to_f64(), -2.5);
    }

    #[test]
    fn moments_match_two_pass_formulas() {
        let xs: Vec<f64> = (0..257).map(|i| 5.0 + 0.01 * ((i * 37 % 101) as f64)).collect();
        let mut m = Moments::default();
        xs.iter().for_each(|&x| assert!(m.push(x)));
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        assert!((m.mean() - mean).abs() < 1e-14);
        assert!(((m.variance() - var) / var).abs() < 1e-12);
    }

    #[test]
    fn encode_decode_round_trips_bit_for_bit() {
        for mode in [QuantileMode::Exact, QuantileMode::Sketch { k: 8, horizon: 40 }] {
            let mut st = TimeSeriesStats::new(3, 2, mode);
            for r in 0..40 {
                let rec: Vec<f64> = (0..6).map(|c| ((r * 7 + c) as f64).sin() * 3.0).collect();
                assert!(st.push(&rec));
            }
            let mut w = crate::codec::Writer::default();
            st.encode(&mut w);
            let mut rd = crate::codec::Reader::new(&w.buf);
            let back = TimeSeriesStats::decode(&mut rd).unwrap();
            assert!(rd.at_end());
            for t in 0..3 {
                for v in 0..2 {
                    assert_eq!(st.moments(t, v), back.moments(t, v));
                    assert_eq!(st.quantiles(t, v, &[0.1, 0.9]), back.quantiles(t, v, &[0.1, 0.9]));
                }
            }
            let cut = &w.buf[..w.buf.len() - 3];
            assert!(TimeSeriesStats::decode(&mut crate::codec::Reader::new(cut)).is_err());
        }
    }

    /// Everything a study reads of its statistics: moments, the quantile table, and (exact
    /// mode) the values in index order.
    fn digest(st: &TimeSeriesStats) -> (Vec<Moments>, Vec<u64>, Vec<Option<Vec<f64>>>) {
        let (nt, nv) = st.shape();
        let cells: Vec<(usize, usize)> = (0..nt).flat_map(|t| (0..nv).map(move |v| (t, v))).collect();
        let table = st.quantile_table(&[0.0, 0.025, 0.5, 0.975, 1.0]);
        (
            cells.iter().map(|&(t, v)| *st.moments(t, v)).collect(),
            table.iter().map(|x| x.to_bits()).collect(),
            cells.iter().map(|&(t, v)| st.values(t, v)).collect(),
        )
    }

    /// Folding a range in one piece, one record at a time, or in uneven pieces folded apart and
    /// merged (as threads and shards do), with failed realizations among them, gives the same
    /// bits, in both modes, over several cell groups; the quantile table equals the per-cell query.
    #[test]
    fn pieces_merged_equal_one_accumulator() {
        let (nt, nv) = (300, 9); // 2700 cells: two groups
        let n = 700usize;
        let rec = |r: usize| -> Option<Vec<f64>> {
            (r % 97 != 13).then(|| (0..nt * nv).map(|c| ((r * 7919 + c * 104_729) % 10_007) as f64 * 1e-3 - 5.0).collect())
        };
        let recs: Vec<Option<Vec<f64>>> = (0..n).map(rec).collect();
        let view = |r: std::ops::Range<usize>| recs[r].iter().map(|x| x.as_deref()).collect::<Vec<_>>();
        for mode in [QuantileMode::Exact, QuantileMode::Sketch { k: 16, horizon: n as u64 }] {
            let mut whole = TimeSeriesStats::new(nt, nv, mode);
            let folded = whole.fold(0, &view(0..n)).unwrap();
            assert_eq!(folded.iter().filter(|f| !**f).count(), 8);
            let mut single = TimeSeriesStats::new(nt, nv, mode);
            for i in 0..n {
                single.fold(i as u64, &view(i..i + 1)).unwrap();
            }
            let cuts = [0, 1, 64, 65, 300, 333, 512, 699, n];
            let mut merged = TimeSeriesStats::new(nt, nv, mode);
            for w in cuts.windows(2) {
                let mut piece = TimeSeriesStats::new(nt, nv, mode);
                piece.fold(w[0] as u64, &view(w[0]..w[1])).unwrap();
                merged.merge(piece).unwrap();
            }
            assert_eq!(merged.covered(), Some(0..n as u64));
            assert_eq!(whole.count(), (n - 8) as u64);
            let d = digest(&whole);
            assert!(d == digest(&single), "{mode:?}: one at a time");
            assert!(d == digest(&merged), "{mode:?}: merged pieces");
            for (t, v) in [(0, 0), (150, 4), (299, 8)] {
                let q = whole.quantiles(t, v, &[0.0, 0.025, 0.5, 0.975, 1.0]);
                let row = &d.1[(t * nv + v) * 5..(t * nv + v + 1) * 5];
                assert_eq!(q.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), row);
            }
            // pieces out of order are refused, as is a range beyond a sketch's horizon
            let mut late = TimeSeriesStats::new(nt, nv, mode);
            late.fold(10, &view(10..20)).unwrap();
            let mut early = TimeSeriesStats::new(nt, nv, mode);
            early.fold(0, &view(0..5)).unwrap();
            assert!(matches!(early.merge(late), Err(UqError::NotContiguous { have: (0, 5), next: 10 })));
            assert!(early.fold(6, &view(6..7)).is_err());
            if let QuantileMode::Sketch { .. } = mode {
                assert!(matches!(whole.fold(n as u64, &view(0..1)), Err(UqError::BeyondHorizon { .. })));
            }
        }
    }

    /// The exact quantile table by extremes (levels near the ends) and by selection equals
    /// numpy's linear quantiles of each cell's sorted values, bit for bit, with ties and zeros,
    /// and with distinct values of both signs and many magnitudes; also for levels that need
    /// more values at one end than at the other, or none at one end.
    #[test]
    fn exact_table_equals_sorted_values() {
        let ties = |r: usize, c: usize| if (r + c).is_multiple_of(9) { [0.0, -0.0][r % 2] } else { ((r * 31 + c * 17) % 23) as f64 - 11.0 };
        let distinct = |r: usize, c: usize| {
            let u = ((r as u64).wrapping_mul(6_364_136_223_846_793_005).wrapping_add((c as u64).wrapping_mul(1_442_695_040_888_963_407))
                >> 11) as f64
                / (1u64 << 53) as f64;
            (u - 0.5) * 10f64.powi((r * 7 + c) as i32 % 13 - 6)
        };
        for (n, value) in
            [1usize, 2, 5, 40, 100, 799].into_iter().flat_map(|n| [(n, &ties as &dyn Fn(usize, usize) -> f64), (n, &distinct)])
        {
            let mut st = TimeSeriesStats::new(3, 5, QuantileMode::Exact);
            for r in 0..n {
                let rec: Vec<f64> = (0..15).map(|c| value(r, c)).collect();
                assert!(st.push(&rec));
            }
            for ps in [&[0.025, 0.975][..], &[0.0, 0.01, 0.99, 1.0], &[0.025, 0.5, 0.975], &[0.0, 0.05], &[0.96, 1.0], &[0.01, 0.97]] {
                let table = st.quantile_table(ps);
                for c in 0..15 {
                    let mut v = st.values(c / 5, c % 5).unwrap();
                    v.sort_by(f64::total_cmp);
                    for (j, &p) in ps.iter().enumerate() {
                        assert_eq!(table[c * ps.len() + j].to_bits(), quantile_sorted(&v, p).to_bits(), "n {n} cell {c} p {p}");
                    }
                }
            }
        }
    }

    /// Exact quantiles by selection equal those of the sorted values, bit for bit.
    #[test]
    fn selection_equals_sorting() {
        for n in [1usize, 2, 3, 10, 24, 25, 40, 100, 799, 1001] {
            let xs: Vec<f64> = (0..n)
                .map(|i| {
                    if i % 11 == 3 {
                        0.0
                    } else if i % 13 == 5 {
                        -0.0
                    } else {
                        ((i * 7919) % 97) as f64 * 0.37 - 10.0
                    }
                })
                .collect();
            let mut sorted = xs.clone();
            sorted.sort_by(f64::total_cmp);
            for p in [0.0, 0.001, 0.01, 0.025, 0.3, 0.5, 0.975, 0.99, 0.999, 1.0] {
                let mut v = xs.clone();
                assert_eq!(quantile_select(&mut v, p).to_bits(), quantile_sorted(&sorted, p).to_bits(), "n {n} p {p}");
            }
        }
    }

    /// A batch push equals pushing the records one by one, bit for bit, and skips the bad one.
    #[test]
    fn batch_push_equals_one_by_one() {
        for mode in [QuantileMode::Exact, QuantileMode::Sketch { k: 8, horizon: 5 }] {
            let recs: Vec<Vec<f64>> = (0..5).map(|r| (0..12).map(|c| ((r * 13 + c) as f64).sin() * 1e3).collect()).collect();
            let mut bad = recs[2].clone();
            bad[7] = f64::NAN;
            let all: Vec<&[f64]> = vec![&recs[0], &recs[1], &bad, &recs[3], &recs[4]];
            let mut one = TimeSeriesStats::new(4, 3, mode);
            let flags: Vec<bool> = all.iter().map(|r| one.push(r)).collect();
            let mut batch = TimeSeriesStats::new(4, 3, mode);
            assert_eq!(batch.push_batch(&all), flags);
            assert_eq!(flags, [true, true, false, true, true]);
            let (mut w1, mut w2) = (crate::codec::Writer::default(), crate::codec::Writer::default());
            one.encode(&mut w1);
            batch.encode(&mut w2);
            assert_eq!(w1.buf, w2.buf);
        }
    }

    #[test]
    fn numpy_linear_quantile() {
        // numpy.quantile([1, 2, 3, 4], [0.025, 0.5, 0.975]) = [1.075, 2.5, 3.925]
        let s = [1.0, 2.0, 3.0, 4.0];
        assert!((quantile_sorted(&s, 0.025) - 1.075).abs() < 1e-12);
        assert!((quantile_sorted(&s, 0.5) - 2.5).abs() < 1e-12);
        assert!((quantile_sorted(&s, 0.975) - 3.925).abs() < 1e-12);
    }
}
