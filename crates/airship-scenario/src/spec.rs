//! The scenario types (the JSON format) and their validation.

use crate::ScenarioError;
use crate::validated::{BuiltDriver, Priors, ValidatedDriver, ValidatedScenario};
use airship_control::hua_airship::{HuaAirship, HuaAirshipConfig};
use airship_control::{ControlError, SantosCunha, SantosCunhaGains};
use airship_math::Vec3;
use airship_plant::{AirshipParams, Atmosphere, PlantError};
use airship_sim::Requirement;
use airship_sim::SensorSpec;
use airship_sim::wind::WindSpec;
use airship_sim::{Reference, RotorSchedule, RotorStep, SimConfig, SimError, Waypoint, WaypointPath, nominal_model};
use airship_uq::{GaussianCopula, JointPrior, Knowledge, Prior, SamplerKind};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

fn nominal_atmosphere() -> Atmosphere {
    Atmosphere::NOMINAL
}
fn default_substeps() -> usize {
    1
}
fn default_output_interval() -> f64 {
    0.01
}
fn default_quantile_budget() -> usize {
    512
}
fn default_chunk() -> usize {
    64
}
/// Replicates of a randomized design: 16 (L'Ecuyer & Lemieux's usual choice: a t-interval with
/// 15 degrees of freedom is within 9% of the normal one).
pub const DEFAULT_REPLICATES: usize = 16;
/// Most replicates a design may be split into.
pub const MAX_REPLICATES: usize = 4096;
/// Most characters of a requirement's name.
pub const MAX_NAME_CHARS: usize = 64;

/// Whether `name` can name a requirement (or a sensitivity group): 1..=[`MAX_NAME_CHARS`]
/// characters, each a letter or a digit (of any script) or one of `_ - .`. The name becomes part of output file names
/// (`fig_requirement_NAME.svg`) and CSV column names, so no separator, space, quote or control
/// character; with names unique ignoring case, no two requirements share a file, on a
/// case-insensitive file system too.
pub fn is_safe_name(name: &str) -> bool {
    (1..=MAX_NAME_CHARS).contains(&name.chars().count()) && name.chars().all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// [`is_safe_name`]'s rule in words, for the messages that refuse a name.
pub fn safe_name_rule() -> String {
    format!("1..={MAX_NAME_CHARS} letters, digits, '_', '-' or '.'")
}

/// Most controllers in `uq.compare`: each is flown on every realization and keeps its own
/// per-time statistics and outputs (about 20 MB of memory and 10 MB of files each at the
/// paper's timing), so a long list is a sweep, which is `airship tune`'s job.
pub const MAX_COMPARED: usize = 16;
fn default_replicates() -> usize {
    DEFAULT_REPLICATES
}

/// A scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The JSON Schema an editor checks the file against (e.g. `../schemas/scenario.schema.json`);
    /// accepted and ignored: not part of the scenario (nor of its hash).
    #[serde(rename = "$schema", default, skip_serializing)]
    pub schema: Option<String>,
    /// Short identifier, used in reports.
    pub name: String,
    /// One or two sentences for humans.
    #[serde(default)]
    pub description: String,
    /// The true vehicle (default: Table 1 of Santos & Cunha 2019).
    #[serde(default)]
    pub plant: AirshipParams,
    /// True ambient conditions of a single run (default: 20 degC, 101 325 Pa).
    #[serde(default = "nominal_atmosphere")]
    pub atmosphere: Atmosphere,
    /// Conditions the controller believes in (its nominal model; default: 20 degC, 101 325 Pa).
    #[serde(default = "nominal_atmosphere")]
    pub nominal_atmosphere: Atmosphere,
    /// What drives the rotors.
    pub driver: DriverSpec,
    /// The reference trajectory (required with a controller).
    #[serde(default)]
    pub reference: Option<ReferenceSpec>,
    /// Timing.
    pub simulation: SimulationSpec,
    /// Wind (none: the papers' still air).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<WindSpec>,
    /// The uncertainty study (for `airship uq`).
    #[serde(default)]
    pub uq: Option<UqSpec>,
    /// What every flight must meet (default: the physical requirements, see
    /// `airship_sim::Requirement::defaults`); a verdict per flight, a probability per study.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub requirements: Vec<Requirement>,
    /// Rotor faults of the true vehicle during the flight (none: every rotor works throughout).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultSpec>,
    /// What the controllers measure and the estimator they fly on (none: the true state, as in
    /// both papers). docs/sensing.md.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensors: Option<SensorSpec>,
    /// Gains (or any fields) to tune for the whole envelope (for `airship tune`; docs/tuning.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tune: Option<crate::tune::TuneSpec>,
}

