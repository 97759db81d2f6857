//! The Hua–Hamel–Morin–Samson position law (Prop. 5 with the bounded integrator and the
//! section-4 robustification) flying the hexa-rotor airship, behind the [`Controller`](crate::Controller) interface.
//!
//! - **Frames**: the airship's z-up ground frame and z-up body (thrust `+z_B`) are mapped to the
//!   paper's NED frames by [`FrameAdapter`] (rotation of pi about x of both frames).
//! - **Design model**: `m xddot = F^c z_B + (F^b - m g) e3` (z up), i.e. the paper's eq. (5) with
//!   `u = F^c / m` and `gamma_e = (g - F^b/m) k` (NED), `m = m_t + m_h` without added mass, as the
//!   Santos–Cunha position law assumes.
//! - **Inner loop**: eq. (37) with the nominal J, plus the feed-forward cancellation of the
//!   restoring torque and of the rotor gyroscopic torque (the first and third terms of
//!   Santos–Cunha eq. 38); torque clamped to `±T_max`, thrust to `[0, F_max]`, then the
//!   minimum-norm allocation (eq. 44) and rotor clamps, as in the Santos–Cunha case.
//! - **Heading**: `omega_d3 = k_psi (psi - psibar)` in the NED body frame (yaw rate about `z_B`
//!   is `-omega_3`), a first-order heading hold.
//! - **Internal states** (eq. 17 integrator, observer) advance once per control period by one
//!   RK4 step with the measured state extrapolated at constant velocity over the period (a
//!   discrete-time implementation; the VTOL reproduction integrates them with the plant instead).

use crate::allocation::MinNormAllocator;
use crate::hua::{
    FrameAdapter, GammaEstimate, HuaGains, HuaInternal, HuaMode, HuaReference, HuaState, Integrator, ThrustSign, hua_command,
    internal_derivative,
};
use crate::santos_cunha::{attitude_command, gyroscopic_feedforward_b, restoring_feedforward_b, signed_rotor_sum};
use crate::{ControlError, ControlOutput, LoopDriver, Measurement, NominalAirship, ReferenceSample, SaturationFlags, Vec6};
use airship_math::{Real, Vec3, clamp_box_flags, euler123_from_attitude, map_lanes};
use airship_model::allocate_rotor_commands;
use airship_model::rk4_step;
use nalgebra::{Matrix3, Matrix6x4, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which of Hua et al.'s laws flies the airship (all behind the same inner loop and allocation).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum HuaAirshipLaw {
    /// Prop. 4/5 (eqs. 17-23): track the reference position (with the bounded integrator if
    /// `integrator` is `"bounded"`).
    #[default]
    Position,
    /// Prop. 2 (eq. 11): track the reference velocity (the position is not controlled).
    Velocity,
    /// Prop. 3 (eqs. 13-16): track the reference velocity with the bounded integral of the
    /// velocity error, which removes the steady error a wrong `gamma_e` leaves.
    VelocityIntegral,
    /// Prop. 1 (eq. 7): point the thrust along `direction_g` with a constant thrust.
    ThrustDirection {
        /// Desired direction of the thrust force in G (z up), any length > 0.
        direction_g: [f64; 3],
        /// Gain k of eq. (7), 1/s.
        gain_per_s: f64,
        /// The constant thrust, N.
        thrust_n: f64,
    },
}

impl HuaAirshipLaw {
    /// True for the default (position) law.
    pub fn is_position(&self) -> bool {
        *self == HuaAirshipLaw::Position
    }
}

/// Configuration of the Hua law on the airship.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HuaAirshipConfig {
    /// Gains (see `docs/reproduction.md` for the A.10 tuning used).
    pub gains: HuaGains,
    /// The bounded integrator of eq. (17), `"bounded"` or `"off"` (older files: `integral`
    /// true/false).
    #[serde(alias = "integral")]
    pub integrator: Integrator,
    /// gammahat_e (NED): a constant or the observer.
    pub estimate: GammaEstimate,
    /// Heading-hold gain k_psi, 1/s.
    pub heading_gain_per_s: f64,
    /// Torque bound T_max, N m (Table 2: [16.3, 14.1, 0.58]).
    pub torque_max_nm: [f64; 3],
    /// Thrust bound, N (Table 2's F_max_3: 54.6).
    pub thrust_max_n: f64,
    /// The law (default: position, Prop. 5).
    #[serde(default, skip_serializing_if = "HuaAirshipLaw::is_position")]
    pub law: HuaAirshipLaw,
}

