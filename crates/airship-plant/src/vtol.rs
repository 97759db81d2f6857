//! The ducted-fan VTOL of Hua, Hamel, Morin & Samson (2009), eq. (35) with the aerodynamic
//! model of appendix A.11 and the reading of its lever arm in docs/reproduction.md
//! (docs/reproduction.md).
//!
//! Frames: inertial NED (z down), body with the thrust along `-k_B`; `R` active (body -> I).
//! State: position and velocity in I, R, omega in B. Inputs held over a step: thrust T (N),
//! torque Gamma (N m, B) and the wind velocity `xdot_f` (I).
//!
//! ```text
//! xddot = -(T/m) R e3 + g e3 + F_ae/m - (1/(m L)) R S(e3) Gamma          (eq. 35, in I)
//! J omegadot = -omega x J omega + Gamma + M_ae
//! v_e = R^T xdot + omega x GP - R^T xdot_f,  GP = c k_B  (c = -0.05 m: P 5 cm above G)
//! F_a,i = -k1e |v_e,12| v_e,i - k2e |v_e| v_e,i (i = 1, 2),  F_a,3 = -k3e |v_e,12|^2 - k4e |v_e,3| v_e,3
//! D_m = -0.28 sqrt(|T|) v_e,  F_ae = R (F_a + D_m),  M_ae = GP x (R^T F_ae)
//! ```

use crate::{OdeState, PlantError};
use airship_math::{Mat3, Vec3, orthonormalize, skew};
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul};

/// Parameters of the VTOL (true or nominal).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct VtolParams {
    /// Mass m, kg.
    pub mass_kg: f64,
    /// Gravity g, m/s^2.
    pub gravity_m_s2: f64,
    /// Principal inertia diag(J1, J1, J2), kg m^2.
    pub inertia_kg_m2: [f64; 3],
    /// Fin lever L, m.
    pub fin_lever_m: f64,
    /// Signed position of the centre of pressure P along k_B, m (default -0.05, i.e. 5 cm above G in NED; docs/reproduction.md).
    pub cp_offset_m: f64,
    /// k1e, k2e, k3e, k4e of A.11.
    pub aero_k: [f64; 4],
    /// Momentum-drag coefficient (A.11: 0.28), N^(1/2) s/m.
    pub momentum_drag: f64,
    /// Thrust limit, N (None: unlimited).
    #[serde(default)]
    pub thrust_max_n: Option<f64>,
    /// Torque limit as a fraction of T L: `|Gamma_i| <= ratio T L` (None: unlimited).
    #[serde(default)]
    pub torque_ratio_max: Option<f64>,
}

impl VtolParams {
    /// The true plant of the reproduction (docs/reproduction.md): m* = 3.2 kg, g* = 9.81, J* = diag(0.13, 0.13, 0.04), L = 0.2 m.
    pub fn paper_true() -> Self {
        VtolParams {
            mass_kg: 3.2,
            gravity_m_s2: 9.81,
            inertia_kg_m2: [0.13, 0.13, 0.04],
            fin_lever_m: 0.2,
            cp_offset_m: -0.05,
            aero_k: [0.13, 0.03, 0.03, 0.005],
            momentum_drag: 0.28,
            thrust_max_n: None,
            torque_ratio_max: None,
        }
    }
    /// The controller's model of Table 1: m = 3 kg, g = 9.8, J = diag(0.1, 0.1, 0.03), L = 0.2 m.
    pub fn paper_nominal() -> Self {
        VtolParams { mass_kg: 3.0, gravity_m_s2: 9.8, inertia_kg_m2: [0.1, 0.1, 0.03], ..Self::paper_true() }
    }
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), PlantError> {
        let pos = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(PlantError::OutOfRange { field, value: v, allowed: "a finite number > 0" }) }
        };
        pos("mass_kg", self.mass_kg)?;
        pos("gravity_m_s2", self.gravity_m_s2)?;
        pos("fin_lever_m", self.fin_lever_m)?;
        for (f, v) in ["inertia_kg_m2[0]", "inertia_kg_m2[1]", "inertia_kg_m2[2]"].into_iter().zip(self.inertia_kg_m2) {
            pos(f, v)?;
        }
        let finite = |field: &'static str, v: f64| {
            if v.is_finite() { Ok(()) } else { Err(PlantError::OutOfRange { field, value: v, allowed: "a finite number" }) }
        };
        finite("cp_offset_m", self.cp_offset_m)?;
        finite("momentum_drag", self.momentum_drag)?;
        for (f, v) in ["aero_k[0]", "aero_k[1]", "aero_k[2]", "aero_k[3]"].into_iter().zip(self.aero_k) {
            finite(f, v)?;
        }
        // the limits of `saturate`: a negative one made its torque box [-m, m] upside down
        if let Some(t) = self.thrust_max_n {
            pos("thrust_max_n", t)?;
        }
        if let Some(r) = self.torque_ratio_max
            && !(r.is_finite() && r >= 0.0)
        {
            return Err(PlantError::OutOfRange { field: "torque_ratio_max", value: r, allowed: "a finite number >= 0" });
        }
        Ok(())
    }
}

