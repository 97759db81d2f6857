//! The sampled-data loop: driver sampled every control period, rotor commands held
//! (zero-order hold) over `substeps` RK4 steps of the plant.
//!
//! Timing convention (docs/model.md, "Timing, holds and output files"): step `k` starts at `t_k = k dt`. At a
//! control instant the driver is evaluated from the state at `t_k`; an output sample
//! at `t_k` holds that state and those commands. At `t_f` the driver is evaluated once
//! more for the last sample, though that command is never applied.

#[cfg(feature = "fly")]
use crate::sensing::Sensed;
use crate::sensing::SensorSuite;
use crate::{Reference, RotorSchedule};
use airship_control::hua_airship::HuaAirship;
use airship_control::{ControlOutput, Controller, LoopDriver, Measurement, ReferenceSample, SantosCunha, SaturationFlags, Vec6};
use airship_math::{EulerAngles123, MAX_LANES as LANES, Mat3, Real, Vec3, euler123_from_attitude, lane, lanes_from_fn, mask_from_fn};
#[cfg(feature = "fly")]
use airship_plant::AirshipModel;
use airship_plant::{AirshipState, FaultKind, PlantKernel, clamp_rotor_commands, rk4_step};
use nalgebra::{Matrix3, SimdBool, Vector3, Vector6};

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

/// A timing or a reference path outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A timing field outside its range.
    #[error("{field} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// The field (its JSON key).
        field: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range in words (with the numbers of the bounds).
        allowed: std::borrow::Cow<'static, str>,
    },
}

/// Most output samples of a run after t = 0 (`t_final_s / output_interval_s`): the flight holds
/// its samples in memory (a few hundred bytes each), a study a statistics cell per sample.
pub const MAX_OUTPUT_INTERVALS: usize = 1_000_000;
/// Most RK4 steps of a run (`t_final_s / control_period_s * substeps`): at the paper flight's
/// speed, about two hours of computing for one flight.
pub const MAX_STEPS: usize = 10_000_000_000;
/// Most RK4 substeps of one control period.
pub const MAX_SUBSTEPS: usize = 1_000_000;

/// `a / b` when it is a whole number `n` in `1..=max` (to 1e-9 relative), else `None`.
fn is_multiple(a: f64, b: f64, max: usize) -> Option<usize> {
    let n = (a / b).round();
    if n >= 1.0 && n <= max as f64 && ((a - n * b).abs() <= 1e-9 * a.abs()) { Some(n as usize) } else { None }
}

