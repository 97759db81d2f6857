//! Property tests of the conventions layer (proptest): the identities each function must satisfy
//! for *every* input of its domain, not for a grid of them.
//!
//! - Euler 1-2-3 <-> D (eq. 42) round trips: angles -> D -> angles is the identity on the
//!   principal domain (roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2]) away from the gimbal lock,
//!   with the error bound `eps / cos(theta)` the extraction has near it; and D -> angles -> D is
//!   the identity everywhere, the lock's documented branch (`phi = 0`) included.
//! - `orthonormalize` maps a perturbed rotation back to SO(3): `D^T D = I` and `det D = 1` to
//!   rounding after a few steps, and it is a fixed point on rotations.
//! - `skew(a) b = a x b` and `skew(a)^T = -skew(a)`.
//! - The saturations are bounded, odd and monotone; the ball saturation is a radial projection.
//! - Hua et al.'s smooth bounded functions `h`, `sigma`, `mu_tau` stay within their stated bounds
//!   and their derivatives match central differences.

use airship_math::{
    BoundedH, Mat3, MuTau, SigmaKind, SmoothSigma, Vec3, attitude_from_euler123, ball_saturate, clamp_box, euler123_from_attitude,
    orthonormalize, skew,
};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

/// Strategy: Euler angles on the principal domain.
fn angles() -> impl Strategy<Value = (f64, f64, f64)> {
    (-PI..PI, -FRAC_PI_2..=FRAC_PI_2, -PI..PI)
}

/// Strategy: a rotation matrix (from any angles).
fn rotation() -> impl Strategy<Value = Mat3> {
    angles().prop_map(|(a, b, c)| attitude_from_euler123(a, b, c))
}

/// Strategy: a 3-vector with components of any sign over many magnitudes.
fn vector() -> impl Strategy<Value = Vec3> {
    let c = prop_oneof![-1e3..1e3, -1.0..1.0f64, -1e-6..1e-6f64];
    (c.clone(), c.clone(), c).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// Smallest angle between two angles, rad.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    d.min(2.0 * PI - d)
}

