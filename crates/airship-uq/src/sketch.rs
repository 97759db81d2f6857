//! A mergeable quantile sketch: KLL (Karnin, Lang & Liberty, "Optimal quantile
//! approximation in streams", FOCS 2016), with deterministic compaction offsets so that
//! the same input order gives the same sketch.
//!
//! **Error.** Level `h` holds items of weight `2^h`; level capacities shrink
//! geometrically (factor 2/3) below the top one, of capacity `k`. The normalised rank
//! error is about `1.65 / (k/200) %` at 99% confidence (the published figure for KLL,
//! `k = 200` -> 1.65%); with the default `k = 256`, about 1.3% of `n`: the returned
//! value's rank lies within `p n ± 0.013 n`. Items are stored as `f32` (relative
//! precision 6e-8), which is far below that rank error. Memory: at most about `3k`
//! items (12 bytes per item for `k = 256`: ~3 KB per cell), whatever `n`.

/// Largest sketch size parameter accepted (far beyond any useful accuracy).
pub const MAX_K: usize = 1 << 16;
/// Levels a sketch can have: level `h` items weigh `2^h`, so 64 levels cover any `u64` count.
const MAX_LEVELS: usize = 64;

/// A decoded sketch size parameter `k`, checked to be in `8..=MAX_K`.
pub(crate) fn checked_k(k: u64) -> Result<usize, crate::UqError> {
    if (8..=MAX_K as u64).contains(&k) {
        Ok(k as usize)
    } else {
        Err(crate::UqError::Corrupt(format!("sketch size parameter k = {k} (8..={MAX_K})")))
    }
}

/// The KLL sketch.
#[derive(Clone, Debug, PartialEq)]
pub struct Kll {
    k: usize,
    levels: Vec<Vec<f32>>,
    n: u64,
    coin: u64,
}

impl Kll {
    /// Empty sketch with top capacity `k` (>= 8).
    pub fn new(k: usize) -> Self {
        let k = k.min(MAX_K);
        Kll { k: k.max(8), levels: vec![Vec::new()], n: 0, coin: 0x853c_49e6_748f_ea9b }
    }

    /// Number of items inserted.
    pub fn count(&self) -> u64 {
        self.n
    }

    fn capacity(&self, h: usize) -> usize {
        let depth = self.levels.len() - 1 - h;
        ((self.k as f64) * (2.0f64 / 3.0).powi(depth as i32)).ceil().max(2.0) as usize
    }

    fn size(&self) -> usize {
        self.levels.iter().map(|l| l.len()).sum()
    }

    fn total_capacity(&self) -> usize {
        (0..self.levels.len()).map(|h| self.capacity(h)).sum()
    }

    fn next_coin(&mut self) -> usize {
        self.coin = self.coin.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.coin >> 63) as usize
    }

    fn compress(&mut self) {
        while self.size() > self.total_capacity() {
            let h = (0..self.levels.len()).find(|&h| self.levels[h].len() >= self.capacity(h)).unwrap_or(0);
            if h + 1 == self.levels.len() {
                self.levels.push(Vec::new());
            }
            let mut level = std::mem::take(&mut self.levels[h]);
            level.sort_by(f32::total_cmp);
            let keep_last = level.len() % 2 == 1;
            let leftover = if keep_last { level.pop() } else { None };
            let offset = self.next_coin();
            let promoted: Vec<f32> = level.iter().skip(offset).step_by(2).copied().collect();
            self.levels[h + 1].extend(promoted);
            if let Some(x) = leftover {
                self.levels[h].push(x);
            }
        }
    }

    /// Inserts a value.
    pub fn insert(&mut self, x: f64) {
        self.levels[0].push(x as f32);
        self.n += 1;
        if self.levels[0].len() >= self.capacity(0) {
            self.compress();
        }
    }

    /// Merges another sketch (the result summarises both streams).
    pub fn merge(&mut self, other: &Kll) {
        while self.levels.len() < other.levels.len() {
            self.levels.push(Vec::new());
        }
        for (a, b) in self.levels.iter_mut().zip(&other.levels) {
            a.extend_from_slice(b);
        }
        self.n += other.n;
        self.compress();
    }

    /// Serialises the sketch (bit-exact round trip).
    pub fn encode(&self, w: &mut crate::codec::Writer) {
        w.u64(self.k as u64);
        w.u64(self.n);
        w.u64(self.coin);
        w.u64(self.levels.len() as u64);
        for l in &self.levels {
            w.u64(l.len() as u64);
            l.iter().for_each(|&x| w.f32(x));
        }
    }

    /// Reads a sketch written by [`Kll::encode`].
    pub fn decode(r: &mut crate::codec::Reader) -> Result<Self, crate::UqError> {
        let k = checked_k(r.u64()?)?;
        let n = r.u64()?;
        let coin = r.u64()?;
        let nl = r.len(8)?;
        if !(1..=MAX_LEVELS).contains(&nl) {
            return Err(crate::UqError::Corrupt(format!("a sketch with {nl} levels (1..={MAX_LEVELS})")));
        }
        let mut levels = Vec::with_capacity(nl);
        for _ in 0..nl {
            let len = r.len(4)?;
            levels.push((0..len).map(|_| r.f32()).collect::<Result<Vec<_>, _>>()?);
        }
        Ok(Kll { k, levels, n, coin })
    }

    /// Approximate `p`-quantile: the smallest kept value whose weighted rank reaches `p n`.
    pub fn quantile(&self, p: f64) -> f64 {
        let mut items: Vec<(f32, u64)> = self.levels.iter().enumerate().flat_map(|(h, l)| l.iter().map(move |&x| (x, 1u64 << h))).collect();
        if items.is_empty() {
            return f64::NAN;
        }
        items.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: u64 = items.iter().map(|i| i.1).sum();
        let target = p * total as f64;
        let mut cum = 0u64;
        for (x, w) in &items {
            cum += w;
            if cum as f64 >= target {
                return *x as f64;
            }
        }
        items.last().map_or(f64::NAN, |i| i.0 as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rank error on a shuffled stream of 100 000 distinct values, sketched in one
    /// piece and in 7 merged pieces, stays within the stated 1.3% (k = 256).
    #[test]
    fn rank_error_within_statement() {
        let n = 100_000u64;
        let vals: Vec<f64> = (0..n).map(|i| ((i * 48271) % n) as f64).collect();
        let mut one = Kll::new(256);
        vals.iter().for_each(|&x| one.insert(x));
        let mut parts: Vec<Kll> = (0..7).map(|_| Kll::new(256)).collect();
        for (i, &x) in vals.iter().enumerate() {
            parts[i % 7].insert(x);
        }
        let mut merged = parts[0].clone();
        parts[1..].iter().for_each(|p| merged.merge(p));
        assert_eq!(merged.count(), n);
        for s in [&one, &merged] {
            assert!(s.size() <= 3 * 256 + 64, "size {}", s.size());
            for p in [0.025, 0.1, 0.5, 0.9, 0.975] {
                let q = s.quantile(p);
                let rank = q / n as f64; // values are 0..n-1, so rank = value / n
                assert!((rank - p).abs() < 0.013, "p {p}: rank {rank}");
            }
        }
    }
}