impl SimConfig {
    /// Validates and builds a timing. The step is `dt = control_period_s / substeps`;
    /// `t_final_s` must be a multiple of `output_interval_s`, itself a multiple of
    /// `control_period_s`.
    pub fn try_new(t_final_s: f64, control_period_s: f64, substeps: usize, output_interval_s: f64) -> Result<Self, SimError> {
        let err = |field, value, allowed: std::borrow::Cow<'static, str>| Err(SimError::OutOfRange { field, value, allowed });
        if !(t_final_s.is_finite() && t_final_s > 0.0) {
            return err("t_final_s", t_final_s, "a finite number > 0".into());
        }
        if !(control_period_s.is_finite() && control_period_s > 0.0 && control_period_s <= t_final_s) {
            return err("control_period_s", control_period_s, "> 0 and <= t_final_s".into());
        }
        if !(1..=MAX_SUBSTEPS).contains(&substeps) {
            return err("substeps", substeps as f64, format!("an integer in 1..={MAX_SUBSTEPS}").into());
        }
        let Some(out_periods) = is_multiple(output_interval_s, control_period_s, MAX_STEPS) else {
            return err(
                "output_interval_s",
                output_interval_s,
                format!("a positive integer multiple of control_period_s, at most {MAX_STEPS:e} control periods").into(),
            );
        };
        let Some(n_out) = is_multiple(t_final_s, output_interval_s, MAX_OUTPUT_INTERVALS) else {
            return err(
                "t_final_s",
                t_final_s,
                format!(
                    "a positive integer multiple of output_interval_s, at most {MAX_OUTPUT_INTERVALS} output intervals (raise output_interval_s for a longer flight)"
                )
                .into(),
            );
        };
        let Some(n_steps) = out_periods.checked_mul(substeps).and_then(|s| s.checked_mul(n_out)).filter(|&n| n <= MAX_STEPS) else {
            return err(
                "t_final_s",
                t_final_s,
                format!("at most {MAX_STEPS:e} RK4 steps (t_final_s / control_period_s * substeps): shorten the flight or lengthen control_period_s")
                    .into(),
            );
        };
        let output_stride = out_periods * substeps;
        Ok(SimConfig { t_final_s, control_period_s, substeps, output_interval_s, n_steps, output_stride })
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

/// What drives the rotors of one flight.
pub enum Driver {
    /// The Santos–Cunha law, called directly (inlined into the loop).
    SantosCunha(Box<SantosCunha>),
    /// The Hua law on the airship, called directly (inlined into the loop).
    Hua(Box<HuaAirship>),
    /// Any other feedback controller, called through [`Controller`].
    Controller(Box<dyn Controller>),
    /// An open-loop schedule.
    OpenLoop(RotorSchedule),
}

impl Driver {
    fn initial_commands(&self) -> Vec6 {
        match self {
            Driver::SantosCunha(c) => c.hover_trim(),
            Driver::Hua(c) => c.initial_rotor_commands(),
            Driver::Controller(c) => c.initial_rotor_commands(),
            Driver::OpenLoop(s) => s.commands_at(0.0),
        }
    }
}

impl<T: Real> LoopDriver<T> for RotorSchedule {
    fn reset(&mut self) {}
    fn initial_commands(&self) -> Vector6<T> {
        self.commands_at(0.0).map(T::splat)
    }
    fn sample(&mut self, t_s: f64, _: &Measurement<T>, _: &ReferenceSample, _: &mut Option<ControlOutput<T>>) -> Vector6<T> {
        self.commands_at(t_s).map(T::splat)
    }
}

/// Any driver flies one realization: a match per control sample (a flight matches once, in
/// [`run_in_wind`], and calls the law itself).
impl LoopDriver<f64> for Driver {
    fn reset(&mut self) {
        match self {
            Driver::SantosCunha(c) => LoopDriver::<f64>::reset(c.as_mut()),
            Driver::Hua(c) => LoopDriver::<f64>::reset(c.as_mut()),
            Driver::Controller(c) => c.reset(),
            Driver::OpenLoop(_) => {}
        }
    }
    fn initial_commands(&self) -> Vec6 {
        Driver::initial_commands(self)
    }
    fn sample(&mut self, t_s: f64, m: &Measurement, r: &ReferenceSample, out: &mut Option<ControlOutput>) -> Vec6 {
        match self {
            Driver::SantosCunha(c) => c.sample(t_s, m, r, out),
            Driver::Hua(c) => c.sample(t_s, m, r, out),
            Driver::Controller(c) => c.as_mut().sample(t_s, m, r, out),
            Driver::OpenLoop(s) => LoopDriver::<f64>::sample(s, t_s, m, r, out),
        }
    }
    fn rotor_fault_detected(&mut self, lanes: u64, rotor: usize, effectiveness: f64) {
        match self {
            Driver::SantosCunha(c) => LoopDriver::<f64>::rotor_fault_detected(c.as_mut(), lanes, rotor, effectiveness),
            Driver::Hua(c) => LoopDriver::<f64>::rotor_fault_detected(c.as_mut(), lanes, rotor, effectiveness),
            Driver::Controller(c) => LoopDriver::<f64>::rotor_fault_detected(c.as_mut(), lanes, rotor, effectiveness),
            Driver::OpenLoop(_) => {}
        }
    }
}

/// Scalar drivers, one per lane: lane `i` is measured, commanded by `drivers[i]` and written
/// back, so each lane runs exactly the operations of its flight alone while the plant around
/// them flies in SIMD lanes. For laws without a lane-generic form (a user's [`Controller`]).
pub struct PerLane {
    drivers: Vec<Driver>,
}

impl<T: Real> LoopDriver<T> for PerLane {
    fn reset(&mut self) {
        self.drivers.iter_mut().for_each(LoopDriver::<f64>::reset);
    }
    fn initial_commands(&self) -> Vector6<T> {
        let w: [Vec6; LANES] = std::array::from_fn(|i| self.drivers[i.min(T::LANES - 1)].initial_commands());
        Vector6::from_fn(|r, _| lanes_from_fn(|i| w[i][r]))
    }
    fn sample(&mut self, t_s: f64, m: &Measurement<T>, r: &ReferenceSample, out: &mut Option<ControlOutput<T>>) -> Vector6<T> {
        let mut w = [Vec6::zeros(); LANES];
        let mut o = [None; LANES];
        for (i, d) in self.drivers.iter_mut().enumerate().take(T::LANES) {
            let mi = Measurement {
                position_g: m.position_g.map(|a| lane(a, i)),
                velocity_g: m.velocity_g.map(|a| lane(a, i)),
                attitude: m.attitude.map(|a| lane(a, i)),
                angular_velocity_b: m.angular_velocity_b.map(|a| lane(a, i)),
            };
            w[i] = d.sample(t_s, &mi, r, &mut o[i]);
        }
        *out = gather_outputs::<T>(&o);
        Vector6::from_fn(|k, _| lanes_from_fn(|i| w[i][k]))
    }
    /// The driver of each lane in `lanes` is told (as a flight alone: its bit 0).
    fn rotor_fault_detected(&mut self, lanes: u64, rotor: usize, effectiveness: f64) {
        for (l, d) in self.drivers.iter_mut().enumerate() {
            if lanes & (1 << l) != 0 {
                LoopDriver::<f64>::rotor_fault_detected(d, 1, rotor, effectiveness);
            }
        }
    }
}

/// The lane output of per-lane outputs (`None` unless every lane has one).
fn gather_outputs<T: Real>(o: &[Option<ControlOutput>; LANES]) -> Option<ControlOutput<T>> {
    if o[..T::LANES].iter().any(Option::is_none) {
        return None;
    }
    let first = o[0].as_ref()?;
    let o: [&ControlOutput; LANES] = std::array::from_fn(|i| o[i].as_ref().unwrap_or(first));
    let v = |f: &dyn Fn(&ControlOutput) -> Vec3| Vector3::from_fn(|r, _| lanes_from_fn(|i| f(o[i])[r]));
    let flag = |f: &dyn Fn(&ControlOutput) -> bool| mask_from_fn::<T>(|i| f(o[i]));
    Some(ControlOutput {
        rotor_commands_rad_s: Vector6::from_fn(|r, _| lanes_from_fn(|i| o[i].rotor_commands_rad_s[r])),
        thrust_n: lanes_from_fn(|i| o[i].thrust_n),
        torque_b_nm: v(&|c| c.torque_b_nm),
        attitude_command: Matrix3::from_fn(|r, k| lanes_from_fn(|i| o[i].attitude_command[(r, k)])),
        attitude_error_rad: v(&|c| c.attitude_error_rad),
        saturation: SaturationFlags {
            force: std::array::from_fn(|a| flag(&|c| c.saturation.force[a])),
            torque: std::array::from_fn(|a| flag(&|c| c.saturation.torque[a])),
            rotor: flag(&|c| c.saturation.rotor),
        },
    })
}

/// What drives the rotors of one realization per lane of `T`: the Santos–Cunha or the Hua law
/// in lanes, any other controller one per lane ([`PerLane`]), or an open-loop schedule.
pub enum LaneDriver<T: Real> {
    /// [`SantosCunha::in_lanes`].
    SantosCunha(Box<SantosCunha<T>>),
    /// [`HuaAirship::in_lanes`].
    Hua(Box<HuaAirship<T>>),
    /// One scalar driver per lane.
    PerLane(PerLane),
    /// The same schedule in every lane.
    OpenLoop(RotorSchedule),
}

impl<T: Real> LaneDriver<T> {
    /// The driver of `T::LANES` realizations whose drivers `make()` builds, all from the same
    /// specification: called once for the Santos–Cunha and Hua laws and open-loop schedules
    /// (lane-generic), once per lane for any other controller (each lane keeps its own state).
    pub fn new(mut make: impl FnMut() -> Driver) -> Self {
        match make() {
            Driver::SantosCunha(sc) => LaneDriver::SantosCunha(Box::new(sc.in_lanes())),
            Driver::Hua(h) => LaneDriver::Hua(Box::new(h.in_lanes())),
            Driver::OpenLoop(s) => LaneDriver::OpenLoop(s),
            first @ Driver::Controller(_) => {
                let mut drivers = vec![first];
                drivers.extend((1..T::LANES).map(|_| make()));
                LaneDriver::PerLane(PerLane { drivers })
            }
        }
    }

    /// One scalar driver per lane, `make(lane)` for lanes `0..T::LANES`: for realizations whose
    /// controllers differ (a realized belief); each lane runs the operations of its flight alone.
    pub fn per_lane(make: impl FnMut(usize) -> Driver) -> Self {
        LaneDriver::PerLane(PerLane { drivers: (0..T::LANES).map(make).collect() })
    }

    /// Flies the lanes in still air (`wind` `None`) or in their winds: [`run_lanes_dispatch`]
    /// with the law's own type for the Santos–Cunha and Hua laws (inlined into the loop),
    /// [`run_lanes_dispatch_dyn`] for the others (one match per run). The loops are the ones
    /// this crate compiles for `T` ([`LaneLoop`]).
    pub fn fly(
        &mut self,
        plant: &PlantKernel<T>,
        reference: &Reference,
        cfg: &SimConfig,
        x0: AirshipState<T>,
        wind: Option<&mut LaneWinds<'_>>,
        mut observe: impl FnMut(&Sample<T>, u64),
    ) -> [RunReport; LANES]
    where
        T: LaneLoop,
    {
        T::fly_lanes(self, plant, reference, cfg, x0, wind, None, &mut observe)
    }

    /// [`LaneDriver::fly`] on estimates: lane `i`'s true state goes through `sensors[i]`
    /// (a [`Sensed`] driver); `None` is [`LaneDriver::fly`] (the true state, the same bits).
    #[allow(clippy::too_many_arguments)]
    pub fn fly_sensed(
        &mut self,
        plant: &PlantKernel<T>,
        reference: &Reference,
        cfg: &SimConfig,
        x0: AirshipState<T>,
        wind: Option<&mut LaneWinds<'_>>,
        sensors: Option<&mut [SensorSuite]>,
        mut observe: impl FnMut(&Sample<T>, u64),
    ) -> [RunReport; LANES]
    where
        T: LaneLoop,
    {
        T::fly_lanes(self, plant, reference, cfg, x0, wind, sensors, &mut observe)
    }

    /// The body of [`LaneLoop::fly_lanes`].
    #[cfg(feature = "fly")]
    #[allow(clippy::too_many_arguments)]
    fn fly_in<W: WindSource<T>>(
        &mut self,
        plant: &PlantKernel<T>,
        reference: &Reference,
        cfg: &SimConfig,
        x0: AirshipState<T>,
        wind: Option<&mut W>,
        sensors: Option<&mut [SensorSuite]>,
        observe: &mut Observer<'_, T>,
    ) -> [RunReport; LANES] {
        if let Some(suites) = sensors {
            let inner: &mut dyn LoopDriver<T> = match self {
                LaneDriver::SantosCunha(d) => d.as_mut(),
                LaneDriver::Hua(d) => d.as_mut(),
                LaneDriver::PerLane(d) => d,
                LaneDriver::OpenLoop(d) => d,
            };
            // the loop of any driver (the estimators run one lane at a time and dominate anyway)
            return run_lanes_dispatch_dyn(plant, &mut Sensed { inner, suites }, reference, cfg, x0, wind, observe);
        }
        match self {
            LaneDriver::SantosCunha(d) => run_lanes_dispatch(plant, d.as_mut(), reference, cfg, x0, wind, observe),
            LaneDriver::Hua(d) => run_lanes_dispatch(plant, d.as_mut(), reference, cfg, x0, wind, observe),
            LaneDriver::PerLane(d) => run_lanes_dispatch_dyn(plant, d, reference, cfg, x0, wind, observe),
            LaneDriver::OpenLoop(d) => run_lanes_dispatch_dyn(plant, d, reference, cfg, x0, wind, observe),
        }
    }
}

/// The lane types whose loops this crate compiles ([`F64x4`](airship_math::F64x4),
/// [`F64x8`](airship_math::F64x8); with the `fly` feature). Generic code is compiled again in
/// each crate that uses it (Rust shares generic instances between crates only below opt-level
/// 2), and each copy of the loop is the whole flight in several CPU variants: a crate that flies
/// lanes (a study, a test) calls the copies compiled here instead of compiling its own.
pub trait LaneLoop: Real {
    /// [`LaneDriver::fly_sensed`] for this lane type.
    #[allow(clippy::too_many_arguments)]
    fn fly_lanes(
        driver: &mut LaneDriver<Self>,
        plant: &PlantKernel<Self>,
        reference: &Reference,
        cfg: &SimConfig,
        x0: AirshipState<Self>,
        wind: Option<&mut LaneWinds<'_>>,
        sensors: Option<&mut [SensorSuite]>,
        observe: &mut Observer<'_, Self>,
    ) -> [RunReport; LANES];
}

/// [`LaneLoop`] for a lane type: not generic, so compiled once, here.
macro_rules! lane_loop {
    ($lanes:ty) => {
        #[cfg(feature = "fly")]
        impl LaneLoop for $lanes {
            #[inline(never)]
            fn fly_lanes(
                driver: &mut LaneDriver<Self>,
                plant: &PlantKernel<Self>,
                reference: &Reference,
                cfg: &SimConfig,
                x0: AirshipState<Self>,
                wind: Option<&mut LaneWinds<'_>>,
                sensors: Option<&mut [SensorSuite]>,
                observe: &mut Observer<'_, Self>,
            ) -> [RunReport; LANES] {
                driver.fly_in(plant, reference, cfg, x0, wind, sensors, observe)
            }
        }
    };
}
lane_loop!(airship_math::F64x4);
lane_loop!(airship_math::F64x8);

/// What the loops hand each output sample to, with the bit mask of the lanes still flying: a
/// trait object, so that a loop is compiled once per plant, driver and wind type rather than
/// once per caller's closure.
pub type Observer<'a, T = f64> = dyn FnMut(&Sample<T>, u64) + 'a;

/// One output sample (a `timeseries.csv` row); `T = F64x4` holds four realizations in lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<T: Real = f64> {
    /// Time, s.
    pub t_s: f64,
    /// Position in G, m.
    pub position_g: Vector3<T>,
    /// Velocity in G, m/s.
    pub velocity_g: Vector3<T>,
    /// Reference position in G, m (None in open loop).
    pub reference_g: Option<Vec3>,
    /// Euler 1-2-3 angles of D, rad.
    pub attitude: EulerAngles123<T>,
    /// Controller outputs at this instant (None in open loop).
    pub control: Option<ControlOutput<T>>,
    /// Plant buoyancy magnitude, N.
    pub lift_n: T,
    /// Rotor speeds, rad/s.
    pub rotor_speeds_rad_s: Vector6<T>,
    /// Wind held over this control period, m/s, G (zero in still air).
    pub wind_g: Vector3<T>,
}

impl<T: Real> Sample<T> {
    /// The sample of the realization in lane `i` (inlined, so a caller that reads a few
    /// fields extracts only those).
    #[inline(always)]
    pub fn lane(&self, i: usize) -> Sample {
        let v = |x: &Vector3<T>| x.map(|a| lane(a, i));
        Sample {
            t_s: self.t_s,
            position_g: v(&self.position_g),
            velocity_g: v(&self.velocity_g),
            reference_g: self.reference_g,
            attitude: EulerAngles123 {
                roll_rad: lane(self.attitude.roll_rad, i),
                pitch_rad: lane(self.attitude.pitch_rad, i),
                yaw_rad: lane(self.attitude.yaw_rad, i),
            },
            control: self.control.map(|c| ControlOutput {
                rotor_commands_rad_s: c.rotor_commands_rad_s.map(|a| lane(a, i)),
                thrust_n: lane(c.thrust_n, i),
                torque_b_nm: v(&c.torque_b_nm),
                attitude_command: c.attitude_command.map(|a| lane(a, i)),
                attitude_error_rad: v(&c.attitude_error_rad),
                saturation: SaturationFlags {
                    force: c.saturation.force.map(|b| lane_flag(b, i)),
                    torque: c.saturation.torque.map(|b| lane_flag(b, i)),
                    rotor: lane_flag(c.saturation.rotor, i),
                },
            }),
            lift_n: lane(self.lift_n, i),
            rotor_speeds_rad_s: self.rotor_speeds_rad_s.map(|a| lane(a, i)),
            wind_g: v(&self.wind_g),
        }
    }
}

impl Sample {
    /// The columns of [`Sample::row`] (those of `timeseries.csv`), each name ending in its unit:
    /// position and reference in G, Euler 1-2-3 angles of `D` and the attitude error, the thrust
    /// and the body-frame torque commands, the lift, then the six rotor speeds.
    pub const COLUMNS: [&'static str; 24] = [
        "t_s",
        "x_m",
        "y_m",
        "z_m",
        "x_ref_m",
        "y_ref_m",
        "z_ref_m",
        "roll_rad",
        "pitch_rad",
        "yaw_rad",
        "roll_err_rad",
        "pitch_err_rad",
        "yaw_err_rad",
        "thrust_cmd_n",
        "torque_cmd_x_nm",
        "torque_cmd_y_nm",
        "torque_cmd_z_nm",
        "lift_n",
        "rotor_1_rad_s",
        "rotor_2_rad_s",
        "rotor_3_rad_s",
        "rotor_4_rad_s",
        "rotor_5_rad_s",
        "rotor_6_rad_s",
    ];

