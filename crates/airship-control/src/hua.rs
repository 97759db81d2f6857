//! The Hua–Hamel–Morin–Samson (2009) controller family for thrust-propelled vehicles
//! ("Control of thrust-propelled underactuated vehicles", INRIA RR-6453), with the
//! choices of docs/reproduction.md.
//!
//! **Frames** (the paper's): inertial `I` is NED (z down), body `B` has the thrust along
//! `-k_B`; `R` is the *active* rotation body -> inertial (`R = D^T` in the convention of
//! `airship-math`), `Rdot = R S(omega)`. A z-up vehicle is adapted by a rotation of pi about
//! x of both frames ([`FrameAdapter`]), not by another copy of the laws.
//!
//! The model (paper eq. 5): `xddot = -u R e3 + gamma_e`, `u = T/m`. Each mode builds the
//! vector `gamma` (in I) and its analytic derivative `gammadot`, and a velocity error `nu`
//! (in B); [`outer_law`] turns them into `u, omega_1, omega_2` (eqs. 7, 11, 22, 23 with the
//! section-4 robustification eqs. 24-30). [`inner_loop_torque`] is eq. (37).

use crate::ControlError;
use airship_math::{BoundedH, Mat3, MuTau, SigmaKind, SmoothSigma, Vec3, ball_saturate};
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul};

/// Gains and shaping functions of the Hua laws. JSON keys as in the paper's symbols.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HuaGains {
    /// k1 (thrust / vertical velocity gain), s.
    pub k1: f64,
    /// k2 (lateral velocity gain).
    pub k2: f64,
    /// k3 (thrust-direction gain), 1/s.
    pub k3: f64,
    /// `h(s) = beta / sqrt(1 + beta^2 s / eta^2)`: `beta = h(0)`, 1/s^2.
    pub h_beta: f64,
    /// Bound `eta` on `h(|y|^2)|y|`, m/s^2.
    pub h_eta: f64,
    /// Integrator gain k_z, 1/s (eq. 17).
    pub kz: f64,
    /// `h_z(0) = beta_z`, 1/s.
    pub hz_beta: f64,
    /// Bound `eta_z` of `h_z`, m/s.
    pub hz_eta: f64,
    /// Radius Delta of `sat_Delta` in eq. (17), m.
    pub delta_m: f64,
    /// `sigma` shape of Prop. 5.
    pub sigma_tanh: bool,
    /// `alpha` of `sigma`, in (0, 1].
    pub sigma_alpha: f64,
    /// `gamma_d` of eqs. (29)-(30), m/s^2, in I.
    pub gamma_d: [f64; 3],
    /// Radius M of `satbar_M` (eq. 28), m/s^2.
    pub sat_m: f64,
    /// `tau` of `mu_tau` (eq. 24), m/s^2.
    pub tau: f64,
    /// Inner-loop gains K_omega (eq. 37), 1/s.
    pub k_omega: [f64; 3],
}

impl HuaGains {
    /// The paper's sec. 5 values (simulation 1b): k1 = 0.24, k2 = 0.08, k3 = 12.8, eta = 12,
    /// beta = 1.28, alpha = 0.9, k_z = 0.8, beta_z = eta_z = 0.8, Delta = 8, gamma_d = 0, M = 50, tau = 1,
    /// K_omega = 20 I.
    pub fn paper() -> Self {
        HuaGains {
            k1: 0.24,
            k2: 0.08,
            k3: 12.8,
            h_beta: 1.28,
            h_eta: 12.0,
            kz: 0.8,
            hz_beta: 0.8,
            hz_eta: 0.8,
            delta_m: 8.0,
            sigma_tanh: true,
            sigma_alpha: 0.9,
            gamma_d: [0.0; 3],
            sat_m: 50.0,
            tau: 1.0,
            k_omega: [20.0; 3],
        }
    }

