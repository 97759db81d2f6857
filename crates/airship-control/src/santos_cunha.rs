//! The Santos–Cunha flight control hierarchy (Santos & Cunha 2019, sec. 3):
//! position law -> attitude command -> attitude law -> allocation.
//!
//! Each stage is a pure function with its equation number; [`SantosCunha`] chains them
//! behind the [`Controller`](crate::Controller) interface, keeping the previous rotor commands for the
//! gyroscopic feed-forward of eq. (38).

use crate::allocation::MinNormAllocator;
use crate::{ControlError, ControlOutput, LoopDriver, Measurement, NominalAirship, ReferenceSample, SaturationFlags, Vec6};
use airship_math::{
    Real, Vec3, add_e3_scaled, attitude_from_euler123_sin_cos, clamp_box_flags, cross_e3_scaled, euler123_vector_of_error, mat3_mul_vec,
};
use airship_model::allocate_rotor_commands;
use nalgebra::{Matrix3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Gains and bounds of Table 2. JSON keys carry units; gains are diagonal entries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SantosCunhaGains {
    /// K1, position proportional gain, 1/s^2 (eq. 33).
    pub k1_per_s2: [f64; 3],
    /// K2, position derivative gain, 1/s (eq. 33).
    pub k2_per_s: [f64; 3],
    /// K3, attitude proportional gain, 1/s^2 (eq. 38).
    pub k3_per_s2: [f64; 3],
    /// K4, attitude derivative gain, 1/s (eq. 38).
    pub k4_per_s: [f64; 3],
    /// T^max, torque command bound, N m (eq. 37).
    pub torque_max_nm: [f64; 3],
    /// F^min, lower force command bound in G, N (eq. 34).
    pub force_min_n: [f64; 3],
    /// F^max, upper force command bound in G, N (eq. 34).
    pub force_max_n: [f64; 3],
    /// phi^max, the design inclination bound, deg (sec. 3.1; reported, not used by the law).
    pub max_inclination_deg: f64,
}

impl SantosCunhaGains {
    /// Table 2 of the paper. F^min_3 = 2.7 N as printed; note it contradicts the paper's own
    /// `F12max = F3min tan(phi_max)`, which needs 27.3 N (see docs/model.md).
    pub fn paper() -> Self {
        SantosCunhaGains {
            k1_per_s2: [0.5, 0.2, 0.7],
            k2_per_s: [2.0, 1.0, 3.0],
            k3_per_s2: [20.0, 50.0, 1.0],
            k4_per_s: [10.0, 20.0, 1.0],
            torque_max_nm: [16.3, 14.1, 0.58],
            force_min_n: [-5.8, -5.8, 2.7],
            force_max_n: [5.8, 5.8, 54.6],
            max_inclination_deg: 12.0,
        }
    }

    /// Checks signs and orderings; names the offending field.
    pub fn validate(&self) -> Result<(), ControlError> {
        let err = |field: String, value: f64, allowed: &'static str| Err(ControlError::OutOfRange { field, value, allowed });
        for (name, g) in [
            ("k1_per_s2", self.k1_per_s2),
            ("k2_per_s", self.k2_per_s),
            ("k3_per_s2", self.k3_per_s2),
            ("k4_per_s", self.k4_per_s),
            ("torque_max_nm", self.torque_max_nm),
        ] {
            for (i, v) in g.iter().enumerate() {
                if !(v.is_finite() && *v > 0.0) {
                    return err(format!("{name}[{i}]"), *v, "a finite number > 0");
                }
            }
        }
        for i in 0..3 {
            if !(self.force_min_n[i].is_finite() && self.force_max_n[i].is_finite() && self.force_min_n[i] < self.force_max_n[i]) {
                return err(format!("force_max_n[{i}]"), self.force_max_n[i], "finite and > force_min_n");
            }
        }
        if self.force_min_n[2] <= 0.0 {
            return err("force_min_n[2]".into(), self.force_min_n[2], "> 0 (the thrust must point up for eqs. 40-41)");
        }
        if !(self.max_inclination_deg > 0.0 && self.max_inclination_deg < 90.0) {
            return err("max_inclination_deg".into(), self.max_inclination_deg, "in (0, 90)");
        }
        Ok(())
    }
}

/// Position law before saturation, eq. (33) with erratum 2 of docs/model.md (`rbar - r`, not `rdot - r`):
/// `gamma_p = (m g - F^b) e3 + m K1 (rbar - r) - m K2 v`, N, in G.
#[inline(always)]
pub fn position_law_gamma_g<T: Real>(
    model: &NominalAirship,
    k1: &Vector3<T>,
    k2: &Vector3<T>,
    r_ref_g: &Vector3<T>,
    r_g: &Vector3<T>,
    v_g: &Vector3<T>,
) -> Vector3<T> {
    add_e3_scaled(
        &((k1.component_mul(&(r_ref_g - r_g)) - k2.component_mul(v_g)) * T::splat(model.mass_kg)),
        T::splat(model.hover_thrust_n()),
    )
}

/// Attitude command from the force command, eqs. (39)-(42): `nbar = Fbar_G / |Fbar_G|`,
/// `phibar = -atan(n2 / n3)`, `thetabar = asin(n1)`, then `Dbar` from eq. (42) with `psibar`.
/// The law guarantees `n3 > 0` (`F^min_3 > 0`); for any other force the command stays defined:
/// a zero force has no direction and gives the level attitude (`phibar = thetabar = 0`), and a
/// horizontal one (`F2 = F3 = 0`) has no roll and gives `phibar = 0`, `thetabar = ±pi/2`, so
/// `z_B` still points along it. Neither case produces a NaN.
///
/// Evaluated without inverse trigonometry: with `rho = sqrt(F2^2 + F3^2)`, eqs. (40)-(41) give
/// `s theta = F1 / |F|`, `c theta = rho / |F|`, `c phi = F3 / rho`, `s phi = -F2 / rho`, which
/// are substituted into eq. (42) (the two square roots are independent, so the four quotients
/// follow one square root deep); `(sin psibar, cos psibar)` is passed in (constant for a
/// constant heading).
#[inline(always)]
pub fn attitude_command<T: Real>(force_g: &Vector3<T>, (sp, cp): (f64, f64)) -> Matrix3<T> {
    let f = force_g;
    let (zero, one) = (T::zero(), T::one());
    let (norm, rho) = (f.norm(), (f.y * f.y + f.z * f.z).simd_sqrt());
    let (no_force, no_roll) = (norm.simd_eq(zero), rho.simd_eq(zero));
    let (st, ct) = (zero.select(no_force, f.x / norm), one.select(no_force, rho / norm));
    let (sf, cf) = (zero.select(no_roll, -f.y / rho), one.select(no_roll, f.z / rho));
    attitude_from_euler123_sin_cos((sf, cf), (st, ct), (T::splat(sp), T::splat(cp)))
}

/// Attitude law before saturation, eq. (38):
/// `gamma_a = -d F^b [e3 x] D e3 + Omega x J Omega + J_r (Omega x e3) sum_i (-1)^i omegabar_i - J K3 eps - J K4 Omega`,
/// N m in B, where `eps` are the Euler 1-2-3 angles of `D Dbar^T` and `omegabar` the rotor
/// commands held from the previous sample.
#[inline(always)]
pub fn attitude_law_gamma_b<T: Real>(
    model: &NominalAirship,
    j: &Matrix3<T>,
    k3: &Vector3<T>,
    k4: &Vector3<T>,
    attitude: &Matrix3<T>,
    omega_b: &Vector3<T>,
    eps: &Vector3<T>,
    rotor_momentum_sum_rad_s: T,
) -> Vector3<T> {
    restoring_feedforward_b(model, attitude)
        + omega_b.cross(&mat3_mul_vec(j, omega_b))
        + gyroscopic_feedforward_b(model, omega_b, rotor_momentum_sum_rad_s)
        - mat3_mul_vec(j, &k3.component_mul(eps))
        - mat3_mul_vec(j, &k4.component_mul(omega_b))
}

/// The first term of eq. (38), which cancels the nominal restoring torque (eq. 9):
/// `-d F^b [e3 x] D e3`, N m in B (`D = D^{B/G}`).
#[inline(always)]
pub fn restoring_feedforward_b<T: Real>(model: &NominalAirship, attitude: &Matrix3<T>) -> Vector3<T> {
    let up_b = attitude.column(2).into_owned();
    // -[e3 x] D e3 = (D e3) x e3; the products with e3's zeros are skipped (same bits)
    cross_e3_scaled(&up_b, T::splat(model.cb_offset_m * model.buoyancy_n))
}

/// The third term of eq. (38), which cancels the rotors' gyroscopic torque (eq. 16):
/// `J_r (Omega x e3) sum_i (-1)^i omegabar_i`, N m in B, with the signed sum of the rotor
/// commands held from the last sample.
#[inline(always)]
pub fn gyroscopic_feedforward_b<T: Real>(model: &NominalAirship, omega_b: &Vector3<T>, rotor_momentum_sum_rad_s: T) -> Vector3<T> {
    cross_e3_scaled(omega_b, T::splat(model.rotor_inertia_kg_m2) * rotor_momentum_sum_rad_s)
}

/// Sum `sum_i (-1)^i omega_i` (i = 1..6) of eq. (16).
#[inline(always)]
pub fn signed_rotor_sum<T: Real>(w: &Vector6<T>) -> T {
    -w[0] + w[1] - w[2] + w[3] - w[4] + w[5]
}

/// The gains, bounds, nominal inertia and allocation pseudo-inverse of a [`SantosCunha`]
/// controller as `T` (splatted once per controller for lanes).
#[derive(Clone, Copy, Debug)]
struct LawConstants<T: Real> {
    k1: Vector3<T>,
    k2: Vector3<T>,
    k3: Vector3<T>,
    k4: Vector3<T>,
    f_min: Vector3<T>,
    f_max: Vector3<T>,
    t_min: Vector3<T>,
    t_max: Vector3<T>,
    inertia: Matrix3<T>,
    pinv: nalgebra::Matrix6x4<T>,
}

impl LawConstants<f64> {
    fn splat<T: Real>(&self) -> LawConstants<T> {
        let s = |v: &Vec3| v.map(T::splat);
        LawConstants {
            k1: s(&self.k1),
            k2: s(&self.k2),
            k3: s(&self.k3),
            k4: s(&self.k4),
            f_min: s(&self.f_min),
            f_max: s(&self.f_max),
            t_min: s(&self.t_min),
            t_max: s(&self.t_max),
            inertia: self.inertia.map(T::splat),
            pinv: self.pinv.map(T::splat),
        }
    }
}

/// The Santos–Cunha controller: the whole hierarchy of sec. 3, for one realization
/// (`SantosCunha<f64>`, also a [`Controller`](crate::Controller)) or one per lane (`SantosCunha<F64x4>`, from
/// [`SantosCunha::in_lanes`]; every lane shares the nominal model and the gains, each lane
/// holds its own previous rotor commands for the feed-forward of eq. 38).
#[derive(Clone, Debug)]
pub struct SantosCunha<T: Real = f64> {
    model: NominalAirship,
    gains: SantosCunhaGains,
    consts: LawConstants<f64>,
    lanes: LawConstants<T>,
    trim: Vec6,
    previous_commands: Vector6<T>,
    /// Per lane, once a rotor fault is known there: the constrained allocation without it (see
    /// `airship_model::fault_tolerant`); none in a lane whose rotors are all believed healthy.
    fault_tolerant: airship_model::LaneAllocators,
    /// The heading of the last sample, rad, and its `(sin, cos)`.
    heading_cache: (f64, (f64, f64)),
}

impl SantosCunha<f64> {
    /// Builds the controller; validates the model and gains.
    pub fn try_new(model: NominalAirship, gains: SantosCunhaGains) -> Result<Self, ControlError> {
        model.validate()?;
        gains.validate()?;
        let allocator = MinNormAllocator::try_new(&model.allocation)?;
        let trim = model.hover_trim()?;
        let consts = LawConstants {
            k1: Vec3::from(gains.k1_per_s2),
            k2: Vec3::from(gains.k2_per_s),
            k3: Vec3::from(gains.k3_per_s2),
            k4: Vec3::from(gains.k4_per_s),
            f_min: Vec3::from(gains.force_min_n),
            f_max: Vec3::from(gains.force_max_n),
            t_min: -Vec3::from(gains.torque_max_nm),
            t_max: Vec3::from(gains.torque_max_nm),
            inertia: model.inertia_kg_m2,
            pinv: *allocator.pseudo_inverse(),
        };
        Ok(SantosCunha {
            lanes: consts,
            consts,
            model,
            gains,
            trim,
            previous_commands: trim,
            fault_tolerant: airship_model::LaneAllocators::none(),
            heading_cache: (0.0, (0.0, 1.0)),
        })
    }

    /// The same law flying one realization per lane of `U`, every lane at its t = 0 state.
    pub fn in_lanes<U: Real>(&self) -> SantosCunha<U> {
        SantosCunha {
            model: self.model.clone(),
            gains: self.gains.clone(),
            consts: self.consts,
            lanes: self.consts.splat(),
            trim: self.trim,
            previous_commands: self.trim.map(U::splat),
            fault_tolerant: airship_model::LaneAllocators::none(),
            heading_cache: (0.0, (0.0, 1.0)),
        }
    }
}

impl<T: Real> SantosCunha<T> {
    /// The nominal model.
    pub fn model(&self) -> &NominalAirship {
        &self.model
    }
    /// The gains.
    pub fn gains(&self) -> &SantosCunhaGains {
        &self.gains
    }
    /// Hover-trim rotor speeds: allocation (eq. 44) of `(m g - F^b, 0)` with the nominal model.
    pub fn hover_trim(&self) -> Vec6 {
        self.trim
    }

    /// One control sample: the law at the measurement, then the held commands for the next.
    #[inline(always)]
    fn step(&mut self, m: &Measurement<T>, r: &ReferenceSample) -> ControlOutput<T> {
        if r.heading_rad != self.heading_cache.0 {
            self.heading_cache = (r.heading_rad, r.heading_rad.sin_cos());
        }
        let out = self.law(self.heading_cache.1, m, r);
        self.previous_commands = out.rotor_commands_rad_s;
        out
    }

    /// The whole hierarchy at one sample, in every lane: position law (eqs. 32-35), attitude
    /// command (eqs. 39-42, heading given as `(sin, cos)`), attitude law (eqs. 37-38, with the
    /// rotor commands held from the last sample) and allocation (eq. 44).
    #[inline(always)]
    fn law(&self, heading_sin_cos: (f64, f64), m: &Measurement<T>, r: &ReferenceSample) -> ControlOutput<T> {
        let c = &self.lanes;
        let r_ref_g = Vector3::new(T::splat(r.position_g.x), T::splat(r.position_g.y), T::splat(r.position_g.z));
        // position law, eqs. (32)-(35)
        let gamma_p = position_law_gamma_g(&self.model, &c.k1, &c.k2, &r_ref_g, &m.position_g, &m.velocity_g);
        let (force_g, force_sat) = clamp_box_flags(&gamma_p, &c.f_min, &c.f_max);
        let thrust = force_g.norm();
        // attitude command, eqs. (39)-(42)
        let d_cmd = attitude_command(&force_g, heading_sin_cos);
        // attitude law, eqs. (37)-(38)
        let eps = euler123_vector_of_error(&m.attitude, &d_cmd);
        let gamma_a = attitude_law_gamma_b(
            &self.model,
            &c.inertia,
            &c.k3,
            &c.k4,
            &m.attitude,
            &m.angular_velocity_b,
            &eps,
            signed_rotor_sum(&self.previous_commands),
        );
        let (torque, torque_sat) = clamp_box_flags(&gamma_a, &c.t_min, &c.t_max);
        // allocation, eq. (44) (constrained, without a rotor known to have failed), and rotor speeds
        let (w, rotor_sat) = allocate_rotor_commands(
            &c.pinv,
            &self.fault_tolerant,
            thrust,
            &torque,
            &self.model.thrust_coeff_n_per_rad2_s2,
            self.model.rotor_speed_max_rad_s,
        );
        ControlOutput {
            rotor_commands_rad_s: w,
            thrust_n: thrust,
            torque_b_nm: torque,
            attitude_command: d_cmd,
            attitude_error_rad: eps,
            saturation: SaturationFlags { force: force_sat, torque: torque_sat, rotor: rotor_sat },
        }
    }
}

impl<T: Real> LoopDriver<T> for SantosCunha<T> {
    #[inline(always)]
    fn reset(&mut self) {
        self.previous_commands = self.trim.map(T::splat);
        self.fault_tolerant = airship_model::LaneAllocators::none();
    }
    #[inline(always)]
    fn initial_commands(&self) -> Vector6<T> {
        self.trim.map(T::splat)
    }
    #[inline(always)]
    fn sample(&mut self, _t_s: f64, m: &Measurement<T>, r: &ReferenceSample, out: &mut Option<ControlOutput<T>>) -> Vector6<T> {
        out.insert(self.step(m, r)).rotor_commands_rad_s
    }
    fn rotor_fault_detected(&mut self, lanes: u64, rotor: usize, effectiveness: f64) {
        let model = &self.model;
        self.fault_tolerant.learn(lanes, |known| model.reallocate(known, rotor, effectiveness));
    }
}

crate::interface::controller_of_lane_law!(SantosCunha, "santos_cunha");

#[cfg(test)]
mod tests {
    use super::*;
    use airship_math::{Mat3, attitude_from_euler123, euler123_from_attitude};
    use approx::assert_relative_eq;

    #[test]
    fn attitude_command_third_row_is_thrust_direction() {
        let f = Vec3::new(1.5, -2.0, 40.0);
        for &psi in &[0.0, 0.7, -2.0] {
            let d = attitude_command(&f, f64::sin_cos(psi));
            // eq. (42) with the angles of eqs. (40)-(41), evaluated with trigonometry
            let n = f.normalize();
            let direct = attitude_from_euler123(-(n.y / n.z).atan(), n.x.asin(), psi);
            assert_relative_eq!(d, direct, epsilon = 1e-15);
            let n = f.normalize();
            assert_relative_eq!(d.row(2).transpose(), n, epsilon = 1e-14);
            // D^T e3 = z_B in G points along the force: F^c_G = F^c D^T e3 (eq. 12)
            assert_relative_eq!(d.transpose() * Vec3::z(), n, epsilon = 1e-14);
            assert_relative_eq!(euler123_from_attitude(&d).yaw_rad, psi, epsilon = 1e-14);
        }
    }

    /// Singular points of eqs. (39)-(42): a vertical force gives the level attitude at the
    /// heading; a zero force (no direction) the level attitude; a horizontal force (no roll) a
    /// pitch of ±90 deg with z_B along it. No NaN in any case.
    #[test]
    fn attitude_command_at_its_singular_points() {
        for &psi in &[0.0, 1.2, -2.9] {
            let level = attitude_from_euler123(0.0, 0.0, psi);
            assert_relative_eq!(attitude_command(&Vec3::new(0.0, 0.0, 38.0), f64::sin_cos(psi)), level, epsilon = 1e-15);
            assert_eq!(attitude_command(&Vec3::zeros(), f64::sin_cos(psi)), attitude_command(&Vec3::new(0.0, 0.0, 1.0), f64::sin_cos(psi)));
            for f in [Vec3::new(5.0, 0.0, 0.0), Vec3::new(-5.0, 0.0, 0.0)] {
                let d = attitude_command(&f, f64::sin_cos(psi));
                assert!(d.iter().all(|x| x.is_finite()));
                assert_relative_eq!(d.row(2).transpose(), f.normalize(), epsilon = 1e-15);
                assert_relative_eq!(d.transpose() * d, Mat3::identity(), epsilon = 1e-15);
            }
        }
    }

    /// An attitude error of 180 deg (about each body axis): the Euler 1-2-3 error angles of eq.
    /// (38) stay finite, rebuild the error rotation, and the attitude law's torque is finite.
    #[test]
    fn attitude_law_at_a_half_turn_error() {
        use airship_math::{euler123_vector_of_error, skew};
        // a nominal model of the paper's magnitudes (the allocation does not enter eq. 38)
        let model = crate::NominalAirship {
            gravity_m_s2: 9.81,
            mass_kg: 9.9,
            buoyancy_n: 58.9,
            cb_offset_m: 0.85,
            inertia_kg_m2: Mat3::from_diagonal(&Vec3::new(5.1, 5.1, 2.7)),
            rotor_inertia_kg_m2: 1e-4,
            thrust_coeff_n_per_rad2_s2: [1e-5; 6],
            rotor_speed_max_rad_s: 900.0,
            allocation: crate::Mat4x6::zeros(),
        };
        let g = SantosCunhaGains::paper();
        let dbar = attitude_from_euler123(0.1, -0.2, 0.3);
        for axis in 0..3 {
            let mut a = Vec3::zeros();
            a[axis] = std::f64::consts::PI;
            // the half-turn about `axis`: exp(-[a x]) (passive), Rodrigues at pi: I + 2 [n x]^2
            let n = a.normalize();
            let half_turn = Mat3::identity() + 2.0 * skew(&n) * skew(&n);
            let d = half_turn * dbar;
            let eps = euler123_vector_of_error(&d, &dbar);
            assert!(eps.iter().all(|x| x.is_finite() && x.abs() <= std::f64::consts::PI + 1e-12), "{eps}");
            assert_relative_eq!(attitude_from_euler123(eps.x, eps.y, eps.z), d * dbar.transpose(), epsilon = 1e-12);
            let j = model.inertia_kg_m2;
            let (k3, k4) = (Vec3::from(g.k3_per_s2), Vec3::from(g.k4_per_s));
            let torque = attitude_law_gamma_b(&model, &j, &k3, &k4, &d, &Vec3::new(0.1, 0.0, -0.1), &eps, 0.0);
            assert!(torque.iter().all(|x| x.is_finite()), "{torque}");
        }
    }

    #[test]
    fn signed_sum_matches_definition() {
        let w = Vec6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        let s: f64 = (1..=6).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 } * w[i - 1]).sum();
        assert_eq!(signed_rotor_sum(&w), s);
    }
}