    /// The sample as one row of [`Sample::COLUMNS`]; `None` where it has no value (the
    /// reference and the controller's outputs in open loop).
    pub fn row(&self) -> [Option<f64>; 24] {
        let r = self.reference_g;
        let c = self.control;
        let a = self.attitude;
        let w = self.rotor_speeds_rad_s;
        [
            Some(self.t_s),
            Some(self.position_g.x),
            Some(self.position_g.y),
            Some(self.position_g.z),
            r.map(|r| r.x),
            r.map(|r| r.y),
            r.map(|r| r.z),
            Some(a.roll_rad),
            Some(a.pitch_rad),
            Some(a.yaw_rad),
            c.map(|c| c.attitude_error_rad.x),
            c.map(|c| c.attitude_error_rad.y),
            c.map(|c| c.attitude_error_rad.z),
            c.map(|c| c.thrust_n),
            c.map(|c| c.torque_b_nm.x),
            c.map(|c| c.torque_b_nm.y),
            c.map(|c| c.torque_b_nm.z),
            Some(self.lift_n),
            Some(w[0]),
            Some(w[1]),
            Some(w[2]),
            Some(w[3]),
            Some(w[4]),
            Some(w[5]),
        ]
    }
}

fn lane_flag<B: SimdBool>(b: B, i: usize) -> bool {
    (b.bitmask() >> i) & 1 == 1
}

/// How a run ended. Divergence is an outcome, not an error: the caller isolates it.
#[derive(Clone, Debug, PartialEq)]
pub enum RunOutcome {
    /// Reached t_f.
    Completed,
    /// The state became non-finite, its attitude left SO(3), or it left the plausible envelope.
    Diverged {
        /// Time of detection, s.
        t_s: f64,
        /// What was detected.
        reason: DivergenceReason,
    },
}

impl std::fmt::Display for RunOutcome {
    /// `completed`, or `diverged at t = T s: REASON` (the text of summaries and `samples.csv`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunOutcome::Completed => write!(f, "completed"),
            RunOutcome::Diverged { t_s, reason } => write!(f, "diverged at t = {t_s} s: {reason}"),
        }
    }
}

