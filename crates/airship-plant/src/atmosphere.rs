//! Ideal-gas densities of air and helium (Santos–Cunha eq. 56).

use serde::{Deserialize, Serialize};

/// Specific gas constant of dry air, J/(kg K) (Santos–Cunha sec. 4).
pub const R_AIR_J_KG_K: f64 = 286.9;
/// Specific gas constant of helium, J/(kg K) (Santos–Cunha sec. 4).
pub const R_HELIUM_J_KG_K: f64 = 2077.0;
/// Standard atmosphere, Pa.
pub const ATM_PA: f64 = 101_325.0;
/// 0 degC in K.
pub const ZERO_CELSIUS_K: f64 = 273.15;

/// Local ambient conditions. The air outside and the helium inside the balloon are
/// taken at the same temperature and pressure (Santos–Cunha sec. 4 and 5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Atmosphere {
    /// Temperature, K (> 0).
    pub temperature_k: f64,
    /// Pressure, Pa (> 0).
    pub pressure_pa: f64,
}

impl Atmosphere {
    /// The paper's nominal conditions: 20 degC and 101 325 Pa (sec. 4).
    pub const NOMINAL: Atmosphere = Atmosphere { temperature_k: 293.15, pressure_pa: ATM_PA };

    /// Ideal-gas density `rho = p / (R T)`, kg/m^3 (eq. 56).
    #[inline]
    pub fn density_kg_m3(&self, gas_constant_j_kg_k: f64) -> f64 {
        self.pressure_pa / (gas_constant_j_kg_k * self.temperature_k)
    }

    /// Air density, kg/m^3 (eq. 56 with `R_air`).
    ///
    /// # Example
    /// ```
    /// let rho = airship_plant::Atmosphere::NOMINAL.rho_air_kg_m3();
    /// approx::assert_relative_eq!(rho, 1.2047479, epsilon = 1e-7);
    /// ```
    #[inline]
    pub fn rho_air_kg_m3(&self) -> f64 {
        self.density_kg_m3(R_AIR_J_KG_K)
    }

    /// Helium density, kg/m^3 (eq. 56 with `R_helium`).
    #[inline]
    pub fn rho_helium_kg_m3(&self) -> f64 {
        self.density_kg_m3(R_HELIUM_J_KG_K)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn spec_nominal_densities() {
        let a = Atmosphere::NOMINAL;
        assert!((a.rho_air_kg_m3() - 1.2047479).abs() < 5e-8);
        assert!((a.rho_helium_kg_m3() - 0.16641414).abs() < 5e-9);
    }
}
