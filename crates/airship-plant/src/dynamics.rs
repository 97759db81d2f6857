//! The airship's state, its derivative, and the six-DOF equations of motion
//! (Santos–Cunha eqs. 4-30 with the errata of docs/model.md).
//!
//! Unknowns of each right-hand-side evaluation: the inertial acceleration in body
//! components `a_b = D vdot_g` and `Omegadot_b`. With `v_b = D v_g` and
//! `vdot_b = a_b - Omega x v_b` (the body-frame derivative in eq. 18), eqs. (10), (15)-(18) become
//!
//! ```text
//! [m I + M11   M12   ] [a_b     ]   [ (F^b - m g) D e3 + F^c e3 + M11 (Omega x v_b) - Omega x p                                ]
//! [M21         J + M22] [Omegadot] = [ T^c + T^b - hdot_r e3 - Omega x (J Omega + h_r e3) + M21 (Omega x v_b) - v_b x p - Omega x q ]
//! ```
//!
//! with `p = M11 v_b + M12 Omega`, `q = M21 v_b + M22 Omega`, `h_r = J_r sum_i (-1)^i omega_i`
//! (eq. 16; erratum 1 of docs/model.md: eq. 17 prints `omegadot_i` inside the cross product) and
//! `hdot_r = J_r sum_i (-1)^i omegadot_i`. The 6x6 matrix is constant for given densities,
//! so its inverse is computed once in [`AirshipModel::new`].

use crate::added_mass::SpheroidAddedMass;
use crate::aerostatics::{buoyancy_n, restoring_torque_b};
use crate::fault::RotorFaults;
use crate::rotor::{rotor_speed_derivative, spin_sign};
use crate::{AirshipParams, Atmosphere, Mat4x6, Mat6, OdeState, PlantError, Vec6};
use airship_math::{
    MAX_LANES, Mat3, Real, Vec3, add_e3_scaled, cross_e3_scaled, e3_cross_scaled, lane, lanes_from_fn, mat3_mul_vec, neg_skew_mul,
    orthonormalize,
};
use nalgebra::{Matrix3, Matrix4x6, Matrix6, Vector3, Vector6};
use std::ops::{Add, Mul};

/// Six rotor quantities (speeds in rad/s, thrusts in N), rotor 1 first.
pub type RotorVector = Vec6;

/// The airship's state (docs/model.md, "Frames and state"); `T = F64x4` holds four realizations in lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirshipState<T: Real = f64> {
    /// Position of the CM in G, m.
    pub position_g: Vector3<T>,
    /// Velocity of the CM in G, m/s.
    pub velocity_g: Vector3<T>,
    /// Attitude matrix `D = D^{B/G}` (ground -> body components).
    pub attitude: Matrix3<T>,
    /// Angular velocity of B w.r.t. G in body components, rad/s.
    pub angular_velocity_b: Vector3<T>,
    /// Rotor speeds omega_1..6, rad/s.
    pub rotor_speeds_rad_s: Vector6<T>,
}

/// Time derivative of [`AirshipState`], component by component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirshipStateDot<T: Real = f64> {
    /// `rdot_g = v_g`, m/s.
    pub velocity_g: Vector3<T>,
    /// `vdot_g`, m/s^2.
    pub acceleration_g: Vector3<T>,
    /// `Ddot = -[Omega x] D`, 1/s (eq. 14).
    pub attitude_rate: Matrix3<T>,
    /// `Omegadot_b`, rad/s^2.
    pub angular_acceleration_b: Vector3<T>,
    /// `omegadot_i`, rad/s^2 (eq. 4).
    pub rotor_accelerations: Vector6<T>,
}

impl AirshipState {
    /// At rest at `position_g`, level (`D = I`), with the given rotor speeds.
    pub fn at_rest(position_g: Vec3, rotor_speeds_rad_s: RotorVector) -> Self {
        AirshipState {
            position_g,
            velocity_g: Vec3::zeros(),
            attitude: Mat3::identity(),
            angular_velocity_b: Vec3::zeros(),
            rotor_speeds_rad_s,
        }
    }

    /// True if every component is finite.
    pub fn is_finite(&self) -> bool {
        self.position_g.iter().all(|x| x.is_finite())
            && self.velocity_g.iter().all(|x| x.is_finite())
            && self.attitude.iter().all(|x| x.is_finite())
            && self.angular_velocity_b.iter().all(|x| x.is_finite())
            && self.rotor_speeds_rad_s.iter().all(|x| x.is_finite())
    }
}

