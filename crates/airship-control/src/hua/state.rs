//! What the Hua laws see and hold: the mode, the estimate of `gamma_e`, the internal state, and
//! the state and reference in the paper's frames.

use super::Integrator;
use airship_math::Real;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul};

/// Which law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum HuaMode {
    /// Prop. 1 (eq. 7): align the thrust direction with a unit vector `gamma` given in I,
    /// with thrust `thrust_accel_m_s2` (u) held constant.
    ThrustDirection {
        /// Desired thrust direction in I (normalised).
        direction: [f64; 3],
        /// Gain k, 1/s.
        k: f64,
        /// u, m/s^2.
        thrust_accel_m_s2: f64,
    },
    /// Prop. 2 (eq. 11): track the reference velocity.
    Velocity,
    /// Prop. 3 (eqs. 13-16): velocity with the bounded integral `h(|I_v|^2) I_v`.
    VelocityIntegral,
    /// Prop. 4/5 (eqs. 17-23): position; without the integrator z = zdot = zddot = 0.
    Position {
        /// The bounded nonlinear integrator of eq. (17), `"bounded"` or `"off"` (older files:
        /// `integral` true/false).
        #[serde(alias = "integral")]
        integrator: Integrator,
    },
}

/// How `gammahat_e` is obtained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum GammaEstimate {
    /// A constant vector in I (the paper's sim. 1: `g e3`).
    Constant {
        /// gammahat_e, m/s^2, in I.
        value: [f64; 3],
    },
    /// The high-gain observer of `docs/hua-observer.md`:
    /// `xihat' = -u R e3 + gammahat + l1 (xdot - xihat)`, `gammahat' = l2 (xdot - xihat)`,
    /// `l1 = 2 omega_o`, `l2 = omega_o^2` (double pole at `-omega_o`).
    Observer {
        /// Observer bandwidth omega_o, rad/s.
        bandwidth_rad_s: f64,
    },
}

/// The controller's continuous internal state, integrated with the plant by the same RK4
/// stages: the integrator of eq. (17), the observer, and `I_v` of eq. (13). All in I; one
/// realization (`f64`) or one per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HuaInternal<T: Real = f64> {
    /// z, m.
    pub z: Vector3<T>,
    /// zdot, m/s.
    pub zdot: Vector3<T>,
    /// Observer's velocity estimate, m/s.
    pub xi_hat: Vector3<T>,
    /// Observer's gammahat_e, m/s^2.
    pub gamma_hat: Vector3<T>,
    /// Velocity-error integral I_v, m.
    pub i_v: Vector3<T>,
}

impl<T: Real> Default for HuaInternal<T> {
    #[inline(always)]
    fn default() -> Self {
        let z = Vector3::zeros();
        HuaInternal { z, zdot: z, xi_hat: z, gamma_hat: z, i_v: z }
    }
}

impl<T: Real> Add for HuaInternal<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        HuaInternal {
            z: self.z + o.z,
            zdot: self.zdot + o.zdot,
            xi_hat: self.xi_hat + o.xi_hat,
            gamma_hat: self.gamma_hat + o.gamma_hat,
            i_v: self.i_v + o.i_v,
        }
    }
}
impl<T: Real> Mul<f64> for HuaInternal<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: f64) -> Self {
        let s = T::splat(s);
        HuaInternal { z: self.z * s, zdot: self.zdot * s, xi_hat: self.xi_hat * s, gamma_hat: self.gamma_hat * s, i_v: self.i_v * s }
    }
}

/// The internal state steps by the RK4 of `airship-model` (its derivative is the same type).
impl<T: Real> airship_model::OdeState for HuaInternal<T> {
    type Deriv = HuaInternal<T>;
    #[inline(always)]
    fn add_scaled(&self, k: &HuaInternal<T>, h: f64) -> Self {
        *self + *k * h
    }
}

/// The state the law sees, in the paper's frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HuaState<T: Real = f64> {
    /// Position x in I, m.
    pub x: Vector3<T>,
    /// Velocity xdot in I, m/s.
    pub xdot: Vector3<T>,
    /// R: body -> I.
    pub r: Matrix3<T>,
    /// omega in B, rad/s.
    pub omega: Vector3<T>,
}

/// The reference in I: position, velocity, acceleration, jerk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HuaReference<T: Real = f64> {
    /// x_r, m.
    pub x: Vector3<T>,
    /// xdot_r, m/s.
    pub v: Vector3<T>,
    /// xddot_r, m/s^2.
    pub a: Vector3<T>,
    /// xdddot_r, m/s^3.
    pub j: Vector3<T>,
}
