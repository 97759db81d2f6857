//! The gains and shaping functions of the Hua laws (sec. 5 values by default).

use crate::ControlError;
use airship_math::{BoundedH, SigmaKind, SmoothSigma};
use serde::{Deserialize, Serialize};

/// Gains and shaping functions of the Hua laws. JSON keys are the paper's symbols with their
/// units; the bare symbols of earlier versions (`k1`, `kz`, `sat_m`, ...) are accepted too.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HuaGains {
    /// k1 (thrust / vertical velocity gain), s/m (A.10: `3 lambda_0 / g`).
    #[serde(alias = "k1")]
    pub k1_s_per_m: f64,
    /// k2 (lateral velocity gain), s^2/m^2 (A.10: `k1 k3 / (4 g)`).
    #[serde(alias = "k2")]
    pub k2_s2_per_m2: f64,
    /// k3 (thrust-direction gain), 1/s.
    #[serde(alias = "k3")]
    pub k3_per_s: f64,
    /// `h(s) = beta / sqrt(1 + beta^2 s / eta^2)`: `beta = h(0)`, 1/s^2.
    #[serde(alias = "h_beta")]
    pub h_beta_per_s2: f64,
    /// Bound `eta` on `h(|y|^2)|y|`, m/s^2.
    #[serde(alias = "h_eta")]
    pub h_eta_m_s2: f64,
    /// Integrator gain k_z, 1/s (eq. 17).
    #[serde(alias = "kz")]
    pub kz_per_s: f64,
    /// `h_z(0) = beta_z`, 1/s.
    #[serde(alias = "hz_beta")]
    pub hz_beta_per_s: f64,
    /// Bound `eta_z` of `h_z`, m/s.
    #[serde(alias = "hz_eta")]
    pub hz_eta_m_s: f64,
    /// Radius Delta of `sat_Delta` in eq. (17), m.
    pub delta_m: f64,
    /// `sigma` shape of Prop. 5: `"tanh"` or `"algebraic"` (older files: `sigma_tanh` true/false).
    #[serde(alias = "sigma_tanh", with = "super::choice::sigma_kind")]
    #[cfg_attr(feature = "schema", schemars(with = "super::choice::sigma_kind::SigmaName"))]
    pub sigma: SigmaKind,
    /// `alpha` of `sigma`, in (0, 1].
    pub sigma_alpha: f64,
    /// `gamma_d` of eqs. (29)-(30), m/s^2, in I.
    #[serde(alias = "gamma_d")]
    pub gamma_d_m_s2: [f64; 3],
    /// Radius M of `satbar_M` (eq. 28), m/s^2.
    #[serde(alias = "sat_m")]
    pub sat_radius_m_s2: f64,
    /// `tau` of `mu_tau` (eq. 24), m/s^2.
    #[serde(alias = "tau")]
    pub tau_m_s2: f64,
    /// Inner-loop gains K_omega (eq. 37), 1/s.
    #[serde(alias = "k_omega")]
    pub k_omega_per_s: [f64; 3],
}

impl HuaGains {
    /// The paper's sec. 5 values (simulation 1b): k1 = 0.24, k2 = 0.08, k3 = 12.8, eta = 12,
    /// beta = 1.28, alpha = 0.9, k_z = 0.8, beta_z = eta_z = 0.8, Delta = 8, gamma_d = 0, M = 50, tau = 1,
    /// K_omega = 20 I.
    pub fn paper() -> Self {
        HuaGains {
            k1_s_per_m: 0.24,
            k2_s2_per_m2: 0.08,
            k3_per_s: 12.8,
            h_beta_per_s2: 1.28,
            h_eta_m_s2: 12.0,
            kz_per_s: 0.8,
            hz_beta_per_s: 0.8,
            hz_eta_m_s: 0.8,
            delta_m: 8.0,
            sigma: SigmaKind::Tanh,
            sigma_alpha: 0.9,
            gamma_d_m_s2: [0.0; 3],
            sat_radius_m_s2: 50.0,
            tau_m_s2: 1.0,
            k_omega_per_s: [20.0; 3],
        }
    }

    /// Checks signs; names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        let pos = [
            ("k1_s_per_m", self.k1_s_per_m),
            ("k2_s2_per_m2", self.k2_s2_per_m2),
            ("k3_per_s", self.k3_per_s),
            ("h_beta_per_s2", self.h_beta_per_s2),
            ("h_eta_m_s2", self.h_eta_m_s2),
            ("kz_per_s", self.kz_per_s),
            ("hz_beta_per_s", self.hz_beta_per_s),
            ("hz_eta_m_s", self.hz_eta_m_s),
            ("delta_m", self.delta_m),
            ("sat_radius_m_s2", self.sat_radius_m_s2),
            ("tau_m_s2", self.tau_m_s2),
            ("k_omega_per_s[0]", self.k_omega_per_s[0]),
            ("k_omega_per_s[1]", self.k_omega_per_s[1]),
            ("k_omega_per_s[2]", self.k_omega_per_s[2]),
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

    #[inline(always)]
    pub(crate) fn h(&self) -> BoundedH {
        BoundedH { beta: self.h_beta_per_s2, eta: self.h_eta_m_s2 }
    }
    #[inline(always)]
    pub(crate) fn hz(&self) -> BoundedH {
        BoundedH { beta: self.hz_beta_per_s, eta: self.hz_eta_m_s }
    }
    #[inline(always)]
    pub(crate) fn sigma(&self) -> SmoothSigma {
        SmoothSigma { kind: self.sigma, alpha: self.sigma_alpha, k1: self.k1_s_per_m }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The keys with units are the ones written; the bare symbols of earlier scenario files
    /// still load, to the same gains.
    #[test]
    fn old_keys_load_as_aliases() {
        let new = serde_json::to_value(HuaGains::paper()).unwrap();
        assert!(new.get("k1_s_per_m").is_some() && new.get("k1").is_none());
        assert_eq!(new["sigma"], "tanh");
        let old = r#"{"k1": 0.24, "k2": 0.08, "k3": 12.8, "h_beta": 1.28, "h_eta": 12.0, "kz": 0.8, "hz_beta": 0.8,
            "hz_eta": 0.8, "delta_m": 8.0, "sigma_tanh": true, "sigma_alpha": 0.9, "gamma_d": [0.0, 0.0, 0.0],
            "sat_m": 50.0, "tau": 1.0, "k_omega": [20.0, 20.0, 20.0]}"#;
        assert_eq!(serde_json::from_str::<HuaGains>(old).unwrap(), HuaGains::paper());
    }
}
