//! What the Hua laws see and hold: the mode, the estimate of `gamma_e`, the internal state, and
//! the state and reference in the paper's frames.

use super::Integrator;
use airship_math::{Mat3, Vec3};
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
/// stages: the integrator of eq. (17), the observer, and `I_v` of eq. (13). All in I.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HuaInternal {
    /// z, m.
    pub z: Vec3,
    /// zdot, m/s.
    pub zdot: Vec3,
    /// Observer's velocity estimate, m/s.
    pub xi_hat: Vec3,
    /// Observer's gammahat_e, m/s^2.
    pub gamma_hat: Vec3,
    /// Velocity-error integral I_v, m.
    pub i_v: Vec3,
}

impl Add for HuaInternal {
    type Output = Self;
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
impl Mul<f64> for HuaInternal {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        HuaInternal { z: self.z * s, zdot: self.zdot * s, xi_hat: self.xi_hat * s, gamma_hat: self.gamma_hat * s, i_v: self.i_v * s }
    }
}

/// The internal state steps by the RK4 of `airship-model` (its derivative is the same type).
impl airship_model::OdeState for HuaInternal {
    type Deriv = HuaInternal;
    fn add_scaled(&self, k: &HuaInternal, h: f64) -> Self {
        *self + *k * h
    }
}

/// The state the law sees, in the paper's frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HuaState {
    /// Position x in I, m.
    pub x: Vec3,
    /// Velocity xdot in I, m/s.
    pub xdot: Vec3,
    /// R: body -> I.
    pub r: Mat3,
    /// omega in B, rad/s.
    pub omega: Vec3,
}

/// The reference in I: position, velocity, acceleration, jerk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HuaReference {
    /// x_r, m.
    pub x: Vec3,
    /// xdot_r, m/s.
    pub v: Vec3,
    /// xddot_r, m/s^2.
    pub a: Vec3,
    /// xdddot_r, m/s^3.
    pub j: Vec3,
}