impl<T: Real> AirshipState<T> {
    /// Lanes `0..n` packed from `states` (lane `i` from `states[i.min(len - 1)]`), or `None`
    /// unless `1 <= states.len() <= T::LANES`.
    pub fn try_gather(states: &[AirshipState]) -> Option<Self> {
        if states.is_empty() || states.len() > T::LANES {
            return None;
        }
        let at = |i: usize| &states[i.min(states.len() - 1)];
        Some(AirshipState {
            position_g: Vector3::from_fn(|r, _| lanes_from_fn(|i| at(i).position_g[r])),
            velocity_g: Vector3::from_fn(|r, _| lanes_from_fn(|i| at(i).velocity_g[r])),
            attitude: Matrix3::from_fn(|r, c| lanes_from_fn(|i| at(i).attitude[(r, c)])),
            angular_velocity_b: Vector3::from_fn(|r, _| lanes_from_fn(|i| at(i).angular_velocity_b[r])),
            rotor_speeds_rad_s: Vector6::from_fn(|r, _| lanes_from_fn(|i| at(i).rotor_speeds_rad_s[r])),
        })
    }

    /// The realization in lane `i`.
    pub fn lane(&self, i: usize) -> AirshipState {
        AirshipState {
            position_g: self.position_g.map(|x| lane(x, i)),
            velocity_g: self.velocity_g.map(|x| lane(x, i)),
            attitude: self.attitude.map(|x| lane(x, i)),
            angular_velocity_b: self.angular_velocity_b.map(|x| lane(x, i)),
            rotor_speeds_rad_s: self.rotor_speeds_rad_s.map(|x| lane(x, i)),
        }
    }
}

impl<T: Real> Add for AirshipStateDot<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        AirshipStateDot {
            velocity_g: self.velocity_g + o.velocity_g,
            acceleration_g: self.acceleration_g + o.acceleration_g,
            attitude_rate: self.attitude_rate + o.attitude_rate,
            angular_acceleration_b: self.angular_acceleration_b + o.angular_acceleration_b,
            rotor_accelerations: self.rotor_accelerations + o.rotor_accelerations,
        }
    }
}

impl<T: Real> Mul<f64> for AirshipStateDot<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: f64) -> Self {
        let s = T::splat(s);
        AirshipStateDot {
            velocity_g: self.velocity_g * s,
            acceleration_g: self.acceleration_g * s,
            attitude_rate: self.attitude_rate * s,
            angular_acceleration_b: self.angular_acceleration_b * s,
            rotor_accelerations: self.rotor_accelerations * s,
        }
    }
}

impl<T: Real> OdeState for AirshipState<T> {
    type Deriv = AirshipStateDot<T>;
    #[inline(always)]
    fn add_scaled(&self, k: &AirshipStateDot<T>, h: f64) -> Self {
        let h = T::splat(h);
        AirshipState {
            position_g: self.position_g + k.velocity_g * h,
            velocity_g: self.velocity_g + k.acceleration_g * h,
            attitude: self.attitude + k.attitude_rate * h,
            angular_velocity_b: self.angular_velocity_b + k.angular_acceleration_b * h,
            rotor_speeds_rad_s: self.rotor_speeds_rad_s + k.rotor_accelerations * h,
        }
    }
    /// Re-orthonormalises D after each step, keeping the attitude on SO(3).
    #[inline(always)]
    fn project(&mut self) {
        self.attitude = orthonormalize(&self.attitude);
    }
}

/// The plant for one realization of the ambient conditions: the parameters plus
/// everything that is constant during a run (densities, masses, Gamma, the inverse
/// of the 6x6 mass matrix).
#[derive(Clone, Debug)]
pub struct AirshipModel {
    params: AirshipParams,
    atmosphere: Atmosphere,
    rho_air_kg_m3: f64,
    rho_helium_kg_m3: f64,
    mass_kg: f64,
    buoyancy_n: f64,
    gamma: Mat4x6,
    inertia_kg_m2: Mat3,
    added_mass: Mat6,
    kernel: PlantKernel<f64>,
}

/// What one right-hand-side evaluation reads, precomputed per run: for one realization
/// (`T = f64`, inside [`AirshipModel`]) or for one realization per lane
/// ([`PlantKernel::gather`]). Units as in [`AirshipParams`]; matrices in body axes.
#[derive(Clone, Copy, Debug)]
pub struct PlantKernel<T: Real> {
    /// k_f per rotor, N/(rad/s)^2.
    thrust_coeff: Vector6<T>,
    rotor_gain: T,
    /// `1 / tau_omega` per rotor, 1/s.
    rotor_rate_per_s: Vector6<T>,
    rotor_inertia: T,
    cb_offset_m: T,
    gravity_m_s2: T,
    buoyancy_n: T,
    mass_kg: T,
    rho_air_kg_m3: T,
    gamma: Matrix4x6<T>,
    inertia_kg_m2: Matrix3<T>,
    spin_signs: Vector6<T>,
    added_mass: Matrix6<T>,
    mass_matrix_inv: Matrix6<T>,
    sparse: Option<SparseAddedMass<T>>,
    block_inv: Option<BlockInverse<T>>,
    /// `(k_lat, k_ax)` of [`hull_drag_force_b`], if the hull has drag.
    hull_drag: Option<(T, T)>,
    rotor_speed_max_rad_s: f64,
    /// The rotor faults scheduled for each lane's flight (for `f64`, entry 0).
    faults: [RotorFaults; MAX_LANES],
}