/// Why a run was declared diverged (checked at every output sample, in this order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DivergenceReason {
    /// A component of the state is NaN or infinite.
    NonFiniteState,
    /// The attitude matrix is no longer a rotation: `max |(D^T D - I)_ij|` exceeds
    /// [`SO3_TOLERANCE`] although it is re-orthonormalised after every step (the integration
    /// step is too coarse for the rotation rate).
    AttitudeLeftSo3 {
        /// `max |(D^T D - I)_ij|` when detected.
        deviation: f64,
    },
    /// Position beyond [`DIVERGED_POSITION_M`] or angular rate beyond [`DIVERGED_RATE_RAD_S`].
    LeftEnvelope,
    /// The state is finite but the controller's output is not (a NaN or an infinity in its
    /// thrust, torque, attitude error or rotor commands: its estimate or its law broke down).
    /// The commands it holds then mean nothing, whatever the saturations make of them.
    NonFiniteControl,
}

impl std::fmt::Display for DivergenceReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DivergenceReason::NonFiniteState => write!(f, "non-finite state"),
            DivergenceReason::AttitudeLeftSo3 { deviation } => {
                write!(f, "attitude matrix left SO(3): max |D^T D - I| = {deviation:.3e} > {SO3_TOLERANCE:e}")
            }
            DivergenceReason::LeftEnvelope => write!(f, "state left the plausible envelope"),
            DivergenceReason::NonFiniteControl => write!(f, "non-finite controller output"),
        }
    }
}

/// Largest `max |(D^T D - I)_ij|` of a healthy run (re-orthonormalised every step, it stays
/// near 1e-15).
pub const SO3_TOLERANCE: f64 = 1e-6;

/// The divergence test of both loops (airship and VTOL): the state's finiteness, its attitude
/// matrix (`D`, or the VTOL's `R`: either way `M^T M = I`), its position in m and its angular
/// rate in rad/s against the envelope.
pub fn divergence_of(finite: bool, attitude: &Mat3, position_m: &Vec3, rate_rad_s: &Vec3) -> Option<DivergenceReason> {
    if !finite {
        return Some(DivergenceReason::NonFiniteState);
    }
    let deviation = (attitude.transpose() * attitude - Mat3::identity()).amax();
    // a NaN deviation (a non-finite matrix slipped through) counts as off SO(3)
    if deviation.is_nan() || deviation > SO3_TOLERANCE {
        return Some(DivergenceReason::AttitudeLeftSo3 { deviation });
    }
    (position_m.amax() > DIVERGED_POSITION_M || rate_rad_s.amax() > DIVERGED_RATE_RAD_S).then_some(DivergenceReason::LeftEnvelope)
}

/// The lanes (bit per lane) that surely pass [`divergence_of`]: every component of the state
/// finite, position and angular rate within the envelope, and every entry of `D^T D - I` within
/// half of [`SO3_TOLERANCE`] (formed in the lanes by the exact test's expression; half the
/// tolerance leaves margin should the lanes' rounding differ, by a few units of 1e-16). Computed in the lanes at once,
/// so that at an output sample only a lane outside the mask needs the exact, lane-by-lane test:
/// the reasons reported and the steps at which they are found are those of the exact test.
/// Out of line, like [`sample_attitude`]: it runs once per output sample, and inlined into the
/// step loop it cost the loop registers (the 200-realization study took 60% longer).
#[inline(never)]
fn surely_inside<T: Real>(x: &AirshipState<T>) -> u64 {
    let within = |v: T, bound: f64| v.simd_abs().simd_le(T::splat(bound));
    let mut ok = within(x.position_g[0], DIVERGED_POSITION_M);
    for i in 1..3 {
        ok = ok & within(x.position_g[i], DIVERGED_POSITION_M);
    }
    for i in 0..3 {
        ok = ok & within(x.angular_velocity_b[i], DIVERGED_RATE_RAD_S) & within(x.velocity_g[i], f64::MAX);
    }
    for w in x.rotor_speeds_rad_s.iter() {
        ok = ok & within(*w, f64::MAX);
    }
    // D^T D - I as divergence_of forms it; a non-finite D makes some entry non-finite, which
    // fails the comparison (NaN compares false)
    let d = &x.attitude;
    for e in (d.transpose() * d - Matrix3::identity()).iter() {
        ok = ok & within(*e, 0.5 * SO3_TOLERANCE);
    }
    ok.bitmask()
}

/// The lanes (bit per lane) whose controller output holds a NaN or an infinity (thrust, torque,
/// attitude error, rotor commands); none in open loop. Out of line, like [`surely_inside`].
#[inline(never)]
fn control_not_finite<T: Real>(control: &Option<ControlOutput<T>>) -> u64 {
    let Some(c) = control else { return 0 };
    let finite = |v: T| v.simd_abs().simd_le(T::splat(f64::MAX));
    let mut ok = finite(c.thrust_n);
    for i in 0..3 {
        ok = ok & finite(c.torque_b_nm[i]) & finite(c.attitude_error_rad[i]);
    }
    for w in c.rotor_commands_rad_s.iter() {
        ok = ok & finite(*w);
    }
    !ok.bitmask() & ((1u64 << T::LANES) - 1)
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
    /// How many applied control samples had each saturation active.
    pub saturation_counts: SaturationCounts,
    /// Final state.
    pub final_state: AirshipState,
}

/// The number of applied control samples at which each command was clamped: per axis, and per
/// channel with *any* axis clamped (a sample with two force axes clamped counts once there).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SaturationCounts {
    /// The force command clamped on G axis x, y, z (eqs. 34-35).
    pub force_axis: [usize; 3],
    /// The torque command clamped on B axis x, y, z (eq. 37).
    pub torque_axis: [usize; 3],
    /// Some force axis clamped.
    pub force: usize,
    /// Some torque axis clamped.
    pub torque: usize,
    /// Some rotor command clamped (allocation infeasible).
    pub rotor: usize,
}

impl SaturationCounts {
    /// Adds one sample's flags (`B` a lane mask) to the counts of lane `l`, for the lanes in `alive`.
    #[inline(always)]
    fn add<B: SimdBool>(counts: &mut [SaturationCounts], flags: &SaturationFlags<B>, alive: u64) {
        let f = flags.force.map(|b| b.bitmask() & alive);
        let t = flags.torque.map(|b| b.bitmask() & alive);
        let (f_any, t_any, r) = (f[0] | f[1] | f[2], t[0] | t[1] | t[2], flags.rotor.bitmask() & alive);
        let bit = |m: u64, l: usize| ((m >> l) & 1) as usize;
        for (l, c) in counts.iter_mut().enumerate() {
            for a in 0..3 {
                c.force_axis[a] += bit(f[a], l);
                c.torque_axis[a] += bit(t[a], l);
            }
            c.force += bit(f_any, l);
            c.torque += bit(t_any, l);
            c.rotor += bit(r, l);
        }
    }

