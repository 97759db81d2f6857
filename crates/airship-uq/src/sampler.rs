//! Designs on the unit cube: plain Monte Carlo, Latin hypercube, scrambled Sobol'.
//! Point `i` is a function of `(seed, i)` (and, for LHS, of `n`), so a study is
//! reproducible whatever the thread count, and can be split into shards.

use crate::UqError;
use crate::replicate::Replicates;
use crate::rng::{mix_key, realization_rng, study_rng};
use crate::sobol::{MAX_DIM, Sobol};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// Which design.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    /// Independent uniform points (the paper's Monte Carlo).
    #[default]
    Mc,
    /// Latin hypercube: each 1/n stratum of each input holds one point.
    Lhs,
    /// Owen-scrambled Sobol' points (randomised quasi-Monte Carlo).
    Sobol,
}

impl SamplerKind {
    /// The CLI / JSON name.
    pub fn name(&self) -> &'static str {
        match self {
            SamplerKind::Mc => "mc",
            SamplerKind::Lhs => "lhs",
            SamplerKind::Sobol => "sobol",
        }
    }
}

/// A design of `n` points in `[0, 1)^dim`, made of `R` independent randomizations
/// ([`Replicates`]: contiguous blocks of the index) so that its error can be estimated
/// honestly ([`crate::replicate`]). With `R = 1` it is one design of `n` points.
#[derive(Clone, Debug)]
pub struct Design {
    kind: SamplerKind,
    seed: u64,
    n: usize,
    dim: usize,
    replicates: Replicates,
    /// LHS: per replicate, per input, the stratum of each of the replicate's points.
    lhs_strata: Vec<Vec<Vec<u32>>>,
    /// Sobol': one scrambling per replicate.
    sobol: Vec<Sobol>,
}

impl Design {
    /// Builds one design of `n` points (a single replicate). Sobol' supports up to 16 inputs
    /// and n <= 2^32.
    pub fn try_new(kind: SamplerKind, seed: u64, n: usize, dim: usize) -> Result<Self, UqError> {
        Self::try_replicated(kind, seed, n, dim, 1)
    }

    /// Builds a design of `n` points as `replicates` independent randomizations of about
    /// `n / replicates` points each (held to `1..=n`): replicate `k` is an LHS of its own size, or
    /// its own scrambling of the Sobol' sequence (points `0..size` of it). Plain Monte Carlo
    /// points are independent whatever `replicates` is. Replicate `k`'s randomization is seeded
    /// from `(seed, k)`; with one replicate, from `seed` itself (the design of [`Design::try_new`]).
    pub fn try_replicated(kind: SamplerKind, seed: u64, n: usize, dim: usize, replicates: usize) -> Result<Self, UqError> {
        if n == 0 {
            return Err(UqError::BadSampleSize("the number of realizations must be >= 1".into()));
        }
        let reps = Replicates::new(n, replicates);
        let seed_of = |k: usize| if reps.count() == 1 { seed } else { mix_key(&[seed, REPLICATE_STREAM, k as u64]) };
        let mut d = Design { kind, seed, n, dim, replicates: reps, lhs_strata: Vec::new(), sobol: Vec::new() };
        match kind {
            SamplerKind::Mc => {}
            SamplerKind::Lhs => {
                if n > u32::MAX as usize {
                    return Err(UqError::BadSampleSize("LHS supports at most 2^32 - 1 realizations".into()));
                }
                d.lhs_strata = (0..reps.count())
                    .map(|k| {
                        let m = reps.range(k).len();
                        (0..dim)
                            .map(|j| {
                                let mut rng = study_rng(seed_of(k), j as u64);
                                let mut p: Vec<u32> = (0..m as u32).collect();
                                for i in (1..m).rev() {
                                    p.swap(i, rng.random_range(0..=i));
                                }
                                p
                            })
                            .collect()
                    })
                    .collect();
            }
            SamplerKind::Sobol => {
                if dim > MAX_DIM {
                    return Err(UqError::BadSampleSize(format!("the Sobol sampler supports at most {MAX_DIM} inputs")));
                }
                d.sobol = (0..reps.count()).filter_map(|k| Sobol::scrambled(dim.max(1), seed_of(k))).collect();
            }
        }
        Ok(d)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.n
    }
    /// True if the design has no points (never: `n >= 1`).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// The kind.
    pub fn kind(&self) -> SamplerKind {
        self.kind
    }
    /// How the points split into independent replicates.
    pub fn replicates(&self) -> Replicates {
        self.replicates
    }

