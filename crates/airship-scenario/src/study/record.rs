//! What a study records: the per-time variables ([`StatVar`]), each realization's inputs,
//! status and scalar summary, the per-controller and whole results, and the tally that turns a
//! flight's samples into a record and a summary.

#[cfg(feature = "fly")]
use airship_plant::Atmosphere;
use airship_sim::{DivergenceReason, RunOutcome};
#[cfg(feature = "fly")]
use airship_sim::{FlightMetrics, MetricContext, RunReport, Sample};
use airship_uq::TimeSeriesStats;
#[cfg(feature = "fly")]
use airship_uq::convergence::trapezoid;
use serde::Serialize;

/// The per-time variables of `stats.csv`, in order (docs/model.md, "Timing, holds and output files"): each
/// name ends in its unit: ground-frame position m, Euler 1-2-3 angles and errors rad, thrust N,
/// body-frame torque N m, lift N. A realization's record holds them at `t * StatVar::COUNT + v`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StatVar {
    /// Position x in G, m.
    X,
    /// Position y in G, m.
    Y,
    /// Position z in G, m.
    Z,
    /// Euler 1-2-3 roll of D, rad.
    Roll,
    /// Euler 1-2-3 pitch of D, rad.
    Pitch,
    /// Euler 1-2-3 yaw of D, rad.
    Yaw,
    /// Roll of the attitude error `D Dbar^T`, rad.
    RollErr,
    /// Pitch of the attitude error, rad.
    PitchErr,
    /// Yaw of the attitude error, rad.
    YawErr,
    /// Thrust command, N.
    ThrustCmd,
    /// Torque command about body x, N m.
    TorqueCmdX,
    /// Torque command about body y, N m.
    TorqueCmdY,
    /// Torque command about body z, N m.
    TorqueCmdZ,
    /// Buoyancy, N.
    Lift,
}

impl StatVar {
    /// Every variable, in record order.
    pub const ALL: [StatVar; 14] = [
        StatVar::X,
        StatVar::Y,
        StatVar::Z,
        StatVar::Roll,
        StatVar::Pitch,
        StatVar::Yaw,
        StatVar::RollErr,
        StatVar::PitchErr,
        StatVar::YawErr,
        StatVar::ThrustCmd,
        StatVar::TorqueCmdX,
        StatVar::TorqueCmdY,
        StatVar::TorqueCmdZ,
        StatVar::Lift,
    ];
    /// The number of variables.
    pub const COUNT: usize = Self::ALL.len();
    /// The position of each ground axis x, y, z.
    pub const POSITION: [StatVar; 3] = [StatVar::X, StatVar::Y, StatVar::Z];
    /// The attitude error about each axis (roll, pitch, yaw).
    pub const ATTITUDE_ERROR: [StatVar; 3] = [StatVar::RollErr, StatVar::PitchErr, StatVar::YawErr];
    /// The torque command about each body axis.
    pub const TORQUE_CMD: [StatVar; 3] = [StatVar::TorqueCmdX, StatVar::TorqueCmdY, StatVar::TorqueCmdZ];

    /// Its place in a record (and its column block in `stats.csv`).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Its name in `stats.csv` (with its unit).
    pub const fn name(self) -> &'static str {
        match self {
            StatVar::X => "x_m",
            StatVar::Y => "y_m",
            StatVar::Z => "z_m",
            StatVar::Roll => "roll_rad",
            StatVar::Pitch => "pitch_rad",
            StatVar::Yaw => "yaw_rad",
            StatVar::RollErr => "roll_err_rad",
            StatVar::PitchErr => "pitch_err_rad",
            StatVar::YawErr => "yaw_err_rad",
            StatVar::ThrustCmd => "thrust_cmd_n",
            StatVar::TorqueCmdX => "torque_cmd_x_nm",
            StatVar::TorqueCmdY => "torque_cmd_y_nm",
            StatVar::TorqueCmdZ => "torque_cmd_z_nm",
            StatVar::Lift => "lift_n",
        }
    }
}