/// What happens to a faulty rotor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FaultType {
    /// Its speed command goes to zero: the rotor spins down with its time constant.
    Off,
    /// It keeps the speed it had at the fault, whatever is commanded.
    Stuck,
    /// Its thrust and drag torque are scaled by `effectiveness`.
    LossOfEffectiveness,
}

/// One rotor fault (`faults[]`): the plant is the truth; the controller learns of it after
/// `detection_delay_s`, or never (`detected: false`). docs/faults.md.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// The rotor, 1..=6 (one fault per rotor).
    pub rotor: usize,
    /// When it happens, s (>= 0; it takes effect at the first control instant at or after it).
    pub at_s: f64,
    /// `off`, `stuck` or `loss_of_effectiveness`.
    #[serde(rename = "type")]
    pub kind: FaultType,
    /// For `loss_of_effectiveness` (and only then): the fraction of thrust and torque left, in [0, 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effectiveness: Option<f64>,
    /// Whether the controller is told of the fault (default true).
    #[serde(default = "default_true")]
    pub detected: bool,
    /// Seconds from the fault to the controller's knowing of it (default 0.2; >= 0).
    #[serde(default = "default_detection_delay")]
    pub detection_delay_s: f64,
}

fn default_true() -> bool {
    true
}
/// Detection delay of a rotor fault by default, s.
pub const DEFAULT_DETECTION_DELAY_S: f64 = 0.2;
fn default_detection_delay() -> f64 {
    DEFAULT_DETECTION_DELAY_S
}

impl Scenario {
    /// The plant's fault schedule (`faults`, already validated).
    pub fn rotor_faults(&self) -> airship_plant::RotorFaults {
        let mut out = airship_plant::RotorFaults::none();
        for f in &self.faults {
            let kind = match f.kind {
                FaultType::Off => airship_plant::FaultKind::Off,
                FaultType::Stuck => airship_plant::FaultKind::Stuck,
                FaultType::LossOfEffectiveness => {
                    airship_plant::FaultKind::LossOfEffectiveness { effectiveness: f.effectiveness.unwrap_or(1.0) }
                }
            };
            if let Some(slot) = out.rotors.get_mut(f.rotor.wrapping_sub(1)) {
                *slot =
                    Some(airship_plant::RotorFault { at_s: f.at_s, kind, detection_delay_s: f.detected.then_some(f.detection_delay_s) });
            }
        }
        out
    }
}

/// Checks `faults[]`: rotors 1..=6 once each, finite times >= 0, an effectiveness in [0, 1)
/// exactly for a loss of effectiveness, a finite delay >= 0.
pub(crate) fn validate_faults(file: &str, faults: &[FaultSpec]) -> Result<(), ScenarioError> {
    for (i, f) in faults.iter().enumerate() {
        let at = |k: &str| format!("faults[{i}].{k}");
        if !(1..=6).contains(&f.rotor) {
            return Err(ScenarioError::invalid(file, at("rotor"), f.rotor, "an integer in 1..=6"));
        }
        if faults[..i].iter().any(|g| g.rotor == f.rotor) {
            return Err(ScenarioError::invalid(file, at("rotor"), f.rotor, "each rotor at most once in faults"));
        }
        if !(f.at_s.is_finite() && f.at_s >= 0.0) {
            return Err(ScenarioError::invalid(file, at("at_s"), f.at_s, "a finite number >= 0"));
        }
        match (f.kind, f.effectiveness) {
            (FaultType::LossOfEffectiveness, Some(e)) if (0.0..1.0).contains(&e) => {}
            (FaultType::LossOfEffectiveness, e) => {
                return Err(ScenarioError::invalid(
                    file,
                    at("effectiveness"),
                    e.map_or("null".to_string(), |e| e.to_string()),
                    "a number in [0, 1) for a loss_of_effectiveness",
                ));
            }
            (_, Some(e)) => {
                return Err(ScenarioError::invalid(
                    file,
                    at("effectiveness"),
                    e,
                    "only for type loss_of_effectiveness (off and stuck leave none)",
                ));
            }
            (_, None) => {}
        }
        if !(f.detection_delay_s.is_finite() && f.detection_delay_s >= 0.0) {
            return Err(ScenarioError::invalid(file, at("detection_delay_s"), f.detection_delay_s, "a finite number >= 0"));
        }
    }
    Ok(())
}

/// The rotor driver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum DriverSpec {
    /// The Santos–Cunha hierarchy (sec. 3), gains default to Table 2.
    SantosCunha {
        /// Gains and bounds.
        #[serde(default = "SantosCunhaGains::paper")]
        gains: SantosCunhaGains,
    },
    /// The Hua–Hamel–Morin–Samson position law (Prop. 5, bounded integrator, sec. 4) on the airship.
    Hua {
        /// Gains, estimate, limits.
        config: HuaAirshipConfig,
    },
    /// Open loop: the nominal hover trim times the factors of the steps.
    OpenLoop {
        /// Rotor command steps.
        #[serde(default)]
        steps: Vec<RotorStep>,
    },
}

