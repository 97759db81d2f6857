//! The Monte Carlo study of a scenario (Santos–Cunha sec. 5): realize the uncertain
//! ambient conditions, fly every controller on each realization (common random
//! numbers), fold per-time statistics as the realizations complete, keep one scalar
//! summary per realization.
//!
//! The plant of realization `i` uses the realized densities (helium mass, lift,
//! restoring torque, added mass); every controller keeps its nominal model.

use crate::spec::UncertainInput;
use crate::{ScenarioError, ValidatedScenario};
use airship_math::{F64x4, F64x8, MAX_LANES, Real};
use airship_plant::Atmosphere;
use airship_plant::{AirshipModel, AirshipState, PlantKernel};
use airship_sim::wind::{WindField, WindSpec};
use airship_sim::{DivergenceReason, Driver, FlightMetrics, LaneDriver, LaneWinds, RunOutcome, RunReport, Sample, run_in_wind};
use airship_uq::convergence::trapezoid;
use airship_uq::{Design, QuantileMode, SamplerKind, TimeSeriesStats, run_chunked};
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

/// One realization's inputs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RealizationInput {
    /// Index in the study.
    pub index: usize,
    /// Ambient temperature, K.
    pub temperature_k: f64,
    /// Ambient pressure, Pa.
    pub pressure_pa: f64,
    /// Mean wind speed, m/s (the scenario's if not uncertain; 0 without wind).
    pub wind_speed_m_s: f64,
    /// Mean wind direction, deg.
    pub wind_direction_deg: f64,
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
    pub rho_air: f64,
    /// Realized helium density, kg/m^3.
    pub rho_he: f64,
    /// Mean wind speed, m/s.
    pub wind_speed_m_s: f64,
    /// Mean wind direction, deg.
    pub wind_direction_deg: f64,
    /// Whether the realization entered the statistics, and if not, why.
    pub status: RealizationStatus,
    /// Final position x, y, z in G, m.
    pub final_position_m: [f64; 3],
    /// `int_0^tf |r(t)|^2 dt` (trapezoid on the output grid), m^2 s (eq. 61).
    pub int_position_sq: f64,
    /// `int_0^tf |alpha(t)|^2 dt`, alpha the Euler 1-2-3 angles of D, rad^2 s (eq. 62).
    pub int_attitude_sq: f64,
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
}

