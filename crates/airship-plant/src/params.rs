//! The airship's physical parameters (Santos–Cunha Table 1), typed and serde-loadable.

use crate::{PlantError, added_mass::AddedMassModel};
use serde::{Deserialize, Serialize};

/// Physical parameters of the hexa-rotor airship. JSON keys carry their units.
/// The defaults ([`AirshipParams::paper`]) are Table 1 of Santos & Cunha (2019) with g = 9.81 m/s^2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AirshipParams {
    /// Gravitational acceleration g, m/s^2.
    pub gravity_m_s2: f64,
    /// Rotor thrust coefficient k_f, N/(rad/s)^2 (eq. 2): one number for the six rotors, or six
    /// (rotor 1 first).
    pub thrust_coeff_n_per_rad2_s2: RotorValues,
    /// Rotor reaction-torque coefficient k_tau, N m/(rad/s)^2 (eq. 3): one number or six.
    pub torque_coeff_nm_per_rad2_s2: RotorValues,
    /// Maximum rotor speed command omegabar_max, rad/s.
    pub rotor_speed_max_rad_s: f64,
    /// Motor speed coefficient k_omega (dimensionless, eq. 4).
    pub rotor_speed_gain: f64,
    /// Motor time constant tau_omega, s (eq. 4): one number or six.
    pub rotor_time_constant_s: RotorValues,
    /// Arm length l, m (eq. 6).
    pub arm_length_m: f64,
    /// Balloon (and helium) volume V, m^3, used for buoyancy and helium mass (eqs. 7, 10).
    pub volume_m3: f64,
    /// CB-CM displacement d along +z_B, m (eq. 9).
    pub cb_offset_m: f64,
    /// Spheroid equatorial semi-axis a, m (eqs. 23-28).
    pub semi_major_axis_m: f64,
    /// Spheroid polar semi-axis b (along z_B), m, b <= a (oblate or sphere).
    pub semi_minor_axis_m: f64,
    /// Principal inertia J = diag(Jx, Jy, Jz) about the CM, body frame, kg m^2.
    pub inertia_kg_m2: [f64; 3],
    /// Moment of inertia of each rotor about z_B, J_r, kg m^2 (eq. 16).
    pub rotor_inertia_kg_m2: f64,
    /// Total empty mass m_t (vehicle and payload without helium), kg.
    pub empty_mass_kg: f64,
    /// Which rotational added-inertia formula to use (eq. 25 by default).
    #[serde(default)]
    pub added_mass_rotational: AddedMassModel,
    /// Quadratic hull drag on the air-relative velocity (none in the papers' windless model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hull_drag: Option<HullDrag>,
}

/// A rotor parameter: one value for the six rotors (as in the papers) or one per rotor, rotor 1
/// first (JSON: a number or an array of six).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(untagged)]
pub enum RotorValues {
    /// The same for every rotor.
    Shared(f64),
    /// Rotor by rotor.
    Each([f64; 6]),
}

impl RotorValues {
    /// The value of rotor `i` (0-based).
    pub fn get(&self, i: usize) -> f64 {
        match self {
            RotorValues::Shared(x) => *x,
            RotorValues::Each(v) => v[i],
        }
    }
    /// The six values.
    pub fn each(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.get(i))
    }
}

impl From<f64> for RotorValues {
    fn from(x: f64) -> Self {
        RotorValues::Shared(x)
    }
}

/// Quadratic drag of the oblate hull, applied at the centre of buoyancy:
/// `F_b = -1/2 rho_air |v_r| diag(Cd_lat A_lat, Cd_lat A_lat, Cd_ax A_ax) v_r` with `v_r` the
/// air-relative velocity of the CB in body axes, `A_lat = pi a b` (the hull seen from the side)
/// and `A_ax = pi a^2` (seen from above). See `docs/wind.md` for the coefficients' provenance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HullDrag {
    /// Drag coefficient for flow in the equatorial plane (edge-on), dimensionless.
    pub cd_lateral: f64,
    /// Drag coefficient for flow along the polar axis (face-on), dimensionless.
    pub cd_axial: f64,
}

impl HullDrag {
    /// Subcritical-Reynolds estimates for a 1.56:1 oblate spheroid (Hoerner, *Fluid-Dynamic Drag*,
    /// 1965, ch. 3): edge-on close to a sphere's 0.47 -> 0.45; face-on between the sphere and a
    /// thick disk -> 0.7. Uncertain by +-30%: make them an input of a study when it matters.
    pub const HOERNER: HullDrag = HullDrag { cd_lateral: 0.45, cd_axial: 0.7 };
}

/// The field names of a per-rotor parameter: the field, then rotor by rotor.
macro_rules! rotor_names {
    ($f:literal) => {
        [$f, concat!($f, "[0]"), concat!($f, "[1]"), concat!($f, "[2]"), concat!($f, "[3]"), concat!($f, "[4]"), concat!($f, "[5]")]
    };
}
const K_F: [&str; 7] = rotor_names!("thrust_coeff_n_per_rad2_s2");
const K_TAU: [&str; 7] = rotor_names!("torque_coeff_nm_per_rad2_s2");
const TAU: [&str; 7] = rotor_names!("rotor_time_constant_s");

