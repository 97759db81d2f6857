//! The sampled-data loop: driver sampled every control period, rotor commands held
//! (zero-order hold) over `substeps` RK4 steps of the plant.
//!
//! Timing convention (spec "Output files"): step `k` starts at `t_k = k dt`. At a
//! control instant the driver is evaluated from the state at `t_k`; an output sample
//! at `t_k` holds that state and those commands. At `t_f` the driver is evaluated once
//! more for the last sample, though that command is never applied.

use crate::{Reference, RotorSchedule};
use airship_control::{ControlOutput, Controller, Measurement, Vec6};
use airship_math::{EulerAngles123, Vec3, euler123_from_attitude};
use airship_plant::{AirshipModel, AirshipState, rk4_step};

/// Timing of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig {
    t_final_s: f64,
    control_period_s: f64,
    substeps: usize,
    output_interval_s: f64,
    n_steps: usize,
    output_stride: usize,
}

/// An impossible timing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A timing field outside its range.
    #[error("{field} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// JSON key of the field.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range in words.
        allowed: &'static str,
    },
}

fn is_multiple(a: f64, b: f64) -> Option<usize> {
    let n = (a / b).round();
    if n >= 1.0 && ((a - n * b).abs() <= 1e-9 * a.abs()) { Some(n as usize) } else { None }
}

impl SimConfig {
    /// Validates and builds a timing. The step is `dt = control_period_s / substeps`;
    /// `t_final_s` must be a multiple of `output_interval_s`, itself a multiple of
    /// `control_period_s`.
    pub fn try_new(t_final_s: f64, control_period_s: f64, substeps: usize, output_interval_s: f64) -> Result<Self, SimError> {
        let err = |field, value, allowed| Err(SimError::OutOfRange { field, value, allowed });
        if !(t_final_s.is_finite() && t_final_s > 0.0) {
            return err("t_final_s", t_final_s, "a finite number > 0");
        }
        if !(control_period_s.is_finite() && control_period_s > 0.0 && control_period_s <= t_final_s) {
            return err("control_period_s", control_period_s, "> 0 and <= t_final_s");
        }
        if !(1..=1_000_000).contains(&substeps) {
            return err("substeps", substeps as f64, "an integer in 1..=1000000");
        }
        let Some(out_periods) = is_multiple(output_interval_s, control_period_s) else {
            return err("output_interval_s", output_interval_s, "a positive integer multiple of control_period_s");
        };
        let Some(n_out) = is_multiple(t_final_s, output_interval_s) else {
            return err("t_final_s", t_final_s, "a positive integer multiple of output_interval_s");
        };
        let output_stride = out_periods * substeps;
        Ok(SimConfig { t_final_s, control_period_s, substeps, output_interval_s, n_steps: n_out * output_stride, output_stride })
    }

    /// The paper's timing: 60 s, 1 kHz control, one RK4 substep (dt = 1 ms), output every 10 ms.
    pub fn paper() -> Self {
        Self::try_new(60.0, 0.001, 1, 0.01).expect("valid")
    }
    /// Integration step, s.
    pub fn dt_s(&self) -> f64 {
        self.control_period_s / self.substeps as f64
    }
    /// Number of RK4 steps.
    pub fn n_steps(&self) -> usize {
        self.n_steps
    }
    /// Number of output samples (t = 0 and t_f included).
    pub fn n_samples(&self) -> usize {
        self.n_steps / self.output_stride + 1
    }
    /// Final time, s.
    pub fn t_final_s(&self) -> f64 {
        self.t_final_s
    }
    /// Control period, s.
    pub fn control_period_s(&self) -> f64 {
        self.control_period_s
    }
    /// RK4 steps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
    }
    /// Output interval, s.
    pub fn output_interval_s(&self) -> f64 {
        self.output_interval_s
    }
    /// Time of output sample `i`, s.
    pub fn sample_time_s(&self, i: usize) -> f64 {
        (i * self.output_stride) as f64 * self.dt_s()
    }
}

/// What drives the rotors.
pub enum Driver {
    /// A feedback controller.
    Controller(Box<dyn Controller>),
    /// An open-loop schedule.
    OpenLoop(RotorSchedule),
}

impl Driver {
    fn initial_commands(&self) -> Vec6 {
        match self {
            Driver::Controller(c) => c.initial_rotor_commands(),
            Driver::OpenLoop(s) => s.commands_at(0.0),
        }
    }
}

/// One output sample (spec `timeseries.csv` row).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// Position in G, m.
    pub position_g: Vec3,
    /// Velocity in G, m/s.
    pub velocity_g: Vec3,
    /// Reference position in G, m (None in open loop).
    pub reference_g: Option<Vec3>,
    /// Euler 1-2-3 angles of D, rad.
    pub attitude: EulerAngles123,
    /// Controller outputs at this instant (None in open loop).
    pub control: Option<ControlOutput>,
    /// Plant buoyancy magnitude, N.
    pub lift_n: f64,
    /// Rotor speeds, rad/s.
    pub rotor_speeds_rad_s: Vec6,
    /// Wind held over this control period, m/s, G (zero in still air).
    pub wind_g: Vec3,
}

