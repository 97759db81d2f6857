//! Saturations: componentwise clamp to a box (Santos–Cunha eqs. 34-35) and the
//! ball saturation `sat_Delta(x) = x min(1, Delta/|x|)` (Hua et al. eqs. 18 and 28).

use crate::Real;
use nalgebra::Vector3;

/// Componentwise clamp of `x` to the box `[lo, hi]`, Santos–Cunha eqs. (34)-(35).
///
/// # Example
/// ```
/// use airship_math::{clamp_box, Vec3};
/// let y = clamp_box(&Vec3::new(-9.0, 0.5, 70.0), &Vec3::new(-5.8, -5.8, 2.7), &Vec3::new(5.8, 5.8, 54.6));
/// assert_eq!(y, Vec3::new(-5.8, 0.5, 54.6));
/// ```
#[inline(always)]
pub fn clamp_box<T: Real>(x: &Vector3<T>, lo: &Vector3<T>, hi: &Vector3<T>) -> Vector3<T> {
    Vector3::new(x.x.simd_max(lo.x).simd_min(hi.x), x.y.simd_max(lo.y).simd_min(hi.y), x.z.simd_max(lo.z).simd_min(hi.z))
}

/// As [`clamp_box`], also returning which components were saturated (per lane).
#[inline(always)]
pub fn clamp_box_flags<T: Real>(x: &Vector3<T>, lo: &Vector3<T>, hi: &Vector3<T>) -> (Vector3<T>, [T::SimdBool; 3]) {
    let y = clamp_box(x, lo, hi);
    (y, [y.x.simd_ne(x.x), y.y.simd_ne(x.y), y.z.simd_ne(x.z)])
}

/// Ball saturation `sat_Delta(x) = x min(1, Delta/|x|)`, Hua et al. eq. (18) / (28).
/// Returns `x` unchanged inside the ball of radius `delta` and its radial projection outside.
/// Lane-wise for any [`Real`].
#[inline(always)]
pub fn ball_saturate<T: Real>(x: &Vector3<T>, delta: f64) -> Vector3<T> {
    let n = x.norm();
    let inside = n.simd_le(T::splat(delta));
    let scaled = x * (T::splat(delta) / n);
    Vector3::new(x.x.select(inside, scaled.x), x.y.select(inside, scaled.y), x.z.select(inside, scaled.z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    #[test]
    fn clamp_is_identity_inside_and_projects_outside() {
        let lo = Vec3::new(-1.0, -2.0, 0.0);
        let hi = Vec3::new(1.0, 2.0, 3.0);
        let inside = Vec3::new(0.5, -1.5, 2.9);
        assert_eq!(clamp_box(&inside, &lo, &hi), inside);
        let (y, f) = clamp_box_flags(&Vec3::new(5.0, -5.0, 1.0), &lo, &hi);
        assert_eq!(y, Vec3::new(1.0, -2.0, 1.0));
        assert_eq!(f, [true, true, false]);
    }

    #[test]
    fn ball_saturation_keeps_direction_and_bounds_norm() {
        let x = Vec3::new(3.0, 4.0, 0.0);
        let y = ball_saturate(&x, 1.0);
        assert!((y.norm() - 1.0).abs() < 1e-15);
        assert!((y.normalize() - x.normalize()).norm() < 1e-15);
        assert_eq!(ball_saturate(&x, 10.0), x);
    }
}