/// The inverse mass matrix when it decouples into heave, yaw and the two (surge, pitch) and
/// (sway, roll) pairs — the pattern of the spheroid with its CB on `z_B`. Only entries that are
/// exactly zero in the dense inverse are skipped.
#[derive(Clone, Copy, Debug)]
struct BlockInverse<T: Real> {
    zz: T,
    yaw: T,
    xp: [T; 4],
    yr: [T; 4],
}

impl BlockInverse<f64> {
    fn detect(a: &Mat6) -> Option<Self> {
        has_spheroid_pattern(a).then_some(BlockInverse {
            zz: a[(2, 2)],
            yaw: a[(5, 5)],
            xp: [a[(0, 0)], a[(0, 4)], a[(4, 0)], a[(4, 4)]],
            yr: [a[(1, 1)], a[(1, 3)], a[(3, 1)], a[(3, 3)]],
        })
    }
}

impl<T: Real> BlockInverse<T> {
    #[inline(always)]
    fn mul(&self, r: &Vector6<T>) -> Vector6<T> {
        let [a, b, c, d] = self.xp;
        let [e, f, g, h] = self.yr;
        Vector6::new(a * r[0] + b * r[4], e * r[1] + f * r[3], self.zz * r[2], g * r[1] + h * r[3], c * r[0] + d * r[4], self.yaw * r[5])
    }
}

/// True if every entry outside the diagonal and the (surge, pitch), (sway, roll) couplings is
/// exactly zero: the pattern of `M^a`, and of the mass matrix and its inverse, for a spheroid
/// whose CB lies on `z_B`.
fn has_spheroid_pattern(a: &Mat6) -> bool {
    let nz = [(0, 0), (1, 1), (2, 2), (3, 3), (4, 4), (5, 5), (0, 4), (4, 0), (1, 3), (3, 1)];
    (0..6).all(|i| (0..6).all(|j| nz.contains(&(i, j)) || a[(i, j)] == 0.0))
}

/// The non-zero entries of `M^a` for the spheroid with its CB on `z_B` (eqs. 29-30):
/// `M11 = diag(m1, m2, m3)`, `M12 = [[0, c04, 0], [c13, 0, 0], 0]`, `M21 = M12^T`,
/// `M22 = diag(j1, j2, j3)`. Used only when the computed matrix has exactly this pattern,
/// so the sparse products equal the dense ones bit for bit (only exact zeros are skipped).
#[derive(Clone, Copy, Debug)]
struct SparseAddedMass<T: Real> {
    m: [T; 3],
    c04: T,
    c13: T,
    j: [T; 3],
}

impl SparseAddedMass<f64> {
    fn detect(a: &Mat6) -> Option<Self> {
        (has_spheroid_pattern(a) && a[(0, 4)] == a[(4, 0)] && a[(1, 3)] == a[(3, 1)]).then_some(SparseAddedMass {
            m: [a[(0, 0)], a[(1, 1)], a[(2, 2)]],
            c04: a[(0, 4)],
            c13: a[(1, 3)],
            j: [a[(3, 3)], a[(4, 4)], a[(5, 5)]],
        })
    }
}

/// Hull drag force in body axes at the CB, N: `-1/2 rho |v| (k_lat v_x, k_lat v_y, k_ax v_z)`
/// with `v = v_r + Omega x d e3` the air-relative velocity of the CB (docs/wind.md),
/// `k_lat = C_lat pi a b`, `k_ax = C_ax pi a^2`.
#[inline]
pub fn hull_drag_force_b<T: Real>(
    (k_lat, k_ax): (T, T),
    rho_air_kg_m3: T,
    cb_offset_m: T,
    v_r_b: &Vector3<T>,
    omega_b: &Vector3<T>,
) -> Vector3<T> {
    let v = v_r_b + cross_e3_scaled(omega_b, cb_offset_m);
    Vector3::new(k_lat * v.x, k_lat * v.y, k_ax * v.z) * (T::splat(-0.5) * rho_air_kg_m3 * v.norm())
}

fn hull_drag_coefficients(p: &AirshipParams, hd: &crate::HullDrag) -> (f64, f64) {
    let (a, b) = (p.semi_major_axis_m, p.semi_minor_axis_m);
    (hd.cd_lateral * std::f64::consts::PI * a * b, hd.cd_axial * std::f64::consts::PI * a * a)
}