    /// Checks signs; names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        let pos = [
            ("k1", self.k1),
            ("k2", self.k2),
            ("k3", self.k3),
            ("h_beta", self.h_beta),
            ("h_eta", self.h_eta),
            ("kz", self.kz),
            ("hz_beta", self.hz_beta),
            ("hz_eta", self.hz_eta),
            ("delta_m", self.delta_m),
            ("sat_m", self.sat_m),
            ("tau", self.tau),
            ("k_omega[0]", self.k_omega[0]),
            ("k_omega[1]", self.k_omega[1]),
            ("k_omega[2]", self.k_omega[2]),
        ];
        for (f, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(ControlError::OutOfRange { field: f.into(), value: v, allowed: "a finite number > 0" });
            }
        }
        if !(self.sigma_alpha > 0.0 && self.sigma_alpha <= 1.0) {
            return Err(ControlError::OutOfRange { field: "sigma_alpha".into(), value: self.sigma_alpha, allowed: "in (0, 1]" });
        }
        Ok(())
    }

    fn h(&self) -> BoundedH {
        BoundedH { beta: self.h_beta, eta: self.h_eta }
    }
    fn hz(&self) -> BoundedH {
        BoundedH { beta: self.hz_beta, eta: self.hz_eta }
    }
    fn sigma(&self) -> SmoothSigma {
        SmoothSigma { kind: if self.sigma_tanh { SigmaKind::Tanh } else { SigmaKind::Algebraic }, alpha: self.sigma_alpha, k1: self.k1 }
    }
}

/// Gains of appendix A.10 for a pole `-lambda_0` of multiplicity four in `P_3` (eqs. 64-65).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TunedGains {
    /// `k1 = 3 lambda_0 / g`.
    pub k1: f64,
    /// `k2 = 3 lambda_0 k3 / (4 g^2)` (= `k1 k3 / (4 g)`, eq. 64).
    pub k2: f64,
    /// `k_z = lambda_0`.
    pub kz: f64,
    /// `h_z(0) = lambda_0`.
    pub hz0: f64,
    /// `h(0) = 2 g k1 k_z - 4 k_z^2 = 2 lambda_0^2`.
    pub h0: f64,
}

/// Appendix A.10 gain tuning from `lambda_0 > 0`, `k3 >> 4 lambda_0` and the hover
/// acceleration `g` (`|gamma|` at the equilibrium).
pub fn tune_a10(lambda0: f64, k3: f64, g: f64) -> TunedGains {
    let k1 = 3.0 * lambda0 / g;
    let kz = lambda0;
    TunedGains { k1, k2: k1 * k3 / (4.0 * g), kz, hz0: lambda0, h0: 2.0 * g * k1 * kz - 4.0 * kz * kz }
}

/// Coefficients (highest degree first) of `P_3(lambda)` and `P_i(lambda)` of appendix A.10
/// for given gains: the linearised closed loop's vertical and horizontal characteristic polynomials.
pub fn a10_polynomials(k1: f64, k2: f64, k3: f64, kz: f64, hz0: f64, h0: f64, g: f64) -> ([f64; 5], [f64; 6]) {
    let p3 = [1.0, 2.0 * kz + g * k1, h0 + 2.0 * g * kz * k1 + kz * hz0, 2.0 * kz * h0 + g * kz * hz0 * k1, kz * hz0 * h0];
    let pi = [
        1.0,
        2.0 * kz + k3 / 4.0,
        g * g * k2 + kz * k3 / 2.0,
        2.0 * g * g * kz * k2 + h0 * k3 / 4.0 + kz * hz0 * k3 / 4.0,
        g * g * kz * hz0 * k2 + kz * h0 * k3 / 2.0,
        kz * hz0 * h0 * k3 / 4.0,
    ];
    (p3, pi)
}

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
    /// Prop. 4/5 (eqs. 17-23): position; `integral: false` sets z = zdot = zddot = 0.
    Position {
        /// Use the bounded nonlinear integrator of eq. (17).
        integral: bool,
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

/// Time derivative of the ball saturation `sat_M(a)` (eqs. 17, 28) along `adot`.
fn sat_dot(a: &Vec3, adot: &Vec3, m: f64) -> Vec3 {
    let n = a.norm();
    if n <= m { *adot } else { (adot - a * (a.dot(adot) / (n * n))) * (m / n) }
}

/// `d/dt [h(|y|^2) y] = 2 h'(|y|^2) (y . ydot) y + h(|y|^2) ydot`.
fn hy_dot(h: &BoundedH, y: &Vec3, ydot: &Vec3) -> Vec3 {
    let s = y.norm_squared();
    y * (2.0 * h.derivative(s) * y.dot(ydot)) + ydot * h.value(s)
}

/// `zddot` of eq. (17): `-2 k_z zdot - k_z^2 (z - sat_Delta z) + k_z h_z(|xt|^2) xt`.
pub fn integrator_zddot(g: &HuaGains, z: &Vec3, zdot: &Vec3, x_tilde: &Vec3) -> Vec3 {
    -zdot * (2.0 * g.kz) - (z - ball_saturate(z, g.delta_m)) * (g.kz * g.kz) + x_tilde * (g.kz * g.hz().value(x_tilde.norm_squared()))
}

/// `gamma`, `gammadot` (in I) and the velocity error `nu` (in B) of a mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GammaTerms {
    /// gamma, m/s^2.
    pub gamma: Vec3,
    /// gammadot, m/s^3.
    pub gamma_dot: Vec3,
    /// `vtilde` or `vbar` (eq. 20), m/s, in B.
    pub nu: Vec3,
}