impl RealizationSummary {
    /// True if included in the statistics.
    pub fn ok(&self) -> bool {
        self.status == RealizationStatus::Ok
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

/// Realizations `[floor(i n / k), floor((i+1) n / k))` of block `i` of `k`: contiguous,
/// tiling `[0, n)`; with `n` and `k` powers of two (as the Sobol' sampler wants) every block
/// is a power-of-two-aligned run.
pub fn block_range(i: usize, k: usize, n: usize) -> std::ops::Range<usize> {
    let edge = |j: usize| ((j as u128 * n as u128) / k as u128) as usize;
    edge(i)..edge(i + 1)
}

/// One realization given by hand: `(temperature_k, pressure_pa, Some((wind speed m/s, wind direction deg)))`.
pub type SampleRow = (f64, f64, Option<(f64, f64)>);

/// Parses realizations (the `--samples-from` file, named `file` in errors) from CSV with columns
/// `temperature_K` and `pressure_Pa` (and, if both present, `wind_speed_m_s` and
/// `wind_direction_deg`); other columns are ignored, a column named twice is refused, every value
/// must be a finite number (temperature and pressure > 0), and at least one row is needed. A
/// `samples.csv` of any version of this tool qualifies.
pub fn parse_samples_csv(file: &str, bytes: &[u8]) -> Result<Vec<SampleRow>, String> {
    let mut rdr = csv::Reader::from_reader(bytes);
    let headers = rdr.headers().map_err(|e| format!("{file}: {e}"))?.clone();
    for (i, h) in headers.iter().enumerate() {
        if let Some(j) = headers.iter().take(i).position(|g| g.trim() == h.trim()) {
            return Err(format!(
                "{file}: column '{}' appears twice (columns {} and {}): each column must be named once",
                h.trim(),
                j + 1,
                i + 1
            ));
        }
    }
    let find = |name: &str| headers.iter().position(|h| h.trim() == name);
    let col =
        |name: &str| find(name).ok_or_else(|| format!("{file}: no column '{name}' (the header must name temperature_K and pressure_Pa)"));
    let (ti, pi) = (col("temperature_K")?, col("pressure_Pa")?);
    let wind = find("wind_speed_m_s").zip(find("wind_direction_deg"));
    let mut out = Vec::new();
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| format!("{file}: {e}"))?;
        let line = row + 2;
        let get = |i: usize, name: &str, positive: bool| -> Result<f64, String> {
            let txt = rec.get(i).unwrap_or("").trim();
            let v: f64 = txt.parse().map_err(|_| format!("{file}:{line}: {name} = '{txt}' is not a number"))?;
            if !(v.is_finite() && (!positive || v > 0.0)) {
                return Err(format!("{file}:{line}: {name} = {v}: out of range: a finite number{}", if positive { " > 0" } else { "" }));
            }
            Ok(v)
        };
        let w = match wind {
            Some((si, di)) => Some((get(si, "wind_speed_m_s", false)?, get(di, "wind_direction_deg", false)?)),
            None => None,
        };
        out.push((get(ti, "temperature_K", true)?, get(pi, "pressure_Pa", true)?, w));
    }
    if out.is_empty() {
        return Err(format!("{file}: no rows: at least one realization is needed"));
    }
    Ok(out)
}

/// The user's choice of quantile method (`--quantiles`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuantileChoice {
    /// Keep every value: exact order statistics, whatever the memory.
    Exact,
    /// The index-aligned sketch per cell (bounded memory; rank error in `airship_uq::sketch`).
    Sketch,
}

/// How to run a study (command-line overrides of the scenario's `uq` block).
#[derive(Clone, Debug, Default)]
pub struct StudyOptions {
    /// Number of realizations (overrides `uq.samples`).
    pub samples: Option<usize>,
    /// Seed (overrides `uq.seed`).
    pub seed: Option<u64>,
    /// Sampler (overrides `uq.sampler`).
    pub sampler: Option<SamplerKind>,
    /// Worker threads (default: all cores).
    pub threads: usize,
    /// Run exactly these realizations, in order, instead of sampling: `(temperature_k, pressure_pa,
    /// wind speed and direction if given)`.
    pub samples_from: Option<Vec<SampleRow>>,
    /// Realizations per SIMD batch, 1..=8 (default [`airship_sim::preferred_lanes`]). Results
    /// do not depend on it; 1 flies every realization on its own (the scalar path).
    pub lanes: Option<usize>,
    /// How per-time quantiles are kept (default: exact within `uq.quantile_budget_mib`, else a sketch).
    pub quantiles: Option<QuantileChoice>,
    /// Test hook: these realization indices get a NaN initial velocity, so they diverge
    /// (to check that a failed realization is isolated). Not for production use.
    pub inject_faults: Vec<usize>,
}

/// Largest number of realizations of a study (2^48): far beyond what can be flown, small enough
/// that every count and index derived from it fits.
pub const MAX_SAMPLES: usize = 1 << 48;

/// Where the realizations' inputs come from.
enum InputSource {
    /// Drawn from the design and the priors; the rest from `base` (temperature K, pressure Pa,
    /// (wind speed m/s, wind direction deg)).
    Design { design: Design, priors: crate::Priors, base: (f64, f64, (f64, f64)) },
    /// Given rows; the wind, when a row has none, from `wind_nominal`.
    List { rows: Vec<SampleRow>, wind_nominal: (f64, f64) },
}

