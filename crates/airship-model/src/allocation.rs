//! Minimum-norm control allocation (Santos–Cunha eq. 44), rotor speed commands, and the
//! hover trim they give.

use crate::{Mat4x6, Vec6};
use airship_math::Real;
use nalgebra::{Vector3, Vector6};

/// An allocation matrix that cannot allocate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum AllocationError {
    /// `Gamma Gamma^T` is singular: the allocation matrix has rank < 4.
    #[error("the allocation matrix Gamma has rank < 4: Gamma Gamma^T is not invertible")]
    RankDeficient,
    /// A rotor's effectiveness outside `[0, 1]` or its largest thrust not a positive number.
    #[error("a rotor effectiveness outside [0, 1] or a largest thrust that is not a positive number")]
    BadRotorRange,
}

/// `fbar = Gamma^T (Gamma Gamma^T)^{-1} [Fbar; Tbar]` (eq. 44), the rotor thrusts of least
/// Euclidean norm that produce the commanded wrench. The pseudo-inverse is computed once.
#[derive(Clone, Debug, PartialEq)]
pub struct MinNormAllocator {
    pinv: nalgebra::Matrix6x4<f64>,
}

impl MinNormAllocator {
    /// Precomputes the right pseudo-inverse of `gamma`.
    ///
    /// # Example
    /// ```
    /// use airship_model::MinNormAllocator;
    /// let k = 3.0811e-7 / 1.2838e-5;
    /// let gamma = nalgebra::Matrix4x6::from_row_slice(&[
    ///     1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
    ///     0.5, -0.5, -1.0, -0.5, 0.5, 1.0,
    ///     -0.866, -0.866, 0.0, 0.866, 0.866, 0.0,
    ///     k, -k, k, -k, k, -k]);
    /// let a = MinNormAllocator::try_new(&gamma).unwrap();
    /// approx::assert_relative_eq!(gamma * a.pseudo_inverse(), nalgebra::Matrix4::identity(), epsilon = 1e-12);
    /// ```
    pub fn try_new(gamma: &Mat4x6) -> Result<Self, AllocationError> {
        let ggt = gamma * gamma.transpose();
        let inv = ggt.try_inverse().ok_or(AllocationError::RankDeficient)?;
        Ok(MinNormAllocator { pinv: gamma.transpose() * inv })
    }

    /// The pseudo-inverse `Gamma^T (Gamma Gamma^T)^{-1}`.
    pub fn pseudo_inverse(&self) -> &nalgebra::Matrix6x4<f64> {
        &self.pinv
    }

    /// Eq. (44): rotor thrusts (N, may be negative) for thrust `f_n` along z_B and body torque `t_b_nm`.
    #[inline(always)]
    pub fn allocate(&self, thrust_n: f64, torque_b_nm: &Vector3<f64>) -> Vector6<f64> {
        allocate_min_norm(&self.pinv, thrust_n, torque_b_nm)
    }
}

/// Eq. (44) with a given pseudo-inverse (for lanes: [`MinNormAllocator::pseudo_inverse`] splatted).
#[inline(always)]
pub fn allocate_min_norm<T: Real>(pinv: &nalgebra::Matrix6x4<T>, thrust_n: T, torque_b_nm: &Vector3<T>) -> Vector6<T> {
    airship_math::mat_mul_vec(pinv, &nalgebra::Vector4::new(thrust_n, torque_b_nm.x, torque_b_nm.y, torque_b_nm.z))
}