/// What became of a realization (written in `samples.csv` and `summary.json` as its text).
#[derive(Clone, Debug, PartialEq)]
pub enum RealizationStatus {
    /// Flew the whole horizon; its record entered the statistics (`ok`).
    Ok,
    /// Diverged; left out of the statistics (`diverged at t = T s: REASON`).
    Diverged {
        /// Time of detection, s.
        t_s: f64,
        /// What was detected.
        reason: DivergenceReason,
    },
    /// Flew, but its record held a non-finite or out-of-range value; left out of the statistics.
    Rejected,
    /// Its plant or its wind could not be built from its inputs (the message says why); not flown.
    InputsRefused(String),
}

impl std::fmt::Display for RealizationStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RealizationStatus::Ok => write!(f, "ok"),
            RealizationStatus::Diverged { t_s, reason } => RunOutcome::Diverged { t_s: *t_s, reason: *reason }.fmt(f),
            RealizationStatus::Rejected => write!(f, "rejected: non-finite or out-of-range output"),
            RealizationStatus::InputsRefused(why) => write!(f, "rejected: {why}"),
        }
    }
}

impl Serialize for RealizationStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// One realization's inputs: the values of the study's input table (the uncertain inputs in
/// design order, or the columns of a `--samples-from` row), in its order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RealizationInput {
    /// Index in the study.
    pub index: usize,
    /// The values, one per input of the table.
    pub values: Vec<f64>,
}

/// One requirement on one realization: the metric's value and the margin (>= 0: met).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RequirementValue {
    /// The metric's value, in its unit (NaN if not flown or not defined).
    pub value: f64,
    /// The signed distance to the threshold (-inf for a diverged flight, NaN if not flown).
    pub margin: f64,
}

impl RequirementValue {
    /// True if met (margin >= 0).
    pub fn met(&self) -> bool {
        self.margin >= 0.0
    }
}

/// One realization's scalar outcome for one controller (a row of `samples.csv`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RealizationSummary {
    /// Index in the study.
    pub index: usize,
    /// Ambient temperature, K.
    pub temperature_k: f64,
    /// Ambient pressure, Pa.
    pub pressure_pa: f64,
    /// Realized air density, kg/m^3.
    pub rho_air_kg_m3: f64,
    /// Realized helium density, kg/m^3.
    pub rho_he_kg_m3: f64,
    /// Mean wind speed, m/s.
    pub wind_speed_m_s: f64,
    /// Mean wind direction, deg.
    pub wind_direction_deg: f64,
    /// Whether the realization entered the statistics, and if not, why.
    pub status: RealizationStatus,
    /// Final position x, y, z in G, m.
    pub final_position_m: [f64; 3],
    /// `int_0^tf |r(t)|^2 dt` (trapezoid on the output grid), m^2 s (eq. 61).
    pub int_position_sq_m2_s: f64,
    /// `int_0^tf |alpha(t)|^2 dt`, alpha the Euler 1-2-3 angles of D, rad^2 s (eq. 62).
    pub int_attitude_sq_rad2_s: f64,
    /// RMS over time of `|rbar - r|`, m.
    pub rms_tracking_error_m: f64,
    /// Largest `|rbar - r|`, m.
    pub max_tracking_error_m: f64,
    /// Largest inclination of z_B from the vertical, deg.
    pub max_inclination_deg: f64,
    /// Largest thrust command, N.
    pub max_thrust_cmd_n: f64,
    /// Largest `|rbar - r|` over the last quarter of the flight (the final hold), m.
    pub max_error_last_quarter_m: f64,
    /// Fractions of the applied control samples with some force axis, some torque axis, or
    /// some rotor command clamped (a sample counts once per channel however many axes clamp).
    pub saturation_fraction: [f64; 3],
    /// The drawn values of the scenario's `uq.uncertain` inputs, in order.
    pub inputs: Vec<f64>,
    /// Each requirement of the scenario, in order.
    pub requirements: Vec<RequirementValue>,
}

impl RealizationSummary {
    /// True if included in the statistics.
    pub fn ok(&self) -> bool {
        self.status == RealizationStatus::Ok
    }