impl InputSource {
    fn len(&self) -> usize {
        match self {
            InputSource::Design { design, .. } => design.len(),
            InputSource::List { rows, .. } => rows.len(),
        }
    }
    fn input(&self, index: usize) -> RealizationInput {
        match self {
            InputSource::List { rows, wind_nominal } => {
                let (t, p, w) = rows[index];
                let (wind_speed_m_s, wind_direction_deg) = w.unwrap_or(*wind_nominal);
                RealizationInput { index, temperature_k: t, pressure_pa: p, wind_speed_m_s, wind_direction_deg }
            }
            InputSource::Design { design, priors, base } => {
                let mut u = [0.0; 4];
                let u = &mut u[..priors.len()];
                design.point(index, u);
                let (mut t, mut p, (mut ws, mut wd)) = *base;
                for ((input, prior), &ui) in priors.iter().zip(u.iter()) {
                    let x = prior.inverse_cdf(ui);
                    match input {
                        UncertainInput::TemperatureK => t = x,
                        UncertainInput::PressurePa => p = x,
                        UncertainInput::WindSpeedMS => ws = x,
                        UncertainInput::WindDirectionDeg => wd = x,
                    }
                }
                RealizationInput { index, temperature_k: t, pressure_pa: p, wind_speed_m_s: ws, wind_direction_deg: wd }
            }
        }
    }
}

/// A study ready to run: the scenario, its realization inputs, its drivers.
pub struct Study {
    scenario: ValidatedScenario,
    inputs: InputSource,
    sampler: String,
    seed: u64,
    mode: QuantileMode,
    chunk: usize,
    threads: usize,
    lanes: usize,
    faults: Vec<usize>,
}

impl Study {
    /// Prepares the study of `scenario` (which must have a `uq` block); errors name the
    /// scenario's file or the option.
    pub fn new(scenario: &ValidatedScenario, opts: &StudyOptions) -> Result<Study, ScenarioError> {
        let file = scenario.file();
        let uq = scenario.uq.as_ref().ok_or_else(|| ScenarioError::invalid(file, "uq", "null", "a uq block is needed for a study"))?;
        let priors = scenario.priors();
        let seed = opts.seed.unwrap_or(uq.seed);
        let wind_nominal = scenario.wind.as_ref().map_or((0.0, 0.0), |w| (w.mean_speed_m_s, w.direction_deg));
        let (inputs, sampler) = if let Some(list) = &opts.samples_from {
            if list.is_empty() {
                return Err(ScenarioError::invalid(file, "--samples-from", 0, "at least one realization"));
            }
            (InputSource::List { rows: list.clone(), wind_nominal }, "file".to_string())
        } else {
            let n = opts.samples.unwrap_or(uq.samples);
            if !(1..=MAX_SAMPLES).contains(&n) {
                return Err(ScenarioError::invalid(file, "--samples", n, format!("an integer in 1..={MAX_SAMPLES} (2^48)")));
            }
            let kind = opts.sampler.unwrap_or(uq.sampler);
            let design = Design::try_new(kind, seed, n, priors.len())
                .map_err(|e| ScenarioError::invalid(file, "uq.sampler", kind.name(), e.to_string()))?;
            let base = (scenario.atmosphere.temperature_k, scenario.atmosphere.pressure_pa, wind_nominal);
            (InputSource::Design { design, priors: priors.clone(), base }, kind.name().to_string())
        };
        let drivers = scenario.drivers();
        let cfg = scenario.sim_config();
        let cells = cfg.n_samples() * StatVar::COUNT;
        let mode = match opts.quantiles {
            Some(QuantileChoice::Exact) => QuantileMode::Exact,
            Some(QuantileChoice::Sketch) => QuantileMode::Sketch { k: airship_uq::stats::DEFAULT_SKETCH_K, horizon: inputs.len() as u64 },
            None => QuantileMode::for_budget(cells * drivers.len(), inputs.len(), uq.quantile_budget_mib.saturating_mul(1 << 20)),
        };
        if let Some(l) = opts.lanes.filter(|l| !(1..=MAX_LANES).contains(l)) {
            return Err(ScenarioError::invalid(file, "--lanes", l, "an integer in 1..=8"));
        }
        let threads = if opts.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { opts.threads };
        // never more workers than batches of work
        let lanes = opts.lanes.unwrap_or_else(airship_sim::preferred_lanes);
        let threads = threads.clamp(1, inputs.len().div_ceil(lanes).max(1));
        Ok(Study {
            scenario: scenario.clone(),
            inputs,
            sampler,
            seed,
            mode,
            chunk: uq.chunk,
            threads,
            lanes,
            faults: opts.inject_faults.clone(),
        })
    }