/// Builds `gamma` (Remark 1 form of eqs. 16, 21, 29: `gamma_d + satbar_M(gammahat_e - gamma_d) - xddot_r + h(|y|^2) y + zddot`)
/// and its analytic derivative for position / velocity modes. `gamma_hat`, `gamma_hat_dot`
/// are the estimate of gamma_e and its derivative.
pub fn gamma_terms(
    g: &HuaGains,
    mode: &HuaMode,
    s: &HuaState,
    r: &HuaReference,
    internal: &HuaInternal,
    gamma_hat: &Vec3,
    gamma_hat_dot: &Vec3,
) -> GammaTerms {
    let gd = Vec3::from(g.gamma_d);
    let a = gamma_hat - gd;
    let mut gamma = gd + ball_saturate(&a, g.sat_m) - r.a;
    let mut gamma_dot = sat_dot(&a, gamma_hat_dot, g.sat_m) - r.j;
    let ve = s.xdot - r.v; // xdot - xdot_r, in I
    let mut nu_i = ve;
    let h = g.h();
    match mode {
        HuaMode::ThrustDirection { .. } | HuaMode::Velocity => {}
        HuaMode::VelocityIntegral => {
            let y = internal.i_v;
            gamma += y * h.value(y.norm_squared());
            gamma_dot += hy_dot(&h, &y, &ve);
        }
        HuaMode::Position { integral } => {
            let xt = s.x - r.x;
            if *integral {
                let zdd = integrator_zddot(g, &internal.z, &internal.zdot, &xt);
                let y = xt + internal.z;
                let ydot = ve + internal.zdot;
                // zdddot: differentiate eq. (17)
                let sat_d = sat_dot(&internal.z, &internal.zdot, g.delta_m);
                let zddd = -zdd * (2.0 * g.kz) - (internal.zdot - sat_d) * (g.kz * g.kz) + hy_dot(&g.hz(), &xt, &ve) * g.kz;
                gamma += y * h.value(y.norm_squared()) + zdd;
                gamma_dot += hy_dot(&h, &y, &ydot) + zddd;
                nu_i = ve + internal.zdot;
            } else {
                gamma += xt * h.value(xt.norm_squared());
                gamma_dot += hy_dot(&h, &xt, &ve);
            }
        }
    }
    GammaTerms { gamma, gamma_dot, nu: s.r.transpose() * nu_i }
}

