//! The scenario types (the JSON format) and their validation.

use crate::ScenarioError;
use crate::validated::{BuiltDriver, Priors, ValidatedDriver, ValidatedScenario};
use airship_control::hua_airship::{HuaAirship, HuaAirshipConfig};
use airship_control::{ControlError, SantosCunha, SantosCunhaGains};
use airship_math::Vec3;
use airship_plant::{AirshipParams, Atmosphere, PlantError};
use airship_sim::wind::WindSpec;
use airship_sim::{Reference, RotorSchedule, RotorStep, SimConfig, SimError, Waypoint, WaypointPath, nominal_model};
use airship_uq::{Knowledge, Prior, SamplerKind};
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
    /// Final time t_f, s (> 0).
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

/// The uncertain inputs (maximum-entropy priors from what is known about each).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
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
    /// The uncertain inputs; inputs not listed keep `atmosphere`'s value.
    pub inputs: UqInputs,
    /// Memory budget for exact per-time quantiles, MiB; beyond it the quantile sketch is used.
    #[serde(default = "default_quantile_budget")]
    pub quantile_budget_mib: usize,
    /// Realizations evaluated per parallel batch (memory: one batch of trajectories).
    #[serde(default = "default_chunk")]
    pub chunk: usize,
    /// Further controllers flown on the same realizations, for paired comparison.
    #[serde(default)]
    pub compare: Vec<DriverSpec>,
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

/// An input a study can make uncertain (`uq.inputs.*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UncertainInput {
    /// Ambient temperature, K.
    TemperatureK,
    /// Ambient pressure, Pa.
    PressurePa,
    /// Mean wind speed, m/s.
    WindSpeedMS,
    /// Mean wind direction, deg.
    WindDirectionDeg,
}

impl UncertainInput {
    /// Its key under `uq.inputs` (and in `summary.json`).
    pub fn key(self) -> &'static str {
        match self {
            UncertainInput::TemperatureK => "temperature_k",
            UncertainInput::PressurePa => "pressure_pa",
            UncertainInput::WindSpeedMS => "wind_speed_m_s",
            UncertainInput::WindDirectionDeg => "wind_direction_deg",
        }
    }
    /// A property of the wind (needs a `wind` block).
    pub fn is_wind(self) -> bool {
        matches!(self, UncertainInput::WindSpeedMS | UncertainInput::WindDirectionDeg)
    }
}

impl std::fmt::Display for UncertainInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

impl Scenario {
    /// Parses `text` (from `file`, for messages) and validates it.
    pub fn from_json(file: &str, text: &str) -> Result<ValidatedScenario, ScenarioError> {
        let s: Scenario = parse(file, text)?;
        s.validate(file)
    }