impl AirshipModel {
    /// Builds the plant for `params` in `atmosphere` (eq. 56 gives both densities).
    pub fn new(params: &AirshipParams, atmosphere: Atmosphere) -> Result<Self, PlantError> {
        params.validate()?;
        for (field, value) in [("temperature_k", atmosphere.temperature_k), ("pressure_pa", atmosphere.pressure_pa)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(PlantError::OutOfRange { field, value, allowed: "a finite number > 0" });
            }
        }
        let rho_air = atmosphere.rho_air_kg_m3();
        let rho_he = atmosphere.rho_helium_kg_m3();
        let mass_kg = airship_model::translational_mass_kg(params.empty_mass_kg, rho_he, params.volume_m3);
        let inertia = Mat3::from_diagonal(&Vec3::from(params.inertia_kg_m2));
        let added_mass = SpheroidAddedMass::new(params.semi_major_axis_m, params.semi_minor_axis_m, rho_air, params.added_mass_rotational)
            .matrix_at_cm(params.cb_offset_m);
        let mut total = added_mass;
        for i in 0..3 {
            total[(i, i)] += mass_kg;
        }
        total.fixed_view_mut::<3, 3>(3, 3).add_assign(&inertia);
        let mass_matrix_inv = total.cholesky().ok_or(PlantError::MassMatrixNotPositiveDefinite)?.inverse();
        let buoyancy = buoyancy_n(params.volume_m3, params.gravity_m_s2, rho_air);
        let gamma = params.allocation();
        let kernel = PlantKernel {
            thrust_coeff: Vector6::from(params.thrust_coeff_n_per_rad2_s2.each()),
            rotor_gain: params.rotor_speed_gain,
            rotor_rate_per_s: Vector6::from(params.rotor_time_constant_s.each().map(|t| 1.0 / t)),
            rotor_inertia: params.rotor_inertia_kg_m2,
            cb_offset_m: params.cb_offset_m,
            gravity_m_s2: params.gravity_m_s2,
            buoyancy_n: buoyancy,
            mass_kg,
            rho_air_kg_m3: rho_air,
            gamma,
            inertia_kg_m2: inertia,
            spin_signs: RotorVector::from_fn(|i, _| spin_sign(i + 1)),
            added_mass,
            mass_matrix_inv,
            sparse: SparseAddedMass::detect(&added_mass),
            block_inv: BlockInverse::detect(&mass_matrix_inv),
            hull_drag: params.hull_drag.map(|hd| hull_drag_coefficients(params, &hd)),
            rotor_speed_max_rad_s: params.rotor_speed_max_rad_s,
            faults: [RotorFaults::none(); MAX_LANES],
        };
        Ok(AirshipModel {
            params: params.clone(),
            atmosphere,
            rho_air_kg_m3: rho_air,
            rho_helium_kg_m3: rho_he,
            mass_kg,
            buoyancy_n: buoyancy,
            gamma,
            inertia_kg_m2: inertia,
            added_mass,
            kernel,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &AirshipParams {
        &self.params
    }
    /// The ambient conditions of this realization.
    pub fn atmosphere(&self) -> Atmosphere {
        self.atmosphere
    }
    /// Air density, kg/m^3.
    pub fn rho_air_kg_m3(&self) -> f64 {
        self.rho_air_kg_m3
    }
    /// Helium density, kg/m^3.
    pub fn rho_helium_kg_m3(&self) -> f64 {
        self.rho_helium_kg_m3
    }
    /// Translational mass `m = m_t + rho_he V`, kg (eq. 10).
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }
    /// Buoyancy magnitude `F^b = V g rho_air`, N (eq. 7).
    pub fn buoyancy_n(&self) -> f64 {
        self.buoyancy_n
    }
    /// The allocation matrix Gamma (eq. 6).
    pub fn allocation(&self) -> &Mat4x6 {
        &self.gamma
    }
    /// The added-mass matrix `M^a` about the CM, body frame (eqs. 29-30).
    pub fn added_mass(&self) -> &Mat6 {
        &self.added_mass
    }
    /// What the right-hand side reads (for [`PlantKernel::gather`]).
    pub fn kernel(&self) -> &PlantKernel<f64> {
        &self.kernel
    }
    /// The same plant with the rotor faults `faults` scheduled (the loop applies them).
    pub fn with_faults(mut self, faults: RotorFaults) -> Self {
        self.kernel.faults[0] = faults;
        self
    }
    /// The rotor faults scheduled for the flight.
    pub fn faults(&self) -> &RotorFaults {
        &self.kernel.faults[0]
    }
    /// The rigid-body mass matrix `blkdiag(m I, J)`.
    pub fn rigid_body_mass(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        for i in 0..3 {
            m[(i, i)] = self.mass_kg;
        }
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia_kg_m2);
        m
    }

    /// `[F^c; T^c_b] = Gamma f` from the rotor speeds (eqs. 2, 5-6): N and N m, body frame.
    #[inline]
    pub fn control_wrench(&self, rotor_speeds_rad_s: &RotorVector) -> nalgebra::Vector4<f64> {
        self.kernel.control_wrench(rotor_speeds_rad_s)
    }