/// The outer law: `(u, omega_1, omega_2)` from gamma, gammadot (I), nu (B) and R.
/// `unidirectional` selects Prop. 5 (eq. 23), else eqs. (11)/(22); both with the
/// robustification of eq. (25): the terms in `1/(|gamma| + gammabar_3)` are multiplied by
/// `mu_tau(|gamma| + gammabar_3)` and those in `1/|gamma|^2` by `mu_tau(|gamma|)`.
pub fn outer_law(g: &HuaGains, unidirectional: bool, t: &GammaTerms, r: &Mat3) -> (f64, f64, f64) {
    let mu = MuTau { tau: g.tau };
    let gb = r.transpose() * t.gamma;
    let ng = t.gamma.norm();
    let den = ng + gb.z;
    let mu1 = mu.value(den);
    let (c1, c2) = if den > 0.0 { (mu1 / den, mu1 / (den * den)) } else { (0.0, 0.0) };
    let ig2 = if ng > 0.0 { mu.value(ng) / (ng * ng) } else { 0.0 };
    let e1 = t.gamma.dot(&(r.column(0).into_owned().cross(&t.gamma_dot)));
    let e2 = t.gamma.dot(&(r.column(1).into_owned().cross(&t.gamma_dot)));
    let nu = &t.nu;
    if unidirectional {
        let u = ng + ng * g.k1 * g.sigma().value(nu.z);
        let w1 = -ng * g.k2 * (nu.y - nu.z * gb.y * c1) - g.k3 * ng * gb.y * c2 - ig2 * e1;
        let w2 = ng * g.k2 * (nu.x - nu.z * gb.x * c1) + g.k3 * ng * gb.x * c2 - ig2 * e2;
        (u, w1, w2)
    } else {
        let u = gb.z + ng * g.k1 * nu.z;
        let w1 = -ng * g.k2 * nu.y - g.k3 * ng * gb.y * c2 - ig2 * e1;
        let w2 = ng * g.k2 * nu.x + g.k3 * ng * gb.x * c2 - ig2 * e2;
        (u, w1, w2)
    }
}

/// Prop. 1, eq. (7) with the robustification factor `mu_tau(1 + gammabar_3)`: angular
/// velocity that aligns the thrust direction with the unit vector `gamma` (I), moving at `gammadot`.
pub fn thrust_direction_law(k: f64, tau: f64, gamma: &Vec3, gamma_dot: &Vec3, r: &Mat3) -> (f64, f64) {
    let gb = r.transpose() * gamma;
    let den = 1.0 + gb.z;
    let c = if den > 0.0 { MuTau { tau }.value(den) / (den * den) } else { 0.0 };
    let e1 = gamma.dot(&(r.column(0).into_owned().cross(gamma_dot)));
    let e2 = gamma.dot(&(r.column(1).into_owned().cross(gamma_dot)));
    (-k * gb.y * c - e1, k * gb.x * c - e2)
}

/// Inner angular-velocity loop, eq. (37): `Gamma = S(omega) J omega_d - J K_omega (omega - omega_d)`, N m in B.
pub fn inner_loop_torque(j: &Mat3, k_omega: &Vec3, omega: &Vec3, omega_d: &Vec3) -> Vec3 {
    omega.cross(&(j * omega_d)) - j * k_omega.component_mul(&(omega - omega_d))
}

/// Derivative of the internal state (eq. 17, the observer, eq. 13), given the held
/// thrust acceleration `u` (m/s^2, the controller's belief `T / m`).
pub fn internal_derivative(
    g: &HuaGains,
    mode: &HuaMode,
    est: &GammaEstimate,
    s: &HuaState,
    r: &HuaReference,
    i: &HuaInternal,
    u_held: f64,
) -> HuaInternal {
    let mut d = HuaInternal::default();
    if let HuaMode::Position { integral: true } = mode {
        d.z = i.zdot;
        d.zdot = integrator_zddot(g, &i.z, &i.zdot, &(s.x - r.x));
    }
    if let GammaEstimate::Observer { bandwidth_rad_s: w } = est {
        let innov = s.xdot - i.xi_hat;
        d.xi_hat = -s.r.column(2).into_owned() * u_held + i.gamma_hat + innov * (2.0 * w);
        d.gamma_hat = innov * (w * w);
    }
    if let HuaMode::VelocityIntegral = mode {
        d.i_v = s.xdot - r.v;
    }
    d
}

/// `(gammahat_e, its derivative)` for the estimate in use.
pub fn gamma_estimate(est: &GammaEstimate, s: &HuaState, i: &HuaInternal) -> (Vec3, Vec3) {
    match est {
        GammaEstimate::Constant { value } => (Vec3::from(*value), Vec3::zeros()),
        GammaEstimate::Observer { bandwidth_rad_s: w } => (i.gamma_hat, (s.xdot - i.xi_hat) * (w * w)),
    }
}

/// What the outer and inner loops command at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HuaCommand {
    /// Thrust acceleration u, m/s^2.
    pub u: f64,
    /// Desired angular velocity omega_d (omega_d3 as given), rad/s, in B.
    pub omega_d: Vec3,
    /// Torque of eq. (37), N m, in B.
    pub torque: Vec3,
    /// gamma and friends at this sample.
    pub terms: GammaTerms,
    /// gammahat_e used.
    pub gamma_hat: Vec3,
}

