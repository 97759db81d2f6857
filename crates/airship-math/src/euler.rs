//! Euler 1-2-3 angles and the attitude matrix `D = D^{B/G}` (Santos–Cunha eq. 42).

use crate::trig::{asin, atan2};
use crate::{Mat3, Real};
use nalgebra::{Matrix3, Vector3};

/// Euler angles of the 1-2-3 sequence, in radians: roll `phi` (about x), pitch
/// `theta` (about y), yaw `psi` (about z). See the crate docs for the convention.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct EulerAngles123<T: Real = f64> {
    /// Roll angle phi, rad.
    pub roll_rad: T,
    /// Pitch angle theta, rad, in [-pi/2, pi/2].
    pub pitch_rad: T,
    /// Yaw angle psi, rad.
    pub yaw_rad: T,
}

impl<T: Real> EulerAngles123<T> {
    /// The angles as a vector `[phi, theta, psi]`.
    pub fn as_vector(&self) -> Vector3<T> {
        Vector3::new(self.roll_rad, self.pitch_rad, self.yaw_rad)
    }
}

impl EulerAngles123 {
    /// The inclination of `z_B` from the vertical `e3`, rad in `[0, pi]`: `acos(cos(phi) cos(theta))`
    /// (the (3,3) entry of eq. 42's `D`, `e3 . D^T e3`; the heading does not enter).
    pub fn inclination_rad(&self) -> f64 {
        (self.roll_rad.cos() * self.pitch_rad.cos()).clamp(-1.0, 1.0).acos()
    }
}

