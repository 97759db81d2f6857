//! SO(3) helpers: skew matrix, re-orthonormalisation, Euler-angle error kinematics.

use crate::{Mat3, Real, Vec3};
use nalgebra::{Matrix3, Vector3};

/// Skew-symmetric cross-product matrix `[a x]` (Santos–Cunha eq. 1): `skew(a) * b == a.cross(b)`.
///
/// # Example
/// ```
/// use airship_math::{skew, Vec3};
/// let a = Vec3::new(1.0, 2.0, 3.0);
/// let b = Vec3::new(-0.5, 0.25, 4.0);
/// approx::assert_relative_eq!(skew(&a) * b, a.cross(&b), epsilon = 1e-15);
/// ```
#[inline(always)]
pub fn skew<T: Real>(a: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -a.z, a.y, a.z, z, -a.x, -a.y, a.x, z)
}

/// `-[a x] b`, e.g. `Ddot = -[Omega x] D` (Santos–Cunha eq. 14), written column by column as
/// `b_j x a` without the products with the zero diagonal of `[a x]`. Entry for entry it has the
/// bits of `mat3_mul(&-skew(a), b)`, except that an entry that is exactly zero may differ in
/// the sign of the zero (the skipped terms are signed zeros).
#[inline(always)]
pub fn neg_skew_mul<T: Real>(a: &Vector3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    let x = |j: usize| b[(1, j)] * a.z - b[(2, j)] * a.y;
    let y = |j: usize| b[(2, j)] * a.x - b[(0, j)] * a.z;
    let z = |j: usize| b[(0, j)] * a.y - b[(1, j)] * a.x;
    Matrix3::new(x(0), x(1), x(2), y(0), y(1), y(2), z(0), z(1), z(2))
}

/// `s (e3 x u) = s (-u_y, u_x, 0)` without the products with the zero components of `e3`.
/// The third component is `-0.0`, the additive identity (`x + -0.0 == x` for every `x`), so
/// adding the result to a vector costs nothing there. Up to the sign of zero entries, the bits
/// of `e3.cross(u) * s`.
#[inline(always)]
pub fn e3_cross_scaled<T: Real>(u: &Vector3<T>, s: T) -> Vector3<T> {
    Vector3::new(-u.y * s, u.x * s, T::splat(-0.0))
}

/// `s (u x e3) = s (u_y, -u_x, 0)`, like [`e3_cross_scaled`] (third component `-0.0`).
#[inline(always)]
pub fn cross_e3_scaled<T: Real>(u: &Vector3<T>, s: T) -> Vector3<T> {
    Vector3::new(u.y * s, -u.x * s, T::splat(-0.0))
}

/// `v + s e3`, without the products with the zero components of `e3` (the bits of
/// `v + e3 * s` up to the sign of zero entries).
#[inline(always)]
pub fn add_e3_scaled<T: Real>(v: &Vector3<T>, s: T) -> Vector3<T> {
    Vector3::new(v.x, v.y, v.z + s)
}

/// Projects a nearly orthogonal matrix back onto SO(3).
///
/// Uses one step of the symmetric (polar) correction `D <- D (3 I - D^T D) / 2`,
/// which converges quadratically and is exact to first order in the drift; apply it
/// after each integration step, when the drift is ~1e-16, and it is exact to
/// rounding. For large drift, call it repeatedly.
#[inline(always)]
pub fn orthonormalize<T: Real>(d: &Matrix3<T>) -> Matrix3<T> {
    // D^T D is symmetric to the bit (each entry sums the same products in the same order),
    // so the six entries on and above the diagonal are computed and mirrored
    let s = |i: usize, j: usize| d[(0, i)] * d[(0, j)] + d[(1, i)] * d[(1, j)] + d[(2, i)] * d[(2, j)];
    let (s01, s02, s12) = (s(0, 1), s(0, 2), s(1, 2));
    let (three, zero) = (T::splat(3.0), T::zero());
    let c = Matrix3::new(
        three - s(0, 0),
        zero - s01,
        zero - s02,
        zero - s01,
        three - s(1, 1),
        zero - s12,
        zero - s02,
        zero - s12,
        three - s(2, 2),
    );
    mat3_mul(d, &c) * T::splat(0.5)
}