/// One sample of a whole Hua controller: `gamma` terms, outer law, inner loop (nominal `J`).
pub fn hua_command(
    g: &HuaGains,
    mode: &HuaMode,
    est: &GammaEstimate,
    unidirectional: bool,
    j: &Mat3,
    omega_d3: f64,
    s: &HuaState,
    r: &HuaReference,
    i: &HuaInternal,
) -> HuaCommand {
    let (gh, ghd) = gamma_estimate(est, s, i);
    let (terms, u, w1, w2) = match mode {
        HuaMode::ThrustDirection { direction, k, thrust_accel_m_s2 } => {
            let dir = Vec3::from(*direction).normalize();
            let (w1, w2) = thrust_direction_law(*k, g.tau, &dir, &Vec3::zeros(), &s.r);
            (GammaTerms { gamma: dir, gamma_dot: Vec3::zeros(), nu: Vec3::zeros() }, *thrust_accel_m_s2, w1, w2)
        }
        _ => {
            let t = gamma_terms(g, mode, s, r, i, &gh, &ghd);
            let (u, w1, w2) = outer_law(g, unidirectional, &t, &s.r);
            (t, u, w1, w2)
        }
    };
    let omega_d = Vec3::new(w1, w2, omega_d3);
    let torque = inner_loop_torque(j, &Vec3::from(g.k_omega), &s.omega, &omega_d);
    HuaCommand { u, omega_d, torque, terms, gamma_hat: gh }
}

/// The rotation of pi about x applied to both frames: a z-up vehicle with thrust along
/// `+z_B` seen as the paper's NED vehicle with thrust along `-k_B`. Involutive: `F = F^T = F^-1`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameAdapter;