    /// The fractions of `control_samples` (zero samples give zero fractions): per channel
    /// `[force, torque, rotor]`, the fraction of samples with some axis clamped.
    pub fn channel_fractions(&self, control_samples: usize) -> [f64; 3] {
        let n = control_samples.max(1) as f64;
        [self.force as f64 / n, self.torque as f64 / n, self.rotor as f64 / n]
    }
}

/// The initial state (docs/model.md, "Frames and state"): at rest at `position_g`, level, rotors at the driver's initial commands.
pub fn initial_state(driver: &Driver, position_g: Vec3) -> AirshipState {
    AirshipState::at_rest(position_g, driver.initial_commands())
}

/// Position (any ground component, m) beyond which a run is declared diverged.
pub const DIVERGED_POSITION_M: f64 = 1.0e5;
/// Angular rate (any body component, rad/s) beyond which a run is declared diverged.
pub const DIVERGED_RATE_RAD_S: f64 = 1.0e3;

/// Perfect state feedback (both papers).
#[inline(always)]
fn measure<T: Real>(x: &AirshipState<T>) -> Measurement<T> {
    Measurement { position_g: x.position_g, velocity_g: x.velocity_g, attitude: x.attitude, angular_velocity_b: x.angular_velocity_b }
}

/// A wind source for the loop: one field, or one per lane.
pub trait WindSource<T: Real> {
    /// True only for [`Calm`]: the loop compiled for it has no wind path, and every loop
    /// compiled for another source has only the wind's (the entry points send a flight
    /// without wind to the `Calm` loop).
    const STILL: bool = false;

    /// The wind at `t` after advancing by `dt` (once per control period, in order), m/s, G.
    fn sample(&mut self, t: f64, dt: f64) -> Vector3<T>;
}

impl WindSource<f64> for crate::wind::WindField {
    fn sample(&mut self, t: f64, dt: f64) -> Vec3 {
        crate::wind::WindField::sample(self, t, dt)
    }
}

/// Still air as a type: a wind source that cannot exist. A flight without wind runs the loop
/// compiled for it, which carries none of the wind's code, and a flight in wind one without
/// the still-air path. Before, one loop held both RK4 steps whenever the program also flew in
/// wind: in the CLI the paper flight's loop was 120 KB of machine code instead of 65 KB, and
/// flew 13% slower than the same loop in a program that never flies in wind (docs/performance.md).
pub enum Calm {}

impl<T: Real> WindSource<T> for Calm {
    const STILL: bool = true;

    fn sample(&mut self, _t: f64, _dt: f64) -> Vector3<T> {
        match *self {}
    }
}

/// One wind field per lane (lane `i` from `fields[i.min(len - 1)]`; padding lanes repeat the last).
pub struct LaneWinds<'a>(&'a mut [crate::wind::WindField]);

impl<'a> LaneWinds<'a> {
    /// The fields of `1..=MAX_LANES` lanes, or `None` for none or more than there are lanes.
    pub fn try_new(fields: &'a mut [crate::wind::WindField]) -> Option<Self> {
        (1..=LANES).contains(&fields.len()).then_some(LaneWinds(fields))
    }
}

impl<T: Real> WindSource<T> for LaneWinds<'_> {
    fn sample(&mut self, t: f64, dt: f64) -> Vector3<T> {
        let n = self.0.len();
        let mut w = [Vec3::zeros(); LANES];
        for (i, f) in self.0.iter_mut().enumerate() {
            w[i] = f.sample(t, dt);
        }
        Vector3::from_fn(|r, _| lanes_from_fn(|i| w[i.min(n - 1)][r]))
    }
}

/// Runs the loop from `x0` in still air, handing each output sample to `observe`.
#[cfg(feature = "fly")]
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
///
/// The loop is [`run_lanes_dispatch`]'s (compiled for the CPU), called with the driver's own
/// type: the Santos–Cunha law is inlined into it, any other controller called through
/// [`Controller::update`] (the same bits either way, tested). The driver's state advances:
/// after the run it holds the commands of its last sample.
#[cfg(feature = "fly")]
pub fn run_in_wind(
    plant: &AirshipModel,
    driver: &mut Driver,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState,
    wind: Option<&mut crate::wind::WindField>,
    mut observe: impl FnMut(&Sample),
) -> RunReport {
    fly_one(plant, driver, reference, cfg, x0, wind, None, &mut |s, _| observe(s))
}

/// The body of [`run_in_wind`] and [`run_sensed`], not generic: the loops are compiled once,
/// here, instead of once per caller's observer (each copy is the whole flight, in four CPU
/// variants).
#[cfg(feature = "fly")]
#[allow(clippy::too_many_arguments)]
fn fly_one(
    plant: &AirshipModel,
    driver: &mut Driver,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState,
    wind: Option<&mut crate::wind::WindField>,
    sensors: Option<&mut SensorSuite>,
    observe: &mut Observer<'_, f64>,
) -> RunReport {
    let k = plant.kernel();
    if let Some(suite) = sensors {
        let inner: &mut dyn LoopDriver<f64> = driver;
        let mut sensed = Sensed { inner, suites: std::slice::from_mut(suite) };
        let [rep, ..] = run_lanes_dispatch_dyn(k, &mut sensed, reference, cfg, x0, wind, observe);
        return rep;
    }
    let [rep, ..] = match driver {
        Driver::SantosCunha(c) => run_lanes_dispatch(k, c.as_mut(), reference, cfg, x0, wind, observe),
        Driver::Hua(c) => run_lanes_dispatch(k, c.as_mut(), reference, cfg, x0, wind, observe),
        // a user's controller or a schedule: the driver matches its variant at each sample
        other => run_lanes_dispatch_dyn(k, other, reference, cfg, x0, wind, observe),
    };
    rep
}

/// [`run_in_wind`] with the driver flying on `sensors`' estimates of the state
/// ([`crate::sensing`]); `None` is [`run_in_wind`] (the true state, the same bits).
#[cfg(feature = "fly")]
pub fn run_sensed(
    plant: &AirshipModel,
    driver: &mut Driver,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState,
    wind: Option<&mut crate::wind::WindField>,
    sensors: Option<&mut SensorSuite>,
    mut observe: impl FnMut(&Sample),
) -> RunReport {
    fly_one(plant, driver, reference, cfg, x0, wind, sensors, &mut |s, _| observe(s))
}

/// What the rotor faults of a flight have done so far, lane by lane (each lane's flight has its
/// own schedule, `PlantKernel::lane_faults`; see `airship_plant::fault`).
struct FaultState<T: Real> {
    /// Per lane, the faults that have taken effect (bit per rotor).
    active: [u8; LANES],
    /// Per lane, the faults the driver has been told of (bit per rotor).
    told: [u8; LANES],
    /// Per rotor, the lanes (bit per lane) where a fault replaces the controller's command,
    /// and the command there (off: zero; stuck: the speed at the fault over `k_omega`).
    overridden: [u64; 6],
    command: [[f64; LANES]; 6],
    /// The plant with the lost effectiveness, once a rotor has lost some in some lane.
    plant: Option<PlantKernel<T>>,
}