    /// Clamps rotor speed commands to the physical range `[0, omegabar_max]`.
    #[inline]
    pub fn clamp_commands(&self, commands_rad_s: &RotorVector) -> RotorVector {
        clamp_rotor_commands(commands_rad_s, self.params.rotor_speed_max_rad_s)
    }

    /// The state derivative for rotor speed commands `omegabar` (rad/s, clamped to
    /// `[0, omegabar_max]`), held constant over the step.
    pub fn derivative(&self, x: &AirshipState, commands_rad_s: &RotorVector) -> AirshipStateDot {
        self.derivative_clamped(x, &self.clamp_commands(commands_rad_s))
    }

    /// [`AirshipModel::derivative`] for commands already inside `[0, omegabar_max]`
    /// (clamp once per held command with [`AirshipModel::clamp_commands`], not once per RK4 stage).
    #[inline]
    pub fn derivative_clamped(&self, x: &AirshipState, cmd: &RotorVector) -> AirshipStateDot {
        self.kernel.derivative_impl::<false>(x, cmd, &Vec3::zeros())
    }

    /// The state derivative in a wind `wind_g` (m/s, in G, held over the step). The added-mass
    /// terms of eq. (18) use the air-relative velocity `v_r = v_b - D w` and its body derivative
    /// `D vdot - Omega x v_r` (Thomasson 2000, steady uniform wind; for gusts the fluid-acceleration
    /// terms are neglected: docs/wind.md), and the hull drag (if any) acts at the CB on the
    /// air-relative velocity of the CB. With `wind_g = 0` and no drag every operation reduces to
    /// the windless model bit for bit (`v - 0 = v`).
    #[inline]
    pub fn derivative_in_wind(&self, x: &AirshipState, cmd: &RotorVector, wind_g: &Vec3) -> AirshipStateDot {
        self.kernel.derivative_impl::<true>(x, cmd, wind_g)
    }

    /// Hull drag force in body axes at the CB for the air-relative CM velocity `v_r_b`
    /// (the CB moves at `v_r + Omega x d e3`), N.
    pub fn hull_drag_b(&self, hd: &crate::HullDrag, v_r_b: &Vec3, omega_b: &Vec3) -> Vec3 {
        hull_drag_force_b(hull_drag_coefficients(&self.params, hd), self.rho_air_kg_m3, self.params.cb_offset_m, v_r_b, omega_b)
    }

    /// Kinetic energy of body plus fluid, `1/2 nu^T (M_rb + M^a) nu`, `nu = [v_b; Omega_b]`, J.
    /// (Rotor spin energy excluded.)
    pub fn kinetic_energy_j(&self, x: &AirshipState) -> f64 {
        let nu = self.body_twist(x);
        0.5 * nu.dot(&((self.rigid_body_mass() + self.added_mass) * nu))
    }

    /// Potential of the restoring torque, `-d F^b (z_B . e3)`, J (eq. 9 is minus its gradient).
    pub fn restoring_potential_j(&self, x: &AirshipState) -> f64 {
        -self.params.cb_offset_m * self.buoyancy_n * x.attitude[(2, 2)]
    }

    /// Body-plus-fluid linear impulse in G, `D^T ((m I + M11) v_b + M12 Omega)`, kg m/s (Kirchhoff).
    pub fn linear_impulse_g(&self, x: &AirshipState) -> Vec3 {
        let nu = self.body_twist(x);
        let imp = (self.rigid_body_mass() + self.added_mass) * nu;
        x.attitude.transpose() * Vec3::new(imp[0], imp[1], imp[2])
    }

    fn body_twist(&self, x: &AirshipState) -> Vec6 {
        let v_b = x.attitude * x.velocity_g;
        let w = x.angular_velocity_b;
        Vec6::new(v_b.x, v_b.y, v_b.z, w.x, w.y, w.z)
    }
}

/// Clamps rotor speed commands to `[0, omegabar_max]`, lane by lane.
#[inline]
pub fn clamp_rotor_commands<T: Real>(commands_rad_s: &Vector6<T>, speed_max_rad_s: f64) -> Vector6<T> {
    let (lo, hi) = (T::zero(), T::splat(speed_max_rad_s));
    let c = |i: usize| commands_rad_s[i].simd_max(lo).simd_min(hi);
    Vector6::new(c(0), c(1), c(2), c(3), c(4), c(5))
}