impl FrameAdapter {
    const F: [f64; 3] = [1.0, -1.0, -1.0];
    /// A vector (either frame).
    pub fn vec(&self, v: &Vec3) -> Vec3 {
        Vec3::new(v.x * Self::F[0], v.y * Self::F[1], v.z * Self::F[2])
    }
    /// The paper's `R` (body' -> inertial') from a passive `D = D^{B/G}` of the z-up vehicle: `F D^T F`.
    pub fn rotation_from_attitude(&self, d: &Mat3) -> Mat3 {
        let f = Mat3::from_diagonal(&Vec3::from(Self::F));
        f * d.transpose() * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Remark 1's form `gamma = gamma_d + satbar_M(gammahat_e - gamma_d) - xddot_r` with a
    /// non-zero `gamma_d` and a bound `M` that is active (`|gammahat_e - gamma_d| > M`): the value
    /// against the formula written out here, and `gammadot` against a central difference along a
    /// moving estimate (both saturated and, for small M, inside the ball).
    #[test]
    fn gamma_with_a_nonzero_gamma_d_and_an_active_bound() {
        let g = HuaGains { gamma_d: [0.5, 0.0, 1.0], sat_m: 1.0, ..HuaGains::paper() };
        let s = HuaState { x: Vec3::zeros(), xdot: Vec3::new(0.1, 0.0, -0.2), r: Mat3::identity(), omega: Vec3::zeros() };
        let r = HuaReference { x: Vec3::zeros(), v: Vec3::zeros(), a: Vec3::new(0.05, 0.0, 0.0), j: Vec3::zeros() };
        let est = |t: f64| Vec3::new(0.2 * t.sin(), 0.1, 3.7 + 0.3 * t);
        let est_dot = |t: f64| Vec3::new(0.2 * t.cos(), 0.0, 0.3);
        let at = |t: f64| gamma_terms(&g, &HuaMode::Velocity, &s, &r, &HuaInternal::default(), &est(t), &est_dot(t));
        for t in [0.0, 0.7, 2.0] {
            let d = est(t) - Vec3::from(g.gamma_d);
            assert!(d.norm() > g.sat_m, "the bound is active");
            let expected = Vec3::from(g.gamma_d) + d * (g.sat_m / d.norm()) - r.a;
            assert!((at(t).gamma - expected).norm() < 1e-15);
            let h = 1e-6;
            let fd = (at(t + h).gamma - at(t - h).gamma) / (2.0 * h);
            assert!((fd - at(t).gamma_dot).norm() < 1e-8, "{fd} vs {}", at(t).gamma_dot);
        }
        // inside the ball the estimate passes unchanged: gamma = gammahat_e - xddot_r
        let wide = HuaGains { sat_m: 10.0, ..g.clone() };
        let t = gamma_terms(&wide, &HuaMode::Velocity, &s, &r, &HuaInternal::default(), &est(0.3), &est_dot(0.3));
        assert!((t.gamma - (est(0.3) - r.a)).norm() < 1e-15);
    }

    /// The laws' singular points (Hua et al. sec. 3.2, eq. 25): as `|gamma| -> 0` (no thrust
    /// direction defined) and where `gamma` points against the thrust axis (`|gamma| + gammabar_3
    /// = 0`, the singularity of eq. 11), the robustified law stays finite: the factors
    /// `mu_tau(s)/s^2 -> pi/(2 tau^2)` are bounded, so `u` and the angular velocities go to zero
    /// with `|gamma|` instead of blowing up; `gamma = 0` itself gives exactly zero.
    #[test]
    fn outer_law_is_finite_at_its_singular_points() {
        let g = HuaGains::paper();
        let r = airship_math::attitude_from_euler123(0.2, -0.1, 0.4).transpose();
        let dir = Vec3::new(0.3, -0.5, 0.8).normalize();
        for unidirectional in [true, false] {
            let at = |gamma: Vec3| {
                outer_law(
                    &g,
                    unidirectional,
                    &GammaTerms { gamma, gamma_dot: Vec3::new(0.4, 0.1, -0.2), nu: Vec3::new(0.3, -0.2, 0.1) },
                    &r,
                )
            };
            assert_eq!(at(Vec3::zeros()), (0.0, 0.0, 0.0));
            let mut last = f64::INFINITY;
            for k in 1..=12 {
                let eps = 10f64.powi(-k);
                let (u, w1, w2) = at(dir * eps);
                assert!(u.is_finite() && w1.is_finite() && w2.is_finite());
                let size = u.abs().max(w1.abs()).max(w2.abs());
                // bounded by a multiple of |gamma|: no 1/|gamma| growth
                assert!(size <= 100.0 * eps * (1.0 + g.k1 + g.k2 + g.k3 + 1.0 / (g.tau * g.tau)), "{eps}: {size}");
                assert!(size <= last * 1.01 + 1e-300);
                last = size;
            }
            // gamma along minus the thrust axis z_B (in I: R e3): |gamma| + gammabar_3 = 0
            let against = -(r * Vec3::z()) * 3.0;
            let (u, w1, w2) = at(against);
            assert!(u.is_finite() && w1.is_finite() && w2.is_finite(), "{u} {w1} {w2}");
            let (u2, ..) = at(against + Vec3::new(1e-9, 0.0, 0.0));
            assert!((u2 - u).abs() < 1e-6, "continuous through the singular direction: {u} vs {u2}");
        }
        // Prop. 1 (thrust direction only) at the anti-aligned direction: finite too
        let (w1, w2) = thrust_direction_law(g.k3, g.tau, &-(r * Vec3::z()), &Vec3::new(0.1, 0.2, 0.3), &r);
        assert!(w1.is_finite() && w2.is_finite());
    }

    fn roots(coeffs: &[f64]) -> Vec<nalgebra::Complex<f64>> {
        // companion matrix eigenvalues
        let n = coeffs.len() - 1;
        let mut c = nalgebra::DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            c[(0, i)] = -coeffs[i + 1] / coeffs[0];
            if i + 1 < n {
                c[(i + 1, i)] = 1.0;
            }
        }
        c.complex_eigenvalues().iter().copied().collect()
    }

    /// Characteristic polynomial coefficients of a square matrix (Faddeev–LeVerrier).
    fn charpoly(a: &nalgebra::DMatrix<f64>) -> Vec<f64> {
        let n = a.nrows();
        let mut c = vec![1.0];
        let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
        for k in 1..=n {
            m = a * &m + nalgebra::DMatrix::identity(n, n) * c[k - 1];
            c.push(-(a * &m).trace() / k as f64);
        }
        c
    }