/// The reference trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceSpec {
    /// Waypoints joined by straight lines flown at constant speed (the paper's sec. 4.1).
    Waypoints {
        /// Start point in G, m (also the initial position).
        start_m: [f64; 3],
        /// Speed along each segment, m/s (> 0).
        speed_m_s: f64,
        /// The waypoints.
        waypoints: Vec<Waypoint>,
        /// Heading command psibar, rad.
        #[serde(default)]
        heading_rad: f64,
    },
    /// Hold a point.
    Point {
        /// Position in G, m (also the initial position).
        position_m: [f64; 3],
        /// Heading command, rad.
        #[serde(default)]
        heading_rad: f64,
    },
    /// Fly at a constant velocity from a start point (`r(t) = start + v t`): the reference of
    /// Hua et al.'s velocity laws (driver `hua` with `law` `velocity` or `velocity_integral`).
    Velocity {
        /// Start point in G, m (also the initial position).
        start_m: [f64; 3],
        /// Velocity in G, m/s.
        velocity_m_s: [f64; 3],
        /// Heading command, rad.
        #[serde(default)]
        heading_rad: f64,
    },
}

/// Timing of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Final time t_f, s (> 0; at most 1e6 output intervals and 1e10 RK4 steps).
    pub t_final_s: f64,
    /// Controller sampling period, s (paper: 0.001).
    pub control_period_s: f64,
    /// RK4 steps per control period (dt = control_period_s / substeps; paper: 1).
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// Output sampling interval, s (a multiple of the control period; default 0.01).
    #[serde(default = "default_output_interval")]
    pub output_interval_s: f64,
}

/// The paper's four uncertain inputs by their old keys: shorthand for `uncertain` entries with
/// the pointers `/atmosphere/temperature_k`, `/atmosphere/pressure_pa`, `/wind/mean_speed_m_s`,
/// `/wind/direction_deg` (drawn first, in this order).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UqInputs {
    /// Ambient temperature, K (support must be > 0).
    #[serde(default)]
    pub temperature_k: Option<Knowledge>,
    /// Ambient pressure, Pa (support must be > 0).
    #[serde(default)]
    pub pressure_pa: Option<Knowledge>,
    /// Mean wind speed, m/s (needs a `wind` block; support must be >= 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind_speed_m_s: Option<Knowledge>,
    /// Mean wind direction, deg (needs a `wind` block).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind_direction_deg: Option<Knowledge>,
}

/// The Monte Carlo study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UqSpec {
    /// Number of realizations n_s (>= 1).
    pub samples: usize,
    /// Seed of the study's random streams.
    pub seed: u64,
    /// Design: `mc` (the paper's), `lhs` or `sobol`.
    #[serde(default)]
    pub sampler: SamplerKind,
    /// For `lhs` and `sobol`: the realizations are split into this many independent
    /// randomizations of the design (contiguous blocks of the index), whose spread gives the
    /// Student-t intervals of the reported means and probabilities (1..=4096; 1: one design, and
    /// its intervals are not error estimates). Ignored by `mc`.
    #[serde(default = "default_replicates")]
    pub replicates: usize,
    /// The paper's uncertain inputs by key (shorthand); inputs not listed keep the scenario's value.
    #[serde(default)]
    pub inputs: UqInputs,
    /// Any numeric field of the scenario made uncertain, by JSON Pointer (drawn after `inputs`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub uncertain: Vec<UncertainSpec>,
    /// Dependence between uncertain inputs: a Gaussian copula.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correlation: Option<CorrelationSpec>,
    /// Memory budget for exact per-time quantiles, MiB; beyond it the quantile sketch is used.
    #[serde(default = "default_quantile_budget")]
    pub quantile_budget_mib: usize,
    /// Realizations evaluated per parallel batch (memory: two batches of trajectories, one
    /// folded into the statistics while the next is flown).
    #[serde(default = "default_chunk")]
    pub chunk: usize,
    /// Further controllers flown on the same realizations, for paired comparison (at most 16).
    #[serde(default)]
    pub compare: Vec<DriverSpec>,
}

/// Whose value an uncertain input is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Perturbs {
    /// The true vehicle and world only: the controller keeps its nominal model (as in the paper;
    /// the default for `/plant`, `/atmosphere` and `/wind`).
    Plant,
    /// The controller's belief only: its nominal model (`/plant` fields, `/atmosphere` ones as
    /// its `nominal_atmosphere`) or its gains (`/driver`, `/nominal_atmosphere`: the default and
    /// only choice there).
    Controller,
    /// Both the truth and the controller's belief (the controller knows the realized value).
    Both,
}