/// How a run ended. Divergence is an outcome, not an error: the caller isolates it.
#[derive(Clone, Debug, PartialEq)]
pub enum RunOutcome {
    /// Reached t_f.
    Completed,
    /// The state became non-finite or left the plausible envelope.
    Diverged {
        /// Time of detection, s.
        t_s: f64,
        /// What was detected.
        reason: &'static str,
    },
}

/// What a run did, beyond its samples.
#[derive(Clone, Debug, PartialEq)]
pub struct RunReport {
    /// How it ended.
    pub outcome: RunOutcome,
    /// RK4 steps taken.
    pub steps: usize,
    /// Control samples whose commands were applied.
    pub control_samples: usize,
    /// Per saturation (force x, y, z; torque x, y, z; rotor), the number of applied control samples where it was active.
    pub saturation_counts: [usize; 7],
    /// Final state.
    pub final_state: AirshipState,
}

/// Initial state of the spec: at rest at `position_g`, level, rotors at the driver's initial commands.
pub fn initial_state(driver: &Driver, position_g: Vec3) -> AirshipState {
    AirshipState::at_rest(position_g, driver.initial_commands())
}

/// Position or angular rate beyond which a run is declared diverged.
const DIVERGED_POSITION_M: f64 = 1.0e5;
const DIVERGED_RATE_RAD_S: f64 = 1.0e3;

/// Runs the loop from `x0` in still air, handing each output sample to `observe`.
pub fn run(
    plant: &AirshipModel,
    driver: &mut Driver,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState,
    observe: impl FnMut(&Sample),
) -> RunReport {
    run_in_wind(plant, driver, reference, cfg, x0, None, observe)
}

/// Runs the loop in a wind field: the wind is sampled at each control instant (advancing its
/// turbulence by one control period) and held with the commands over the period's RK4 steps.
pub fn run_in_wind(
    plant: &AirshipModel,
    driver: &mut Driver,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState,
    mut wind: Option<&mut crate::wind::WindField>,
    mut observe: impl FnMut(&Sample),
) -> RunReport {
    if let Driver::Controller(c) = driver {
        c.reset();
    }
    let dt = cfg.dt_s();
    let mut x = x0;
    let mut hold = driver.initial_commands();
    let mut control: Option<ControlOutput> = None;
    let mut sat = [0usize; 7];
    let mut control_samples = 0;
    let mut outcome = RunOutcome::Completed;
    let mut wind_g = Vec3::zeros();
    let mut k = 0;
    loop {
        let t = k as f64 * dt;
        let last = k == cfg.n_steps;
        if k % cfg.substeps == 0 {
            if let Some(w) = wind.as_deref_mut() {
                wind_g = w.sample(t, cfg.control_period_s);
            }
            let r = reference.sample(t);
            match driver {
                Driver::Controller(c) => {
                    let m = Measurement {
                        position_g: x.position_g,
                        velocity_g: x.velocity_g,
                        attitude: x.attitude,
                        angular_velocity_b: x.angular_velocity_b,
                    };
                    let out = c.update(t, &m, &r);
                    hold = out.rotor_commands_rad_s;
                    if !last {
                        control_samples += 1;
                        let s = &out.saturation;
                        for (i, f) in s.force.iter().chain(s.torque.iter()).chain(std::iter::once(&s.rotor)).enumerate() {
                            sat[i] += *f as usize;
                        }
                    }
                    control = Some(out);
                }
                Driver::OpenLoop(s) => hold = s.commands_at(t),
            }
        }
        if k % cfg.output_stride == 0 {
            let (reference_g, ctl) = match driver {
                Driver::Controller(_) => (Some(reference.sample(t).position_g), control),
                Driver::OpenLoop(_) => (None, None),
            };
            observe(&Sample {
                t_s: t,
                position_g: x.position_g,
                velocity_g: x.velocity_g,
                reference_g,
                attitude: euler123_from_attitude(&x.attitude),
                control: ctl,
                lift_n: plant.buoyancy_n(),
                rotor_speeds_rad_s: x.rotor_speeds_rad_s,
                wind_g,
            });
        }
        if last {
            break;
        }
        if k % cfg.substeps == 0 {
            hold = plant.clamp_commands(&hold);
        }
        x = if wind.is_some() {
            rk4_step(&x, t, dt, |_, s| plant.derivative_in_wind(s, &hold, &wind_g))
        } else {
            rk4_step(&x, t, dt, |_, s| plant.derivative_clamped(s, &hold))
        };
        k += 1;
        // checked at every output sample (10 ms in the paper), before the sample is handed out
        if k % cfg.output_stride == 0 || k == cfg.n_steps {
            if !x.is_finite() {
                outcome = RunOutcome::Diverged { t_s: k as f64 * dt, reason: "non-finite state" };
                break;
            }
            if x.position_g.amax() > DIVERGED_POSITION_M || x.angular_velocity_b.amax() > DIVERGED_RATE_RAD_S {
                outcome = RunOutcome::Diverged { t_s: k as f64 * dt, reason: "state left the plausible envelope" };
                break;
            }
        }
    }
    RunReport { outcome, steps: k, control_samples, saturation_counts: sat, final_state: x }
}