    /// The columns of [`RealizationSummary::conditions`] (in `samples.csv`, before `status`).
    pub const CONDITION_COLUMNS: [&'static str; 4] = ["temperature_K", "pressure_Pa", "rho_air_kg_m3", "rho_he_kg_m3"];

    /// The realized atmosphere: temperature, pressure, air and helium densities.
    pub fn conditions(&self) -> [f64; 4] {
        [self.temperature_k, self.pressure_pa, self.rho_air_kg_m3, self.rho_he_kg_m3]
    }

    /// The columns of [`RealizationSummary::metrics`] (in `samples.csv`, after `status`).
    pub const METRIC_COLUMNS: [&'static str; 15] = [
        "final_x_m",
        "final_y_m",
        "final_z_m",
        "wind_speed_m_s",
        "wind_direction_deg",
        "int_position_sq_m2_s",
        "int_attitude_sq_rad2_s",
        "rms_tracking_error_m",
        "max_tracking_error_m",
        "max_error_last_quarter_m",
        "max_inclination_deg",
        "max_thrust_cmd_n",
        "force_saturation_fraction",
        "torque_saturation_fraction",
        "rotor_saturation_fraction",
    ];

    /// The wind and the flight's whole-run metrics, in the order of [`RealizationSummary::METRIC_COLUMNS`].
    pub fn metrics(&self) -> [f64; 15] {
        [
            self.final_position_m[0],
            self.final_position_m[1],
            self.final_position_m[2],
            self.wind_speed_m_s,
            self.wind_direction_deg,
            self.int_position_sq_m2_s,
            self.int_attitude_sq_rad2_s,
            self.rms_tracking_error_m,
            self.max_tracking_error_m,
            self.max_error_last_quarter_m,
            self.max_inclination_deg,
            self.max_thrust_cmd_n,
            self.saturation_fraction[0],
            self.saturation_fraction[1],
            self.saturation_fraction[2],
        ]
    }
}

/// Per-controller results.
#[derive(Clone, Debug)]
pub struct ControllerResult {
    /// Controller name (e.g. `santos_cunha`, or `santos_cunha#2` for a second one).
    pub name: String,
    /// Per-time statistics over the successful realizations.
    pub stats: TimeSeriesStats,
    /// One summary per realization, in index order.
    pub summaries: Vec<RealizationSummary>,
}

/// The study's outcome.
#[derive(Clone, Debug)]
pub struct StudyResult {
    /// Output times, s.
    pub times: Vec<f64>,
    /// Primary controller first, then `uq.compare` in order.
    pub controllers: Vec<ControllerResult>,
    /// Design used (`mc`, `lhs`, `sobol`, or `file`).
    pub sampler: String,
    /// Independent replicates of the design over `n_total` realizations (contiguous blocks,
    /// [`airship_uq::Replicates`]): `uq.replicates` for `lhs` and `sobol`, 1 for `mc` and `file`.
    pub replicates: usize,
    /// Seed.
    pub seed: u64,
    /// First realization index covered.
    pub start: usize,
    /// Realizations run from `start` (fewer than requested if interrupted): indices `start..start + completed`.
    pub completed: usize,
    /// Realizations requested in this run.
    pub requested: usize,
    /// Realizations in the whole study (all shards).
    pub n_total: usize,
}

impl StudyResult {
    /// Appends the realizations of `other`, which must start where `self` ends and come
    /// from the same study; statistics merge exactly (see `airship_uq::stats`).
    pub fn append(&mut self, other: StudyResult) -> Result<(), String> {
        if other.start != self.start + self.completed {
            return Err(format!(
                "realizations {}..{} do not continue {}..{}",
                other.start,
                other.start + other.completed,
                self.start,
                self.start + self.completed
            ));
        }
        if other.controllers.len() != self.controllers.len() || other.times.len() != self.times.len() {
            return Err("results of different studies".into());
        }
        for (a, b) in self.controllers.iter_mut().zip(other.controllers) {
            a.stats.merge(b.stats).map_err(|e| e.to_string())?;
            a.summaries.extend(b.summaries);
        }
        self.completed += other.completed;
        self.requested += other.requested;
        Ok(())
    }
}

#[cfg(feature = "fly")]
impl RealizationSummary {
    /// The inputs of a realization in its world (or, when that could not be built, the
    /// scenario's conditions), outcome fields not yet known (NaN), status `ok`.
    pub(crate) fn base(index: usize, atmosphere: Atmosphere, wind: (f64, f64), inputs: Vec<f64>, n_requirements: usize) -> Self {
        RealizationSummary {
            index,
            temperature_k: atmosphere.temperature_k,
            pressure_pa: atmosphere.pressure_pa,
            rho_air_kg_m3: atmosphere.rho_air_kg_m3(),
            rho_he_kg_m3: atmosphere.rho_helium_kg_m3(),
            wind_speed_m_s: wind.0,
            wind_direction_deg: wind.1,
            status: RealizationStatus::Ok,
            final_position_m: [f64::NAN; 3],
            int_position_sq_m2_s: f64::NAN,
            int_attitude_sq_rad2_s: f64::NAN,
            rms_tracking_error_m: f64::NAN,
            max_tracking_error_m: f64::NAN,
            max_inclination_deg: f64::NAN,
            max_thrust_cmd_n: f64::NAN,
            max_error_last_quarter_m: f64::NAN,
            saturation_fraction: [f64::NAN; 3],
            inputs,
            requirements: vec![RequirementValue { value: f64::NAN, margin: f64::NAN }; n_requirements],
        }
    }
}

/// What a realization's flight is judged by: its timing, reference, requirements and true rotor
/// drag coefficient.
#[cfg(feature = "fly")]
pub(crate) struct Judge<'a> {
    pub(crate) cfg: &'a airship_sim::SimConfig,
    pub(crate) reference: &'a airship_sim::Reference,
    pub(crate) requirements: &'a [airship_sim::Requirement],
    pub(crate) torque_coeff: [f64; 6],
}