impl Perturbs {
    /// True if the truth takes the value.
    pub fn truth(self) -> bool {
        matches!(self, Perturbs::Plant | Perturbs::Both)
    }
    /// True if the controller's belief takes the value.
    pub fn belief(self) -> bool {
        matches!(self, Perturbs::Controller | Perturbs::Both)
    }
}

/// One uncertain scenario field (`uq.uncertain[]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UncertainSpec {
    /// A JSON Pointer (RFC 6901) to a number of the scenario under `/plant`, `/atmosphere`,
    /// `/nominal_atmosphere`, `/wind`, `/driver`, `/faults` or `/sensors`, e.g.
    /// `/plant/empty_mass_kg`, `/driver/gains/k1_per_s2/2`, `/faults/0/rotor` (a whole number
    /// for an integer field: a discrete prior), `/sensors/gnss/position_noise_m/2`.
    pub pointer: String,
    /// Its name in outputs (default: the pointer as a path, e.g. `plant.empty_mass_kg`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// What is known about it (maximum-entropy information or a named distribution).
    pub prior: Knowledge,
    /// Whose value it is (default: `plant`; `controller` under `/driver` and `/nominal_atmosphere`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perturbs: Option<Perturbs>,
}

/// A Gaussian copula between some uncertain inputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CorrelationSpec {
    /// The inputs, by name or pointer (legacy inputs by their key, e.g. `temperature_k`).
    pub inputs: Vec<String>,
    /// The correlation matrix of their normal scores, one row per input: symmetric, unit
    /// diagonal, positive definite.
    pub matrix: Vec<Vec<f64>>,
}

fn plant_err(file: &str, prefix: &str, e: PlantError) -> ScenarioError {
    match e {
        PlantError::OutOfRange { field, value, allowed } => ScenarioError::invalid(file, format!("{prefix}{field}"), value, allowed),
        other => ScenarioError::invalid(file, prefix.trim_end_matches('.'), "", other.to_string()),
    }
}
fn control_err(file: &str, prefix: &str, e: ControlError) -> ScenarioError {
    match e {
        ControlError::OutOfRange { field, value, allowed } => ScenarioError::invalid(file, format!("{prefix}{field}"), value, allowed),
        other => ScenarioError::invalid(file, prefix.trim_end_matches('.'), "", other.to_string()),
    }
}
fn sim_err(file: &str, e: SimError) -> ScenarioError {
    sim_err_in(file, "simulation.", e)
}
fn sim_err_in(file: &str, prefix: &str, e: SimError) -> ScenarioError {
    let SimError::OutOfRange { field, value, allowed } = e;
    ScenarioError::invalid(file, format!("{prefix}{field}"), value, allowed)
}

/// An uncertain input, resolved: the field it sets and whose value it is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UncertainInput {
    /// The JSON Pointer of the field.
    pub pointer: String,
    /// Its name in outputs (`temperature_k` etc. for the paper's inputs).
    pub name: String,
    /// Whose value it is.
    pub perturbs: Perturbs,
    /// Its place in the scenario file, for messages (`uq.inputs.temperature_k`, `uq.uncertain[2]`).
    pub field: String,
}

impl std::fmt::Display for UncertainInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name)
    }
}

/// The pointers of the paper's four inputs (`uq.inputs`), in design order.
pub const LEGACY_POINTERS: [(&str, &str); 4] = [
    ("temperature_k", "/atmosphere/temperature_k"),
    ("pressure_pa", "/atmosphere/pressure_pa"),
    ("wind_speed_m_s", "/wind/mean_speed_m_s"),
    ("wind_direction_deg", "/wind/direction_deg"),
];

/// Whether an `uq.uncertain` input may not take `name`: the columns `samples.csv` always has
/// (`realization`, the atmosphere, `status`, the flight's metrics: the lists its writer uses),
/// the keys of `uq.inputs`, and the words `index` and `inputs`.
pub fn is_reserved_name(name: &str) -> bool {
    use crate::study::RealizationSummary;
    ["realization", "status", "index", "inputs"].contains(&name)
        || RealizationSummary::CONDITION_COLUMNS.contains(&name)
        || RealizationSummary::METRIC_COLUMNS.contains(&name)
        || LEGACY_POINTERS.iter().any(|(key, _)| *key == name)
}

/// A readable name for a pointer: `/plant/inertia_kg_m2/2` -> `plant.inertia_kg_m2[2]`.
pub fn pointer_name(pointer: &str) -> String {
    let mut out = String::new();
    for tok in pointer.split('/').skip(1) {
        let tok = tok.replace("~1", "/").replace("~0", "~");
        if !tok.is_empty() && tok.bytes().all(|b| b.is_ascii_digit()) {
            out.push_str(&format!("[{tok}]"));
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            out.push_str(&tok);
        }
    }
    out
}