    /// Point `i` (0-based) into `out` (length `dim`).
    pub fn point(&self, i: usize, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.dim);
        match self.kind {
            SamplerKind::Mc => {
                let mut rng = realization_rng(self.seed, i as u64);
                for o in out.iter_mut() {
                    *o = open01(&mut rng);
                }
            }
            SamplerKind::Lhs => {
                let k = self.replicates.of(i);
                let range = self.replicates.range(k);
                let (local, m) = (i - range.start, range.len() as f64);
                let mut rng = realization_rng(self.seed, i as u64);
                for (j, o) in out.iter_mut().enumerate() {
                    *o = (self.lhs_strata[k][j][local] as f64 + open01(&mut rng)) / m;
                }
            }
            SamplerKind::Sobol => {
                let k = self.replicates.of(i);
                let local = (i - self.replicates.range(k).start) as u64;
                let s = &self.sobol[k];
                for (j, o) in out.iter_mut().enumerate() {
                    *o = s.coordinate(local, j);
                }
            }
        }
    }
}

/// The study-level stream that seeds the replicates' randomizations.
const REPLICATE_STREAM: u64 = 0x5245_504C_4943_4154;

/// A uniform draw in the open interval (0, 1) (53 random bits, offset by half an ulp). The
/// largest, `(2^53 - 1/2) / 2^53`, rounds to 1 in double precision, so it is held at the largest
/// double below 1 (an inverse CDF at 1 is infinite).
#[inline]
pub fn open01(rng: &mut impl Rng) -> f64 {
    (((rng.next_u64() >> 11) as f64 + 0.5) / 9_007_199_254_740_992.0).min(1.0 - f64::EPSILON / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lhs_is_stratified_per_input() {
        let n = 97;
        let d = Design::try_new(SamplerKind::Lhs, 3, n, 3).unwrap();
        let mut seen = vec![vec![false; n]; 3];
        let mut p = [0.0; 3];
        for i in 0..n {
            d.point(i, &mut p);
            for j in 0..3 {
                let c = (p[j] * n as f64) as usize;
                assert!(!seen[j][c]);
                seen[j][c] = true;
            }
        }
    }

    /// Each replicate of a replicated LHS is a Latin hypercube of its own size, and one
    /// replicate is the single design of `try_new` (the same bits).
    #[test]
    fn every_replicate_of_an_lhs_is_stratified() {
        let (n, r) = (100, 16);
        let d = Design::try_replicated(SamplerKind::Lhs, 3, n, 2, r).unwrap();
        let mut p = [0.0; 2];
        for k in 0..r {
            let range = d.replicates().range(k);
            let m = range.len();
            let mut seen = vec![vec![false; m]; 2];
            for i in range {
                d.point(i, &mut p);
                for j in 0..2 {
                    let c = (p[j] * m as f64) as usize;
                    assert!(!seen[j][c], "replicate {k} input {j} stratum {c} twice");
                    seen[j][c] = true;
                }
            }
        }
        let (one, single) =
            (Design::try_replicated(SamplerKind::Lhs, 3, 50, 2, 1).unwrap(), Design::try_new(SamplerKind::Lhs, 3, 50, 2).unwrap());
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        for i in 0..50 {
            one.point(i, &mut a);
            single.point(i, &mut b);
            assert_eq!(a, b);
        }
    }

    /// A Sobol' replicate of 2^k points holds one point in each of the 2^k elementary
    /// intervals of one coordinate (the (0, 1)-sequence property survives scrambling), and
    /// different replicates are scrambled differently.
    #[test]
    fn every_replicate_of_a_sobol_design_is_balanced_and_its_own() {
        let d = Design::try_replicated(SamplerKind::Sobol, 11, 256, 3, 4).unwrap();
        let mut p = [0.0; 3];
        let mut firsts = Vec::new();
        for k in 0..4 {
            let mut seen = [false; 64];
            for i in d.replicates().range(k) {
                d.point(i, &mut p);
                let c = (p[1] * 64.0) as usize;
                assert!(!seen[c]);
                seen[c] = true;
            }
            d.point(d.replicates().range(k).start, &mut p);
            firsts.push(p[0]);
        }
        firsts.dedup();
        assert_eq!(firsts.len(), 4);
    }

    /// The largest 53-bit draw would round to exactly 1 without the hold.
    #[test]
    fn open01_never_reaches_one() {
        struct Max;
        impl rand::TryRng for Max {
            type Error = std::convert::Infallible;
            fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
                Ok(u32::MAX)
            }
            fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
                Ok(u64::MAX)
            }
            fn try_fill_bytes(&mut self, d: &mut [u8]) -> Result<(), Self::Error> {
                d.fill(0xff);
                Ok(())
            }
        }
        assert_eq!(open01(&mut Max), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(((u64::MAX >> 11) as f64 + 0.5) / 9_007_199_254_740_992.0, 1.0, "the case the hold is for");
    }

    #[test]
    fn points_depend_only_on_seed_and_index() {
        for kind in [SamplerKind::Mc, SamplerKind::Lhs, SamplerKind::Sobol] {
            let a = Design::try_new(kind, 11, 64, 2).unwrap();
            let b = Design::try_new(kind, 11, 64, 2).unwrap();
            let (mut p, mut q) = ([0.0; 2], [0.0; 2]);
            a.point(40, &mut p);
            b.point(40, &mut q);
            assert_eq!(p, q);
            assert!(p.iter().all(|&x| x > 0.0 && x < 1.0));
        }
    }
}
