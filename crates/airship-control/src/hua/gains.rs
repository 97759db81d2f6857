//! The gains and shaping functions of the Hua laws (sec. 5 values by default).

use crate::ControlError;
use airship_math::{BoundedH, SigmaKind, SmoothSigma};
use serde::{Deserialize, Serialize};

/// Gains and shaping functions of the Hua laws. JSON keys as in the paper's symbols.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HuaGains {
    /// k1 (thrust / vertical velocity gain), s.
    pub k1: f64,
    /// k2 (lateral velocity gain).
    pub k2: f64,
    /// k3 (thrust-direction gain), 1/s.
    pub k3: f64,
    /// `h(s) = beta / sqrt(1 + beta^2 s / eta^2)`: `beta = h(0)`, 1/s^2.
    pub h_beta: f64,
    /// Bound `eta` on `h(|y|^2)|y|`, m/s^2.
    pub h_eta: f64,
    /// Integrator gain k_z, 1/s (eq. 17).
    pub kz: f64,
    /// `h_z(0) = beta_z`, 1/s.
    pub hz_beta: f64,
    /// Bound `eta_z` of `h_z`, m/s.
    pub hz_eta: f64,
    /// Radius Delta of `sat_Delta` in eq. (17), m.
    pub delta_m: f64,
    /// `sigma` shape of Prop. 5.
    pub sigma_tanh: bool,
    /// `alpha` of `sigma`, in (0, 1].
    pub sigma_alpha: f64,
    /// `gamma_d` of eqs. (29)-(30), m/s^2, in I.
    pub gamma_d: [f64; 3],
    /// Radius M of `satbar_M` (eq. 28), m/s^2.
    pub sat_m: f64,
    /// `tau` of `mu_tau` (eq. 24), m/s^2.
    pub tau: f64,
    /// Inner-loop gains K_omega (eq. 37), 1/s.
    pub k_omega: [f64; 3],
}

impl HuaGains {
    /// The paper's sec. 5 values (simulation 1b): k1 = 0.24, k2 = 0.08, k3 = 12.8, eta = 12,
    /// beta = 1.28, alpha = 0.9, k_z = 0.8, beta_z = eta_z = 0.8, Delta = 8, gamma_d = 0, M = 50, tau = 1,
    /// K_omega = 20 I.
    pub fn paper() -> Self {
        HuaGains {
            k1: 0.24,
            k2: 0.08,
            k3: 12.8,
            h_beta: 1.28,
            h_eta: 12.0,
            kz: 0.8,
            hz_beta: 0.8,
            hz_eta: 0.8,
            delta_m: 8.0,
            sigma_tanh: true,
            sigma_alpha: 0.9,
            gamma_d: [0.0; 3],
            sat_m: 50.0,
            tau: 1.0,
            k_omega: [20.0; 3],
        }
    }

    /// Checks signs; names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        let pos = [
            ("k1", self.k1),
            ("k2", self.k2),
            ("k3", self.k3),
            ("h_beta", self.h_beta),
            ("h_eta", self.h_eta),
            ("kz", self.kz),
            ("hz_beta", self.hz_beta),
            ("hz_eta", self.hz_eta),
            ("delta_m", self.delta_m),
            ("sat_m", self.sat_m),
            ("tau", self.tau),
            ("k_omega[0]", self.k_omega[0]),
            ("k_omega[1]", self.k_omega[1]),
            ("k_omega[2]", self.k_omega[2]),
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

    pub(crate) fn h(&self) -> BoundedH {
        BoundedH { beta: self.h_beta, eta: self.h_eta }
    }
    pub(crate) fn hz(&self) -> BoundedH {
        BoundedH { beta: self.hz_beta, eta: self.hz_eta }
    }
    pub(crate) fn sigma(&self) -> SmoothSigma {
        SmoothSigma { kind: if self.sigma_tanh { SigmaKind::Tanh } else { SigmaKind::Algebraic }, alpha: self.sigma_alpha, k1: self.k1 }
    }
}