impl<T: Real> Default for FaultState<T> {
    fn default() -> Self {
        FaultState { active: [0; LANES], told: [0; LANES], overridden: [0; 6], command: [[0.0; LANES]; 6], plant: None }
    }
}

impl<T: Real> FaultState<T> {
    /// At the control instant `t`, in each lane: the faults whose time has come take effect
    /// (the state `x` gives a stuck rotor's speed), and the driver learns of those whose
    /// detection time has come (in that lane only), rotor by rotor as a flight alone would.
    #[inline(never)]
    fn advance<D: LoopDriver<T> + ?Sized>(&mut self, plant: &PlantKernel<T>, t: f64, x: &AirshipState<T>, driver: &mut D) {
        for l in 0..T::LANES {
            for (i, f) in plant.lane_faults(l).iter() {
                let bit = 1u8 << i;
                if self.active[l] & bit == 0 && t >= f.at_s {
                    self.active[l] |= bit;
                    match f.kind {
                        FaultKind::Off => self.set_command(i, l, 0.0),
                        FaultKind::Stuck => self.set_command(i, l, lane(x.rotor_speeds_rad_s[i] / plant.rotor_gain(), l)),
                        FaultKind::LossOfEffectiveness { effectiveness } => {
                            self.plant = Some(self.plant.as_ref().unwrap_or(plant).with_rotor_effectiveness(i, l, effectiveness));
                        }
                    }
                }
                if self.told[l] & bit == 0 && f.detected_at_s().is_some_and(|d| t >= d) {
                    self.told[l] |= bit;
                    driver.rotor_fault_detected(1 << l, i, f.kind.usable_effectiveness());
                }
            }
        }
    }

    fn set_command(&mut self, rotor: usize, l: usize, command: f64) {
        self.overridden[rotor] |= 1 << l;
        self.command[rotor][l] = command;
    }

    /// The commands the rotors receive: the controller's, except where a fault overrides them.
    #[inline(always)]
    fn override_commands(&self, hold: &mut Vector6<T>) {
        for (i, h) in hold.iter_mut().enumerate() {
            let mask = self.overridden[i];
            if mask != 0 {
                let c = &self.command[i];
                *h = lanes_from_fn(|l| if mask & (1 << l) != 0 { c[l] } else { lane(*h, l) });
            }
        }
    }
}

/// The Euler angles of an output sample in lanes: out of line, as they are computed once per
/// output sample (not per step), and inlined into the lanes' step loop they cost it registers
/// (the 100-realization study's flights took 24% more instructions).
#[inline(never)]
fn sample_attitude<T: Real>(d: &nalgebra::Matrix3<T>) -> EulerAngles123<T> {
    euler123_from_attitude(d)
}

/// The build's baseline loop, for a CPU without the extensions of [`run_lanes_dispatch`]: one
/// copy with the rotor faults' bookkeeping compiled in (with no fault it changes no bit).
#[inline(never)]
fn run_lanes_one_copy_in<T: Real, D: LoopDriver<T> + ?Sized, W: WindSource<T>>(
    plant: &PlantKernel<T>,
    driver: &mut D,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState<T>,
    wind: Option<&mut W>,
    observe: &mut Observer<'_, T>,
) -> [RunReport; LANES] {
    run_lanes::<T, D, W, true>(plant, driver, reference, cfg, x0, wind, observe)
}

/// A driver by reference, so that a driver of any type flies the one loop compiled for
/// `dyn LoopDriver` (eight lanes, and on x86-64 the baseline, a fallback for old CPUs: one copy,
/// not one per driver type).
struct ByRef<'a, D: ?Sized>(&'a mut D);

impl<T: Real, D: LoopDriver<T> + ?Sized> LoopDriver<T> for ByRef<'_, D> {
    fn reset(&mut self) {
        self.0.reset();
    }
    fn initial_commands(&self) -> Vector6<T> {
        self.0.initial_commands()
    }
    fn sample(&mut self, t_s: f64, m: &Measurement<T>, r: &ReferenceSample, out: &mut Option<ControlOutput<T>>) -> Vector6<T> {
        self.0.sample(t_s, m, r, out)
    }
    fn rotor_fault_detected(&mut self, lanes: u64, rotor: usize, effectiveness: f64) {
        self.0.rotor_fault_detected(lanes, rotor, effectiveness);
    }
}

/// The loop of [`run_lanes_dispatch`], inlined into its copies for each CPU. The wind is
/// `Some` unless `W` is [`Calm`] (the dispatch sees to it). With `FAULTS` (the one copy of
/// [`run_lanes_dispatch_dyn`], which also flies every flight with rotor faults) the copy has
/// the faults' bookkeeping compiled in (with no fault it changes no bit, tested); without, it
/// has none, and the dispatch never sends it a plant with a fault.
#[inline(always)]
fn run_lanes<T: Real, D: LoopDriver<T> + ?Sized, W: WindSource<T>, const FAULTS: bool>(
    plant: &PlantKernel<T>,
    driver: &mut D,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState<T>,
    mut wind: Option<&mut W>,
    observe: &mut Observer<'_, T>,
) -> [RunReport; LANES] {
    debug_assert!(FAULTS || !plant.any_fault(), "a flight with rotor faults sent to a copy without their bookkeeping");
    driver.reset();
    let dt = cfg.dt_s();
    let lanes = T::LANES;
    let all = (1u64 << lanes) - 1;
    let mut alive = all;
    let mut x = x0;
    let mut hold = driver.initial_commands();
    let mut control: Option<ControlOutput<T>> = None;
    let mut sat = [SaturationCounts::default(); LANES];
    let mut control_samples = 0;
    let blank = || RunReport {
        outcome: RunOutcome::Completed,
        steps: 0,
        control_samples: 0,
        saturation_counts: SaturationCounts::default(),
        final_state: x0.lane(0),
    };
    let mut reports: [RunReport; LANES] = std::array::from_fn(|_| blank());
    let mut wind_g = Vector3::zeros();
    // rotor faults (none in most flights: then nothing below changes a bit)
    let has_faults = FAULTS;
    let mut faults = FaultState::<T>::default();
    let mut k = 0;
    loop {
        let t = k as f64 * dt;
        let last = k == cfg.n_steps;
        if k % cfg.substeps == 0 {
            if let Some(w) = wind.as_deref_mut() {
                wind_g = w.sample(t, cfg.control_period_s);
            }
            if has_faults {
                faults.advance(plant, t, &x, driver);
            }
            let r = reference.sample(t);
            hold = driver.sample(t, &measure(&x), &r, &mut control);
            if let (Some(o), false) = (&control, last) {
                control_samples += 1;
                SaturationCounts::add(&mut sat[..lanes], &o.saturation, alive);
            }
        }
        if k % cfg.output_stride == 0 {
            let reference_g = control.is_some().then(|| reference.sample(t).position_g);
            let sample = Sample {
                t_s: t,
                position_g: x.position_g,
                velocity_g: x.velocity_g,
                reference_g,
                attitude: if T::LANES == 1 { euler123_from_attitude(&x.attitude) } else { sample_attitude(&x.attitude) },
                control,
                lift_n: plant.buoyancy_n(),
                rotor_speeds_rad_s: x.rotor_speeds_rad_s,
                wind_g,
            };
            // the controller's output, before its sample is handed out: a NaN that the
            // saturations turn into finite commands would otherwise fly on unreported (checked
            // on the sample's copy: taking the loop's own `control` by reference cost the
            // scalar flight 56 instructions per step)
            let broken = control_not_finite(&sample.control) & alive;
            if broken != 0 {
                for l in (0..lanes).filter(|l| broken & (1 << l) != 0) {
                    reports[l] = RunReport {
                        outcome: RunOutcome::Diverged { t_s: t, reason: DivergenceReason::NonFiniteControl },
                        steps: k,
                        control_samples,
                        saturation_counts: sat[l],
                        final_state: x.lane(l),
                    };
                }
                alive &= !broken;
                if alive == 0 {
                    break;
                }
            }
            observe(&sample, alive);
        }
        if last {
            break;
        }
        if k % cfg.substeps == 0 {
            hold = clamp_rotor_commands(&hold, plant.rotor_speed_max_rad_s());
            if has_faults {
                faults.override_commands(&mut hold);
            }
        }
        // the plant of this step: a rotor that lost effectiveness flies on a scaled copy
        let plant = if FAULTS { faults.plant.as_ref().unwrap_or(plant) } else { plant };
        // one of the two, fixed by the type (the wind is `Some` unless `W` is `Calm`)
        x = if !W::STILL {
            rk4_step(
                &x,
                t,
                dt,
                #[inline(always)]
                |_, s| plant.derivative_in_wind(s, &hold, &wind_g),
            )
        } else {
            rk4_step(
                &x,
                t,
                dt,
                #[inline(always)]
                |_, s| plant.derivative_clamped(s, &hold),
            )
        };
        k += 1;
        // checked at every output sample (10 ms in the paper), before the sample is handed out
        // (in lanes, those surely inside the envelope first, all at once: the exact test runs
        // only for a live lane that is not; one lane goes straight to the exact test)
        if (k % cfg.output_stride == 0 || k == cfg.n_steps) && (lanes == 1 || alive & !surely_inside(&x) != 0) {
            for l in 0..lanes {
                if alive & (1 << l) == 0 {
                    continue;
                }
                let xl = x.lane(l);
                let reason = divergence_of(xl.is_finite(), &xl.attitude, &xl.position_g, &xl.angular_velocity_b);
                if let Some(reason) = reason {
                    alive &= !(1 << l);
                    reports[l] = RunReport {
                        outcome: RunOutcome::Diverged { t_s: k as f64 * dt, reason },
                        steps: k,
                        control_samples,
                        saturation_counts: sat[l],
                        final_state: xl,
                    };
                }
            }
            if alive == 0 {
                break;
            }
        }
    }
    for l in 0..lanes {
        if alive & (1 << l) != 0 {
            reports[l] =
                RunReport { outcome: RunOutcome::Completed, steps: k, control_samples, saturation_counts: sat[l], final_state: x.lane(l) };
        }
    }
    for l in lanes..LANES {
        reports[l] = reports[0].clone();
    }
    reports
}

