//! The controller's own nominal model of the vehicle.

use crate::{ControlError, Mat4x6, Vec6};
use airship_math::{Mat3, Vec3};

/// The vehicle as the controller believes it to be (Santos–Cunha sec. 5: the laws keep
/// the nominal densities whatever the true temperature and pressure).
#[derive(Clone, Debug, PartialEq)]
pub struct NominalAirship {
    /// Gravity g, m/s^2.
    pub gravity_m_s2: f64,
    /// Translational mass `m = m_t + rho_he_nom V`, kg.
    pub mass_kg: f64,
    /// Nominal buoyancy `F^b = V g rho_air_nom`, N.
    pub buoyancy_n: f64,
    /// CB-CM offset d, m.
    pub cb_offset_m: f64,
    /// Inertia matrix J about the CM, body frame, kg m^2.
    pub inertia_kg_m2: Mat3,
    /// Rotor inertia J_r, kg m^2.
    pub rotor_inertia_kg_m2: f64,
    /// Rotor thrust coefficients k_f, rotor 1 first, N/(rad/s)^2.
    pub thrust_coeff_n_per_rad2_s2: [f64; 6],
    /// Rotor speed limit omegabar_max, rad/s.
    pub rotor_speed_max_rad_s: f64,
    /// Allocation matrix Gamma (eq. 6) of the nominal geometry.
    pub allocation: Mat4x6,
}

impl NominalAirship {
    /// Hover thrust `m g - F^b`, N (the feed-forward of eq. 33).
    pub fn hover_thrust_n(&self) -> f64 {
        self.mass_kg * self.gravity_m_s2 - self.buoyancy_n
    }

    /// Hover-trim rotor speeds of this model, rad/s: eq. (44) applied to `(m g - F^b, 0)`,
    /// then `omega_i = sqrt(f_i / k_f)` clamped.
    pub fn hover_trim(&self) -> Result<Vec6, ControlError> {
        Ok(airship_model::hover_trim(
            &self.allocation,
            self.hover_thrust_n(),
            &self.thrust_coeff_n_per_rad2_s2,
            self.rotor_speed_max_rad_s,
        )?)
    }

    /// The constrained allocator of this model once rotor `rotor` (0-based) is known to give
    /// `effectiveness` of its thrust, on top of the faults `known` already holds (each rotor's
    /// range `[0, k_f omegabar_max^2]`); `None` if the rotors left cannot produce the four
    /// wrench components (then the caller keeps what it had).
    pub fn reallocate(
        &self,
        known: Option<&airship_model::FaultTolerantAllocator>,
        rotor: usize,
        effectiveness: f64,
    ) -> Option<airship_model::FaultTolerantAllocator> {
        let mut e = known.map_or([1.0; 6], |a| a.effectiveness());
        *e.get_mut(rotor)? = effectiveness.clamp(0.0, 1.0);
        let w2 = self.rotor_speed_max_rad_s * self.rotor_speed_max_rad_s;
        airship_model::FaultTolerantAllocator::with_effectiveness(&self.allocation, self.thrust_coeff_n_per_rad2_s2.map(|k| k * w2), e).ok()
    }

    /// Checks the model's ranges.
    pub fn validate(&self) -> Result<(), ControlError> {
        let pos = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ControlError::OutOfRange { field: field.to_string(), value: v, allowed: "a finite number > 0" })
            }
        };
        pos("gravity_m_s2", self.gravity_m_s2)?;
        pos("mass_kg", self.mass_kg)?;
        for (i, &k) in self.thrust_coeff_n_per_rad2_s2.iter().enumerate() {
            pos(&format!("thrust_coeff_n_per_rad2_s2[{i}]"), k)?;
        }
        pos("rotor_speed_max_rad_s", self.rotor_speed_max_rad_s)?;
        let d: Vec3 = self.inertia_kg_m2.diagonal();
        for i in 0..3 {
            pos(&format!("inertia_kg_m2[{i}]"), d[i])?;
        }
        Ok(())
    }
}
