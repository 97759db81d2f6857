//! The Hua–Hamel–Morin–Samson controller flying the paper's ducted-fan VTOL (sec. 5):
//! the sampled-data loop with the controller's continuous states (eq. 17 integrator,
//! observer) integrated by the same RK4 stages as the plant (docs/model.md, "Timing, holds and output files").

use airship_control::hua::{
    GammaEstimate, HuaCommand, HuaGains, HuaInternal, HuaMode, HuaReference, HuaState, ThrustSign, hua_command, internal_derivative,
};
use airship_math::{EulerAngles123, Mat3, Vec3, euler123_from_attitude};
use airship_plant::vtol::{VtolModel, VtolParams, VtolState, VtolStateDot};
use airship_plant::{OdeState, rk4_step};
use serde::{Deserialize, Serialize};

use crate::{RunOutcome, SimConfig};

/// The Hua controller configuration for the VTOL.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HuaVtolController {
    /// Gains and shaping functions.
    pub gains: HuaGains,
    /// Which law.
    pub mode: HuaMode,
    /// gammahat_e.
    pub estimate: GammaEstimate,
    /// `"unidirectional"` (Prop. 5, thrust >= 0) or `"bidirectional"` (eq. 22); older files:
    /// `unidirectional` true/false.
    #[serde(alias = "unidirectional")]
    pub thrust: ThrustSign,
    /// omega_d3, rad/s (the paper: 0).
    #[serde(default)]
    pub omega_d3_rad_s: f64,
    /// The controller's model (m, g, J, L): Table 1.
    pub nominal: VtolParams,
}

/// Wind `xdot_f(t)` in I, held at its value at each step's start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum VtolWind {
    /// None.
    Calm,
    /// Piecewise constant: each step sets the wind from `t_s` on.
    Steps {
        /// `(t_s, wind m/s in I)`, in time order.
        steps: Vec<(f64, [f64; 3])>,
    },
    /// The sim. 2 profile of docs/reproduction.md: zero before `t0_s`, then
    /// `(6 + 4 sin(2 pi t/25) + 2 sin(2 pi t/7), 3 sin(2 pi t/40), 0)`.
    Sim2 {
        /// Onset, s.
        t0_s: f64,
    },
}

impl VtolWind {
    /// The wind at `t`.
    pub fn at(&self, t: f64) -> Vec3 {
        use std::f64::consts::PI;
        match self {
            VtolWind::Calm => Vec3::zeros(),
            VtolWind::Steps { steps } => steps.iter().rev().find(|(ts, _)| t >= *ts).map_or(Vec3::zeros(), |(_, w)| Vec3::from(*w)),
            VtolWind::Sim2 { t0_s } => {
                if t < *t0_s {
                    Vec3::zeros()
                } else {
                    Vec3::new(
                        6.0 + 4.0 * (2.0 * PI * t / 25.0).sin() + 2.0 * (2.0 * PI * t / 7.0).sin(),
                        3.0 * (2.0 * PI * t / 40.0).sin(),
                        0.0,
                    )
                }
            }
        }
    }
}

/// The reference in I (NED).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum VtolReference {
    /// A fixed point.
    Point {
        /// x_r, m.
        position_m: [f64; 3],
    },
    /// `x_r = c + (r cos(w t), r sin(w t), v_z t)` (sim. 2: r = 10, w = pi/10, v_z = -1).
    Helix {
        /// Centre c, m.
        center_m: [f64; 3],
        /// Radius r, m.
        radius_m: f64,
        /// Angular rate w, rad/s.
        rate_rad_s: f64,
        /// Vertical speed v_z (NED: negative climbs), m/s.
        vertical_speed_m_s: f64,
    },
}

impl VtolReference {
    /// `x_r` and its first three derivatives at `t`.
    pub fn at(&self, t: f64) -> HuaReference {
        match self {
            VtolReference::Point { position_m } => {
                HuaReference { x: Vec3::from(*position_m), v: Vec3::zeros(), a: Vec3::zeros(), j: Vec3::zeros() }
            }
            VtolReference::Helix { center_m, radius_m: r, rate_rad_s: w, vertical_speed_m_s: vz } => {
                let (s, c) = (w * t).sin_cos();
                HuaReference {
                    x: Vec3::from(*center_m) + Vec3::new(r * c, r * s, vz * t),
                    v: Vec3::new(-r * w * s, r * w * c, *vz),
                    a: Vec3::new(-r * w * w * c, -r * w * w * s, 0.0),
                    j: Vec3::new(r * w * w * w * s, -r * w * w * w * c, 0.0),
                }
            }
        }
    }
}

/// One output sample of a VTOL run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VtolSample {
    /// Time, s.
    pub t_s: f64,
    /// Position in I (NED), m.
    pub position_i: Vec3,
    /// Reference position, m.
    pub reference_i: Vec3,
    /// Euler 1-2-3 angles of `D = R^T` (R = Rx(roll) Ry(pitch) Rz(yaw)), rad.
    pub attitude: EulerAngles123,
    /// Applied thrust T, N.
    pub thrust_n: f64,
    /// Applied torque Gamma, N m, B.
    pub torque_b: Vec3,
    /// Wind, m/s, I.
    pub wind_i: Vec3,
    /// True gamma_e (eq. 36), m/s^2.
    pub gamma_e_true: Vec3,
    /// gammahat_e used by the controller, m/s^2.
    pub gamma_e_hat: Vec3,
    /// The whole command at this sample.
    pub command: HuaCommand,
    /// The plant state.
    pub state: VtolState,
    /// The controller's internal state.
    pub internal: HuaInternal,
}

#[derive(Clone, Copy)]
struct Joint {
    x: VtolState,
    c: HuaInternal,
}

