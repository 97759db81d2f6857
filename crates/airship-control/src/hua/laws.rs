//! The laws: `gamma` and its derivative per mode (Remark 1 of eqs. 16, 21, 29), the outer law
//! (Props. 2, 4, 5 with the robustification of eq. 25), Prop. 1, the inner loop (eq. 37), and
//! one whole sample. Every function takes any [`Real`]: one realization (`f64`) or one per SIMD
//! lane, where each lane carries out exactly the operations of the `f64` instance (the
//! branches of the paper's formulas are lane selects).

use super::observer::gamma_estimate;
use super::{GammaEstimate, HuaGains, HuaInternal, HuaMode, HuaReference, HuaState, Integrator, ThrustSign};
use airship_math::{BoundedH, MuTau, Real, ball_saturate};
use nalgebra::{Matrix3, Vector3};

/// `v` in every lane of `T`.
#[inline(always)]
fn splat3<T: Real>(v: [f64; 3]) -> Vector3<T> {
    Vector3::new(T::splat(v[0]), T::splat(v[1]), T::splat(v[2]))
}

/// `a` where `mask`, else `b`, per lane and component.
#[inline(always)]
fn select3<T: Real>(mask: T::SimdBool, a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
    Vector3::new(a.x.select(mask, b.x), a.y.select(mask, b.y), a.z.select(mask, b.z))
}

/// Time derivative of the ball saturation `sat_M(a)` (eqs. 17, 28) along `adot`.
#[inline(always)]
fn sat_dot<T: Real>(a: &Vector3<T>, adot: &Vector3<T>, m: f64) -> Vector3<T> {
    let n = a.norm();
    let outside = (adot - a * (a.dot(adot) / (n * n))) * (T::splat(m) / n);
    select3(n.simd_le(T::splat(m)), adot, &outside)
}

/// `d/dt [h(|y|^2) y] = 2 h'(|y|^2) (y . ydot) y + h(|y|^2) ydot`.
#[inline(always)]
fn hy_dot<T: Real>(h: &BoundedH, y: &Vector3<T>, ydot: &Vector3<T>) -> Vector3<T> {
    let s = y.norm_squared();
    y * (T::splat(2.0) * h.derivative(s) * y.dot(ydot)) + ydot * h.value(s)
}

/// `zddot` of eq. (17): `-2 k_z zdot - k_z^2 (z - sat_Delta z) + k_z h_z(|xt|^2) xt`.
#[inline(always)]
pub fn integrator_zddot<T: Real>(g: &HuaGains, z: &Vector3<T>, zdot: &Vector3<T>, x_tilde: &Vector3<T>) -> Vector3<T> {
    -zdot * T::splat(2.0 * g.kz_per_s) - (z - ball_saturate(z, g.delta_m)) * T::splat(g.kz_per_s * g.kz_per_s)
        + x_tilde * (T::splat(g.kz_per_s) * g.hz().value(x_tilde.norm_squared()))
}

/// `gamma`, `gammadot` (in I) and the velocity error `nu` (in B) of a mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GammaTerms<T: Real = f64> {
    /// gamma, m/s^2.
    pub gamma: Vector3<T>,
    /// gammadot, m/s^3.
    pub gamma_dot: Vector3<T>,
    /// `vtilde` or `vbar` (eq. 20), m/s, in B.
    pub nu: Vector3<T>,
}