impl<T: Real> PlantKernel<T> {
    /// The kernels of `models` in lanes (lane `i` from `models[i.min(len - 1)]`), or `None`
    /// if they do not share the sparse added-mass and block-inverse forms or the hull drag, or
    /// unless `1 <= models.len() <= T::LANES`.
    pub fn gather(models: &[&AirshipModel]) -> Option<Self> {
        if models.is_empty() || models.len() > T::LANES {
            return None;
        }
        let k = |i: usize| &models[i.min(models.len() - 1)].kernel;
        let all = |f: &dyn Fn(&PlantKernel<f64>) -> bool| models.iter().all(|m| f(&m.kernel));
        let same = |f: &dyn Fn(&PlantKernel<f64>) -> bool| all(f) || all(&|x| !f(x));
        let speed_max = k(0).rotor_speed_max_rad_s;
        if !(same(&|x| x.sparse.is_some())
            && same(&|x| x.block_inv.is_some())
            && same(&|x| x.hull_drag.is_some())
            && all(&|x| x.rotor_speed_max_rad_s == speed_max))
        {
            return None;
        }
        let s = |f: &dyn Fn(&PlantKernel<f64>) -> f64| -> T { lanes_from_fn(|i| f(k(i))) };
        let arr =
            |f: &dyn Fn(&PlantKernel<f64>, usize) -> f64, n: usize| -> Vec<T> { (0..n).map(|j| lanes_from_fn(|i| f(k(i), j))).collect() };
        Some(PlantKernel {
            thrust_coeff: Vector6::from_fn(|r, _| s(&|x| x.thrust_coeff[r])),
            rotor_gain: s(&|x| x.rotor_gain),
            rotor_rate_per_s: Vector6::from_fn(|r, _| s(&|x| x.rotor_rate_per_s[r])),
            rotor_inertia: s(&|x| x.rotor_inertia),
            cb_offset_m: s(&|x| x.cb_offset_m),
            gravity_m_s2: s(&|x| x.gravity_m_s2),
            buoyancy_n: s(&|x| x.buoyancy_n),
            mass_kg: s(&|x| x.mass_kg),
            rho_air_kg_m3: s(&|x| x.rho_air_kg_m3),
            gamma: Matrix4x6::from_fn(|r, c| s(&|x| x.gamma[(r, c)])),
            inertia_kg_m2: Matrix3::from_fn(|r, c| s(&|x| x.inertia_kg_m2[(r, c)])),
            spin_signs: Vector6::from_fn(|r, _| s(&|x| x.spin_signs[r])),
            added_mass: Matrix6::from_fn(|r, c| s(&|x| x.added_mass[(r, c)])),
            mass_matrix_inv: Matrix6::from_fn(|r, c| s(&|x| x.mass_matrix_inv[(r, c)])),
            sparse: k(0).sparse.map(|_| {
                let m = arr(&|x, j| x.sparse.unwrap().m[j], 3);
                let j = arr(&|x, j| x.sparse.unwrap().j[j], 3);
                SparseAddedMass {
                    m: [m[0], m[1], m[2]],
                    c04: s(&|x| x.sparse.unwrap().c04),
                    c13: s(&|x| x.sparse.unwrap().c13),
                    j: [j[0], j[1], j[2]],
                }
            }),
            block_inv: k(0).block_inv.map(|_| {
                let xp = arr(&|x, j| x.block_inv.unwrap().xp[j], 4);
                let yr = arr(&|x, j| x.block_inv.unwrap().yr[j], 4);
                BlockInverse {
                    zz: s(&|x| x.block_inv.unwrap().zz),
                    yaw: s(&|x| x.block_inv.unwrap().yaw),
                    xp: [xp[0], xp[1], xp[2], xp[3]],
                    yr: [yr[0], yr[1], yr[2], yr[3]],
                }
            }),
            hull_drag: k(0).hull_drag.map(|_| (s(&|x| x.hull_drag.unwrap().0), s(&|x| x.hull_drag.unwrap().1))),
            rotor_speed_max_rad_s: speed_max,
            faults: std::array::from_fn(|i| k(i).faults[0]),
        })
    }

    /// The rotor faults scheduled for lane `lane`'s flight (`lane < T::LANES`; for `f64`, 0).
    #[inline]
    pub fn lane_faults(&self, lane: usize) -> &RotorFaults {
        &self.faults[lane]
    }
    /// True if some lane's flight has a rotor fault scheduled.
    #[inline]
    pub fn any_fault(&self) -> bool {
        self.faults[..T::LANES].iter().any(RotorFaults::any)
    }
    /// The rotor speed gain `k_omega` of eq. (4).
    #[inline]
    pub fn rotor_gain(&self) -> T {
        self.rotor_gain
    }
    /// The kernel with rotor `rotor`'s (0-based) thrust and torque coefficients scaled by
    /// `effectiveness` in lane `in_lane` only (a loss of effectiveness, [`crate::fault`]): `k_f`
    /// here, and so `k_tau`, whose ratio to `k_f` Gamma's last row carries.
    pub fn with_rotor_effectiveness(&self, rotor: usize, in_lane: usize, effectiveness: f64) -> Self {
        let mut k = *self;
        let c = self.thrust_coeff[rotor];
        k.thrust_coeff[rotor] = lanes_from_fn(|l| if l == in_lane { lane(c, l) * effectiveness } else { lane(c, l) });
        k
    }