/// The controller, for one realization (`HuaAirship<f64>`, also a [`Controller`](crate::Controller)) or one per
/// SIMD lane (`HuaAirship<F64x4>` etc., from [`HuaAirship::in_lanes`]: every lane shares the
/// nominal model, the gains and the allocation; each holds its own integrator, observer and
/// previous rotor commands). Each lane carries out exactly the operations of the `f64` law.
#[derive(Clone, Debug)]
pub struct HuaAirship<T: Real = f64> {
    model: NominalAirship,
    cfg: HuaAirshipConfig,
    mode: HuaMode,
    /// The allocation's pseudo-inverse (eq. 44) in every lane.
    pinv: Matrix6x4<T>,
    /// The nominal inertia J in every lane, kg m^2.
    inertia: Matrix3<T>,
    trim: Vec6,
    previous_commands: Vector6<T>,
    /// Per lane, once a rotor fault is known there: the constrained allocation without it (see
    /// `airship_model::fault_tolerant`); none in a lane whose rotors are all believed healthy.
    fault_tolerant: airship_model::LaneAllocators,
    internal: HuaInternal<T>,
    period_s: f64,
}

impl HuaAirship<f64> {
    /// Builds the controller for a control period `period_s`.
    pub fn try_new(model: NominalAirship, cfg: HuaAirshipConfig, period_s: f64) -> Result<Self, ControlError> {
        model.validate()?;
        cfg.gains.validate()?;
        for (i, t) in cfg.torque_max_nm.iter().enumerate() {
            if !(t.is_finite() && *t > 0.0) {
                return Err(ControlError::OutOfRange { field: format!("torque_max_nm[{i}]"), value: *t, allowed: "a finite number > 0" });
            }
        }
        if cfg.thrust_max_n.is_nan() || cfg.thrust_max_n <= model.hover_thrust_n() {
            return Err(ControlError::OutOfRange {
                field: "thrust_max_n".into(),
                value: cfg.thrust_max_n,
                allowed: "above the hover thrust m g - F^b",
            });
        }
        if !(cfg.heading_gain_per_s.is_finite() && cfg.heading_gain_per_s >= 0.0) {
            return Err(ControlError::OutOfRange {
                field: "heading_gain_per_s".into(),
                value: cfg.heading_gain_per_s,
                allowed: "a finite number >= 0",
            });
        }
        let pinv = *MinNormAllocator::try_new(&model.allocation)?.pseudo_inverse();
        let trim = model.hover_trim()?;
        let mode = match &cfg.law {
            HuaAirshipLaw::Position => HuaMode::Position { integrator: cfg.integrator },
            HuaAirshipLaw::Velocity => HuaMode::Velocity,
            HuaAirshipLaw::VelocityIntegral => HuaMode::VelocityIntegral,
            HuaAirshipLaw::ThrustDirection { direction_g, gain_per_s, thrust_n } => {
                let d = Vec3::from(*direction_g);
                let n = d.norm();
                if !(n.is_finite() && n > 0.0) {
                    return Err(ControlError::OutOfRange {
                        field: "law.direction_g".into(),
                        value: n,
                        allowed: "a finite direction of length > 0",
                    });
                }
                if !(gain_per_s.is_finite() && *gain_per_s > 0.0) {
                    return Err(ControlError::OutOfRange {
                        field: "law.gain_per_s".into(),
                        value: *gain_per_s,
                        allowed: "a finite number > 0",
                    });
                }
                if !(thrust_n.is_finite() && *thrust_n > 0.0 && *thrust_n <= cfg.thrust_max_n) {
                    return Err(ControlError::OutOfRange {
                        field: "law.thrust_n".into(),
                        value: *thrust_n,
                        allowed: "in (0, thrust_max_n]",
                    });
                }
                // the paper's thrust force is -u R e3 (NED) and eq. (7) brings R e3 to gamma:
                // gamma = -(the force direction in NED)
                let gamma = -FrameAdapter.vec(&(d / n));
                HuaMode::ThrustDirection { direction: gamma.into(), k: *gain_per_s, thrust_accel_m_s2: thrust_n / model.mass_kg }
            }
        };
        let inertia = model.inertia_kg_m2;
        let internal = HuaInternal::default();
        let mut c = HuaAirship {
            model,
            cfg,
            mode,
            pinv,
            inertia,
            trim,
            previous_commands: trim,
            fault_tolerant: airship_model::LaneAllocators::none(),
            internal,
            period_s,
        };
        LoopDriver::<f64>::reset(&mut c);
        Ok(c)
    }

    /// The same law flying one realization per lane of `U`, every lane at its t = 0 state.
    pub fn in_lanes<U: Real>(&self) -> HuaAirship<U> {
        let mut c = HuaAirship {
            model: self.model.clone(),
            cfg: self.cfg.clone(),
            mode: self.mode.clone(),
            pinv: self.pinv.map(U::splat),
            inertia: self.inertia.map(U::splat),
            trim: self.trim,
            previous_commands: self.trim.map(U::splat),
            fault_tolerant: airship_model::LaneAllocators::none(),
            internal: HuaInternal::default(),
            period_s: self.period_s,
        };
        LoopDriver::<U>::reset(&mut c);
        c
    }

    /// The nominal `gamma_e = (g - F^b/m) k` in NED, m/s^2.
    pub fn nominal_gamma_e(model: &NominalAirship) -> [f64; 3] {
        [0.0, 0.0, model.gravity_m_s2 - model.buoyancy_n / model.mass_kg]
    }
}