/// State of the VTOL.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VtolState {
    /// Position of G in I (NED), m.
    pub position_i: Vec3,
    /// Velocity of G in I, m/s.
    pub velocity_i: Vec3,
    /// R, body -> I.
    pub rotation: Mat3,
    /// omega in B, rad/s.
    pub omega_b: Vec3,
}

/// Time derivative of [`VtolState`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VtolStateDot {
    /// xdot.
    pub velocity_i: Vec3,
    /// xddot.
    pub acceleration_i: Vec3,
    /// Rdot = R S(omega).
    pub rotation_rate: Mat3,
    /// omegadot.
    pub omega_dot_b: Vec3,
}

impl Add for VtolStateDot {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        VtolStateDot {
            velocity_i: self.velocity_i + o.velocity_i,
            acceleration_i: self.acceleration_i + o.acceleration_i,
            rotation_rate: self.rotation_rate + o.rotation_rate,
            omega_dot_b: self.omega_dot_b + o.omega_dot_b,
        }
    }
}
impl Mul<f64> for VtolStateDot {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        VtolStateDot {
            velocity_i: self.velocity_i * s,
            acceleration_i: self.acceleration_i * s,
            rotation_rate: self.rotation_rate * s,
            omega_dot_b: self.omega_dot_b * s,
        }
    }
}

impl OdeState for VtolState {
    type Deriv = VtolStateDot;
    fn add_scaled(&self, k: &VtolStateDot, h: f64) -> Self {
        VtolState {
            position_i: self.position_i + k.velocity_i * h,
            velocity_i: self.velocity_i + k.acceleration_i * h,
            rotation: self.rotation + k.rotation_rate * h,
            omega_b: self.omega_b + k.omega_dot_b * h,
        }
    }
    fn project(&mut self) {
        self.rotation = orthonormalize(&self.rotation);
    }
}

/// The VTOL plant.
#[derive(Clone, Debug)]
pub struct VtolModel {
    p: VtolParams,
    j: Mat3,
    j_inv: Mat3,
}

impl VtolModel {
    /// Builds the plant.
    pub fn new(p: &VtolParams) -> Result<Self, PlantError> {
        p.validate()?;
        let j = Mat3::from_diagonal(&Vec3::from(p.inertia_kg_m2));
        Ok(VtolModel { p: p.clone(), j, j_inv: j.try_inverse().expect("positive diagonal") })
    }
    /// Parameters.
    pub fn params(&self) -> &VtolParams {
        &self.p
    }

    /// Actuator limits: `0 <= T <= T_max`, `|Gamma_i| <= ratio T L` (sim. 2).
    pub fn saturate(&self, thrust_n: f64, torque_b: &Vec3) -> (f64, Vec3) {
        let t = thrust_n.max(0.0).min(self.p.thrust_max_n.unwrap_or(f64::INFINITY));
        let g = match self.p.torque_ratio_max {
            Some(r) => {
                let m = r * t * self.p.fin_lever_m;
                torque_b.map(|x| x.clamp(-m, m))
            }
            None => *torque_b,
        };
        (t, g)
    }

    /// Aerodynamic force in I and torque in B (A.11).
    pub fn aero(&self, x: &VtolState, thrust_n: f64, wind_i: &Vec3) -> (Vec3, Vec3) {
        let r = &x.rotation;
        let gp = Vec3::new(0.0, 0.0, self.p.cp_offset_m);
        let ve = r.transpose() * (x.velocity_i - wind_i) + x.omega_b.cross(&gp);
        let [k1, k2, k3, k4] = self.p.aero_k;
        let n12 = (ve.x * ve.x + ve.y * ve.y).sqrt();
        let n = ve.norm();
        let fa = Vec3::new(-k1 * n12 * ve.x - k2 * n * ve.x, -k1 * n12 * ve.y - k2 * n * ve.y, -k3 * n12 * n12 - k4 * ve.z.abs() * ve.z);
        let dm = ve * (-self.p.momentum_drag * thrust_n.abs().sqrt());
        let f_b = fa + dm;
        (r * f_b, gp.cross(&f_b))
    }