    /// Every realization's inputs, in index order (computed: O(n) memory; a run never holds
    /// them all, see [`Study::input`]).
    pub fn inputs(&self) -> Vec<RealizationInput> {
        (0..self.len()).map(|i| self.input(i)).collect()
    }
    /// Realization `i`'s inputs: a function of `(seed, i)` (or row `i` of the given list),
    /// drawn when it is flown, so a shard's memory does not grow with the study's size.
    pub fn input(&self, index: usize) -> RealizationInput {
        self.inputs.input(index)
    }
    /// Number of realizations in the whole study.
    pub fn len(&self) -> usize {
        self.inputs.len()
    }
    /// True if the study has no realizations (never: construction refuses it).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The scenario.
    pub fn scenario(&self) -> &ValidatedScenario {
        &self.scenario
    }
    /// Design name (`mc`, `lhs`, `sobol`, `file`).
    pub fn sampler(&self) -> &str {
        &self.sampler
    }
    /// Seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Controller names, primary first.
    pub fn controller_names(&self) -> Vec<String> {
        self.scenario.drivers().iter().map(|d| d.name().to_string()).collect()
    }
    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }
    /// The quantile mode chosen for the memory budget.
    pub fn quantile_mode(&self) -> QuantileMode {
        self.mode
    }

    /// Runs realizations `range` (all if `None`); `progress(done, total)` is called in
    /// index order; `stop()` is polled between batches.
    pub fn run(&self, range: Option<std::ops::Range<usize>>, progress: impl Fn(usize, usize), stop: impl Fn() -> bool) -> StudyResult {
        self.run_with_checkpoints(range, progress, stop, |_| {})
    }

    /// [`Study::run`], handing the result so far to `checkpoint` after every chunk (in index
    /// order: the realizations `start..start + completed` it holds are exactly those a run
    /// stopped there would hold), so the caller can save progress that survives a crash.
    pub fn run_with_checkpoints(
        &self,
        range: Option<std::ops::Range<usize>>,
        progress: impl Fn(usize, usize),
        stop: impl Fn() -> bool,
        mut checkpoint: impl FnMut(&StudyResult),
    ) -> StudyResult {
        let range = range.unwrap_or(0..self.len());
        let cfg = self.scenario.sim_config();
        let times: Vec<f64> = (0..cfg.n_samples()).map(|i| cfg.sample_time_s(i)).collect();
        let nv = StatVar::COUNT;
        let mut controllers: Vec<ControllerResult> = self
            .scenario
            .drivers()
            .iter()
            .map(|d| ControllerResult {
                name: d.name().to_string(),
                stats: {
                    let mut st = TimeSeriesStats::new(times.len(), nv, self.mode);
                    st.reserve(range.len());
                    st
                },
                summaries: Vec::new(),
            })
            .collect();
        let total = range.len();
        let first = range.start;
        // lends the statistics so far to `checkpoint` as a result of `done` realizations
        let hand_over = |controllers: &mut Vec<ControllerResult>, done: usize, checkpoint: &mut dyn FnMut(&StudyResult)| {
            let partial = StudyResult {
                times: times.clone(),
                controllers: std::mem::take(controllers),
                sampler: self.sampler.clone(),
                seed: self.seed,
                start: first,
                completed: done,
                requested: total,
                n_total: self.len(),
            };
            checkpoint(&partial);
            *controllers = partial.controllers;
        };
        // work items are batches of up to `lanes` consecutive realizations (flown in SIMD lanes)
        let lanes = self.lanes;
        let batch = |b: usize| first + b * lanes..(first + (b + 1) * lanes).min(range.end);
        let n_batches = total.div_ceil(lanes);
        let chunk = self.chunk.div_ceil(lanes).max(1);
        let batch_inputs = |b: usize| batch(b).map(|i| self.input(i)).collect::<Vec<_>>();
        // per chunk: the batches flown in parallel, then their records folded into each
        // controller's statistics in index order, the cells in groups on the same workers
        let end = run_chunked(
            0..n_batches,
            self.threads,
            chunk,
            |b| self.realize_batch(&batch_inputs(b)),
            |pool, batches, flown| {
                let first_index = batch(batches.start).start;
                let mut flown: Vec<Vec<(RealizationSummary, Vec<f64>)>> = flown.into_iter().flatten().collect();
                for (d, c) in controllers.iter_mut().enumerate() {
                    let records: Vec<Option<&[f64]>> =
                        flown.iter().map(|per_ctl| per_ctl[d].0.ok().then_some(per_ctl[d].1.as_slice())).collect();
                    let folded = pool.install(|| c.stats.fold(first_index as u64, &records)).expect("realizations in index order");
                    let rejected: Vec<usize> = (0..records.len()).filter(|&j| records[j].is_some() && !folded[j]).collect();
                    for j in rejected {
                        flown[j][d].0.status = RealizationStatus::Rejected;
                    }
                }
                for per_ctl in flown {
                    for (c, (s, _)) in controllers.iter_mut().zip(per_ctl) {
                        c.summaries.push(s);
                    }
                }
                let done = batch(batches.end - 1).end - first;
                progress(done, total);
                hand_over(&mut controllers, done, &mut checkpoint);
            },
            stop,
        );
        // first realization not run
        let end = if end == n_batches { range.end } else { batch(end).start };
        StudyResult {
            times,
            controllers,
            sampler: self.sampler.clone(),
            seed: self.seed,
            start: first,
            completed: end - first,
            requested: total,
            n_total: self.len(),
        }
    }

    /// Flies every controller on one realization: `(summary, record)` each, where
    /// `record[t * StatVar::COUNT + v.index()]` holds [`StatVar`] `v` at output time `t`.
    pub fn realize(&self, input: &RealizationInput) -> Vec<(RealizationSummary, Vec<f64>)> {
        self.realize_batch(std::slice::from_ref(input)).pop().expect("one realization")
    }

    /// [`Study::realize`] for several realizations, flown in SIMD lanes [`MAX_LANES`] at a time
    /// (bit-identical to one at a time, see `airship_math::lanes`): the plants in lanes, the
    /// Santos–Cunha and Hua laws in lanes, any other controller one scalar law per lane
    /// ([`airship_sim::PerLane`]). A realization whose plant cannot be built is reported, not flown.
    pub fn realize_batch(&self, inputs: &[RealizationInput]) -> Vec<Vec<(RealizationSummary, Vec<f64>)>> {
        if inputs.len() > MAX_LANES {
            return inputs.chunks(MAX_LANES).flat_map(|c| self.realize_batch(c)).collect();
        }
        if inputs.is_empty() {
            return Vec::new();
        }
        let cfg = self.scenario.sim_config();
        let reference = self.scenario.reference();
        let worlds: Vec<Result<(AirshipModel, Option<WindField>), String>> = inputs.iter().map(|i| self.world(i, &cfg)).collect();
        let mut out: Vec<Vec<(RealizationSummary, Vec<f64>)>> =
            inputs.iter().map(|_| Vec::with_capacity(self.scenario.drivers().len())).collect();
        let ok: Vec<usize> = (0..inputs.len()).filter(|&i| worlds[i].is_ok()).collect();
        let built: Vec<&(AirshipModel, Option<WindField>)> = worlds.iter().filter_map(|w| w.as_ref().ok()).collect();
        let models: Vec<&AirshipModel> = built.iter().map(|(m, _)| m).collect();
        // eight lanes for five or more realizations, four for two to four, none for one
        let kernel = match ok.len() {
            5.. => PlantKernel::<F64x8>::gather(&models).map(|k| LaneKernel::Eight(Box::new(k))),
            2..=4 => PlantKernel::<F64x4>::gather(&models).map(|k| LaneKernel::Four(Box::new(k))),
            _ => None,
        };
        for spec in self.scenario.drivers() {
            let mut tallies: Vec<Option<Tally>> = inputs.iter().map(|_| None).collect();
            let mut reports: Vec<Option<RunReport>> = inputs.iter().map(|_| None).collect();
            let x0 = |i: usize, driver: &Driver| {
                let mut x0 = self.scenario.initial_state(driver);
                if self.faults.contains(&inputs[i].index) {
                    x0.velocity_g.x = f64::NAN;
                }
                x0
            };
            let mut winds: Vec<WindField> = built.iter().filter_map(|(_, w)| w.clone()).collect();
            match &kernel {
                Some(kernel) => {
                    let driver = spec.build();
                    let x0s: Vec<AirshipState> = ok.iter().map(|&i| x0(i, &driver)).collect();
                    let make = || spec.build();
                    let flown = match kernel {
                        LaneKernel::Eight(k) => fly_in_lanes(k, make, reference, &cfg, &x0s, &mut winds),
                        LaneKernel::Four(k) => fly_in_lanes(k, make, reference, &cfg, &x0s, &mut winds),
                    };
                    for (&i, (tally, rep)) in ok.iter().zip(flown) {
                        tallies[i] = Some(tally);
                        reports[i] = Some(rep);
                    }
                }
                None => {
                    for (j, &i) in ok.iter().enumerate() {
                        let mut driver = spec.build();
                        let x = x0(i, &driver);
                        let mut tally = Tally::new(&cfg);
                        let wind = winds.get_mut(j);
                        let rep = run_in_wind(models[j], &mut driver, reference, &cfg, x, wind, |s| tally.observe(s));
                        tallies[i] = Some(tally);
                        reports[i] = Some(rep);
                    }
                }
            }
            for (i, input) in inputs.iter().enumerate() {
                let base = RealizationSummary::base(input);
                out[i].push(match (&worlds[i], tallies[i].take(), &reports[i]) {
                    (Ok(_), Some(tally), Some(rep)) => tally.finish(rep, base, &cfg),
                    (Err(e), ..) => (RealizationSummary { status: RealizationStatus::InputsRefused(e.clone()), ..base }, Vec::new()),
                    _ => unreachable!("every built plant flies"),
                });
            }
        }
        out
    }

    /// Realizations per SIMD batch (`--lanes`; default [`airship_sim::preferred_lanes`]).
    pub fn lanes(&self) -> usize {
        self.lanes
    }

    /// The true plant and wind of a realization, or why they cannot be built from its inputs.
    fn world(&self, input: &RealizationInput, cfg: &airship_sim::SimConfig) -> Result<(AirshipModel, Option<WindField>), String> {
        let atm = Atmosphere { temperature_k: input.temperature_k, pressure_pa: input.pressure_pa };
        let plant = self.scenario.plant_at(atm).map_err(|e| e.to_string())?;
        let wind = match &self.scenario.wind {
            None => None,
            Some(w) => {
                let spec = WindSpec { mean_speed_m_s: input.wind_speed_m_s, direction_deg: input.wind_direction_deg, ..w.clone() };
                Some(WindField::try_new(&spec, input.index as u64, cfg.control_period_s()).map_err(|e| format!("wind: {e}"))?)
            }
        };
        Ok((plant, wind))
    }
}