/// The loop for one realization per lane of `T` (for `f64`, [`run_in_wind`]): every lane
/// runs exactly the operations of its own scalar run. `observe(sample, alive)` gets each
/// output sample with the bit mask of the lanes that have not diverged; a diverged lane is
/// reported (its [`RunReport`]) and left out of later samples, the others go on. Reports
/// beyond `T::LANES` are copies of lane 0.
///
/// The loop is compiled for the driver's own type `D` (the law inlined into it: for the
/// Santos–Cunha and Hua laws; any other driver flies the loop of [`run_lanes_dispatch_dyn`]),
/// for the CPU's extensions (checked at run time): AVX2 for four lanes, SSE4.1 for one
/// realization (its blends shorten the selects and clamps on the scalar loop's critical path;
/// AVX2 measured slower there), else the build's baseline; and for the wind case (a flight
/// without wind flies the loop of [`Calm`]). Eight lanes, and flights with rotor faults in any
/// lane, fly the one copy of [`run_lanes_dispatch_dyn`] (AVX2 when present) for every driver:
/// four lanes are the fast width ([`preferred_lanes`]), eight measured slower even with their
/// own AVX-512 copies, faults are the off-nominal case, and each copy of the loop costs the
/// build minutes on two cores. Only the speed differs: Rust never contracts `a * b + c` into an
/// FMA, so every build carries out the same IEEE operations and gives the same bits.
pub fn run_lanes_dispatch<T: Real, D: LoopDriver<T> + ?Sized, W: WindSource<T>>(
    plant: &PlantKernel<T>,
    driver: &mut D,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState<T>,
    wind: Option<&mut W>,
    observe: &mut Observer<'_, T>,
) -> [RunReport; LANES] {
    if T::LANES == 8 || plant.any_fault() {
        // (for eight lanes the compiler leaves out the other branch)
        return run_lanes_dispatch_dyn(plant, &mut ByRef(driver), reference, cfg, x0, wind, observe);
    }
    match wind {
        Some(w) => run_lanes_for_cpu::<T, D, W, false>(plant, driver, reference, cfg, x0, Some(w), observe),
        None => run_lanes_for_cpu::<T, D, Calm, false>(plant, driver, reference, cfg, x0, None, observe),
    }
}

/// [`run_lanes_dispatch`] for a driver called through `dyn LoopDriver` (a user's controller,
/// controllers per lane, a schedule, a driver on estimates; and every driver in eight lanes or
/// with rotor faults): one copy of the loop for all of them (per lane type, CPU and wind case),
/// with the rotor faults' bookkeeping compiled in. A dynamic call per control sample, not per
/// step; each copy of the loop is minutes of compile time on two cores.
pub fn run_lanes_dispatch_dyn<T: Real, W: WindSource<T>>(
    plant: &PlantKernel<T>,
    driver: &mut dyn LoopDriver<T>,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState<T>,
    wind: Option<&mut W>,
    observe: &mut Observer<'_, T>,
) -> [RunReport; LANES] {
    match wind {
        Some(w) => run_lanes_for_cpu::<T, dyn LoopDriver<T>, W, true>(plant, driver, reference, cfg, x0, Some(w), observe),
        None => run_lanes_for_cpu::<T, dyn LoopDriver<T>, Calm, true>(plant, driver, reference, cfg, x0, None, observe),
    }
}

/// [`run_lanes_dispatch`] for one wind case (`Some` unless `W` is [`Calm`]).
fn run_lanes_for_cpu<T: Real, D: LoopDriver<T> + ?Sized, W: WindSource<T>, const FAULTS: bool>(
    plant: &PlantKernel<T>,
    driver: &mut D,
    reference: &Reference,
    cfg: &SimConfig,
    x0: AirshipState<T>,
    wind: Option<&mut W>,
    observe: &mut Observer<'_, T>,
) -> [RunReport; LANES] {
    #[cfg(target_arch = "x86_64")]
    {
        if T::LANES == 1 && std::arch::is_x86_feature_detected!("sse4.1") {
            // SAFETY: the CPU supports SSE4.1, the only feature the callee is compiled for.
            #[allow(unsafe_code)]
            return unsafe { sse41_x1::fly::<T, D, W, FAULTS>(plant, driver, reference, cfg, x0, wind, observe) };
        }
        if T::LANES > 1 && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, the only feature the callee is compiled for.
            #[allow(unsafe_code)]
            return unsafe {
                if T::LANES == 8 {
                    avx2_x8::fly::<T, D, W, FAULTS>(plant, driver, reference, cfg, x0, wind, observe)
                } else {
                    avx2_x4::fly::<T, D, W, FAULTS>(plant, driver, reference, cfg, x0, wind, observe)
                }
            };
        }
        // an old CPU: the one baseline copy for every driver
        run_lanes_one_copy_in::<T, dyn LoopDriver<T> + '_, W>(plant, &mut ByRef(driver), reference, cfg, x0, wind, observe)
    }
    #[cfg(not(target_arch = "x86_64"))]
    run_lanes_one_copy_in(plant, driver, reference, cfg, x0, wind, observe)
}

