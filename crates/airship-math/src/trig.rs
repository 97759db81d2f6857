//! Inverse trigonometric functions written with lane-wise arithmetic, so that four (or eight)
//! realizations evaluate them in one pass instead of one `libm` call per lane.
//!
//! [`atan2`] and [`asin`] are used by the Euler-angle extraction of the hot path (the
//! Santos–Cunha attitude error and the output samples). The `f64` instance and every lane of a
//! lane instance carry out the same operations, so a realization keeps its bits whichever way
//! it is flown. Accuracy against glibc's correctly rounded `atan2` and `asin` (tested below):
//! at most 2 ulp for `atan2` and 3 ulp for `asin`; IEEE special values (signed zeros,
//! infinities, NaN) as in C99 Annex F.
//!
//! Method: octant reduction to `|t| <= tan(pi/8)` with one division, `atan(t)` from the
//! rational approximation `t + t z P(z) / Q(z)`, `z = t^2`, of S. L. Moshier's Cephes library
//! (*Methods and Programs for Mathematical Functions*, 1989; relative error below 1e-16 on
//! `|t| <= 0.66`), and the octant's multiple of `pi/4` added as a two-part constant.

use crate::Real;

/// Numerator coefficients of Cephes `atan`, highest power first (as published; the digits
/// beyond `f64`'s are kept so the source can be checked against the book).
#[allow(clippy::excessive_precision)]
const ATAN_P: [f64; 5] = [
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
];
/// Denominator coefficients of Cephes `atan` (leading coefficient 1), highest power first.
#[allow(clippy::excessive_precision)]
const ATAN_Q: [f64; 5] =
    [2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2, 4.853903996359136964868e2, 1.945506571482613964425e2];
/// `tan(pi/8) = sqrt(2) - 1`, the reduction threshold.
const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
/// `pi/4` rounded to `f64`, and the rest `pi/4 - PIO4_HI`.
const PIO4_HI: f64 = std::f64::consts::FRAC_PI_4;
const PIO4_LO: f64 = 3.061_616_997_868_383e-17;
/// The rounding error of `3 PIO4_HI` in `f64` (exact, by Knuth's two-sum of `2 PIO4_HI + PIO4_HI`).
const THREE_PIO4_ERR: f64 = {
    let (a, b) = (2.0 * PIO4_HI, PIO4_HI);
    let s = a + b;
    let bb = s - a;
    (a - (s - bb)) + (b - bb)
};

/// `atan(t)` for `|t| <= tan(pi/8)`: `t + t z P(z) / Q(z)` with `z = t^2` (Cephes).
#[inline(always)]
fn atan_reduced<T: Real>(t: T) -> T {
    let c = |v: f64| T::splat(v);
    let z = t * t;
    // Horner for P, Estrin for the longer Q (its chain then ends with P's)
    let p = (((c(ATAN_P[0]) * z + c(ATAN_P[1])) * z + c(ATAN_P[2])) * z + c(ATAN_P[3])) * z + c(ATAN_P[4]);
    let z2 = z * z;
    let q = ((z + c(ATAN_Q[0])) * z2 + (c(ATAN_Q[1]) * z + c(ATAN_Q[2]))) * z2 + (c(ATAN_Q[3]) * z + c(ATAN_Q[4]));
    t + t * (z * p / q)
}

/// The four-quadrant arc tangent of `y / x`, in `[-pi, pi]`, lane by lane (C99 `atan2`,
/// within 2 ulp of the correctly rounded value).
///
/// # Example
/// ```
/// let a = airship_math::atan2(1.0_f64, -1.0);
/// assert!((a - 0.75 * std::f64::consts::PI).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn atan2<T: Real>(y: T, x: T) -> T {
    let (zero, one, two, four) = (T::zero(), T::one(), T::splat(2.0), T::splat(4.0));
    let (a, b) = (y.simd_abs(), x.simd_abs());
    // the octant: swap so that num <= den (the comparisons keep a NaN in the quotient)
    let swap = a.simd_gt(b);
    let (num, den) = (b.select(swap, a), a.select(swap, b));
    // beyond tan(pi/8): atan(num/den) = pi/4 + atan((num - den) / (num + den)); not for 0/0
    let big = num.simd_ge(T::splat(TAN_PI_8) * den) & den.simd_ne(zero);
    // both quotients, then the choice: the division does not wait for the comparison
    let quotient = ((num - den) / (num + den)).select(big, num / den);
    // num == den: 0 (also for 0/0 and inf/inf, whose quotient is NaN)
    let t = zero.select(num.simd_eq(den), quotient);
    // result = k pi/4 + s atan(t): k in 0..=4 from the octant, s = +-1
    let mut k = one.select(big, zero);
    let mut s = one;
    k = (two - k).select(swap, k);
    s = (-s).select(swap, s);
    let x_negative = one.simd_copysign(x).simd_lt(zero);
    k = (four - k).select(x_negative, k);
    s = (-s).select(x_negative, s);
    let hi = k * T::splat(PIO4_HI);
    let lo = k * T::splat(PIO4_LO) + T::splat(THREE_PIO4_ERR).select(k.simd_eq(T::splat(3.0)), zero);
    let base = atan_reduced(t);
    (hi + (lo + (-base).select(s.simd_lt(zero), base))).simd_copysign(y)
}

