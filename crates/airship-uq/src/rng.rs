//! One independent random stream per realization, derived from `(seed, index)`.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// Name of the generator and of the derivation, for manifests and reports.
pub const RNG_ALGORITHM: &str = "Pcg64Mcg (rand_pcg 0.10), stream i seeded with SplitMix64(seed, i)";

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mixer.
#[inline]
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit key from several words, each passed through SplitMix64.
#[inline]
pub fn mix_key(words: &[u64]) -> u64 {
    words.iter().fold(0x243F_6A88_85A3_08D3, |h, &w| splitmix64(h ^ splitmix64(w)))
}

/// The generator of realization `index` in a study seeded with `seed`: a function of
/// `(seed, index)` only, so results never depend on the thread count or the order of execution.
pub fn realization_rng(seed: u64, index: u64) -> Pcg64Mcg {
    let k = mix_key(&[seed, index]);
    let k2 = splitmix64(k ^ 0xA5A5_A5A5_5A5A_5A5A);
    Pcg64Mcg::new(((k as u128) << 64) | (k2 as u128 | 1))
}

/// A generator for study-level randomness (e.g. LHS permutations) identified by `purpose`.
pub fn study_rng(seed: u64, purpose: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(mix_key(&[seed, u64::MAX, purpose]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = realization_rng(7, 3).random();
        let b: u64 = realization_rng(7, 3).random();
        let c: u64 = realization_rng(7, 4).random();
        let d: u64 = realization_rng(8, 3).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }
}