/// The most a scenario file may hold, bytes (the built-in ones hold a few kB; a `--samples-from`
/// table is a file of its own).
pub const MAX_SCENARIO_BYTES: u64 = 64 << 20;

/// A scenario file's name (for messages) and text, read up to [`MAX_SCENARIO_BYTES`]: a larger
/// file, or a device that never ends (`/dev/zero`), is refused without reading the rest.
pub(crate) fn read_scenario_text(path: &std::path::Path) -> Result<(String, String), ScenarioError> {
    use std::io::Read as _;
    let file = path.display().to_string();
    let io = |source| ScenarioError::Io { file: file.clone(), source };
    let mut text = String::new();
    std::fs::File::open(path).and_then(|f| f.take(MAX_SCENARIO_BYTES + 1).read_to_string(&mut text)).map_err(io)?;
    if text.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(ScenarioError::TooLarge { file, limit_bytes: MAX_SCENARIO_BYTES });
    }
    Ok((file, text))
}

impl Scenario {
    /// Parses `text` (from `file`, for messages) and validates it.
    pub fn from_json(file: &str, text: &str) -> Result<ValidatedScenario, ScenarioError> {
        let s: Scenario = parse(file, text)?;
        s.validate(file)
    }

    /// Reads and validates a scenario file.
    pub fn from_file(path: &std::path::Path) -> Result<ValidatedScenario, ScenarioError> {
        let (file, text) = read_scenario_text(path)?;
        Self::from_json(&file, &text)
    }