impl<T: Real> HuaAirship<T> {
    /// One control sample in every lane: the Hua law in the paper's frames, the inner loop with
    /// the feed-forward, the allocation, then the internal states advanced over the period.
    #[inline(always)]
    fn step(&mut self, m: &Measurement<T>, r: &ReferenceSample) -> ControlOutput<T> {
        let a = FrameAdapter;
        let splat = |v: &Vec3| v.map(T::splat);
        let s = HuaState {
            x: a.vec(&m.position_g),
            xdot: a.vec(&m.velocity_g),
            r: a.rotation_from_attitude(&m.attitude),
            omega: a.vec(&m.angular_velocity_b),
        };
        let rf = HuaReference {
            x: splat(&a.vec(&r.position_g)),
            v: splat(&a.vec(&r.velocity_g)),
            a: splat(&a.vec(&r.acceleration_g)),
            j: splat(&a.vec(&r.jerk_g)),
        };
        let psi = euler123_from_attitude(&m.attitude).yaw_rad;
        let heading = r.heading_rad;
        let dpsi = map_lanes(psi, |p| (p - heading + PI).rem_euclid(2.0 * PI) - PI);
        let c = hua_command(
            &self.cfg.gains,
            &self.mode,
            &self.cfg.estimate,
            ThrustSign::Unidirectional,
            &self.inertia,
            T::splat(self.cfg.heading_gain_per_s) * dpsi,
            &s,
            &rf,
            &self.internal,
        );
        // the thrust clamped to [0, F_max] (as f64::clamp: a NaN stays NaN)
        let (mass, thrust_max) = (T::splat(self.model.mass_kg), T::splat(self.cfg.thrust_max_n));
        let wanted = mass * c.u;
        let low = T::zero().select(wanted.simd_lt(T::zero()), wanted);
        let thrust = thrust_max.select(low.simd_gt(thrust_max), low);
        let thrust_sat = thrust.simd_ne(wanted);
        // eq. (37) back in the airship body frame, plus restoring-torque and gyroscopic feed-forward
        let gamma = a.vec(&c.torque)
            + restoring_feedforward_b(&self.model, &m.attitude)
            + gyroscopic_feedforward_b(&self.model, &m.angular_velocity_b, signed_rotor_sum(&self.previous_commands));
        let tmax = splat(&Vec3::from(self.cfg.torque_max_nm));
        let (torque, torque_sat) = clamp_box_flags(&gamma, &(-tmax), &tmax);
        let (wcmd, rotor_sat) = allocate_rotor_commands(
            &self.pinv,
            &self.fault_tolerant,
            thrust,
            &torque,
            &self.model.thrust_coeff_n_per_rad2_s2,
            self.model.rotor_speed_max_rad_s,
        );
        self.previous_commands = wcmd;
        // advance the integrator and the observer over one control period (one RK4 step)
        let (g, mode, est, h) = (&self.cfg.gains, &self.mode, &self.cfg.estimate, self.period_s);
        let u = thrust / mass;
        let at = |tau: f64| {
            let tau = T::splat(tau);
            (HuaState { x: s.x + s.xdot * tau, ..s }, HuaReference { x: rf.x + rf.v * tau, ..rf })
        };
        let f0 = |tau: f64, y: &HuaInternal<T>| {
            let (st, rr) = at(tau);
            internal_derivative(g, mode, est, &st, &rr, y, u)
        };
        self.internal = rk4_step(&self.internal, 0.0, h, f0);
        // the attitude whose z_B points along the commanded force, for logs (eps columns)
        let force_g = a.vec(&(-c.terms.gamma));
        let d_cmd = attitude_command(&force_g, r.heading_rad.sin_cos());
        let never = T::zero().simd_ne(T::zero());
        ControlOutput {
            rotor_commands_rad_s: wcmd,
            thrust_n: thrust,
            torque_b_nm: torque,
            attitude_command: d_cmd,
            attitude_error_rad: euler123_from_attitude(&(m.attitude * d_cmd.transpose())).as_vector(),
            saturation: SaturationFlags { force: [never, never, thrust_sat], torque: torque_sat, rotor: rotor_sat },
        }
    }
}

impl<T: Real> LoopDriver<T> for HuaAirship<T> {
    /// Back to t = 0: integrator at zero; the observer starts at the nominal `gamma_e` (so the
    /// first thrust command is the hover trim, not zero) and at zero velocity.
    fn reset(&mut self) {
        self.previous_commands = self.trim.map(T::splat);
        self.fault_tolerant = airship_model::LaneAllocators::none();
        let g = HuaAirship::nominal_gamma_e(&self.model);
        self.internal = HuaInternal { gamma_hat: Vector3::new(T::splat(g[0]), T::splat(g[1]), T::splat(g[2])), ..HuaInternal::default() };
    }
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

crate::interface::controller_of_lane_law!(HuaAirship, "hua");
