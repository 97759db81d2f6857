//! Scalars of the hot path: one realization (`f64`) or several realizations in SIMD lanes
//! ([`F64x4`], [`F64x8`]: simba's array-backed vectors, which the compiler maps onto
//! SSE2/AVX/AVX-512 registers).
//!
//! Code written for `T: Real` uses only lane-wise operations: `+ - * /`, `sqrt`, `min`/`max`,
//! selects, this crate's [`crate::atan2`] and [`crate::asin`] (lane-wise arithmetic), and
//! `libm`'s functions applied lane by lane where the hot path has none of its own. A lane therefore
//! carries out exactly the floating-point operations of the same code instantiated with `f64`:
//! batching realizations changes no bit of any of them.

use nalgebra::SimdRealField;

/// A scalar for the equations of motion and the control laws: `f64`, [`F64x4`] or [`F64x8`].
pub trait Real: SimdRealField<Element = f64, SimdBool: std::fmt::Debug + PartialEq> + Copy {}
impl<T: SimdRealField<Element = f64, SimdBool: std::fmt::Debug + PartialEq> + Copy> Real for T {}

/// Four `f64` realizations side by side (one AVX2 register).
pub type F64x4 = simba::simd::AutoF64x4;

/// Eight `f64` realizations side by side (one AVX-512 register).
pub type F64x8 = simba::simd::AutoF64x8;

/// The most lanes of any lane scalar here ([`F64x8`]).
pub const MAX_LANES: usize = 8;

/// Lane `i` of `x` (`x` itself for `f64`).
#[inline(always)]
pub fn lane<T: Real>(x: T, i: usize) -> f64 {
    x.extract(i)
}

/// A `T` whose lane `i` is `f(i)`.
#[inline(always)]
pub fn lanes_from_fn<T: Real>(mut f: impl FnMut(usize) -> f64) -> T {
    let mut x = T::splat(f(0));
    for i in 1..T::LANES {
        x.replace(i, f(i));
    }
    x
}

/// `f` applied to each lane of `x` (for a function the lanes have no lane-wise form of, e.g.
/// `rem_euclid`): each lane gets exactly `f` of its `f64`.
#[inline(always)]
pub fn map_lanes<T: Real>(x: T, f: impl Fn(f64) -> f64) -> T {
    lanes_from_fn(|i| f(lane(x, i)))
}

/// The lane mask of `T` whose lane `i` is `f(i)`.
#[inline(always)]
pub fn mask_from_fn<T: Real>(mut f: impl FnMut(usize) -> bool) -> T::SimdBool {
    lanes_from_fn::<T>(|i| if f(i) { 1.0 } else { 0.0 }).simd_gt(T::zero())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SimdComplexField;

    /// Every lane of a lane-wise expression equals the scalar expression bit for bit,
    /// transcendental functions included.
    #[test]
    fn lanes_compute_the_scalar_operations() {
        let xs = [0.3, -1.7, 2.5e-3, 12.0];
        let ys = [1.1, 0.2, -4.0, 3.0];
        let x: F64x4 = lanes_from_fn(|i| xs[i]);
        let y: F64x4 = lanes_from_fn(|i| ys[i]);
        let v = (x * y + x / y).simd_atan2(y) + (x.simd_sin() * y.simd_cos()).simd_asin() + (x * x + y).simd_abs().simd_sqrt();
        for i in 0..4 {
            let (a, b) = (xs[i], ys[i]);
            let s = (a * b + a / b).atan2(b) + (a.sin() * b.cos()).asin() + (a * a + b).abs().sqrt();
            assert_eq!(lane(v, i).to_bits(), s.to_bits(), "lane {i}");
        }
        assert_eq!(lane(2.5f64, 0), 2.5);
    }

    #[test]
    fn masks_hold_their_lanes() {
        use nalgebra::SimdBool;
        let m = mask_from_fn::<F64x8>(|i| i % 3 == 1);
        assert_eq!(m.bitmask(), 0b1001_0010);
        assert!(mask_from_fn::<f64>(|_| true) && !mask_from_fn::<f64>(|_| false));
    }
}