fn max_abs(m: &Mat3) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(x.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]

    /// angles -> D -> angles: the identity, to `1e-14 / cos(theta)` (the extraction reads roll and
    /// yaw from entries scaled by cos(theta), so their error grows as the pitch nears the lock).
    #[test]
    fn euler_round_trip_recovers_the_angles((roll, pitch, yaw) in angles()) {
        let e = euler123_from_attitude(&attitude_from_euler123(roll, pitch, yaw));
        let ct = pitch.cos();
        prop_assume!(ct > 1e-9);
        let tol = 4e-15 / ct + 1e-15;
        // asin near +-1 has slope 1/cos(theta), and sin(pi/2 - x) = 1 - x^2/2 keeps x only to sqrt(eps)
        let tol_pitch = (4e-16 / ct + 1e-15).min(3e-8);
        prop_assert!((e.pitch_rad - pitch).abs() <= tol_pitch, "pitch {pitch} -> {}", e.pitch_rad);
        prop_assert!(angle_diff(e.roll_rad, roll) <= tol, "roll {roll} -> {} (pitch {pitch})", e.roll_rad);
        prop_assert!(angle_diff(e.yaw_rad, yaw) <= tol, "yaw {yaw} -> {} (pitch {pitch})", e.yaw_rad);
    }

    /// D -> angles -> D: the identity for every rotation, including pitch within 1e-9 of +-90 deg
    /// and exactly at it (the documented branch).
    #[test]
    fn euler_extraction_rebuilds_every_rotation(d in rotation(), lock in prop_oneof![Just(0.0), Just(1.0), Just(-1.0)], roll in -PI..PI, yaw in -PI..PI, near in -1e-9..1e-9f64) {
        let d = if lock == 0.0 { d } else { attitude_from_euler123(roll, lock * (FRAC_PI_2 + near), yaw) };
        let e = euler123_from_attitude(&d);
        prop_assert!(e.pitch_rad.abs() <= FRAC_PI_2 && e.roll_rad.abs() <= PI && e.yaw_rad.abs() <= PI);
        let back = attitude_from_euler123(e.roll_rad, e.pitch_rad, e.yaw_rad);
        prop_assert!(max_abs(&(back - d)) < 1e-7, "{d} -> {e:?} -> {back}");
    }

    /// `orthonormalize` pulls a perturbed rotation back onto SO(3) and leaves rotations alone.
    #[test]
    fn orthonormalize_returns_to_so3(d in rotation(), noise in proptest::array::uniform9(-1e-3..1e-3f64)) {
        let fixed = orthonormalize(&d);
        prop_assert!(max_abs(&(fixed - d)) < 1e-15);
        let mut m = d + Mat3::from_column_slice(&noise);
        for _ in 0..4 {
            m = orthonormalize(&m);
        }
        prop_assert!(max_abs(&(m.transpose() * m - Mat3::identity())) < 1e-14, "{m}");
        prop_assert!((m.determinant() - 1.0).abs() < 1e-14);
        // it is the nearest rotation to first order: it moved the matrix by about the noise
        prop_assert!(max_abs(&(m - d)) < 3e-3);
    }

    /// `[a x] b = a x b` (eq. 1), skew-symmetric.
    #[test]
    fn skew_is_the_cross_product(a in vector(), b in vector()) {
        let s = skew(&a);
        let scale = a.norm() * b.norm() + 1e-300;
        prop_assert!((s * b - a.cross(&b)).norm() <= 1e-15 * scale);
        prop_assert_eq!(s.transpose(), -s);
    }

    /// The box clamp (Santos–Cunha eqs. 34-35) with a symmetric box is bounded, odd, monotone
    /// componentwise, and the identity inside the box.
    #[test]
    fn box_clamp_is_bounded_odd_monotone(x in vector(), dx in vector(), half in proptest::array::uniform3(1e-3..1e3f64)) {
        let hi = Vec3::new(half[0], half[1], half[2]);
        let y = clamp_box(&x, &-hi, &hi);
        prop_assert!((0..3).all(|i| y[i].abs() <= hi[i]));
        prop_assert_eq!(clamp_box(&-x, &-hi, &hi), -y);
        let up = x + dx.abs();
        let yu = clamp_box(&up, &-hi, &hi);
        prop_assert!((0..3).all(|i| yu[i] >= y[i]));
        if (0..3).all(|i| x[i].abs() <= hi[i]) {
            prop_assert_eq!(y, x);
        }
    }

    /// The ball saturation (Hua et al. eq. 18) is bounded by delta, odd, radial, the identity inside
    /// the ball, and its norm is monotone along a ray.
    #[test]
    fn ball_saturation_is_a_radial_projection(x in vector(), delta in 1e-3..1e3f64, k in 1.0..10.0f64) {
        let y = ball_saturate(&x, delta);
        prop_assert!(y.norm() <= delta * (1.0 + 1e-15));
        prop_assert_eq!(ball_saturate(&-x, delta), -y);
        prop_assert!(y.cross(&x).norm() <= 1e-12 * x.norm() * y.norm() + 1e-300);
        prop_assert!(y.dot(&x) >= 0.0);
        if x.norm() <= delta {
            prop_assert_eq!(y, x);
        }
        prop_assert!(ball_saturate(&(x * k), delta).norm() >= y.norm() * (1.0 - 1e-15));
    }

    /// `h` (Hua et al. eqs. 14-15): `h(0) = beta`, `0 < h <= beta`, `sqrt(s) h(s) < eta`,
    /// decreasing; its derivative matches a central difference.
    #[test]
    fn bounded_h_within_its_bounds(beta in 1e-2..1e2f64, eta in 1e-2..1e2f64, s in 0.0..1e4f64) {
        let h = BoundedH { beta, eta };
        prop_assert!((h.value(0.0) - beta).abs() <= 1e-15 * beta);
        let v = h.value(s);
        prop_assert!(v > 0.0 && v <= beta);
        prop_assert!(s.sqrt() * v < eta);
        prop_assert!(h.derivative(s) < 0.0);
        let step = 1e-6 * (1.0 + s);
        let fd = (h.value(s + step) - h.value((s - step).max(0.0))) / (s + step - (s - step).max(0.0));
        prop_assert!((fd - h.derivative(s)).abs() <= 1e-5 * h.derivative(s).abs() + 1e-9 * beta / (1.0 + s), "{fd} vs {}", h.derivative(s));
    }

    /// `sigma` (Hua et al. Prop. 5, eq. 23), both forms: odd, strictly increasing, `sigma(0) = 0`,
    /// `sigma'(0) = 1`, `|sigma| < alpha / k1`; the derivative matches a central difference.
    #[test]
    fn sigma_within_its_bounds(alpha in 0.01..0.99f64, k1 in 1e-2..1e2f64, s in -1e3..1e3f64, tanh in any::<bool>()) {
        let sg = SmoothSigma { kind: if tanh { SigmaKind::Tanh } else { SigmaKind::Algebraic }, alpha, k1 };
        prop_assert_eq!(sg.value(0.0), 0.0);
        prop_assert!((sg.derivative(0.0) - 1.0).abs() < 1e-15);
        prop_assert_eq!(sg.value(-s), -sg.value(s));
        // in floating point tanh saturates to 1, so the bound is reached (to an ulp), not exceeded
        prop_assert!(sg.value(s).abs() <= alpha / k1 * (1.0 + 4.0 * f64::EPSILON));
        // increasing; where it is flat to rounding (far out), at most an ulp or two back
        let (a, b) = (sg.value(s), sg.value(s + 1e-3 * (1.0 + s.abs())));
        prop_assert!(b >= a - 4.0 * f64::EPSILON * a.abs(), "{a} then {b}");
        prop_assert!(sg.derivative(s) >= 0.0 && sg.derivative(s) <= 1.0);
        let step = 1e-6 * alpha / k1;
        let fd = (sg.value(s + step) - sg.value(s - step)) / (2.0 * step);
        prop_assert!((fd - sg.derivative(s)).abs() <= 1e-6, "{fd} vs {}", sg.derivative(s));
    }

    /// `mu_tau` (Hua et al. eq. 24): in [0, 1], `mu(0) = 0`, 1 from tau on, nondecreasing, C^1
    /// (derivative continuous at tau, matching a central difference elsewhere).
    #[test]
    fn mu_tau_within_its_bounds(tau in 1e-2..1e2f64, r in 0.0..3.0f64) {
        let mu = MuTau { tau };
        let s = r * tau;
        prop_assert_eq!(mu.value(0.0), 0.0);
        prop_assert!((0.0..=1.0).contains(&mu.value(s)));
        prop_assert!(mu.derivative(s) >= 0.0);
        prop_assert!(mu.derivative(tau).abs() < 1e-12 / tau);
        let step = 1e-7 * tau;
        prop_assume!((s - tau).abs() > 2.0 * step && s > step);
        let fd = (mu.value(s + step) - mu.value(s - step)) / (2.0 * step);
        prop_assert!((fd - mu.derivative(s)).abs() <= 1e-6 / tau, "{fd} vs {}", mu.derivative(s));
    }
}

