//! Mass and buoyancy of the balloon-carrying vehicle (Santos–Cunha eqs. 7, 11).

/// The translational mass `m = m_t + rho_He V`, kg: the structure plus the helium it carries
/// (the added mass of the displaced air is separate, in the plant's mass matrix).
#[inline]
pub fn translational_mass_kg(empty_mass_kg: f64, rho_helium_kg_m3: f64, volume_m3: f64) -> f64 {
    empty_mass_kg + rho_helium_kg_m3 * volume_m3
}

/// Buoyancy magnitude `F^b = V g rho_air`, N (eq. 7); the force is `F^b e3` in G (z up).
#[inline]
pub fn buoyancy_n(volume_m3: f64, gravity_m_s2: f64, rho_air_kg_m3: f64) -> f64 {
    volume_m3 * gravity_m_s2 * rho_air_kg_m3
}