/// Checks a per-rotor parameter with `check`, naming the field (shared) or the rotor's element.
fn per_rotor(v: &RotorValues, names: &[&'static str; 7], check: fn(&'static str, f64) -> Result<(), PlantError>) -> Result<(), PlantError> {
    match v {
        RotorValues::Shared(x) => check(names[0], *x),
        RotorValues::Each(e) => e.iter().enumerate().try_for_each(|(i, &x)| check(names[i + 1], x)),
    }
}

impl AirshipParams {
    /// Table 1 of the paper (docs/model.md lists its use).
    pub fn paper() -> Self {
        AirshipParams {
            gravity_m_s2: 9.81,
            thrust_coeff_n_per_rad2_s2: RotorValues::Shared(1.2838e-5),
            torque_coeff_nm_per_rad2_s2: RotorValues::Shared(3.0811e-7),
            rotor_speed_max_rad_s: 906.66,
            rotor_speed_gain: 1.0,
            rotor_time_constant_s: RotorValues::Shared(0.01),
            arm_length_m: 1.0,
            volume_m3: 5.3,
            cb_offset_m: 0.85,
            semi_major_axis_m: 1.25,
            semi_minor_axis_m: 0.8,
            inertia_kg_m2: [2.0633, 2.0651, 1.9556],
            rotor_inertia_kg_m2: 0.001,
            empty_mass_kg: 9.392,
            added_mass_rotational: AddedMassModel::PaperEq25,
            hull_drag: None,
        }
    }

    /// The allocation matrix Gamma (eq. 6) of these rotors: column `i` with rotor `i`'s
    /// drag-to-thrust ratio `k_tau,i / k_f,i`.
    pub fn allocation(&self) -> crate::Mat4x6 {
        let k = std::array::from_fn(|i| self.torque_coeff_nm_per_rad2_s2.get(i) / self.thrust_coeff_n_per_rad2_s2.get(i));
        airship_model::allocation_matrix_per_rotor(self.arm_length_m, k)
    }

    /// Checks that the parameters describe a physically possible vehicle.
    ///
    /// A per-rotor field is checked rotor by rotor, and a violation names the rotor
    /// (`thrust_coeff_n_per_rad2_s2[2]`, 0-based as in a JSON Pointer).
    /// Returns the first violation, naming the JSON field.
    pub fn validate(&self) -> Result<(), PlantError> {
        fn positive(field: &'static str, v: f64) -> Result<(), PlantError> {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(PlantError::OutOfRange { field, value: v, allowed: "a finite number > 0" }) }
        }
        fn non_negative(field: &'static str, v: f64) -> Result<(), PlantError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(PlantError::OutOfRange { field, value: v, allowed: "a finite number >= 0" })
            }
        }
        positive("gravity_m_s2", self.gravity_m_s2)?;
        per_rotor(&self.thrust_coeff_n_per_rad2_s2, &K_F, positive)?;
        per_rotor(&self.torque_coeff_nm_per_rad2_s2, &K_TAU, non_negative)?;
        positive("rotor_speed_max_rad_s", self.rotor_speed_max_rad_s)?;
        positive("rotor_speed_gain", self.rotor_speed_gain)?;
        per_rotor(&self.rotor_time_constant_s, &TAU, positive)?;
        positive("arm_length_m", self.arm_length_m)?;
        positive("volume_m3", self.volume_m3)?;
        if !self.cb_offset_m.is_finite() {
            return Err(PlantError::OutOfRange { field: "cb_offset_m", value: self.cb_offset_m, allowed: "a finite number" });
        }
        positive("semi_major_axis_m", self.semi_major_axis_m)?;
        positive("semi_minor_axis_m", self.semi_minor_axis_m)?;
        if self.semi_minor_axis_m > self.semi_major_axis_m {
            return Err(PlantError::OutOfRange {
                field: "semi_minor_axis_m",
                value: self.semi_minor_axis_m,
                allowed: "<= semi_major_axis_m (the added-mass formulas, eqs. 23-28, are for an oblate spheroid or a sphere; prolate hulls are not supported)",
            });
        }
        for (field, v) in ["inertia_kg_m2[0]", "inertia_kg_m2[1]", "inertia_kg_m2[2]"].into_iter().zip(self.inertia_kg_m2) {
            positive(field, v)?;
        }
        non_negative("rotor_inertia_kg_m2", self.rotor_inertia_kg_m2)?;
        positive("empty_mass_kg", self.empty_mass_kg)?;
        if let Some(d) = self.hull_drag {
            non_negative("hull_drag.cd_lateral", d.cd_lateral)?;
            non_negative("hull_drag.cd_axial", d.cd_axial)?;
        }
        Ok(())
    }
}

impl Default for AirshipParams {
    fn default() -> Self {
        Self::paper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_params_validate_and_round_trip_json() {
        let p = AirshipParams::paper();
        p.validate().unwrap();
        let s = serde_json::to_string(&p).unwrap();
        let q: AirshipParams = serde_json::from_str(&s).unwrap();
        assert_eq!(p, q);
    }

    #[test]
    fn prolate_and_negative_mass_are_refused() {
        let mut p = AirshipParams::paper();
        p.semi_minor_axis_m = 2.0;
        assert!(matches!(p.validate(), Err(PlantError::OutOfRange { field: "semi_minor_axis_m", .. })));
        let mut p = AirshipParams::paper();
        p.empty_mass_kg = -1.0;
        assert!(matches!(p.validate(), Err(PlantError::OutOfRange { field: "empty_mass_kg", .. })));
    }
}