    /// Buoyancy magnitude `F^b = V g rho_air`, N (eq. 7).
    #[inline]
    pub fn buoyancy_n(&self) -> T {
        self.buoyancy_n
    }
    /// Rotor speed bound `omegabar_max`, rad/s (the same in every lane).
    #[inline]
    pub fn rotor_speed_max_rad_s(&self) -> f64 {
        self.rotor_speed_max_rad_s
    }

    /// `[F^c; T^c_b] = Gamma f` from the rotor speeds (eqs. 2, 5-6): N and N m, body frame.
    #[inline(always)]
    pub fn control_wrench(&self, rotor_speeds_rad_s: &Vector6<T>) -> nalgebra::Vector4<T> {
        let f = rotor_speeds_rad_s.component_mul(rotor_speeds_rad_s).component_mul(&self.thrust_coeff);
        airship_math::mat_mul_vec(&self.gamma, &f)
    }

    /// The state derivative in still air for commands inside `[0, omegabar_max]`
    /// ([`AirshipModel::derivative_clamped`], lane by lane).
    #[inline(always)]
    pub fn derivative_clamped(&self, x: &AirshipState<T>, cmd: &Vector6<T>) -> AirshipStateDot<T> {
        self.derivative_impl::<false>(x, cmd, &Vector3::zeros())
    }

    /// The state derivative in the wind `wind_g` ([`AirshipModel::derivative_in_wind`], lane by lane).
    #[inline(always)]
    pub fn derivative_in_wind(&self, x: &AirshipState<T>, cmd: &Vector6<T>, wind_g: &Vector3<T>) -> AirshipStateDot<T> {
        self.derivative_impl::<true>(x, cmd, wind_g)
    }

    #[inline(always)]
    fn derivative_impl<const WIND: bool>(&self, x: &AirshipState<T>, cmd: &Vector6<T>, wind_g: &Vector3<T>) -> AirshipStateDot<T> {
        let rd = |i: usize| rotor_speed_derivative(x.rotor_speeds_rad_s[i], cmd[i], self.rotor_gain, self.rotor_rate_per_s[i]);
        let rotor_acc = Vector6::new(rd(0), rd(1), rd(2), rd(3), rd(4), rd(5));
        let w = self.control_wrench(&x.rotor_speeds_rad_s);
        let thrust_n = w[0];
        let torque_c_b = Vector3::new(w[1], w[2], w[3]);

        let d = &x.attitude;
        let omega = x.angular_velocity_b;
        // air-relative velocity of the CM, body frame (in still air, D v: the same bits as D v - D 0)
        let v_b = if WIND { mat3_mul_vec(d, &x.velocity_g) - mat3_mul_vec(d, wind_g) } else { mat3_mul_vec(d, &x.velocity_g) };
        let up_b = d.column(2).into_owned();

        let omega_x_v = omega.cross(&v_b);
        // p = M11 v + M12 Omega, q = M21 v + M22 Omega, M11 (Omega x v), M21 (Omega x v)
        let (pm, qm, m11_oxv, m21_oxv) = match &self.sparse {
            Some(a) => (
                Vector3::new(a.m[0] * v_b.x + a.c04 * omega.y, a.m[1] * v_b.y + a.c13 * omega.x, a.m[2] * v_b.z),
                Vector3::new(a.c13 * v_b.y + a.j[0] * omega.x, a.c04 * v_b.x + a.j[1] * omega.y, a.j[2] * omega.z),
                Vector3::new(a.m[0] * omega_x_v.x, a.m[1] * omega_x_v.y, a.m[2] * omega_x_v.z),
                // -0.0: the additive identity, so adding this zero is skipped
                Vector3::new(a.c13 * omega_x_v.y, a.c04 * omega_x_v.x, T::splat(-0.0)),
            ),
            None => {
                let m11 = self.added_mass.fixed_view::<3, 3>(0, 0);
                let m12 = self.added_mass.fixed_view::<3, 3>(0, 3);
                let m21 = self.added_mass.fixed_view::<3, 3>(3, 0);
                let m22 = self.added_mass.fixed_view::<3, 3>(3, 3);
                (m11 * v_b + m12 * omega, m21 * v_b + m22 * omega, m11 * omega_x_v, m21 * omega_x_v)
            }
        };

        let h_r = self.rotor_inertia * self.spin_signs.dot(&x.rotor_speeds_rad_s);
        let hdot_r = self.rotor_inertia * self.spin_signs.dot(&rotor_acc);
        let torque_b_b = restoring_torque_b(self.cb_offset_m, self.buoyancy_n, d);

        // the e3 terms are added to the third components only (add_e3_scaled: same bits)
        let rhs_lin = add_e3_scaled(&(up_b * (self.buoyancy_n - self.mass_kg * self.gravity_m_s2)), thrust_n) + m11_oxv - omega.cross(&pm);
        let h_total = add_e3_scaled(&mat3_mul_vec(&self.inertia_kg_m2, &omega), h_r);
        let rhs_ang =
            add_e3_scaled(&(torque_c_b + torque_b_b), -hdot_r) - omega.cross(&h_total) + m21_oxv - v_b.cross(&pm) - omega.cross(&qm);
        let (rhs_lin, rhs_ang) = match self.hull_drag {
            None => (rhs_lin, rhs_ang),
            Some(k) => {
                let f = hull_drag_force_b(k, self.rho_air_kg_m3, self.cb_offset_m, &v_b, &omega);
                (rhs_lin + f, rhs_ang + e3_cross_scaled(&f, self.cb_offset_m))
            }
        };
        let rhs = Vector6::new(rhs_lin.x, rhs_lin.y, rhs_lin.z, rhs_ang.x, rhs_ang.y, rhs_ang.z);
        let acc = match &self.block_inv {
            Some(b) => b.mul(&rhs),
            None => self.mass_matrix_inv * rhs,
        };
        let a_b = Vector3::new(acc[0], acc[1], acc[2]);
        let omega_dot = Vector3::new(acc[3], acc[4], acc[5]);

        AirshipStateDot {
            velocity_g: x.velocity_g,
            acceleration_g: mat3_mul_vec(&d.transpose(), &a_b),
            attitude_rate: neg_skew_mul(&omega, d),
            angular_acceleration_b: omega_dot,
            rotor_accelerations: rotor_acc,
        }
    }
}