/// The plants of a lane batch.
enum LaneKernel {
    Eight(Box<PlantKernel<F64x8>>),
    Four(Box<PlantKernel<F64x4>>),
}

/// Flies the realizations `x0s` (with their plants in `kernel`'s lanes and their winds, if any)
/// in SIMD lanes, each under a driver `make` builds ([`LaneDriver`]): one tally and report per
/// realization.
fn fly_in_lanes<T: Real>(
    kernel: &PlantKernel<T>,
    make: impl FnMut() -> Driver,
    reference: &airship_sim::Reference,
    cfg: &airship_sim::SimConfig,
    x0s: &[AirshipState],
    winds: &mut [WindField],
) -> Vec<(Tally, RunReport)> {
    let mut t: Vec<Tally> = x0s.iter().map(|_| Tally::new(cfg)).collect();
    let mut driver = LaneDriver::<T>::new(make);
    let mut wind = LaneWinds::try_new(winds);
    let x0 = AirshipState::try_gather(x0s).expect("a lane batch holds 1..=MAX_LANES realizations");
    let reps = driver.fly(kernel, reference, cfg, x0, wind.as_mut(), |s, alive| {
        for (l, tally) in t.iter_mut().enumerate() {
            if alive & (1 << l) != 0 {
                tally.observe(&s.lane(l));
            }
        }
    });
    t.into_iter().zip(reps).collect()
}