    /// Appendix A.10: the tuned gains are the paper's, the printed polynomials are those of the
    /// linearised systems (Sigma_3), (Sigma_i) (checked against their matrices), and the roots are
    /// where the tuning puts them. Erratum found here: with eqs. (64)-(65), `P_3` factors as
    /// `(lambda + 2 k_z)(lambda + lambda_0)^3 = (lambda + 2 lambda_0)(lambda + lambda_0)^3`, not
    /// `(lambda + lambda_0)^4` as printed (the paper's own factorisation shows the `lambda + 2 k_z` factor).
    #[test]
    fn a10_tuning_reproduces_the_papers_gains_and_poles() {
        let (l0, k3, g) = (0.8, 12.8, 9.8);
        let t = tune_a10(l0, k3, g);
        assert!((t.k1 - 0.24).abs() < 0.005, "{t:?}");
        assert!((t.k2 - 0.08).abs() < 0.0005);
        assert!((t.h0 - 1.28).abs() < 1e-12 && t.kz == 0.8 && t.hz0 == 0.8);
        let (p3, pi) = a10_polynomials(t.k1, t.k2, k3, t.kz, t.hz0, t.h0, g);
        // (Sigma_3) state (z3, w3, xt3, vt3)
        let (kz, hz0, h0, k1, k2) = (t.kz, t.hz0, t.h0, t.k1, t.k2);
        let a3 = nalgebra::DMatrix::from_row_slice(
            4,
            4,
            &[0.0, 1.0, 0.0, 0.0, 0.0, -2.0 * kz, kz * hz0, 0.0, 0.0, 0.0, 0.0, 1.0, -h0, -(g * k1 - 2.0 * kz), -(h0 + kz * hz0), -g * k1],
        );
        for (a, b) in charpoly(&a3).iter().zip(p3) {
            assert!((a - b).abs() < 1e-9, "P3 {p3:?} vs matrix");
        }
        // (Sigma_i) state (z, w, xt, vt, theta)
        let ai = nalgebra::DMatrix::from_row_slice(
            5,
            5,
            &[
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                0.0,
                -2.0 * kz,
                kz * hz0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                g,
                -k3 * h0 / (4.0 * g),
                -(g * k2 - k3 * kz / (2.0 * g)),
                -k3 / (4.0 * g) * (h0 + kz * hz0),
                -g * k2,
                -k3 / 4.0,
            ],
        );
        for (a, b) in charpoly(&ai).iter().zip(pi) {
            assert!((a - b).abs() < 1e-9, "P_i {pi:?} vs matrix");
        }
        // roots of P3: -2 lambda_0 once, -lambda_0 three times (numerically, from the polynomial)
        let mut r3: Vec<f64> = roots(&p3).iter().map(|r| r.re).collect();
        r3.sort_by(f64::total_cmp);
        assert!((r3[0] + 2.0 * l0).abs() < 1e-6, "{r3:?}");
        for r in &r3[1..] {
            assert!((r + l0).abs() < 1e-3, "{r3:?}"); // a triple root: numerically split ~ eps^(1/3)
        }
        assert!(roots(&p3).iter().all(|r| r.im.abs() < 1e-3));
        // P_i = (lambda + lambda_0)(lambda^4 + k3/4 (lambda + lambda_0)^3) up to the same 2 k_z factor:
        // all roots stable, and near those of (lambda + lambda_0)^3 (lambda + k3/4) for k3 >> 4 lambda_0
        let ri = roots(&pi);
        assert!(ri.iter().all(|r| r.re < 0.0), "{ri:?}");
        assert!(ri.iter().any(|r| (r.re + 2.0 * l0).abs() < 1e-6 && r.im.abs() < 1e-6), "{ri:?}");
    }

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

    #[test]
    fn outer_law_at_hover_gives_hover_thrust_and_no_rotation() {
        let g = HuaGains::paper();
        let t = GammaTerms { gamma: Vec3::new(0.0, 0.0, 9.8), gamma_dot: Vec3::zeros(), nu: Vec3::zeros() };
        for uni in [false, true] {
            let (u, w1, w2) = outer_law(&g, uni, &t, &Mat3::identity());
            assert!((u - 9.8).abs() < 1e-12 && w1 == 0.0 && w2 == 0.0);
        }
    }
}