use std::ops::AddAssign as _;

#[cfg(test)]
mod tests {
    use super::*;
    use airship_math::attitude_from_euler123;

    /// Library input the CLI never gives: no realization, or more than there are lanes, is
    /// refused (`None`) instead of indexing out of range.
    #[test]
    fn gathering_no_or_too_many_lanes_is_refused() {
        use airship_math::F64x4;
        let m = AirshipModel::new(&AirshipParams::paper(), Atmosphere::NOMINAL).unwrap();
        assert!(PlantKernel::<F64x4>::gather(&[]).is_none());
        assert!(PlantKernel::<F64x4>::gather(&[&m; 5]).is_none());
        assert!(PlantKernel::<F64x4>::gather(&[&m; 4]).is_some());
        let x = AirshipState {
            position_g: Vec3::new(1.0, 2.0, 3.0),
            velocity_g: Vec3::zeros(),
            attitude: attitude_from_euler123(0.0, 0.0, 0.0),
            angular_velocity_b: Vec3::zeros(),
            rotor_speeds_rad_s: RotorVector::repeat(600.0),
        };
        assert!(AirshipState::<F64x4>::try_gather(&[]).is_none());
        assert!(AirshipState::<F64x4>::try_gather(&[x; 5]).is_none());
        let g = AirshipState::<F64x4>::try_gather(&[x; 3]).unwrap();
        assert_eq!(g.lane(3).position_g, x.position_g);
    }

    /// The sparse added-mass path is taken for the paper's spheroid and gives the dense products' bits.
    #[test]
    fn sparse_added_mass_equals_dense() {
        let m = AirshipModel::new(&AirshipParams::paper(), Atmosphere::NOMINAL).unwrap();
        assert!(m.kernel.sparse.is_some());
        assert!(m.kernel.block_inv.is_some());
        let mut dense = m.clone();
        dense.kernel.sparse = None;
        dense.kernel.block_inv = None;
        for k in 0..20 {
            let f = k as f64;
            let x = AirshipState {
                position_g: Vec3::new(f, -f, 0.5 * f),
                velocity_g: Vec3::new((0.3 * f).sin(), (0.7 * f).cos(), 0.1 * f),
                attitude: attitude_from_euler123(0.1 * f.sin(), -0.2 * f.cos(), 0.05 * f),
                angular_velocity_b: Vec3::new((1.1 * f).sin(), (0.4 * f).cos() * 0.3, 0.2),
                rotor_speeds_rad_s: RotorVector::repeat(600.0 + f),
            };
            let cmd = RotorVector::repeat(700.0);
            let (a, b) = (m.derivative(&x, &cmd), dense.derivative(&x, &cmd));
            assert_eq!(a.acceleration_g.map(f64::to_bits), b.acceleration_g.map(f64::to_bits));
            assert_eq!(a.angular_acceleration_b.map(f64::to_bits), b.angular_acceleration_b.map(f64::to_bits));
            let w = Vec3::new(1.0, -0.5, 0.2);
            let (a, b) = (m.derivative_in_wind(&x, &cmd, &w), dense.derivative_in_wind(&x, &cmd, &w));
            assert_eq!(a.acceleration_g.map(f64::to_bits), b.acceleration_g.map(f64::to_bits));
        }
    }
}
