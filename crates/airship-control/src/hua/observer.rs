//! The internal states' derivatives (eq. 17's integrator, the observer of docs/hua-observer.md,
//! eq. 13's integral) and the estimate of `gamma_e` in use.

use super::laws::integrator_zddot;
use super::{GammaEstimate, HuaGains, HuaInternal, HuaMode, HuaReference, HuaState, Integrator};
use airship_math::Real;
use nalgebra::Vector3;

/// Derivative of the internal state (eq. 17, the observer, eq. 13), given the held
/// thrust acceleration `u` (m/s^2, the controller's belief `T / m`).
#[inline(always)]
pub fn internal_derivative<T: Real>(
    g: &HuaGains,
    mode: &HuaMode,
    est: &GammaEstimate,
    s: &HuaState<T>,
    r: &HuaReference<T>,
    i: &HuaInternal<T>,
    u_held: T,
) -> HuaInternal<T> {
    let mut d = HuaInternal::default();
    if let HuaMode::Position { integrator: Integrator::Bounded } = mode {
        d.z = i.zdot;
        d.zdot = integrator_zddot(g, &i.z, &i.zdot, &(s.x - r.x));
    }
    if let GammaEstimate::Observer { bandwidth_rad_s: w } = est {
        let innov = s.xdot - i.xi_hat;
        d.xi_hat = -s.r.column(2).into_owned() * u_held + i.gamma_hat + innov * T::splat(2.0 * w);
        d.gamma_hat = innov * T::splat(w * w);
    }
    if let HuaMode::VelocityIntegral = mode {
        d.i_v = s.xdot - r.v;
    }
    d
}

/// `(gammahat_e, its derivative)` for the estimate in use.
#[inline(always)]
pub fn gamma_estimate<T: Real>(est: &GammaEstimate, s: &HuaState<T>, i: &HuaInternal<T>) -> (Vector3<T>, Vector3<T>) {
    match est {
        GammaEstimate::Constant { value } => (Vector3::new(T::splat(value[0]), T::splat(value[1]), T::splat(value[2])), Vector3::zeros()),
        GammaEstimate::Observer { bandwidth_rad_s: w } => (i.gamma_hat, (s.xdot - i.xi_hat) * T::splat(w * w)),
    }
}
