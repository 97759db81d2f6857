//! Rotor first-order dynamics and aerodynamic efforts (Santos–Cunha eqs. 2-4).

/// Rotor speed derivative, eq. (4): `omega_dot = (k_omega omegabar - omega) / tau_omega`, rad/s^2,
/// with the rate `1 / tau_omega` (1/s) passed in: a product, not a division, on the
/// integration's critical path (the two differ by at most one rounding).
#[inline(always)]
pub fn rotor_speed_derivative<T: airship_math::Real>(omega_rad_s: T, command_rad_s: T, gain: T, rate_per_s: T) -> T {
    (gain * command_rad_s - omega_rad_s) * rate_per_s
}

/// Rotor thrust `f = k_f omega^2`, N (eq. 2).
#[inline]
pub fn rotor_thrust_n(thrust_coeff: f64, omega_rad_s: f64) -> f64 {
    thrust_coeff * omega_rad_s * omega_rad_s
}

/// Rotor reaction torque magnitude `tau = k_tau omega^2`, N m (eq. 3).
#[inline]
pub fn rotor_torque_nm(torque_coeff: f64, omega_rad_s: f64) -> f64 {
    torque_coeff * omega_rad_s * omega_rad_s
}

/// Spin sign `(-1)^i` of rotor `i` (1-based) in the rotor angular momentum
/// `J_r sum_i (-1)^i omega_i e3` (eq. 16): rotor 1 spins about `-z_B`, so its
/// reaction torque on the airframe is `+k_tau omega_1^2` (eq. 6, last row).
#[inline]
pub fn spin_sign(i_one_based: usize) -> f64 {
    if i_one_based.is_multiple_of(2) { 1.0 } else { -1.0 }
}

/// Closed-form response of eq. (4) to a constant command from `omega0`:
/// `omega(t) = k omegabar + (omega0 - k omegabar) exp(-t / tau)`.
pub fn rotor_step_response(omega0: f64, command: f64, gain: f64, time_constant_s: f64, t_s: f64) -> f64 {
    gain * command + (omega0 - gain * command) * (-t_s / time_constant_s).exp()
}