/// The attitude after the body turns by the rotation vector `phi_b` (rad, in B):
/// `exp(-[phi_b x]) D`, the exact solution of `Ddot = -[Omega x] D` (Santos–Cunha eq. 14) over
/// a time `t` with a constant body rate `Omega = phi_b / t` (`D = D^{B/G}`, passive).
pub fn rotate_body(d: &Mat3, phi_b: &Vec3) -> Mat3 {
    nalgebra::Rotation3::new(-phi_b).matrix() * d
}

/// The rotation vector `e` (rad, in B) that takes attitude `from` to attitude `to`:
/// `to = exp(-[e x]) from` ([`rotate_body`]`(from, e) == to`), `|e| <= pi`. For small errors,
/// `e ~ -vex(to from^T - I)`.
pub fn body_rotation_between(from: &Mat3, to: &Mat3) -> Vec3 {
    -rotation_log(&(to * from.transpose()))
}

/// The rotation vector `a` of a rotation matrix `R = exp([a x])`, `|a| <= pi`: the angle from
/// `atan2(|v|, (tr R - 1) / 2)` with `v = vex(R - R^T) / 2 = sin(angle) axis` (no `acos`, so a
/// matrix a rounding error off SO(3) near the identity gives no NaN); near a half turn the axis
/// from the symmetric part, `n n^T = ((R + R^T) / 2 - cos(angle) I) / (1 - cos(angle))`.
fn rotation_log(r: &Mat3) -> Vec3 {
    let v = Vec3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5;
    let (s, c) = (v.norm(), 0.5 * (r.trace() - 1.0));
    let angle = s.atan2(c);
    if c > -0.99 {
        // angle / sin(angle), 1 at the identity
        return if s < 1e-300 { v } else { v * (angle / s) };
    }
    let b = ((r + r.transpose()) * 0.5 - Mat3::identity() * c) / (1.0 - c);
    let k = (0..3).max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)])).unwrap_or(0);
    let n = b.column(k) / b[(k, k)].max(f64::MIN_POSITIVE).sqrt();
    let n = if n.dot(&v) < 0.0 { -n } else { n.into_owned() };
    n.normalize() * angle
}