    /// Checks every physical range and builds what a run needs; the first violation is
    /// returned (naming `file` and the field). The only way to something runnable.
    pub fn validate(self, file: &str) -> Result<ValidatedScenario, ScenarioError> {
        self.plant.validate().map_err(|e| plant_err(file, "plant.", e))?;
        validate_faults(file, &self.faults)?;
        for (key, atm) in [("atmosphere", &self.atmosphere), ("nominal_atmosphere", &self.nominal_atmosphere)] {
            for (f, v) in [("temperature_k", atm.temperature_k), ("pressure_pa", atm.pressure_pa)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(ScenarioError::invalid(file, format!("{key}.{f}"), v, "a finite number > 0"));
                }
            }
        }
        let config = self.sim_config().map_err(|e| sim_err(file, e))?;
        if let Some(w) = &self.wind {
            validate_wind(file, w, config.control_period_s())?;
        }
        let mut drivers = vec![self.build_driver(file, "driver.", &self.driver)?];
        let reference = match (&self.driver, &self.reference) {
            (DriverSpec::SantosCunha { .. } | DriverSpec::Hua { .. }, None) => {
                return Err(ScenarioError::invalid(file, "reference", "null", "a reference trajectory is required with a controller"));
            }
            (_, Some(r)) => build_reference(file, r)?,
            (_, None) => Reference::Point { position_g: Vec3::zeros(), heading_rad: 0.0 },
        };
        // the scenario's own fields before the priors, whose extremes are checked on worlds
        // built from them (a bad field would otherwise be blamed on the first prior)
        let sensors = match &self.sensors {
            None => None,
            Some(spec) => Some(
                spec.plan(config.control_period_s())
                    .map_err(|e| ScenarioError::invalid(file, format!("sensors.{}", e.field), e.value, e.allowed))?,
            ),
        };
        let mut priors = Priors::default();
        let mut value = crate::world::Base::of(&self).into_value();
        if let Some(uq) = &self.uq {
            if matches!(self.driver, DriverSpec::OpenLoop { .. }) {
                return Err(ScenarioError::invalid(
                    file,
                    "driver.type",
                    "open_loop",
                    "a controller (santos_cunha or hua) when the scenario has a uq block",
                ));
            }
            if uq.samples == 0 {
                return Err(ScenarioError::invalid(file, "uq.samples", 0, "an integer >= 1"));
            }
            if uq.chunk == 0 {
                return Err(ScenarioError::invalid(file, "uq.chunk", 0, "an integer >= 1"));
            }
            if !(1..=MAX_REPLICATES).contains(&uq.replicates) {
                return Err(ScenarioError::invalid(file, "uq.replicates", uq.replicates, format!("an integer in 1..={MAX_REPLICATES}")));
            }
            (priors, value) = self.priors(file)?;
            if uq.compare.len() > MAX_COMPARED {
                return Err(ScenarioError::invalid(
                    file,
                    "uq.compare",
                    format!("{} controllers", uq.compare.len()),
                    format!(
                        "at most {MAX_COMPARED} controllers (each flies every realization and keeps its own statistics; a sweep of gains is `airship tune`)"
                    ),
                ));
            }
            for (i, d) in uq.compare.iter().enumerate() {
                if matches!(d, DriverSpec::OpenLoop { .. }) {
                    return Err(ScenarioError::invalid(
                        file,
                        format!("uq.compare[{i}].type"),
                        "open_loop",
                        "a controller (santos_cunha or hua)",
                    ));
                }
                let mut built = self.build_driver(file, &format!("uq.compare[{i}]."), d)?;
                let same = drivers.iter().filter(|n| n.name.starts_with(&built.name)).count();
                if same > 0 {
                    built.name = format!("{}#{}", built.name, same + 1);
                }
                drivers.push(built);
            }
        }
        let requirements = if self.requirements.is_empty() {
            let phi = match &self.driver {
                DriverSpec::SantosCunha { gains } => Some(gains.max_inclination_deg),
                _ => None,
            };
            Requirement::defaults(phi, config.t_final_s())
        } else {
            self.requirements.clone()
        };
        for (i, r) in requirements.iter().enumerate() {
            if !is_safe_name(&r.name) || requirements[..i].iter().any(|o| o.name.to_lowercase() == r.name.to_lowercase()) {
                return Err(ScenarioError::invalid(
                    file,
                    format!("requirements[{i}].name"),
                    format!("{:?}", r.name),
                    format!("{} (it names files and CSV columns), used once ignoring case", safe_name_rule()),
                ));
            }
            r.check(&config, &reference).map_err(|e| sim_err_in(file, &format!("requirements[{i}]."), e))?;
        }
        let has_tune = self.tune.is_some();
        let validated = ValidatedScenario::new(self, file, config, reference, drivers, priors, requirements, value).with_sensors(sensors);
        if has_tune {
            crate::tune::check(&validated)?;
        }
        Ok(validated)
    }

    /// Checks a driver and builds it with the controller's nominal model (`prefix`: its field
    /// path, for messages).
    pub(crate) fn build_driver(&self, file: &str, prefix: &str, d: &DriverSpec) -> Result<ValidatedDriver, ScenarioError> {
        // a singular allocation comes from the plant, not the controller: name the plant field
        let control_err = |file: &str, prefix: &str, e: ControlError| match e {
            ControlError::Allocation(airship_control::AllocationError::RankDeficient) => {
                let (field, value) = ("plant.torque_coeff_nm_per_rad2_s2", self.plant.torque_coeff_nm_per_rad2_s2);
                let why = "the allocation matrix Gamma (eq. 6) has rank < 4, so the rotors cannot make every force and torque the controller commands";
                if value.each().iter().all(|&k| k == 0.0) {
                    ScenarioError::invalid(
                        file,
                        field,
                        serde_json::to_string(&value).unwrap_or_default(),
                        format!("a number > 0 with a controller: without rotor drag torque there is no yaw torque and {why}"),
                    )
                } else {
                    ScenarioError::invalid(file, "plant", "rotor geometry", why)
                }
            }
            other => control_err(file, prefix, other),
        };
        let nominal = nominal_model(&self.plant, self.nominal_atmosphere);
        let built = match d {
            DriverSpec::SantosCunha { gains } => {
                gains.validate().map_err(|e| control_err(file, &format!("{prefix}gains."), e))?;
                BuiltDriver::SantosCunha(Box::new(SantosCunha::try_new(nominal, gains.clone()).map_err(|e| control_err(file, prefix, e))?))
            }
            DriverSpec::Hua { config } => BuiltDriver::Hua(Box::new(
                HuaAirship::try_new(nominal, config.clone(), self.simulation.control_period_s)
                    .map_err(|e| control_err(file, &format!("{prefix}config."), e))?,
            )),
            DriverSpec::OpenLoop { steps } => {
                for (i, s) in steps.iter().enumerate() {
                    let p = format!("{prefix}steps[{i}]");
                    if s.rotors.is_empty() {
                        return Err(ScenarioError::invalid(file, format!("{p}.rotors"), "[]", "a non-empty list of rotor numbers 1..=6"));
                    }
                    if let Some(r) = s.rotors.iter().find(|r| !(1..=6).contains(*r)) {
                        return Err(ScenarioError::invalid(file, format!("{p}.rotors"), r, "rotor numbers 1..=6"));
                    }
                    if !(s.factor.is_finite() && s.factor >= 0.0) {
                        return Err(ScenarioError::invalid(file, format!("{p}.factor"), s.factor, "a finite number >= 0"));
                    }
                    if !(s.start_s.is_finite() && s.end_s.is_finite() && s.start_s < s.end_s) {
                        return Err(ScenarioError::invalid(file, format!("{p}.end_s"), s.end_s, "finite and > start_s"));
                    }
                }
                let base_rad_s = nominal.hover_trim().map_err(|e| control_err(file, prefix, e))?;
                BuiltDriver::OpenLoop(RotorSchedule { base_rad_s, steps: steps.clone() })
            }
        };
        Ok(ValidatedDriver::new(driver_name(d), d.clone(), built))
    }

    /// The study's uncertain inputs and their joint prior, in design order: `uq.inputs`
    /// (temperature, pressure, wind speed, wind direction), then `uq.uncertain`. Each pointer
    /// must reach a number of a perturbable part of the scenario, and every value its prior can
    /// draw (the inverse CDF at the design's extreme uniforms) must give a world that can be
    /// built (a positive mass, a balloon heavier than its gas...).
    /// Also returns the scenario's JSON value that realizations write into (a shared rotor
    /// parameter addressed rotor by rotor is spread into its six values there).
    fn priors(&self, file: &str) -> Result<(Priors, serde_json::Value), ScenarioError> {
        let Some(uq) = &self.uq else { return Ok((Priors::default(), crate::world::Base::of(self).into_value())) };
        let mut base = crate::world::Base::of(self);
        for u in &uq.uncertain {
            base.spread_rotor_value(&u.pointer);
        }
        let mut inputs = Vec::new();
        let mut marginals = Vec::new();
        let legacy = [&uq.inputs.temperature_k, &uq.inputs.pressure_pa, &uq.inputs.wind_speed_m_s, &uq.inputs.wind_direction_deg];
        let mut specs: Vec<(String, String, String, &Knowledge, Option<Perturbs>)> = Vec::new();
        for ((key, pointer), k) in LEGACY_POINTERS.iter().zip(legacy) {
            let Some(k) = k else { continue };
            if pointer.starts_with("/wind") && self.wind.is_none() {
                return Err(ScenarioError::invalid(file, format!("uq.inputs.{key}"), "given", "a wind input needs a top-level wind block"));
            }
            specs.push((format!("uq.inputs.{key}"), key.to_string(), pointer.to_string(), k, Some(Perturbs::Plant)));
        }
        for (i, u) in uq.uncertain.iter().enumerate() {
            let name = u.name.clone().unwrap_or_else(|| pointer_name(&u.pointer));
            specs.push((format!("uq.uncertain[{i}]"), name, u.pointer.clone(), &u.prior, u.perturbs));
        }
        for (field, name, pointer, k, perturbs) in specs {
            if field.starts_with("uq.uncertain") && is_reserved_name(&name) {
                return Err(ScenarioError::invalid(
                    file,
                    format!("{field}.name"),
                    &name,
                    "a name that is not a column samples.csv always has (the paper's inputs go under uq.inputs: temperature_k, pressure_pa, wind_speed_m_s, wind_direction_deg)",
                ));
            }
            if let Some(other) = inputs.iter().find(|o: &&UncertainInput| o.pointer == pointer || o.name == name) {
                return Err(ScenarioError::invalid(
                    file,
                    format!("{field}.pointer"),
                    &pointer,
                    format!("each field uncertain once and each name used once: {} already is ({})", other.field, other.name),
                ));
            }
            let perturbs = base
                .check_pointer(&pointer, perturbs)
                .map_err(|why| ScenarioError::invalid(file, format!("{field}.pointer"), &pointer, why))?;
            let prior_field = if field.starts_with("uq.inputs") { field.clone() } else { format!("{field}.prior") };
            let p = Prior::from_knowledge(&prior_field, k).map_err(|e| {
                // the field is the error's own: its message alone says what is allowed
                let why = match e {
                    airship_uq::UqError::BadPrior { message, .. } => message,
                    other => other.to_string(),
                };
                ScenarioError::invalid(file, prior_field.clone(), knowledge_json(k), why)
            })?;
            let input = UncertainInput { pointer, name, perturbs, field };
            let (lo, hi) = p.extremes();
            for (end, x) in [("lowest", lo), ("highest", hi)] {
                if let Err(why) = base.world(&[(&input, x)]) {
                    return Err(ScenarioError::invalid(
                        file,
                        prior_field,
                        p.describe(),
                        format!(
                            "a prior on physically possible values only: its {end} value, {} = {x}, is impossible: {why}",
                            input.pointer
                        ),
                    ));
                }
            }
            inputs.push(input);
            marginals.push(p);
        }
        let copula = match &uq.correlation {
            None => None,
            Some(c) => {
                let mut members = Vec::new();
                for (j, n) in c.inputs.iter().enumerate() {
                    match inputs.iter().position(|i| &i.name == n || &i.pointer == n) {
                        Some(k) => members.push(k),
                        None => {
                            return Err(ScenarioError::invalid(
                                file,
                                format!("uq.correlation.inputs[{j}]"),
                                n,
                                format!(
                                    "the name or pointer of an uncertain input: one of {}",
                                    inputs.iter().map(|i| i.name.as_str()).collect::<Vec<_>>().join(", ")
                                ),
                            ));
                        }
                    }
                }
                Some(
                    GaussianCopula::try_new(members, &c.matrix)
                        .map_err(|e| ScenarioError::invalid(file, "uq.correlation.matrix", format!("{:?}", c.matrix), e.to_string()))?,
                )
            }
        };
        Ok((Priors { inputs, joint: JointPrior { marginals, copula } }, base.into_value()))
    }

    /// The timing.
    fn sim_config(&self) -> Result<SimConfig, SimError> {
        let s = &self.simulation;
        SimConfig::try_new(s.t_final_s, s.control_period_s, s.substeps, s.output_interval_s)
    }

    /// SHA-256 of the scenario's canonical JSON (after defaults), hex.
    pub fn hash(&self) -> String {
        crate::sha256_of_json(self)
    }
}