/// `run_lanes` compiled with extra target features (inlined into it, so every equation is), as
/// `fly` in a module of its own: the compiler makes a code-generation unit of each module, and
/// optimises units on parallel threads, so the copies for each lane width and CPU compile side
/// by side instead of one after the other in one unit (a build on two cores: minutes).
macro_rules! run_lanes_with_features {
    ($module:ident, $features:literal) => {
        #[cfg(target_arch = "x86_64")]
        mod $module {
            use super::*;

            #[target_feature(enable = $features)]
            pub(super) fn fly<T: Real, D: LoopDriver<T> + ?Sized, W: WindSource<T>, const FAULTS: bool>(
                plant: &PlantKernel<T>,
                driver: &mut D,
                reference: &Reference,
                cfg: &SimConfig,
                x0: AirshipState<T>,
                wind: Option<&mut W>,
                observe: &mut Observer<'_, T>,
            ) -> [RunReport; LANES] {
                run_lanes::<T, D, W, FAULTS>(plant, driver, reference, cfg, x0, wind, observe)
            }
        }
    };
}
// one realization (SSE4.1), four and eight (AVX2)
run_lanes_with_features!(sse41_x1, "sse4.1");
run_lanes_with_features!(avx2_x4, "avx2");
run_lanes_with_features!(avx2_x8, "avx2");

/// Realizations per SIMD batch by default: 4 ([`airship_math::F64x4`], AVX2 when present).
/// Eight lanes measured slower on the project's Xeon, even compiled for AVX-512
/// (docs/performance.md); they fly one copy of the loop for every driver.
pub fn preferred_lanes() -> usize {
    4
}

#[cfg(test)]
mod tests {
    use super::*;
    use airship_math::{F64x4, attitude_from_euler123};

    fn rejected_field(t_final_s: f64, control_period_s: f64, substeps: usize, output_interval_s: f64) -> Option<&'static str> {
        match SimConfig::try_new(t_final_s, control_period_s, substeps, output_interval_s) {
            Ok(_) => None,
            Err(SimError::OutOfRange { field, .. }) => Some(field),
        }
    }

    #[test]
    fn timing_counts_steps_and_samples_and_bounds_the_run() {
        let paper = SimConfig::paper();
        assert_eq!((paper.n_steps(), paper.n_samples(), paper.dt_s()), (60_000, 6_001, 0.001));
        let sub = SimConfig::try_new(2.0, 0.01, 4, 0.5).unwrap();
        assert_eq!((sub.n_steps(), sub.n_samples(), sub.sample_time_s(3)), (800, 5, 1.5));
        // the largest run allowed, counted without overflow
        let longest = SimConfig::try_new(1e6, 0.01, 100, 1.0).unwrap();
        assert_eq!((longest.n_steps(), longest.n_samples()), (MAX_STEPS, MAX_OUTPUT_INTERVALS + 1));
        // one output interval too many: 1e7 s at 0.01 s would hold 1e9 samples (376 GB)
        assert_eq!(rejected_field(1e7, 0.001, 1, 0.01), Some("t_final_s"));
        assert_eq!(rejected_field(1_000_001.0, 0.01, 1, 1.0), Some("t_final_s"));
        // one substep too many (1.01e10 steps), and a step so small that the count overflows usize
        assert_eq!(rejected_field(1e6, 0.01, 101, 1.0), Some("t_final_s"));
        assert_eq!(rejected_field(60.0, 1e-300, 1, 0.01), Some("output_interval_s"));
        assert_eq!(rejected_field(60.0, 1e-13, 1_000_000, 1e-3), Some("t_final_s"));
        // not multiples, not positive, not finite
        assert_eq!(rejected_field(60.0, 0.001, 1, 0.0105), Some("output_interval_s"));
        assert_eq!(rejected_field(60.005, 0.001, 1, 0.01), Some("t_final_s"));
        assert_eq!(rejected_field(f64::NAN, 0.001, 1, 0.01), Some("t_final_s"));
        assert_eq!(rejected_field(60.0, 0.0, 1, 0.01), Some("control_period_s"));
        assert_eq!(rejected_field(60.0, 0.001, 0, 0.01), Some("substeps"));
    }

    fn exact(x: &AirshipState) -> Option<DivergenceReason> {
        divergence_of(x.is_finite(), &x.attitude, &x.position_g, &x.angular_velocity_b)
    }

    /// A flying state: tilted, moving, rotors spinning.
    fn flying() -> AirshipState {
        let mut x = AirshipState::at_rest(Vec3::new(4.0, -2.0, 7.5), airship_plant::RotorVector::repeat(310.0));
        x.attitude = attitude_from_euler123(0.3, -1.2, 2.9);
        x.velocity_g = Vec3::new(0.4, -0.1, 1.3);
        x.angular_velocity_b = Vec3::new(0.02, -0.5, 0.1);
        x
    }

    /// Each way out of the envelope, one component at a time, and the near misses on both
    /// sides of every bound: (state, whether the exact test must find it diverged).
    fn cases() -> Vec<(AirshipState, bool)> {
        let mut v = vec![(flying(), false)];
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for c in 0..24 {
                let mut x = flying();
                match c {
                    0..3 => x.position_g[c] = bad,
                    3..6 => x.velocity_g[c - 3] = bad,
                    6..15 => x.attitude[c - 6] = bad,
                    15..18 => x.angular_velocity_b[c - 15] = bad,
                    _ => x.rotor_speeds_rad_s[c - 18] = bad,
                }
                v.push((x, true));
            }
        }
        for (i, s) in [(0, 1.0), (1, -1.0), (2, 1.0)] {
            let mut x = flying();
            x.position_g[i] = s * DIVERGED_POSITION_M * (1.0 + 1e-12);
            v.push((x, true));
            x.position_g[i] = s * DIVERGED_POSITION_M;
            v.push((x, false));
            let mut x = flying();
            x.angular_velocity_b[i] = s * DIVERGED_RATE_RAD_S * (1.0 + 1e-12);
            v.push((x, true));
            x.angular_velocity_b[i] = s * DIVERGED_RATE_RAD_S;
            v.push((x, false));
        }
        // D scaled by (1 + e): D^T D - I is 2e on the diagonal; off SO(3) beyond 1e-6 only
        for (e, off) in [(1e-3, true), (0.6e-6, true), (0.45e-6, false), (0.2e-6, false), (1e-9, false)] {
            let mut x = flying();
            x.attitude *= 1.0 + e;
            v.push((x, off));
        }
        v
    }

    /// The lanes' quick test never passes a lane the exact test would stop (so the exact test,
    /// run on every other live lane, decides every outcome), and it does pass a healthy flight.
    #[test]
    fn a_lane_surely_inside_passes_the_exact_test() {
        let cases = cases();
        let mut passed = 0;
        for (x, diverged) in &cases {
            assert_eq!(exact(x).is_some(), *diverged, "{x:?}");
            let quick = surely_inside(x) == 1;
            assert!(!(quick && *diverged), "the quick test passed a diverged state: {x:?}");
            passed += quick as usize;
        }
        assert!(surely_inside(&flying()) == 1, "a flying state is surely inside");
        // every lane arrangement of four cases gives each lane the scalar answer
        for w in cases.windows(4) {
            let states: Vec<AirshipState> = w.iter().map(|(x, _)| *x).collect();
            let lanes = AirshipState::<F64x4>::try_gather(&states).unwrap();
            let mask = surely_inside(&lanes);
            for (l, x) in states.iter().enumerate() {
                assert_eq!((mask >> l) & 1, surely_inside(x), "lane {l} of {states:?}");
            }
        }
        // the near misses inside the envelope pass it (a deviation of 0.9e-6 is left to the exact test)
        assert_eq!(passed, 1 + 6 + 2, "{passed} of {} cases passed", cases.len());
    }
}