/// Rotor speed commands from thrusts: `fbar_i` clamped at `>= 0`, then
/// `omegabar_i = sqrt(fbar_i / k_f)` clamped to `[0, omegabar_max]` (docs/model.md, the Santos–Cunha table).
/// Returns the commands and whether any clamp was active.
#[inline(always)]
pub fn rotor_commands<T: Real>(thrusts_n: &Vector6<T>, thrust_coeff: &[f64; 6], speed_max_rad_s: f64) -> (Vector6<T>, T::SimdBool) {
    // times 1 / k_f rather than divided by k_f: one rounding apart, shorter on the critical path
    let (zero, max) = (T::zero(), T::splat(speed_max_rad_s));
    let mut clamped = zero.simd_ne(zero);
    // a loop, not `map`: nalgebra's `map` is not always inlined, and then it runs without the
    // caller's target features (the AVX2 lane loop)
    let mut w = Vector6::zeros();
    for i in 0..6 {
        let f = thrusts_n[i];
        let wi = (f.simd_max(zero) * T::splat(1.0 / thrust_coeff[i])).simd_sqrt();
        clamped = clamped | f.simd_lt(zero) | wi.simd_gt(max);
        w[i] = wi.simd_min(max);
    }
    (w, clamped)
}

/// Hover-trim rotor speeds, rad/s: eq. (44) applied to the wrench `(hover_thrust_n, 0)` with
/// the allocation matrix `gamma`, then `omega_i = sqrt(f_i / k_f)` clamped to
/// `[0, omegabar_max]`. For the plant, `hover_thrust_n = m g - F^b` at the true densities; for
/// a controller, at its beliefs.
pub fn hover_trim(gamma: &Mat4x6, hover_thrust_n: f64, thrust_coeff: &[f64; 6], speed_max_rad_s: f64) -> Result<Vec6, AllocationError> {
    let f = MinNormAllocator::try_new(gamma)?.allocate(hover_thrust_n, &Vector3::zeros());
    Ok(rotor_commands(&f, thrust_coeff, speed_max_rad_s).0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use airship_math::Vec3;
    use approx::assert_relative_eq;

    fn gamma() -> Mat4x6 {
        crate::allocation_matrix(1.0, 3.0811e-7 / 1.2838e-5)
    }

    /// The trim of a symmetric hexarotor: six equal thrusts of a sixth of the hover thrust
    /// (no torque), so equal speeds `sqrt(F / (6 k_f))`; rank-deficient geometry is refused.
    #[test]
    fn hover_trim_is_six_equal_speeds() {
        let w = hover_trim(&gamma(), 38.149, &[1.2838e-5; 6], 906.66).unwrap();
        for wi in w.iter() {
            assert_relative_eq!(*wi, (38.149f64 / 6.0 / 1.2838e-5).sqrt(), epsilon = 1e-9);
        }
        assert_eq!(hover_trim(&Mat4x6::zeros(), 38.0, &[1e-5; 6], 900.0), Err(AllocationError::RankDeficient));
    }

    #[test]
    fn allocation_is_exact_and_minimum_norm() {
        let g = gamma();
        let a = MinNormAllocator::try_new(&g).unwrap();
        assert_relative_eq!(g * a.pseudo_inverse(), nalgebra::Matrix4::identity(), epsilon = 1e-12);
        let f = a.allocate(40.0, &Vec3::new(1.0, -2.0, 0.1));
        assert_relative_eq!(g * f, nalgebra::Vector4::new(40.0, 1.0, -2.0, 0.1), epsilon = 1e-12);
        // any other exact solution f + n, n in the null space of Gamma, is longer
        // null-space vectors: (I - pinv Gamma) applied to arbitrary vectors
        let proj = nalgebra::Matrix6::identity() - a.pseudo_inverse() * g;
        for j in 0..6 {
            let n = proj.column(j).into_owned();
            assert!(n.norm() > 1e-3);
            assert!((g * n).norm() < 1e-12);
            assert!((f + 0.3 * n).norm() > f.norm());
            assert!(f.dot(&n).abs() < 1e-12);
        }
    }

    #[test]
    fn rotor_commands_clamp() {
        let (w, c) = rotor_commands(&Vec6::new(1.0, -1.0, 0.0, 4.0, 100.0, 2.0), &[1e-2; 6], 50.0);
        assert!(c);
        assert_relative_eq!(w[0], 10.0, epsilon = 1e-12);
        assert_eq!(w[1], 0.0);
        assert_eq!(w[4], 50.0);
    }
}