#[derive(Clone, Copy)]
struct JointDot {
    x: VtolStateDot,
    c: HuaInternal,
}

impl std::ops::Add for JointDot {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        JointDot { x: self.x + o.x, c: self.c + o.c }
    }
}
impl std::ops::Mul<f64> for JointDot {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        JointDot { x: self.x * s, c: self.c * s }
    }
}
impl OdeState for Joint {
    type Deriv = JointDot;
    fn add_scaled(&self, k: &JointDot, h: f64) -> Self {
        Joint { x: self.x.add_scaled(&k.x, h), c: self.c + k.c * h }
    }
    fn project(&mut self) {
        self.x.project();
    }
}

/// How a VTOL run went.
#[derive(Clone, Debug, PartialEq)]
pub struct VtolReport {
    /// Outcome.
    pub outcome: RunOutcome,
    /// RK4 steps.
    pub steps: usize,
    /// Applied control samples.
    pub control_samples: usize,
    /// Samples where the thrust was limited.
    pub thrust_saturated: usize,
    /// Samples where a torque component was limited.
    pub torque_saturated: usize,
}

/// The state the law sees.
pub fn hua_state(x: &VtolState) -> HuaState {
    HuaState { x: x.position_i, xdot: x.velocity_i, r: x.rotation, omega: x.omega_b }
}

/// Runs the loop from rest at `x0_i`, `R = I` (or `x0`), controller states at zero.
pub fn run_vtol(
    plant: &VtolModel,
    ctl: &HuaVtolController,
    reference: &VtolReference,
    wind: &VtolWind,
    cfg: &SimConfig,
    x0: VtolState,
    mut observe: impl FnMut(&VtolSample),
) -> VtolReport {
    let dt = cfg.dt_s();
    let j_nom = Mat3::from_diagonal(&Vec3::from(ctl.nominal.inertia_kg_m2));
    let m_nom = ctl.nominal.mass_kg;
    let mut s = Joint { x: x0, c: HuaInternal::default() };
    let (mut thrust, mut torque, mut u_held) = (0.0, Vec3::zeros(), 0.0);
    let mut cmd: Option<HuaCommand> = None;
    let mut rep = VtolReport { outcome: RunOutcome::Completed, steps: 0, control_samples: 0, thrust_saturated: 0, torque_saturated: 0 };
    let n = cfg.n_steps();
    let stride = cfg.n_steps() / (cfg.n_samples() - 1);
    let mut k = 0;
    loop {
        let t = k as f64 * dt;
        let last = k == n;
        if k % cfg.substeps() == 0 {
            let c = hua_command(
                &ctl.gains,
                &ctl.mode,
                &ctl.estimate,
                ctl.thrust,
                &j_nom,
                ctl.omega_d3_rad_s,
                &hua_state(&s.x),
                &reference.at(t),
                &s.c,
            );
            let (ta, ga) = plant.saturate(m_nom * c.u, &c.torque);
            if !last {
                rep.control_samples += 1;
                rep.thrust_saturated += (ta != m_nom * c.u) as usize;
                rep.torque_saturated += (ga != c.torque) as usize;
            }
            (thrust, torque, u_held) = (ta, ga, ta / m_nom);
            cmd = Some(c);
        }
        let w = wind.at(t);
        if k % stride == 0 {
            let c = cmd.expect("sampled");
            observe(&VtolSample {
                t_s: t,
                position_i: s.x.position_i,
                reference_i: reference.at(t).x,
                attitude: euler123_from_attitude(&s.x.rotation.transpose()),
                thrust_n: thrust,
                torque_b: torque,
                wind_i: w,
                gamma_e_true: plant.gamma_e(&s.x, thrust, &torque, &w),
                gamma_e_hat: c.gamma_hat,
                command: c,
                state: s.x,
                internal: s.c,
            });
        }
        if last {
            break;
        }
        s = rk4_step(&s, t, dt, |tau, y| JointDot {
            x: plant.derivative(&y.x, thrust, &torque, &w),
            c: internal_derivative(&ctl.gains, &ctl.mode, &ctl.estimate, &hua_state(&y.x), &reference.at(tau), &y.c, u_held),
        });
        k += 1;
        let finite =
            s.x.position_i.iter().chain(s.x.velocity_i.iter()).chain(s.x.omega_b.iter()).chain(s.x.rotation.iter()).all(|v| v.is_finite());
        if let Some(reason) = crate::closed_loop::divergence_of(finite, &s.x.rotation, &s.x.position_i, &s.x.omega_b) {
            rep.outcome = RunOutcome::Diverged { t_s: k as f64 * dt, reason };
            break;
        }
    }
    rep.steps = k;
    rep
}

/// Advances `(state, internal)` by `h` (which may be negative) with held inputs: one RK4
/// step of the joint plant + controller ODE (used to check the analytic gammadot).
pub fn propagate(
    plant: &VtolModel,
    ctl: &HuaVtolController,
    reference: &VtolReference,
    t: f64,
    x: &VtolState,
    c: &HuaInternal,
    thrust_n: f64,
    torque_b: &Vec3,
    wind_i: &Vec3,
    h: f64,
) -> (VtolState, HuaInternal) {
    let s = Joint { x: *x, c: *c };
    let u = thrust_n / ctl.nominal.mass_kg;
    let n = rk4_step(&s, t, h, |tau, y| JointDot {
        x: plant.derivative(&y.x, thrust_n, torque_b, wind_i),
        c: internal_derivative(&ctl.gains, &ctl.mode, &ctl.estimate, &hua_state(&y.x), &reference.at(tau), &y.c, u),
    });
    (n.x, n.c)
}