/// Euler 1-2-3 angle-rate matrix `A(eps)` of Santos–Cunha eq. (53):
/// `eps_dot = A(eps) Omega_b` for a constant command attitude. For small angles
/// `A -> I`, which is eq. (54), the small-angle error kinematics the attitude law is designed on.
/// Singular at `cos(eps2) = 0` (gimbal lock of the 1-2-3 sequence).
pub fn euler123_rate_matrix(eps: &Vec3) -> Mat3 {
    let (s2, c2) = eps.y.sin_cos();
    let (s3, c3) = eps.z.sin_cos();
    Mat3::new(c3 / c2, -s3 / c2, 0.0, s3, c3, 0.0, -c3 * s2 / c2, s3 * s2 / c2, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::euler::{attitude_from_euler123, euler123_from_attitude};
    use approx::assert_relative_eq;

    #[test]
    fn skew_is_antisymmetric_and_cross() {
        let a = Vec3::new(0.3, -1.2, 2.0);
        let s = skew(&a);
        assert_relative_eq!(s + s.transpose(), Mat3::zeros());
        let b = Vec3::new(4.0, 0.1, -0.7);
        assert_relative_eq!(s * b, a.cross(&b), epsilon = 1e-14);
    }

    #[test]
    fn orthonormalize_repairs_drift() {
        let d = attitude_from_euler123(0.3, -0.2, 1.1);
        let perturbed = d + Mat3::new(1e-6, 0.0, 2e-6, 0.0, -1e-6, 0.0, 3e-6, 0.0, 0.0);
        let mut r = orthonormalize(&perturbed);
        r = orthonormalize(&r);
        assert_relative_eq!(r.transpose() * r, Mat3::identity(), epsilon = 1e-14);
        assert_relative_eq!(r, d, epsilon = 1e-5);
    }

    /// `rotate_body` integrates `Ddot = -[Omega x] D` (fine RK4 as the truth) and
    /// `body_rotation_between` inverts it.
    #[test]
    fn body_rotation_matches_kinematics_and_inverts() {
        let d0 = attitude_from_euler123(0.2, -0.35, 0.7);
        let omega = Vec3::new(0.4, -0.3, 0.9);
        let (n, t) = (2000, 0.8);
        let h = t / n as f64;
        let f = |d: &Mat3| -skew(&omega) * d;
        let mut d = d0;
        for _ in 0..n {
            let k1 = f(&d);
            let k2 = f(&(d + k1 * (h / 2.0)));
            let k3 = f(&(d + k2 * (h / 2.0)));
            let k4 = f(&(d + k3 * h));
            d += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        let r = rotate_body(&d0, &(omega * t));
        assert_relative_eq!(r, d, epsilon = 1e-12);
        assert_relative_eq!(body_rotation_between(&d0, &r), omega * t, epsilon = 1e-12);
        // small errors: -vex(to from^T - I)
        let e = Vec3::new(1e-5, -2e-5, 3e-5);
        let m = rotate_body(&d0, &e) * d0.transpose() - Mat3::identity();
        let vex = Vec3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)]);
        assert_relative_eq!(-vex, e, epsilon = 1e-9);
        // the identity a rounding error off SO(3), and near a half turn
        let off = Mat3::identity() * (1.0 + 1e-15);
        assert_eq!(body_rotation_between(&off, &Mat3::identity()).map(f64::is_finite), nalgebra::Vector3::repeat(true));
        let big = Vec3::new(0.3, -2.0, 2.2).normalize() * (std::f64::consts::PI - 1e-3);
        assert_relative_eq!(body_rotation_between(&d0, &rotate_body(&d0, &big)), big, epsilon = 1e-9);
    }

    /// eq (52)-(53): differentiate the Euler angles of `exp(-[Omega x] t) D0` numerically
    /// and compare with `A(eps) Omega` (a constant command, so `eps` are the angles of D).
    #[test]
    fn rate_matrix_matches_finite_difference() {
        let d0 = attitude_from_euler123(0.2, -0.35, 0.7);
        let omega = Vec3::new(0.4, -0.3, 0.9);
        let h = 1e-6;
        let rot = |t: f64| {
            // exact rotation for constant body rate: D(t) = exp(-[Omega x] t) D0
            let axis = nalgebra::Unit::new_normalize(omega);
            let r = nalgebra::Rotation3::from_axis_angle(&axis, -omega.norm() * t);
            r.matrix() * d0
        };
        let e_p = euler123_from_attitude(&rot(h));
        let e_m = euler123_from_attitude(&rot(-h));
        let fd = (e_p.as_vector() - e_m.as_vector()) / (2.0 * h);
        let eps = euler123_from_attitude(&d0).as_vector();
        assert_relative_eq!(fd, euler123_rate_matrix(&eps) * omega, epsilon = 1e-8);
    }
}

/// `a b` for 3x3 matrices, written out so that it inlines for lane scalars; each entry is
/// summed in nalgebra's order, `(a_i0 b_0j + a_i1 b_1j) + a_i2 b_2j`, so the product has
/// the same bits as `a * b`.
#[inline(always)]
pub fn mat3_mul<T: Real>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    let e = |i: usize, j: usize| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)];
    Matrix3::new(e(0, 0), e(0, 1), e(0, 2), e(1, 0), e(1, 1), e(1, 2), e(2, 0), e(2, 1), e(2, 2))
}

/// `a v` for a 3x3 matrix, written out like [`mat3_mul`] (same bits as `a * v`).
#[inline(always)]
pub fn mat3_mul_vec<T: Real>(a: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        a[(0, 0)] * v.x + a[(0, 1)] * v.y + a[(0, 2)] * v.z,
        a[(1, 0)] * v.x + a[(1, 1)] * v.y + a[(1, 2)] * v.z,
        a[(2, 0)] * v.x + a[(2, 1)] * v.y + a[(2, 2)] * v.z,
    )
}

/// `a x` for any fixed-size matrix, written out like [`mat3_mul`] (same bits as `a * x`:
/// `sum_j a_ij x_j` from `j = 0` up).
#[inline(always)]
pub fn mat_mul_vec<T: Real, const R: usize, const C: usize>(
    a: &nalgebra::SMatrix<T, R, C>,
    x: &nalgebra::SVector<T, C>,
) -> nalgebra::SVector<T, R> {
    let mut y = nalgebra::SVector::<T, R>::zeros();
    for i in 0..R {
        let mut s = a[(i, 0)] * x[0];
        for j in 1..C {
            s += a[(i, j)] * x[j];
        }
        y[i] = s;
    }
    y
}

#[cfg(test)]
mod product_tests {
    use super::*;