/// What one realization's samples add up to: the statistics record (the [`StatVar`]s at each
/// output time) and the flight's running metrics.
#[cfg(feature = "fly")]
pub(crate) struct Tally {
    record: Vec<f64>,
    metrics: FlightMetrics,
}

#[cfg(feature = "fly")]
impl Tally {
    pub(crate) fn new(cfg: &airship_sim::SimConfig) -> Self {
        Tally { record: Vec::with_capacity(cfg.n_samples() * StatVar::COUNT), metrics: FlightMetrics::new(cfg) }
    }

    pub(crate) fn observe(&mut self, s: &Sample) {
        let c = s.control.expect("controller");
        let a = s.attitude.as_vector();
        self.record.extend_from_slice(&[
            s.position_g.x,
            s.position_g.y,
            s.position_g.z,
            a.x,
            a.y,
            a.z,
            c.attitude_error_rad.x,
            c.attitude_error_rad.y,
            c.attitude_error_rad.z,
            c.thrust_n,
            c.torque_b_nm.x,
            c.torque_b_nm.y,
            c.torque_b_nm.z,
            s.lift_n,
        ]);
        self.metrics.observe(s);
    }

    pub(crate) fn finish(self, rep: &RunReport, base: RealizationSummary, judge: &Judge) -> (RealizationSummary, Vec<f64>) {
        let cfg = judge.cfg;
        let status = match rep.outcome {
            RunOutcome::Completed => RealizationStatus::Ok,
            RunOutcome::Diverged { t_s, reason } => RealizationStatus::Diverged { t_s, reason },
        };
        let h = cfg.output_interval_s();
        let m = &self.metrics;
        let last = m.final_position_g();
        let summary = RealizationSummary {
            status,
            final_position_m: [last.x, last.y, last.z],
            int_position_sq_m2_s: trapezoid(m.position_sq_m2().iter().copied(), h),
            int_attitude_sq_rad2_s: trapezoid(m.attitude_sq_rad2().iter().copied(), h),
            rms_tracking_error_m: m.rms_tracking_error_m(),
            max_tracking_error_m: m.max_tracking_error_m(),
            max_inclination_deg: m.max_inclination_deg(),
            max_thrust_cmd_n: m.max_thrust_cmd_n(),
            max_error_last_quarter_m: m.max_error_last_quarter_m(),
            saturation_fraction: rep.saturation_counts.channel_fractions(rep.control_samples),
            requirements: {
                let ctx = MetricContext { report: rep, cfg, reference: judge.reference, torque_coeff_nm_per_rad2_s2: judge.torque_coeff };
                m.evaluate(judge.requirements, &ctx).into_iter().map(|r| RequirementValue { value: r.value, margin: r.margin }).collect()
            },
            ..base
        };
        (summary, self.record)
    }
}