/// Exactly at pitch +-90 deg (where `cos` of the f64 nearest pi/2 is 6e-17, not 0) and at a
/// matrix with `cos(theta) = 0` exactly: the documented branch `phi = 0`, `psi = psi +- phi`.
#[test]
fn gimbal_lock_takes_the_documented_branch() {
    for sign in [1.0, -1.0] {
        let (roll, yaw) = (0.3, -1.1);
        // the matrix of pitch exactly +-pi/2, built with cos(theta) = 0
        let (sf, cf) = f64::sin_cos(roll);
        let (sp, cp) = f64::sin_cos(yaw);
        let d = airship_math::attitude_from_euler123_sin_cos((sf, cf), (sign, 0.0), (sp, cp));
        let e = euler123_from_attitude(&d);
        assert_eq!(e.roll_rad, 0.0);
        assert!((e.pitch_rad - sign * FRAC_PI_2).abs() < 1e-15);
        assert!(angle_diff(e.yaw_rad, yaw + sign * roll) < 1e-15, "{e:?}");
        let back = attitude_from_euler123(e.roll_rad, e.pitch_rad, e.yaw_rad);
        assert!(max_abs(&(back - d)) < 1e-15, "{back} vs {d}");
        // no NaN anywhere
        assert!(e.as_vector().iter().all(|x| x.is_finite()));
    }
}
