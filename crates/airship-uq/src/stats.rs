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
//! beyond a memory budget [`QuantileMode::Sketch`] keeps a KLL sketch per cell
//! ([`crate::sketch::Kll`]), whose rank error is stated there.

use crate::UqError;
use crate::sketch::Kll;

/// Largest magnitude accepted by [`Moments::push`].
pub const MAX_ABS_VALUE: f64 = 1_125_899_906_842_624.0; // 2^50

/// A signed 256-bit fixed-point accumulator with quantum 2^-96 (two's complement, 4 limbs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExactSum {
    limbs: [u64; 4],
}

const FRAC_BITS: i32 = 96;

impl ExactSum {
    /// Adds `x` (rounded to a multiple of 2^-96, ties away from zero). Requires `|x| < 2^100`.
    #[inline]
    pub fn add(&mut self, x: f64) {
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
        rest.add(-hi);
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

    /// Adds a value the caller has checked with [`admissible`].
    #[inline]
    fn push_admissible(&mut self, x: f64) {
        debug_assert!(admissible(x));
        self.count += 1;
        self.sum.add(x);
        self.sum_sq.add(x * x);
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

/// The KLL sketch's size parameter when a sketch is used (rank error about 1.65 / k * 200% of n, 1.3% at 256).
pub const DEFAULT_SKETCH_K: usize = 256;

/// How per-time quantiles are kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuantileMode {
    /// Keep every value: exact order statistics.
    Exact,
    /// A KLL sketch of parameter `k` per cell (see [`Kll`]).
    Sketch {
        /// Capacity of the top compactor.
        k: usize,
    },
}

impl QuantileMode {
    /// Exact if `n_cells * n_realizations * 8` bytes fit in `budget_bytes`, else a sketch with k = 256.
    pub fn for_budget(n_cells: usize, n_realizations: usize, budget_bytes: usize) -> Self {
        if n_cells.saturating_mul(n_realizations).saturating_mul(8) <= budget_bytes {
            QuantileMode::Exact
        } else {
            QuantileMode::Sketch { k: DEFAULT_SKETCH_K }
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

/// Per-time statistics of a multivariate time series: `n_times x n_vars` cells, each
/// with [`Moments`] and a quantile store. Mergeable.
#[derive(Clone, Debug)]
pub struct TimeSeriesStats {
    n_times: usize,
    n_vars: usize,
    moments: Vec<Moments>,
    mode: QuantileMode,
    /// Exact mode: the folded records one after another (`block[r * cells + c]`), in blocks, so
    /// folding is an append and merging moves the other side's blocks; a cell's values are
    /// gathered, block after block, when its quantiles are asked for.
    exact: Vec<Vec<f64>>,
    sketches: Vec<Kll>,
}

impl TimeSeriesStats {
    /// Empty statistics.
    pub fn new(n_times: usize, n_vars: usize, mode: QuantileMode) -> Self {
        let cells = n_times * n_vars;
        TimeSeriesStats {
            n_times,
            n_vars,
            moments: vec![Moments::default(); cells],
            mode,
            exact: Vec::new(),
            sketches: match mode {
                QuantileMode::Sketch { k } => vec![Kll::new(k); cells],
                QuantileMode::Exact => Vec::new(),
            },
        }
    }

    /// Shape `(n_times, n_vars)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.n_times, self.n_vars)
    }
    /// The quantile mode.
    pub fn mode(&self) -> QuantileMode {
        self.mode
    }
    /// Number of realizations folded in (count of cell 0).
    pub fn count(&self) -> u64 {
        self.moments.first().map_or(0, |m| m.count)
    }

    /// Folds one realization, `values[t * n_vars + v]`. Returns false (and changes nothing)
    /// if any value is not [`admissible`] or the record is not `n_times * n_vars` long.
    pub fn push(&mut self, values: &[f64]) -> bool {
        self.push_batch(&[values])[0]
    }

    /// Folds several realizations at once, as [`TimeSeriesStats::push`] one after another would
    /// (the same bits: the sums are exact, the values are stored in the given order), but
    /// walking the cells once for all of them. Returns which records were folded.
    pub fn push_batch(&mut self, records: &[&[f64]]) -> Vec<bool> {
        let folded: Vec<bool> = records.iter().map(|r| r.len() == self.moments.len() && r.iter().all(|&x| admissible(x))).collect();
        let good: Vec<&[f64]> = records.iter().zip(&folded).filter(|(_, ok)| **ok).map(|(r, _)| *r).collect();
        for (c, m) in self.moments.iter_mut().enumerate() {
            for r in &good {
                m.push_admissible(r[c]);
            }
        }
        for r in &good {
            match self.mode {
                QuantileMode::Exact => match self.exact.last_mut() {
                    Some(b) => b.extend_from_slice(r),
                    None => self.exact.push(r.to_vec()),
                },
                QuantileMode::Sketch { .. } => self.sketches.iter_mut().zip(r.iter()).for_each(|(s, &x)| s.insert(x)),
            }
        }
        folded
    }

    /// Room for `records` more folded records without reallocating (exact mode; no-op otherwise).
    pub fn reserve_records(&mut self, records: usize) {
        if self.mode == QuantileMode::Exact {
            let extra = records * self.n_times * self.n_vars;
            match self.exact.last_mut() {
                Some(b) => b.reserve(extra),
                None => self.exact.push(Vec::with_capacity(extra)),
            }
        }
    }

    /// [`TimeSeriesStats::merge`] taking `other` by value: the same result, but `other`'s
    /// exact records are moved (their blocks appended), not copied.
    pub fn merge_owned(&mut self, mut other: TimeSeriesStats) -> Result<(), UqError> {
        let blocks = std::mem::take(&mut other.exact);
        self.merge(&other)?;
        self.exact.extend(blocks);
        Ok(())
    }

    /// Merges statistics of the same shape and mode.
    pub fn merge(&mut self, other: &TimeSeriesStats) -> Result<(), UqError> {
        if self.shape() != other.shape() || self.mode != other.mode {
            return Err(UqError::ShapeMismatch { left: self.shape(), right: other.shape() });
        }
        for (a, b) in self.moments.iter_mut().zip(&other.moments) {
            a.merge(b);
        }
        self.exact.extend(other.exact.iter().cloned());
        for (a, b) in self.sketches.iter_mut().zip(&other.sketches) {
            a.merge(b);
        }
        Ok(())
    }

    /// Serialises the statistics (bit-exact round trip; see [`TimeSeriesStats::decode`]).
    pub fn encode(&self, w: &mut crate::codec::Writer) {
        w.bytes(b"TSS1");
        w.u64(self.n_times as u64);
        w.u64(self.n_vars as u64);
        match self.mode {
            QuantileMode::Exact => w.u64(0),
            QuantileMode::Sketch { k } => {
                w.u64(1);
                w.u64(k as u64);
            }
        }
        for m in &self.moments {
            w.u64(m.count);
            m.sum.limbs().iter().chain(m.sum_sq.limbs().iter()).for_each(|&l| w.u64(l));
            w.f64(m.min);
            w.f64(m.max);
        }
        if self.mode == QuantileMode::Exact {
            for c in 0..self.moments.len() {
                let values = self.cell_values(c);
                w.u64(values.len() as u64);
                values.iter().for_each(|&x| w.f64(x));
            }
        }
        for s in &self.sketches {
            s.encode(w);
        }
    }

    /// Reads statistics written by [`TimeSeriesStats::encode`].
    pub fn decode(r: &mut crate::codec::Reader) -> Result<Self, UqError> {
        r.expect(b"TSS1")?;
        let n_times = r.u64()? as usize;
        let n_vars = r.u64()? as usize;
        let cells = n_times.checked_mul(n_vars).ok_or_else(|| UqError::Corrupt("shape overflows".into()))?;
        let mode = match r.u64()? {
            0 => QuantileMode::Exact,
            1 => QuantileMode::Sketch { k: crate::sketch::checked_k(r.u64()?)? },
            t => return Err(UqError::Corrupt(format!("unknown quantile mode {t}"))),
        };
        // every cell takes at least its moments' 88 bytes: a shape the data cannot hold is
        // refused before anything is allocated for it
        const CELL_BYTES: usize = 8 * (1 + 8 + 2);
        if cells.saturating_mul(CELL_BYTES) > r.remaining() {
            return Err(UqError::Corrupt(format!("{n_times} x {n_vars} cells exceed the {} bytes left", r.remaining())));
        }
        let mut st = TimeSeriesStats::new(0, 0, mode);
        st.n_times = n_times;
        st.n_vars = n_vars;
        st.moments.reserve(cells);
        for _ in 0..cells {
            let count = r.u64()?;
            let mut l = [0u64; 8];
            for x in l.iter_mut() {
                *x = r.u64()?;
            }
            let (min, max) = (r.f64()?, r.f64()?);
            st.moments.push(Moments {
                count,
                sum: ExactSum::from_limbs([l[0], l[1], l[2], l[3]]),
                sum_sq: ExactSum::from_limbs([l[4], l[5], l[6], l[7]]),
                min,
                max,
            });
        }
        match mode {
            QuantileMode::Exact => {
                let mut columns = Vec::with_capacity(cells);
                for _ in 0..cells {
                    let len = r.len(8)?;
                    columns.push((0..len).map(|_| r.f64()).collect::<Result<Vec<_>, _>>()?);
                }
                let n = columns.first().map_or(0, Vec::len);
                if columns.iter().any(|c| c.len() != n) {
                    return Err(UqError::Corrupt("cells hold different numbers of values".into()));
                }
                st.exact = vec![(0..n).flat_map(|r| columns.iter().map(move |c| c[r])).collect()];
            }
            QuantileMode::Sketch { .. } => {
                for _ in 0..cells {
                    st.sketches.push(Kll::decode(r)?);
                }
            }
        }
        Ok(st)
    }

    /// Moments of cell `(t, v)`.
    pub fn moments(&self, t: usize, v: usize) -> &Moments {
        &self.moments[t * self.n_vars + v]
    }

    /// The kept values of cell `(t, v)` in the order they were folded (exact mode only).
    pub fn values(&self, t: usize, v: usize) -> Option<Vec<f64>> {
        (self.mode == QuantileMode::Exact && t < self.n_times && v < self.n_vars).then(|| self.cell_values(t * self.n_vars + v))
    }

    fn cell_values(&self, c: usize) -> Vec<f64> {
        let cells = self.moments.len();
        if cells == 0 {
            return Vec::new();
        }
        self.exact.iter().flat_map(|b| b.iter().skip(c).step_by(cells)).copied().collect()
    }

    /// Quantiles `ps` of cell `(t, v)`: exact (numpy linear) or from the sketch.
    pub fn quantiles(&self, t: usize, v: usize, ps: &[f64]) -> Vec<f64> {
        let c = t * self.n_vars + v;
        match self.mode {
            QuantileMode::Exact => {
                let mut s = self.cell_values(c);
                s.sort_by(f64::total_cmp);
                ps.iter().map(|&p| quantile_sorted(&s, p)).collect()
            }
            QuantileMode::Sketch { .. } => ps.iter().map(|&p| self.sketches[c].quantile(p)).collect(),
        }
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
        xs.iter().for_each(|&x| a.add(x));
        let mut b = ExactSum::default();
        xs.iter().rev().for_each(|&x| b.add(x));
        let mut c1 = ExactSum::default();
        let mut c2 = ExactSum::default();
        xs[..333].iter().for_each(|&x| c1.add(x));
        xs[333..].iter().for_each(|&x| c2.add(x));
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
            fast.add(x);
            let mut mag = ExactSum::default();
            mag.add(x.abs());
            if x < 0.0 {
                full.sub_mag(&mag.limbs)
            } else {
                full.add_mag(&mag.limbs)
            }
            assert_eq!(fast, full, "after {i} values");
        }
    }

    #[test]
    fn exact_sum_handles_signs_and_cancellation() {
        let mut s = ExactSum::default();
        s.add(1e20);
        s.add(1.0);
        s.add(-1e20);
        assert_eq!(s.to_f64(), 1.0);
        s.add(-3.5);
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
        for mode in [QuantileMode::Exact, QuantileMode::Sketch { k: 16 }] {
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

    /// Moving the other side's blocks (`merge_owned`) gives the bytes of copying them (`merge`)
    /// and of pushing every record into one accumulator, reserved or not.
    #[test]
    fn merge_owned_equals_merge_and_one_accumulator() {
        let rec = |r: usize| -> Vec<f64> { (0..6).map(|c| ((r * 11 + c) as f64).cos() * 2.0).collect() };
        let bytes = |st: &TimeSeriesStats| {
            let mut w = crate::codec::Writer::default();
            st.encode(&mut w);
            w.buf
        };
        let mut whole = TimeSeriesStats::new(3, 2, QuantileMode::Exact);
        (0..30).for_each(|r| assert!(whole.push(&rec(r))));
        let part = |rs: std::ops::Range<usize>, reserve: usize| {
            let mut st = TimeSeriesStats::new(3, 2, QuantileMode::Exact);
            st.reserve_records(reserve);
            rs.for_each(|r| assert!(st.push(&rec(r))));
            st
        };
        let mut copied = part(0..10, 0);
        copied.merge(&part(10..30, 0)).unwrap();
        let mut moved = TimeSeriesStats::new(3, 2, QuantileMode::Exact);
        moved.merge_owned(part(0..10, 4)).unwrap();
        moved.merge_owned(part(10..25, 15)).unwrap();
        let mut tail = part(25..28, 1);
        tail.merge_owned(part(28..30, 0)).unwrap();
        moved.merge_owned(tail).unwrap();
        assert_eq!(bytes(&copied), bytes(&whole));
        assert_eq!(bytes(&moved), bytes(&whole));
        assert_eq!(moved.values(2, 1), whole.values(2, 1));
        assert!(moved.merge_owned(TimeSeriesStats::new(2, 2, QuantileMode::Exact)).is_err());
    }

    /// A batch push equals pushing the records one by one, bit for bit, and skips the bad one.
    #[test]
    fn batch_push_equals_one_by_one() {
        for mode in [QuantileMode::Exact, QuantileMode::Sketch { k: 8 }] {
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
