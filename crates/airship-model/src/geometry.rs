//! The thrust/torque allocation matrix Gamma (Santos–Cunha eqs. 5-6).

use crate::Mat4x6;

/// `Gamma` of eq. (6): `[F^c; T^c_b] = Gamma f`, with `f` the six rotor thrusts (N),
/// `F^c` the total thrust along `+z_B` (N) and `T^c_b` the control torque (N m, body frame).
///
/// Rotor `i` sits at azimuth `30 deg - 60 deg (i - 1)` from `x_B` at distance `l`
/// (x forward bisects rotors 1 and 2, numbering clockwise seen from above), and its
/// reaction torque about `z_B` is `+k f_i` for odd `i`, `-k f_i` for even `i`, `k = k_tau / k_f`.
///
/// # Example
/// ```
/// let g = airship_model::allocation_matrix(1.0, 0.024);
/// // equal thrusts: pure lift, no torque
/// let f = nalgebra::Vector6::repeat(2.0);
/// approx::assert_relative_eq!(g * f, nalgebra::Vector4::new(12.0, 0.0, 0.0, 0.0), epsilon = 1e-12);
/// ```
pub fn allocation_matrix(arm_length_m: f64, torque_to_thrust_m: f64) -> Mat4x6 {
    allocation_matrix_per_rotor(arm_length_m, [torque_to_thrust_m; 6])
}

/// Gamma (eq. 6) for rotors of different drag-to-thrust ratios `k_i = k_tau,i / k_f,i`, m
/// (rotor 1 first): column `i` is rotor `i`'s thrust, its moment arm and `±k_i` (the spin
/// direction alternates, rotor 1 counter-clockwise). Equal ratios give [`allocation_matrix`].
pub fn allocation_matrix_per_rotor(arm_length_m: f64, k: [f64; 6]) -> Mat4x6 {
    let l = arm_length_m;
    let h = 3f64.sqrt() / 2.0 * l;
    #[rustfmt::skip]
    let gamma = Mat4x6::new(
        1.0,      1.0,      1.0,   1.0,      1.0,     1.0,
        l / 2.0, -l / 2.0, -l,    -l / 2.0,  l / 2.0, l,
        -h,      -h,       0.0,    h,        h,       0.0,
        k[0],    -k[1],    k[2],  -k[3],     k[4],    -k[5],
    );
    gamma
}

#[cfg(test)]
mod tests {
    use super::*;
    use airship_math::Vec3;
    use approx::assert_relative_eq;

    /// Each column of rows 2-3 is `p_i x e3` for a rotor at azimuth `30 - 60 (i-1)` deg.
    #[test]
    fn rows_are_moments_of_rotor_thrusts() {
        let g = allocation_matrix(1.3, 0.02);
        for i in 0..6 {
            let az = (30.0 - 60.0 * i as f64).to_radians();
            let p = Vec3::new(1.3 * az.cos(), 1.3 * az.sin(), 0.0);
            let m = p.cross(&Vec3::z());
            assert_relative_eq!(g[(1, i)], m.x, epsilon = 1e-12);
            assert_relative_eq!(g[(2, i)], m.y, epsilon = 1e-12);
        }
    }

    /// Per-rotor drag ratios go to their own columns, with the alternating spin sign; equal
    /// ratios are exactly the shared matrix.
    #[test]
    fn per_rotor_ratios_fill_the_yaw_row_column_by_column() {
        let k = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06];
        let g = allocation_matrix_per_rotor(1.2, k);
        for i in 0..6 {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            assert_eq!(g[(3, i)], sign * k[i]);
        }
        assert_eq!(allocation_matrix_per_rotor(1.2, [0.02; 6]), allocation_matrix(1.2, 0.02));
    }
}