    /// Reads and validates a scenario file.
    pub fn from_file(path: &std::path::Path) -> Result<ValidatedScenario, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { file: file.clone(), source })?;
        Self::from_json(&file, &text)
    }

    /// Checks every physical range and builds what a run needs; the first violation is
    /// returned (naming `file` and the field). The only way to something runnable.
    pub fn validate(self, file: &str) -> Result<ValidatedScenario, ScenarioError> {
        self.plant.validate().map_err(|e| plant_err(file, "plant.", e))?;
        for (key, atm) in [("atmosphere", &self.atmosphere), ("nominal_atmosphere", &self.nominal_atmosphere)] {
            for (f, v) in [("temperature_k", atm.temperature_k), ("pressure_pa", atm.pressure_pa)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(ScenarioError::invalid(file, format!("{key}.{f}"), v, "a finite number > 0"));
                }
            }
        }
        let config = self.sim_config().map_err(|e| sim_err(file, e))?;
        if let Some(w) = &self.wind {
            validate_wind(file, w)?;
        }
        let mut drivers = vec![self.build_driver(file, "driver.", &self.driver)?];
        let reference = match (&self.driver, &self.reference) {
            (DriverSpec::SantosCunha { .. } | DriverSpec::Hua { .. }, None) => {
                return Err(ScenarioError::invalid(file, "reference", "null", "a reference trajectory is required with a controller"));
            }
            (_, Some(r)) => build_reference(file, r)?,
            (_, None) => Reference::Point { position_g: Vec3::zeros(), heading_rad: 0.0 },
        };
        let mut priors = Vec::new();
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
            priors = self.priors(file)?;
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
        Ok(ValidatedScenario::new(self, file, config, reference, drivers, priors))
    }

    /// Checks a driver and builds it with the controller's nominal model (`prefix`: its field
    /// path, for messages).
    fn build_driver(&self, file: &str, prefix: &str, d: &DriverSpec) -> Result<ValidatedDriver, ScenarioError> {
        // a singular allocation comes from the plant, not the controller: name the plant field
        let control_err = |file: &str, prefix: &str, e: ControlError| match e {
            ControlError::Allocation(airship_control::AllocationError::RankDeficient) => {
                let (field, value) = ("plant.torque_coeff_nm_per_rad2_s2", self.plant.torque_coeff_nm_per_rad2_s2);
                let why = "the allocation matrix Gamma (eq. 6) has rank < 4, so the rotors cannot make every force and torque the controller commands";
                if value == 0.0 {
                    ScenarioError::invalid(
                        file,
                        field,
                        value,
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

    /// The study's priors, in design order (temperature first, then pressure).
    fn priors(&self, file: &str) -> Result<Priors, ScenarioError> {
        let Some(uq) = &self.uq else { return Ok(Vec::new()) };
        let mut out = Vec::new();
        let i = &uq.inputs;
        let inputs = [
            (UncertainInput::TemperatureK, &i.temperature_k),
            (UncertainInput::PressurePa, &i.pressure_pa),
            (UncertainInput::WindSpeedMS, &i.wind_speed_m_s),
            (UncertainInput::WindDirectionDeg, &i.wind_direction_deg),
        ];
        for (input, k) in inputs {
            let Some(k) = k else { continue };
            let field = format!("uq.inputs.{input}");
            if input.is_wind() && self.wind.is_none() {
                return Err(ScenarioError::invalid(file, field, "given", "a wind input needs a top-level wind block"));
            }
            let p = Prior::from_knowledge(&field, k)
                .map_err(|e| ScenarioError::invalid(file, field.clone(), format!("{k:?}"), e.to_string()))?;
            let possible = match (input, p) {
                (UncertainInput::WindDirectionDeg, _) => true,
                (UncertainInput::WindSpeedMS, Prior::Uniform { lo, .. } | Prior::TruncatedExponential { lo, .. }) => lo >= 0.0,
                (UncertainInput::WindSpeedMS, Prior::Normal { mean, std }) => mean - 8.0 * std >= 0.0,
                (_, Prior::Uniform { lo, .. } | Prior::TruncatedExponential { lo, .. }) => lo > 0.0,
                (_, Prior::Normal { mean, std }) => mean - 8.0 * std > 0.0,
            };
            if !possible {
                return Err(ScenarioError::invalid(
                    file,
                    field,
                    p.describe(),
                    "a prior on physically possible values only: positive (support min > 0; >= 0 for a wind speed) or mean > 8 std",
                ));
            }
            out.push((input, p));
        }
        Ok(out)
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

/// The name a study gives a driver (`santos_cunha`, `hua`, `open_loop`).
fn driver_name(d: &DriverSpec) -> String {
    match d {
        DriverSpec::SantosCunha { .. } => "santos_cunha".into(),
        DriverSpec::Hua { .. } => "hua".into(),
        DriverSpec::OpenLoop { .. } => "open_loop".into(),
    }
}

fn validate_wind(file: &str, w: &WindSpec) -> Result<(), ScenarioError> {
    w.check().map_err(|e| ScenarioError::invalid(file, format!("wind.{}", e.field), e.value.to_string(), e.allowed))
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