impl RealizationSummary {
    /// The inputs of `input`, outcome fields not yet known (NaN), status `ok`.
    fn base(input: &RealizationInput) -> Self {
        let atm = Atmosphere { temperature_k: input.temperature_k, pressure_pa: input.pressure_pa };
        RealizationSummary {
            index: input.index,
            temperature_k: input.temperature_k,
            pressure_pa: input.pressure_pa,
            rho_air: atm.rho_air_kg_m3(),
            rho_he: atm.rho_helium_kg_m3(),
            wind_speed_m_s: input.wind_speed_m_s,
            wind_direction_deg: input.wind_direction_deg,
            status: RealizationStatus::Ok,
            final_position_m: [f64::NAN; 3],
            int_position_sq: f64::NAN,
            int_attitude_sq: f64::NAN,
            rms_tracking_error_m: f64::NAN,
            max_tracking_error_m: f64::NAN,
            max_inclination_deg: f64::NAN,
            max_thrust_cmd_n: f64::NAN,
            max_error_last_quarter_m: f64::NAN,
            saturation_fraction: [f64::NAN; 3],
        }
    }
}

/// What one realization's samples add up to: the statistics record (the [`StatVar`]s at each
/// output time) and the flight's running metrics.
struct Tally {
    record: Vec<f64>,
    metrics: FlightMetrics,
}

impl Tally {
    fn new(cfg: &airship_sim::SimConfig) -> Self {
        Tally { record: Vec::with_capacity(cfg.n_samples() * StatVar::COUNT), metrics: FlightMetrics::new(cfg) }
    }

    fn observe(&mut self, s: &Sample) {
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

    fn finish(self, rep: &RunReport, base: RealizationSummary, cfg: &airship_sim::SimConfig) -> (RealizationSummary, Vec<f64>) {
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
            int_position_sq: trapezoid(m.position_sq_m2().iter().copied(), h),
            int_attitude_sq: trapezoid(m.attitude_sq_rad2().iter().copied(), h),
            rms_tracking_error_m: m.rms_tracking_error_m(),
            max_tracking_error_m: m.max_tracking_error_m(),
            max_inclination_deg: m.max_inclination_deg(),
            max_thrust_cmd_n: m.max_thrust_cmd_n(),
            max_error_last_quarter_m: m.max_error_last_quarter_m(),
            saturation_fraction: rep.saturation_counts.channel_fractions(rep.control_samples),
            ..base
        };
        (summary, self.record)
    }
}
