//! Aerostatic lift, restoring torque and gravity (Santos–Cunha eqs. 7, 9, 11).

use airship_math::{Real, Vec3, e3_cross_scaled};
use nalgebra::{Matrix3, Vector3};

pub use airship_model::buoyancy_n;

/// Restoring torque in body frame, eq. (9): `T^b_b = d [e3 x] D e3 F^b`, N m.
/// `d` is the CB offset above the CM along `+z_B`; `D = D^{B/G}`.
#[inline(always)]
pub fn restoring_torque_b<T: Real>(cb_offset_m: T, buoyancy_n: T, attitude: &Matrix3<T>) -> Vector3<T> {
    let up_b = attitude.column(2).into_owned(); // D e3: ground "up" in body components
    e3_cross_scaled(&up_b, cb_offset_m * buoyancy_n)
}

/// Gravity force in G, eq. (11): `F^g_g = -m g e3`, N.
#[inline]
pub fn gravity_force_g(mass_kg: f64, gravity_m_s2: f64) -> Vec3 {
    Vec3::new(0.0, 0.0, -mass_kg * gravity_m_s2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use airship_math::attitude_from_euler123;

    /// A tilt by `phi` about x_B: the CB, d above the CM, is displaced sideways; the
    /// torque `d z_B x F^b e3` has magnitude `d F^b sin(phi)` and points against the tilt.
    #[test]
    fn small_tilt_is_restored() {
        let (d, fb) = (0.85, 62.6);
        for &phi in &[0.01f64, -0.05, 0.2] {
            let dm = attitude_from_euler123(phi, 0.0, 0.0);
            let t = restoring_torque_b(d, fb, &dm);
            assert!((t.norm() - d * fb * phi.abs().sin()).abs() < 1e-12);
            // torque about x opposes the roll angle: restoring
            assert!(t.x * phi < 0.0);
            assert!(t.y.abs() < 1e-15 && t.z.abs() < 1e-15);
        }
        let dm = attitude_from_euler123(0.0, 0.1, 0.0);
        let t = restoring_torque_b(d, fb, &dm);
        assert!(t.y < 0.0 && (t.norm() - d * fb * 0.1f64.sin()).abs() < 1e-12);
    }
}
