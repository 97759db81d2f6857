//! Sobol' low-discrepancy points with nested uniform (Owen) scrambling.
//!
//! Direction numbers: Joe & Kuo (2008), `new-joe-kuo-6.21201`, first 16 dimensions
//! (dimension 1 is van der Corput). Scrambling: Owen's nested uniform scramble, where
//! the flip of bit `j` is a hash of `(seed, dimension, j, the j leading bits)`; each
//! scrambled point set is an independent randomisation of the same net, so the spread
//! of estimates over scramblings gives an error bar.

use crate::rng::mix_key;

/// `(s, a, m_1..m_s)` of Joe & Kuo for dimensions 2..=16.
const JOE_KUO: [(u32, u32, &[u32]); 15] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
];

/// Largest supported dimension.
pub const MAX_DIM: usize = 16;

/// Direction numbers `V_1..V_32` of dimension `d` (0-based), as 32-bit fractions.
fn direction_numbers(d: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if d == 0 {
        for (j, vj) in v.iter_mut().enumerate() {
            *vj = 1u32 << (31 - j);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[d - 1];
    let s = s as usize;
    for j in 0..s {
        v[j] = m[j] << (31 - j);
    }
    for j in s..32 {
        let mut x = v[j - s] ^ (v[j - s] >> s);
        for k in 1..s {
            if (a >> (s - 1 - k)) & 1 == 1 {
                x ^= v[j - k];
            }
        }
        v[j] = x;
    }
    v
}

/// A (possibly scrambled) Sobol' sequence in `dim` dimensions.
#[derive(Clone, Debug)]
pub struct Sobol {
    dirs: Vec<[u32; 32]>,
    scramble_seed: Option<u64>,
}

impl Sobol {
    /// Unscrambled sequence. `dim <= MAX_DIM`.
    pub fn new(dim: usize) -> Option<Self> {
        (1..=MAX_DIM).contains(&dim).then(|| Sobol { dirs: (0..dim).map(direction_numbers).collect(), scramble_seed: None })
    }
    /// Owen-scrambled sequence with the given seed.
    pub fn scrambled(dim: usize, seed: u64) -> Option<Self> {
        Self::new(dim).map(|s| Sobol { scramble_seed: Some(seed), ..s })
    }

    /// The raw 32-bit digits of point `i` in dimension `d`.
    #[inline]
    fn digits(&self, i: u64, d: usize) -> u32 {
        let mut x = 0u32;
        let mut i = i;
        let mut j = 0;
        while i != 0 {
            if i & 1 == 1 {
                x ^= self.dirs[d][j];
            }
            i >>= 1;
            j += 1;
        }
        x
    }

    /// Coordinate `d` of point `i`, in (0, 1).
    pub fn coordinate(&self, i: u64, d: usize) -> f64 {
        let mut x = self.digits(i, d);
        if let Some(seed) = self.scramble_seed {
            let mut y = 0u32;
            for j in 0..32 {
                let prefix = if j == 0 { 0 } else { x >> (32 - j) };
                let flip = (mix_key(&[seed, d as u64, j as u64, prefix as u64]) & 1) as u32;
                y |= (((x >> (31 - j)) & 1) ^ flip) << (31 - j);
            }
            x = y;
        }
        (x as f64 + 0.5) / 4_294_967_296.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first 2^m points of each 2-D projection (dims 1-2) form a (0, m, 2)-net:
    /// every elementary box of volume 2^-m holds exactly one point; this holds
    /// scrambled too (Owen scrambling preserves nets).
    #[test]
    fn first_two_dims_form_a_zero_net() {
        for sob in [Sobol::new(2).unwrap(), Sobol::scrambled(2, 99).unwrap()] {
            let m = 8;
            let n = 1usize << m;
            for k in 0..=m {
                let (bx, by) = (1usize << k, 1usize << (m - k));
                let mut seen = vec![0u8; n];
                for i in 0..n as u64 {
                    let (x, y) = (sob.coordinate(i, 0), sob.coordinate(i, 1));
                    let cell = (x * bx as f64) as usize * by + (y * by as f64) as usize;
                    seen[cell] += 1;
                }
                assert!(seen.iter().all(|&c| c == 1), "k = {k}");
            }
        }
    }

    /// Each 1-D projection of the first 2^m points is stratified: one point per 1/2^m interval.
    #[test]
    fn every_dimension_is_stratified() {
        let sob = Sobol::scrambled(MAX_DIM, 5).unwrap();
        let n = 1024;
        for d in 0..MAX_DIM {
            let mut seen = vec![false; n];
            for i in 0..n as u64 {
                let c = (sob.coordinate(i, d) * n as f64) as usize;
                assert!(!seen[c], "dim {d}");
                seen[c] = true;
            }
        }
    }
}
