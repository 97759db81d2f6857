//! The internal states' derivatives (eq. 17's integrator, the observer of docs/hua-observer.md,
//! eq. 13's integral) and the estimate of `gamma_e` in use.

use super::laws::integrator_zddot;
use super::{GammaEstimate, HuaGains, HuaInternal, HuaMode, HuaReference, HuaState, Integrator};
use airship_math::Vec3;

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
    if let HuaMode::Position { integrator: Integrator::Bounded } = mode {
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
