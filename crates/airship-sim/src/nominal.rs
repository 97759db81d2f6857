//! The bridge from the plant's parameter set to a controller's nominal model.

use airship_control::NominalAirship;
use airship_math::{Mat3, Vec3};
use airship_plant::{AirshipParams, Atmosphere};

/// The controller's nominal model for parameters `p` at the *believed* conditions `atm`
/// (the paper: 20 degC, 101 325 Pa, whatever the true conditions): the same formulas as the
/// plant's (`airship-model`), at the believed densities.
pub fn nominal_model(p: &AirshipParams, atm: Atmosphere) -> NominalAirship {
    NominalAirship {
        gravity_m_s2: p.gravity_m_s2,
        mass_kg: airship_plant::translational_mass_kg(p.empty_mass_kg, atm.rho_helium_kg_m3(), p.volume_m3),
        buoyancy_n: airship_plant::aerostatics::buoyancy_n(p.volume_m3, p.gravity_m_s2, atm.rho_air_kg_m3()),
        cb_offset_m: p.cb_offset_m,
        inertia_kg_m2: Mat3::from_diagonal(&Vec3::from(p.inertia_kg_m2)),
        rotor_inertia_kg_m2: p.rotor_inertia_kg_m2,
        thrust_coeff_n_per_rad2_s2: p.thrust_coeff_n_per_rad2_s2.each(),
        rotor_speed_max_rad_s: p.rotor_speed_max_rad_s,
        allocation: p.allocation(),
    }
}