/// The arc sine of `x` in `[-pi/2, pi/2]`, lane by lane, as `atan2(x, sqrt((1 - x)(1 + x)))`
/// (within 3 ulp of the correctly rounded value; NaN outside `[-1, 1]`).
///
/// # Example
/// ```
/// assert!((airship_math::asin(0.5_f64) - std::f64::consts::FRAC_PI_6).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn asin<T: Real>(x: T) -> T {
    let one = T::one();
    atan2(x, ((one - x) * (one + x)).simd_sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{F64x4, lane, lanes_from_fn};
    use nalgebra::{SimdComplexField, SimdValue};

    /// `|a - b|` in units of the spacing of `f64` at `b` (`b` finite).
    fn ulps(a: f64, b: f64) -> f64 {
        let spacing = f64::from_bits(b.abs().to_bits() + 1) - b.abs();
        (a - b).abs() / spacing
    }

    fn scrambled(n: usize) -> Vec<(f64, f64)> {
        let mut next = crate::xorshift(0x9E37_79B9_7F4A_7C15u64);
        (0..n)
            .map(|i| {
                let (u, v) = (next(), next());
                let mag = |w: u64| ((w >> 11) as f64 / (1u64 << 53) as f64) * 10f64.powi((w % 13) as i32 - 9);
                let sign = |w: u64| if w & 1 == 0 { 1.0 } else { -1.0 };
                if i % 3 == 0 {
                    // the attitude-error regime: x near 1, y small
                    (sign(u) * mag(u) * 1e-3, 1.0 - mag(v) * 1e-6)
                } else {
                    (sign(u >> 1) * mag(u), sign(v >> 1) * mag(v))
                }
            })
            .collect()
    }

    #[test]
    fn atan2_is_within_two_ulp_of_libm() {
        let mut worst = 0.0f64;
        for (y, x) in scrambled(200_000) {
            let (a, b) = (atan2(y, x), y.atan2(x));
            worst = worst.max(ulps(a, b));
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        // and not trivially: the reduction and the polynomial do work
        assert!(worst > 0.0);
    }

    #[test]
    fn asin_is_within_three_ulp_of_libm() {
        let mut worst = 0.0f64;
        for (u, v) in scrambled(100_000) {
            let x = (u / (1.0 + u.abs())).clamp(-1.0, 1.0) * if v > 0.0 { 1.0 } else { 1e-4 };
            worst = worst.max(ulps(asin(x), x.asin()));
        }
        for x in [0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 1e-300, 0.999_999_999_999, -0.707_106_781_186_547_5] {
            let (a, b) = (asin(x), f64::asin(x));
            assert!(ulps(a, b) <= 3.0 && a.to_bits() >> 63 == b.to_bits() >> 63, "asin({x}) = {a}, libm {b}");
        }
        assert!(worst <= 3.0, "worst {worst} ulp");
        assert!(asin(1.5f64).is_nan() && asin(f64::NAN).is_nan());
    }

    /// Signed zeros, infinities and NaN as C99 Annex F (and glibc) specify.
    #[test]
    fn atan2_special_values_follow_c99() {
        let (inf, pi) = (f64::INFINITY, std::f64::consts::PI);
        for (y, x) in [
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (1.0, 0.0),
            (-1.0, -0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (inf, inf),
            (-inf, inf),
            (inf, -inf),
            (-inf, -inf),
            (1.0, inf),
            (-1.0, -inf),
            (inf, 1.0),
            (1e-300, 1e300),
            (1e300, -1e-300),
            (1.0, 1.0),
            (-1.0, -1.0),
        ] {
            let (a, b) = (atan2(y, x), f64::atan2(y, x));
            assert!(a == b && a.is_sign_negative() == b.is_sign_negative(), "atan2({y}, {x}) = {a}, libm {b}");
        }
        assert_eq!(atan2(0.0, -1.0), pi);
        assert!(atan2(f64::NAN, 1.0).is_nan() && atan2(1.0, f64::NAN).is_nan() && atan2(f64::NAN, f64::NAN).is_nan());
    }

    /// Each lane gives the scalar function's bits.
    #[test]
    fn lanes_give_the_scalar_bits() {
        let pts = scrambled(4000);
        for c in pts.chunks(4) {
            let y: F64x4 = lanes_from_fn(|i| c[i].0);
            let x: F64x4 = lanes_from_fn(|i| c[i].1);
            let (a, s) = (atan2(y, x), asin(x / (F64x4::splat(1.0) + x.simd_abs())));
            for (i, &(yi, xi)) in c.iter().enumerate() {
                assert_eq!(lane(a, i).to_bits(), atan2(yi, xi).to_bits());
                assert_eq!(lane(s, i).to_bits(), asin(xi / (1.0 + xi.abs())).to_bits());
            }
        }
    }
}
