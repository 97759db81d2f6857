//! # airship-math — the conventions layer
//!
//! Rotations, Euler angles, saturations and smooth bounded functions shared by the
//! plant, the controllers and the closed loop. This crate knows nothing of any
//! vehicle, does no I/O, and depends on nothing but `nalgebra`.
//!
//! ## Conventions (named once, here, for the whole workspace)
//! - **Frames.** `G` is the ground frame (inertial). In the airship code it is
//!   z-up (Santos–Cunha sec. 2.1); the Hua–Hamel–Morin–Samson VTOL code uses NED
//!   (z down) and is adapted by a rotation of pi about x. `B` is the body frame.
//!   Suffixes `_g` and `_b` on identifiers say which frame a vector's components
//!   are expressed in.
//! - **Attitude matrix.** `D = D^{B/G}` is *passive*: it maps ground components to
//!   body components, `a_b = D a_g` (Santos–Cunha sec. 2.1). Its third row is the
//!   body z axis `z_B` expressed in `G` (`n_G`, eq. 13). The Hua paper's `R` is
//!   `D^T` (active, body -> ground).
//! - **Kinematics.** `Ddot = -[Omega_b x] D` (Santos–Cunha eq. 14), with `Omega_b`
//!   the angular velocity of B w.r.t. G in body components.
//! - **Skew matrix.** `[a x] b = a x b` (eq. 1).
//! - **Euler angles.** The 1-2-3 sequence (roll phi about x, pitch theta about y,
//!   yaw psi about z) with `D = R3(psi) R2(theta) R1(phi)` built from *passive*
//!   elementary rotations, as Santos–Cunha eq. (42) (Markley & Crassidis p. 52).
//! - **Scalars.** The hot-path equations are generic over [`Real`]: `f64` for one
//!   realization, or [`F64x4`] for four realizations in SIMD lanes. Every lane computes
//!   exactly the operations of the `f64` code (same order, same functions), so a
//!   realization gives the same bits whichever way it is flown.

#![deny(missing_docs)]

pub mod bounded;
pub mod euler;
pub mod lanes;
pub mod saturation;
pub mod so3;
pub mod trig;

pub use bounded::{BoundedH, MuTau, SigmaKind, SmoothSigma};
pub use euler::{
    EulerAngles123, attitude_from_euler123, attitude_from_euler123_sin_cos, euler123_from_attitude, euler123_vector_from_attitude,
    euler123_vector_of_error,
};
pub use lanes::{F64x4, F64x8, MAX_LANES, Real, lane, lanes_from_fn, map_lanes, mask_from_fn};
pub use saturation::{ball_saturate, clamp_box, clamp_box_flags};
pub use so3::{
    add_e3_scaled, body_rotation_between, cross_e3_scaled, e3_cross_scaled, euler123_rate_matrix, mat_mul_vec, mat3_mul, mat3_mul_vec,
    neg_skew_mul, orthonormalize, rotate_body, skew,
};
pub use trig::{asin, atan2};

/// 3-vector of `f64` (components in the frame the identifier names).
pub type Vec3 = nalgebra::Vector3<f64>;
/// 3x3 matrix of `f64`.
pub type Mat3 = nalgebra::Matrix3<f64>;

/// Test inputs: Marsaglia's xorshift64 stream from a nonzero `seed` (deterministic, no crate).
#[cfg(test)]
pub(crate) fn xorshift(mut s: u64) -> impl FnMut() -> u64 {
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    }
}