    /// The true apparent acceleration, eq. (36): `g e3 + F_ae/m - (1/(m L)) R S(e3) Gamma`, in I.
    pub fn gamma_e(&self, x: &VtolState, thrust_n: f64, torque_b: &Vec3, wind_i: &Vec3) -> Vec3 {
        let (f_ae, _) = self.aero(x, thrust_n, wind_i);
        Vec3::z() * self.p.gravity_m_s2 + f_ae / self.p.mass_kg
            - x.rotation * Vec3::z().cross(torque_b) / (self.p.mass_kg * self.p.fin_lever_m)
    }

    /// The state derivative, eq. (35), for held (already saturated) inputs.
    pub fn derivative(&self, x: &VtolState, thrust_n: f64, torque_b: &Vec3, wind_i: &Vec3) -> VtolStateDot {
        let (_, m_ae) = self.aero(x, thrust_n, wind_i);
        let acc = -x.rotation.column(2).into_owned() * (thrust_n / self.p.mass_kg) + self.gamma_e(x, thrust_n, torque_b, wind_i);
        let w = x.omega_b;
        VtolStateDot {
            velocity_i: x.velocity_i,
            acceleration_i: acc,
            rotation_rate: x.rotation * skew(&w),
            omega_dot_b: self.j_inv * (-w.cross(&(self.j * w)) + torque_b + m_ae),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Limits `saturate` cannot apply are refused by name (a negative thrust or torque limit
    /// turned its torque box upside down, and `clamp` panicked in the flight); the limits of
    /// sim. 2 saturate as stated: `0 <= T <= T_max`, `|Gamma_i| <= ratio T L`.
    #[test]
    fn actuator_limits_are_checked_and_applied() {
        let with = |t: Option<f64>, r: Option<f64>| VtolParams { thrust_max_n: t, torque_ratio_max: r, ..VtolParams::paper_true() };
        for (p, field) in [
            (with(Some(-1e300), None), "thrust_max_n"),
            (with(Some(0.0), None), "thrust_max_n"),
            (with(None, Some(-1e300)), "torque_ratio_max"),
            (with(None, Some(f64::NAN)), "torque_ratio_max"),
        ] {
            match VtolModel::new(&p) {
                Err(PlantError::OutOfRange { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        let m = VtolModel::new(&with(Some(40.0), Some(0.1))).unwrap();
        let (t, g) = m.saturate(50.0, &Vec3::new(10.0, -10.0, 0.1));
        // T = 40 N, |Gamma_i| <= 0.1 x 40 N x 0.2 m = 0.8 N m
        assert_eq!(t, 40.0);
        assert!((g - Vec3::new(0.8, -0.8, 0.1)).norm() < 1e-15, "{g}");
        assert_eq!(m.saturate(-3.0, &Vec3::new(1.0, 0.0, 0.0)), (0.0, Vec3::zeros()));
    }

    #[test]
    fn hover_without_wind_needs_m_g() {
        let m = VtolModel::new(&VtolParams::paper_true()).unwrap();
        let x = VtolState { position_i: Vec3::zeros(), velocity_i: Vec3::zeros(), rotation: Mat3::identity(), omega_b: Vec3::zeros() };
        let d = m.derivative(&x, 3.2 * 9.81, &Vec3::zeros(), &Vec3::zeros());
        assert!(d.acceleration_i.norm() < 1e-12 && d.omega_dot_b.norm() < 1e-15);
    }

    /// In a steady horizontal wind at rest, level: `v_e = -R^T xdot_f`, the drag is along the wind,
    /// `F = (k1e + k2e) |w| w + 0.28 sqrt(T) w` horizontally, `-k3e |w|^2` vertically (A.11), and
    /// the moment of a force applied at GP = -0.05 k pitches the nose into the wind.
    #[test]
    fn steady_wind_force_is_the_closed_form() {
        let m = VtolModel::new(&VtolParams::paper_true()).unwrap();
        let x = VtolState { position_i: Vec3::zeros(), velocity_i: Vec3::zeros(), rotation: Mat3::identity(), omega_b: Vec3::zeros() };
        let w = Vec3::new(4.0, 0.0, 0.0);
        let t = 30.0;
        let (f, mt) = m.aero(&x, t, &w);
        let fx = (0.13 + 0.03) * 4.0 * 4.0 + 0.28 * t.sqrt() * 4.0;
        assert!((f.x - fx).abs() < 1e-12 && f.y.abs() < 1e-15 && (f.z + 0.03 * 16.0).abs() < 1e-12);
        // M = GP x F = (0, 0, -0.05) x (fx, 0, fz) = (0, -0.05 fx, 0)
        assert!((mt.y + 0.05 * fx).abs() < 1e-12 && mt.x.abs() < 1e-15);
    }
}