    /// The written-out products give nalgebra's bits on scrambled inputs.
    #[test]
    fn written_out_products_equal_nalgebra_bit_for_bit() {
        let mut bits = crate::xorshift(0x9E37_79B9_7F4A_7C15u64);
        let mut next = || {
            let s = bits();
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((s % 7) as i32 - 3)
        };
        for _ in 0..2000 {
            let a = Mat3::from_fn(|_, _| next());
            let b = Mat3::from_fn(|_, _| next());
            let v = Vec3::from_fn(|_, _| next());
            assert_eq!(mat3_mul(&a, &b).map(f64::to_bits), (a * b).map(f64::to_bits));
            assert_eq!(mat3_mul(&a, &b.transpose()).map(f64::to_bits), (a * b.transpose()).map(f64::to_bits));
            assert_eq!(mat3_mul_vec(&a, &v).map(f64::to_bits), (a * v).map(f64::to_bits));
            assert_eq!(mat3_mul_vec(&a.transpose(), &v).map(f64::to_bits), (a.transpose() * v).map(f64::to_bits));
            let g = nalgebra::Matrix4x6::from_fn(|_, _| next());
            let f = nalgebra::Vector6::from_fn(|_, _| next());
            assert_eq!(mat_mul_vec(&g, &f).map(f64::to_bits), (g * f).map(f64::to_bits));
            let q = nalgebra::Vector4::from_fn(|_, _| next());
            assert_eq!(mat_mul_vec(&g.transpose(), &q).map(f64::to_bits), (g.transpose() * q).map(f64::to_bits));
        }
    }

    /// Bits equal, or both zero (the skipped terms are signed zeros).
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a == 0.0 && b == 0.0)
    }

    /// The zero-skipping products give the full products' bits (up to the sign of zeros), on
    /// scrambled inputs and on inputs with exact zeros (an identity attitude, a zero rate).
    #[test]
    fn zero_skipping_products_equal_full_products() {
        let mut bits = crate::xorshift(0x2545_F491_4F6C_DD1Du64);
        let mut next = || {
            let s = bits();
            if s.is_multiple_of(5) { 0.0 } else { ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((s % 7) as i32 - 3) }
        };
        let e3 = Vec3::z();
        for i in 0..2000 {
            let b = if i == 0 { Mat3::identity() } else { Mat3::from_fn(|_, _| next()) };
            let a = Vec3::from_fn(|_, _| next());
            let (k, t) = (next(), next());
            let full = mat3_mul(&-skew(&a), &b);
            assert!(neg_skew_mul(&a, &b).iter().zip(full.iter()).all(|(x, y)| same(*x, *y)), "{a} {b}");
            let (u, v) = (b.column(2).into_owned(), Vec3::from_fn(|_, _| next()));
            // as used: added to a vector, the -0.0 component leaves it unchanged
            let pairs = [
                (v + e3_cross_scaled(&u, k), v + e3.cross(&u) * k),
                (v + cross_e3_scaled(&u, k), v + u.cross(&e3) * k),
                (v + cross_e3_scaled(&u, k), v + mat3_mul_vec(&-skew(&e3), &u) * k),
                (add_e3_scaled(&v, t), v + e3 * t),
                (add_e3_scaled(&v, t) + u, e3 * t + v + u),
            ];
            for (fast, full) in pairs {
                assert!(fast.iter().zip(full.iter()).all(|(x, y)| same(*x, *y)), "{fast} {full}");
            }
        }
        // the third component is the additive identity
        assert_eq!((1.5 + e3_cross_scaled(&e3, 2.0).z).to_bits(), 1.5f64.to_bits());
        assert_eq!((-0.0 + cross_e3_scaled(&e3, 2.0).z).to_bits(), (-0.0f64).to_bits());
    }

    /// The symmetric evaluation of `D^T D` changes no bit of the projection.
    #[test]
    fn orthonormalize_has_the_bits_of_the_full_products() {
        let mut bits = crate::xorshift(0x0123_4567_89AB_CDEFu64);
        let mut next = || {
            let s = bits();
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..2000 {
            let d = crate::attitude_from_euler123(3.0 * next(), next(), 6.0 * next()) + Mat3::from_fn(|_, _| 1e-9 * next());
            let full = mat3_mul(&d, &(Mat3::identity() * 3.0 - mat3_mul(&d.transpose(), &d))) * 0.5;
            assert_eq!(orthonormalize(&d).map(f64::to_bits), full.map(f64::to_bits));
        }
    }
}
