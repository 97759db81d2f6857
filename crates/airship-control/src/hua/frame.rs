//! The z-up vehicle seen in the paper's NED frames.

use airship_math::Real;
use nalgebra::{Matrix3, Vector3};

/// The rotation of pi about x applied to both frames: a z-up vehicle with thrust along
/// `+z_B` seen as the paper's NED vehicle with thrust along `-k_B`. Involutive: `F = F^T = F^-1`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameAdapter;

impl FrameAdapter {
    const F: [f64; 3] = [1.0, -1.0, -1.0];
    /// A vector (either frame).
    #[inline(always)]
    pub fn vec<T: Real>(&self, v: &Vector3<T>) -> Vector3<T> {
        Vector3::new(v.x * T::splat(Self::F[0]), v.y * T::splat(Self::F[1]), v.z * T::splat(Self::F[2]))
    }
    /// The paper's `R` (body' -> inertial') from a passive `D = D^{B/G}` of the z-up vehicle: `F D^T F`.
    #[inline(always)]
    pub fn rotation_from_attitude<T: Real>(&self, d: &Matrix3<T>) -> Matrix3<T> {
        let f = Matrix3::from_diagonal(&Vector3::new(T::splat(Self::F[0]), T::splat(Self::F[1]), T::splat(Self::F[2])));
        f * d.transpose() * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use airship_math::{Mat3, Vec3};

    #[test]
    fn frame_adapter_is_a_rotation_of_pi_about_x() {
        let a = FrameAdapter;
        let v = Vec3::new(1.0, 2.0, 3.0);
        assert_eq!(a.vec(&a.vec(&v)), v);
        // a level z-up vehicle is a level NED vehicle: R = I; its thrust +z_B is -k_B in NED
        assert_eq!(a.rotation_from_attitude(&Mat3::identity()), Mat3::identity());
        assert_eq!(a.vec(&Vec3::z()), -Vec3::z());
        let d = airship_math::attitude_from_euler123(0.3, -0.2, 0.5);
        let r = a.rotation_from_attitude(&d);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
    }
}