/// A prior as the scenario file writes it (its JSON, the fields given), for an error's value.
fn knowledge_json(k: &Knowledge) -> String {
    serde_json::to_string(k).unwrap_or_else(|e| format!("(a prior that cannot be shown: {e})"))
}

/// The name a study gives a driver (`santos_cunha`, `hua`, `open_loop`).
fn driver_name(d: &DriverSpec) -> String {
    match d {
        DriverSpec::SantosCunha { .. } => "santos_cunha".into(),
        DriverSpec::Hua { .. } => "hua".into(),
        DriverSpec::OpenLoop { .. } => "open_loop".into(),
    }
}

fn validate_wind(file: &str, w: &WindSpec, control_period_s: f64) -> Result<(), ScenarioError> {
    w.check_at(control_period_s).map_err(|e| ScenarioError::invalid(file, format!("wind.{}", e.field), e.value.to_string(), e.allowed))
}

/// Checks the reference and builds it.
fn build_reference(file: &str, r: &ReferenceSpec) -> Result<Reference, ScenarioError> {
    let finite3 = |field: String, v: &[f64; 3]| {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(ScenarioError::invalid(file, field, format!("{v:?}"), "three finite numbers"))
        }
    };
    match r {
        ReferenceSpec::Point { position_m, heading_rad } => {
            finite3("reference.position_m".into(), position_m)?;
            if !heading_rad.is_finite() {
                return Err(ScenarioError::invalid(file, "reference.heading_rad", heading_rad, "a finite number"));
            }
        }
        ReferenceSpec::Velocity { start_m, velocity_m_s, heading_rad } => {
            finite3("reference.start_m".into(), start_m)?;
            finite3("reference.velocity_m_s".into(), velocity_m_s)?;
            if !heading_rad.is_finite() {
                return Err(ScenarioError::invalid(file, "reference.heading_rad", heading_rad, "a finite number"));
            }
        }
        ReferenceSpec::Waypoints { start_m, speed_m_s, waypoints, heading_rad } => {
            finite3("reference.start_m".into(), start_m)?;
            if !(speed_m_s.is_finite() && *speed_m_s > 0.0) {
                return Err(ScenarioError::invalid(file, "reference.speed_m_s", speed_m_s, "a finite number > 0"));
            }
            if !heading_rad.is_finite() {
                return Err(ScenarioError::invalid(file, "reference.heading_rad", heading_rad, "a finite number"));
            }
            for (i, w) in waypoints.iter().enumerate() {
                finite3(format!("reference.waypoints[{i}].position_m"), &w.position_m)?;
                if !(w.hold_s.is_finite() && w.hold_s >= 0.0) {
                    return Err(ScenarioError::invalid(file, format!("reference.waypoints[{i}].hold_s"), w.hold_s, "a finite number >= 0"));
                }
            }
        }
    }
    Ok(match r {
        ReferenceSpec::Point { position_m, heading_rad } => {
            Reference::Point { position_g: Vec3::from(*position_m), heading_rad: *heading_rad }
        }
        ReferenceSpec::Waypoints { start_m, speed_m_s, waypoints, heading_rad } => Reference::Waypoints(
            WaypointPath::try_new(Vec3::from(*start_m), waypoints, *speed_m_s, *heading_rad)
                .map_err(|e| sim_err_in(file, "reference.", e))?,
        ),
        ReferenceSpec::Velocity { start_m, velocity_m_s, heading_rad } => {
            Reference::Velocity { start_g: Vec3::from(*start_m), velocity_g: Vec3::from(*velocity_m_s), heading_rad: *heading_rad }
        }
    })
}

/// Deserialises with the field path and position of the first error.
pub(crate) fn parse<T: serde::de::DeserializeOwned>(file: &str, text: &str) -> Result<T, ScenarioError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        ScenarioError::Parse {
            file: file.to_string(),
            line: inner.line(),
            column: inner.column(),
            field: path,
            message: strip_position(&inner.to_string()),
        }
    })
}

/// serde_json appends " at line L column C"; we print the position ourselves.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

impl From<PlantError> for ScenarioError {
    fn from(e: PlantError) -> Self {
        plant_err("<scenario>", "plant.", e)
    }
}