/// Attitude matrix from Euler 1-2-3 angles, Santos–Cunha eq. (42):
/// `D = R3(psi) R2(theta) R1(phi)` with passive elementary rotations.
///
/// # Example
/// ```
/// use airship_math::attitude_from_euler123;
/// let d = attitude_from_euler123(0.1, 0.2, 0.3);
/// // third row is [s theta, -c theta s phi, c theta c phi] (eq. 39)
/// approx::assert_relative_eq!(d[(2, 0)], 0.2f64.sin(), epsilon = 1e-15);
/// approx::assert_relative_eq!(d[(2, 1)], -0.2f64.cos() * 0.1f64.sin(), epsilon = 1e-15);
/// ```
pub fn attitude_from_euler123(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> Mat3 {
    attitude_from_euler123_sin_cos(roll_rad.sin_cos(), pitch_rad.sin_cos(), yaw_rad.sin_cos())
}

/// Eq. (42) from the sines and cosines `(s, c)` of roll, pitch and yaw (for callers that have
/// them without the angles, e.g. the Santos–Cunha attitude command, eqs. 40-41).
#[inline(always)]
pub fn attitude_from_euler123_sin_cos<T: Real>((sf, cf): (T, T), (st, ct): (T, T), (sp, cp): (T, T)) -> Matrix3<T> {
    Matrix3::new(
        cp * ct,
        cp * st * sf + sp * cf,
        -cp * st * cf + sp * sf,
        -sp * ct,
        -sp * st * sf + cp * cf,
        sp * st * cf + cp * sf,
        st,
        -ct * sf,
        ct * cf,
    )
}

/// Euler 1-2-3 angles of an attitude matrix (inverse of eq. 42, Markley & Crassidis):
/// `theta = asin(D31)`, `phi = atan2(-D32, D33)`, `psi = atan2(-D21, D11)` (1-based).
/// `D31` is clamped to [-1, 1] so rounding never produces NaN. [`atan2`] and [`asin`] are this
/// crate's lane-wise ones (within 2 and 3 ulp of `libm`'s).
///
/// **Gimbal lock.** At `cos(theta) = 0` exactly (`D32 = D33 = 0`, pitch `±pi/2`) roll and yaw
/// are not separable: only `psi ± phi` is defined. The branch taken there is `phi = 0`,
/// `psi = atan2(D12, D22)` (which is `psi + phi` at `theta = pi/2` and `psi - phi` at
/// `-pi/2`), so eq. (42) of the returned angles gives back `D`. Everywhere else `phi` and `psi`
/// are the formulas above, whose accuracy degrades like `eps / cos(theta)` near the lock.
#[inline(always)]
pub fn euler123_from_attitude<T: Real>(d: &Matrix3<T>) -> EulerAngles123<T> {
    let e = euler123_vector_from_attitude(d);
    EulerAngles123 { roll_rad: e.x, pitch_rad: e.y, yaw_rad: e.z }
}

/// [`euler123_from_attitude`] as the vector `[phi, theta, psi]`, for any [`Real`] (lanes too).
#[inline(always)]
pub fn euler123_vector_from_attitude<T: Real>(d: &Matrix3<T>) -> Vector3<T> {
    let (zero, one) = (T::zero(), T::one());
    // gimbal lock (see `euler123_from_attitude`): the yaw from the rows that keep it, roll 0
    let lock = d[(2, 1)].simd_eq(zero) & d[(2, 2)].simd_eq(zero);
    let (yaw_y, yaw_x) = (d[(0, 1)].select(lock, -d[(1, 0)]), d[(1, 1)].select(lock, d[(0, 0)]));
    Vector3::new(zero.select(lock, atan2(-d[(2, 1)], d[(2, 2)])), asin(d[(2, 0)].simd_clamp(-one, one)), atan2(yaw_y, yaw_x))
}

/// [`euler123_vector_from_attitude`] of the attitude error `a b^T` (e.g. `D Dbar^T`), from
/// the five entries of the product that the angles read, each summed as in
/// [`crate::mat3_mul`] (so the angles have the bits of the full product's).
#[inline(always)]
pub fn euler123_vector_of_error<T: Real>(a: &Matrix3<T>, b: &Matrix3<T>) -> Vector3<T> {
    let e = |i: usize, j: usize| a[(i, 0)] * b[(j, 0)] + a[(i, 1)] * b[(j, 1)] + a[(i, 2)] * b[(j, 2)];
    let one = T::one();
    Vector3::new(atan2(-e(2, 1), e(2, 2)), asin(e(2, 0).simd_clamp(-one, one)), atan2(-e(1, 0), e(0, 0)))
}

#[cfg(test)]
mod tests {

    /// The inclination is the angle between z_B (in G: `D^T e3`) and e3, for any heading.
    #[test]
    fn inclination_is_the_angle_of_z_b_from_the_vertical() {
        for &(r, p, y) in &[(0.0, 0.0, 1.0), (0.3, -0.2, 2.5), (-1.2, 0.9, -0.4), (3.0, 0.1, 0.0)] {
            let d = attitude_from_euler123(r, p, y);
            let z_b = d.transpose() * crate::Vec3::z();
            let angle = z_b.dot(&crate::Vec3::z()).clamp(-1.0, 1.0).acos();
            let e = EulerAngles123 { roll_rad: r, pitch_rad: p, yaw_rad: y };
            assert!((e.inclination_rad() - angle).abs() < 1e-12, "{r} {p} {y}");
        }
    }
    use super::*;
    use crate::Vec3;
    use approx::assert_relative_eq;

    fn r1(a: f64) -> Mat3 {
        let (s, c) = a.sin_cos();
        Mat3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)
    }
    fn r2(a: f64) -> Mat3 {
        let (s, c) = a.sin_cos();
        Mat3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
    }
    fn r3(a: f64) -> Mat3 {
        let (s, c) = a.sin_cos();
        Mat3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
    }

    #[test]
    fn eq42_is_product_of_elementary_rotations() {
        for &(f, t, p) in &[(0.1, 0.2, 0.3), (-1.0, 0.7, 2.5), (3.0, -1.4, -2.9)] {
            let d = attitude_from_euler123(f, t, p);
            assert_relative_eq!(d, r3(p) * r2(t) * r1(f), epsilon = 1e-14);
            assert_relative_eq!(d * d.transpose(), Mat3::identity(), epsilon = 1e-14);
            assert_relative_eq!(d.determinant(), 1.0, epsilon = 1e-14);
        }
    }

    #[test]
    fn euler_round_trip() {
        let n = 7;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let f = -3.0 + 6.0 * i as f64 / (n - 1) as f64;
                    let t = -1.5 + 3.0 * j as f64 / (n - 1) as f64;
                    let p = -3.1 + 6.2 * k as f64 / (n - 1) as f64;
                    let e = euler123_from_attitude(&attitude_from_euler123(f, t, p));
                    assert_relative_eq!(e.roll_rad, f, epsilon = 1e-9);
                    assert_relative_eq!(e.pitch_rad, t, epsilon = 1e-12);
                    assert_relative_eq!(e.yaw_rad, p, epsilon = 1e-9);
                }
            }
        }
    }

    #[test]
    fn error_angles_from_five_entries_equal_the_full_product() {
        for i in 0..200 {
            let f = i as f64 * 0.37;
            let a = attitude_from_euler123(f.sin(), 0.5 * f.cos(), 3.0 * (0.3 * f).sin());
            let b = attitude_from_euler123(0.2 * f.cos(), -0.4 * f.sin(), f);
            let full = euler123_vector_from_attitude(&crate::mat3_mul(&a, &b.transpose()));
            assert_eq!(euler123_vector_of_error(&a, &b).map(f64::to_bits), full.map(f64::to_bits));
        }
    }

    #[test]
    fn passive_convention_maps_ground_to_body() {
        // yaw by +90 deg: the ground x axis is seen along body -y.
        let d = attitude_from_euler123(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let xb = d * Vec3::x();
        assert_relative_eq!(xb, -Vec3::y(), epsilon = 1e-15);
    }
}