/// Builds `gamma` (Remark 1 form of eqs. 16, 21, 29: `gamma_d + satbar_M(gammahat_e - gamma_d) - xddot_r + h(|y|^2) y + zddot`)
/// and its analytic derivative for position / velocity modes. `gamma_hat`, `gamma_hat_dot`
/// are the estimate of gamma_e and its derivative.
#[inline(always)]
pub fn gamma_terms<T: Real>(
    g: &HuaGains,
    mode: &HuaMode,
    s: &HuaState<T>,
    r: &HuaReference<T>,
    internal: &HuaInternal<T>,
    gamma_hat: &Vector3<T>,
    gamma_hat_dot: &Vector3<T>,
) -> GammaTerms<T> {
    let gd = splat3::<T>(g.gamma_d_m_s2);
    let a = gamma_hat - gd;
    let mut gamma = gd + ball_saturate(&a, g.sat_radius_m_s2) - r.a;
    let mut gamma_dot = sat_dot(&a, gamma_hat_dot, g.sat_radius_m_s2) - r.j;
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
        HuaMode::Position { integrator } => {
            let xt = s.x - r.x;
            if *integrator == Integrator::Bounded {
                let zdd = integrator_zddot(g, &internal.z, &internal.zdot, &xt);
                let y = xt + internal.z;
                let ydot = ve + internal.zdot;
                // zdddot: differentiate eq. (17)
                let sat_d = sat_dot(&internal.z, &internal.zdot, g.delta_m);
                let zddd = -zdd * T::splat(2.0 * g.kz_per_s) - (internal.zdot - sat_d) * T::splat(g.kz_per_s * g.kz_per_s)
                    + hy_dot(&g.hz(), &xt, &ve) * T::splat(g.kz_per_s);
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

/// `value` where `d > 0`, else 0 (per lane): the robustified quotients of eq. (25) are taken
/// as 0 where their denominator vanishes.
#[inline(always)]
fn where_positive<T: Real>(value: T, d: T) -> T {
    value.select(d.simd_gt(T::zero()), T::zero())
}

/// The outer law: `(u, omega_1, omega_2)` from gamma, gammadot (I), nu (B) and R.
/// `thrust` selects Prop. 5 (eq. 23, unidirectional) or eqs. (11)/(22); both with the
/// robustification of eq. (25): the terms in `1/(|gamma| + gammabar_3)` are multiplied by
/// `mu_tau(|gamma| + gammabar_3)` and those in `1/|gamma|^2` by `mu_tau(|gamma|)`.
#[inline(always)]
pub fn outer_law<T: Real>(g: &HuaGains, thrust: ThrustSign, t: &GammaTerms<T>, r: &Matrix3<T>) -> (T, T, T) {
    let mu = MuTau { tau: g.tau_m_s2 };
    let gb = r.transpose() * t.gamma;
    let ng = t.gamma.norm();
    let den = ng + gb.z;
    let mu1 = mu.value(den);
    let (c1, c2) = (where_positive(mu1 / den, den), where_positive(mu1 / (den * den), den));
    let ig2 = where_positive(mu.value(ng) / (ng * ng), ng);
    let e1 = t.gamma.dot(&(r.column(0).into_owned().cross(&t.gamma_dot)));
    let e2 = t.gamma.dot(&(r.column(1).into_owned().cross(&t.gamma_dot)));
    let nu = &t.nu;
    let (k1, k2, k3) = (T::splat(g.k1_s_per_m), T::splat(g.k2_s2_per_m2), T::splat(g.k3_per_s));
    if thrust == ThrustSign::Unidirectional {
        let u = ng + ng * k1 * g.sigma().value(nu.z);
        let w1 = -ng * k2 * (nu.y - nu.z * gb.y * c1) - k3 * ng * gb.y * c2 - ig2 * e1;
        let w2 = ng * k2 * (nu.x - nu.z * gb.x * c1) + k3 * ng * gb.x * c2 - ig2 * e2;
        (u, w1, w2)
    } else {
        let u = gb.z + ng * k1 * nu.z;
        let w1 = -ng * k2 * nu.y - k3 * ng * gb.y * c2 - ig2 * e1;
        let w2 = ng * k2 * nu.x + k3 * ng * gb.x * c2 - ig2 * e2;
        (u, w1, w2)
    }
}

/// Prop. 1, eq. (7) with the robustification factor `mu_tau(1 + gammabar_3)`: angular
/// velocity that aligns the thrust direction with the unit vector `gamma` (I), moving at `gammadot`.
#[inline(always)]
pub fn thrust_direction_law<T: Real>(k: f64, tau: f64, gamma: &Vector3<T>, gamma_dot: &Vector3<T>, r: &Matrix3<T>) -> (T, T) {
    let gb = r.transpose() * gamma;
    let den = T::one() + gb.z;
    let c = where_positive(MuTau { tau }.value(den) / (den * den), den);
    let e1 = gamma.dot(&(r.column(0).into_owned().cross(gamma_dot)));
    let e2 = gamma.dot(&(r.column(1).into_owned().cross(gamma_dot)));
    let k = T::splat(k);
    (-k * gb.y * c - e1, k * gb.x * c - e2)
}

/// Inner angular-velocity loop, eq. (37): `Gamma = S(omega) J omega_d - J K_omega (omega - omega_d)`, N m in B.
#[inline(always)]
pub fn inner_loop_torque<T: Real>(j: &Matrix3<T>, k_omega: &Vector3<T>, omega: &Vector3<T>, omega_d: &Vector3<T>) -> Vector3<T> {
    omega.cross(&(j * omega_d)) - j * k_omega.component_mul(&(omega - omega_d))
}

/// What the outer and inner loops command at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HuaCommand<T: Real = f64> {
    /// Thrust acceleration u, m/s^2.
    pub u: T,
    /// Desired angular velocity omega_d (omega_d3 as given), rad/s, in B.
    pub omega_d: Vector3<T>,
    /// Torque of eq. (37), N m, in B.
    pub torque: Vector3<T>,
    /// gamma and friends at this sample.
    pub terms: GammaTerms<T>,
    /// gammahat_e used.
    pub gamma_hat: Vector3<T>,
}

/// One sample of a whole Hua controller: `gamma` terms, outer law, inner loop (nominal `J`).
#[inline(always)]
pub fn hua_command<T: Real>(
    g: &HuaGains,
    mode: &HuaMode,
    est: &GammaEstimate,
    thrust: ThrustSign,
    j: &Matrix3<T>,
    omega_d3: T,
    s: &HuaState<T>,
    r: &HuaReference<T>,
    i: &HuaInternal<T>,
) -> HuaCommand<T> {
    let (gh, ghd) = gamma_estimate(est, s, i);
    let (terms, u, w1, w2) = match mode {
        HuaMode::ThrustDirection { direction, k, thrust_accel_m_s2 } => {
            let dir = airship_math::Vec3::from(*direction).normalize();
            let dir = splat3::<T>([dir.x, dir.y, dir.z]);
            let (w1, w2) = thrust_direction_law(*k, g.tau_m_s2, &dir, &Vector3::zeros(), &s.r);
            (GammaTerms { gamma: dir, gamma_dot: Vector3::zeros(), nu: Vector3::zeros() }, T::splat(*thrust_accel_m_s2), w1, w2)
        }
        _ => {
            let t = gamma_terms(g, mode, s, r, i, &gh, &ghd);
            let (u, w1, w2) = outer_law(g, thrust, &t, &s.r);
            (t, u, w1, w2)
        }
    };
    let omega_d = Vector3::new(w1, w2, omega_d3);
    let torque = inner_loop_torque(j, &splat3(g.k_omega_per_s), &s.omega, &omega_d);
    HuaCommand { u, omega_d, torque, terms, gamma_hat: gh }
}

#[cfg(test)]
mod tests {
    use super::*;
    use airship_math::{Mat3, Vec3};

    /// Remark 1's form `gamma = gamma_d + satbar_M(gammahat_e - gamma_d) - xddot_r` with a
    /// non-zero `gamma_d` and a bound `M` that is active (`|gammahat_e - gamma_d| > M`): the value
    /// against the formula written out here, and `gammadot` against a central difference along a
    /// moving estimate (both saturated and, for small M, inside the ball).
    #[test]
    fn gamma_with_a_nonzero_gamma_d_and_an_active_bound() {
        let g = HuaGains { gamma_d_m_s2: [0.5, 0.0, 1.0], sat_radius_m_s2: 1.0, ..HuaGains::paper() };
        let s = HuaState { x: Vec3::zeros(), xdot: Vec3::new(0.1, 0.0, -0.2), r: Mat3::identity(), omega: Vec3::zeros() };
        let r = HuaReference { x: Vec3::zeros(), v: Vec3::zeros(), a: Vec3::new(0.05, 0.0, 0.0), j: Vec3::zeros() };
        let est = |t: f64| Vec3::new(0.2 * t.sin(), 0.1, 3.7 + 0.3 * t);
        let est_dot = |t: f64| Vec3::new(0.2 * t.cos(), 0.0, 0.3);
        let at = |t: f64| gamma_terms(&g, &HuaMode::Velocity, &s, &r, &HuaInternal::default(), &est(t), &est_dot(t));
        for t in [0.0, 0.7, 2.0] {
            let d = est(t) - Vec3::from(g.gamma_d_m_s2);
            assert!(d.norm() > g.sat_radius_m_s2, "the bound is active");
            let expected = Vec3::from(g.gamma_d_m_s2) + d * (g.sat_radius_m_s2 / d.norm()) - r.a;
            assert!((at(t).gamma - expected).norm() < 1e-15);
            let h = 1e-6;
            let fd = (at(t + h).gamma - at(t - h).gamma) / (2.0 * h);
            assert!((fd - at(t).gamma_dot).norm() < 1e-8, "{fd} vs {}", at(t).gamma_dot);
        }
        // inside the ball the estimate passes unchanged: gamma = gammahat_e - xddot_r
        let wide = HuaGains { sat_radius_m_s2: 10.0, ..g.clone() };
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
        for thrust in [ThrustSign::Unidirectional, ThrustSign::Bidirectional] {
            let at = |gamma: Vec3| {
                outer_law(&g, thrust, &GammaTerms { gamma, gamma_dot: Vec3::new(0.4, 0.1, -0.2), nu: Vec3::new(0.3, -0.2, 0.1) }, &r)
            };
            assert_eq!(at(Vec3::zeros()), (0.0, 0.0, 0.0));
            let mut last = f64::INFINITY;
            for k in 1..=12 {
                let eps = 10f64.powi(-k);
                let (u, w1, w2) = at(dir * eps);
                assert!(u.is_finite() && w1.is_finite() && w2.is_finite());
                let size = u.abs().max(w1.abs()).max(w2.abs());
                // bounded by a multiple of |gamma|: no 1/|gamma| growth
                assert!(
                    size <= 100.0 * eps * (1.0 + g.k1_s_per_m + g.k2_s2_per_m2 + g.k3_per_s + 1.0 / (g.tau_m_s2 * g.tau_m_s2)),
                    "{eps}: {size}"
                );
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
        let (w1, w2) = thrust_direction_law(g.k3_per_s, g.tau_m_s2, &-(r * Vec3::z()), &Vec3::new(0.1, 0.2, 0.3), &r);
        assert!(w1.is_finite() && w2.is_finite());
    }

    #[test]
    fn outer_law_at_hover_gives_hover_thrust_and_no_rotation() {
        let g = HuaGains::paper();
        let t = GammaTerms { gamma: Vec3::new(0.0, 0.0, 9.8), gamma_dot: Vec3::zeros(), nu: Vec3::zeros() };
        for thrust in [ThrustSign::Bidirectional, ThrustSign::Unidirectional] {
            let (u, w1, w2) = outer_law(&g, thrust, &t, &Mat3::identity());
            assert!((u - 9.8).abs() < 1e-12 && w1 == 0.0 && w2 == 0.0);
        }
    }
}
