//! Scenario files for the Hua–Hamel–Morin–Samson ducted-fan VTOL (`"vehicle": "vtol"`).

use crate::{ScenarioError, SimulationSpec};
use airship_control::ControlError;
use airship_plant::PlantError;
use airship_plant::vtol::{VtolModel, VtolParams, VtolState};
use airship_sim::SimConfig;
use airship_sim::vtol::{HuaVtolController, VtolReference, VtolWind};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The tag of a VTOL scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum VtolTag {
    /// The paper's ducted-fan VTOL.
    Vtol,
}

/// A VTOL scenario (Hua et al. 2009, sec. 5). All vectors in the paper's NED frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VtolScenario {
    /// The JSON Schema an editor checks the file against (e.g. `../schemas/scenario.schema.json`);
    /// accepted and ignored: not part of the scenario (nor of its hash).
    #[serde(rename = "$schema", default, skip_serializing)]
    pub schema: Option<String>,
    /// Short identifier.
    pub name: String,
    /// For humans.
    #[serde(default)]
    pub description: String,
    /// Must be `"vtol"`.
    pub vehicle: VtolTag,
    /// The true plant (m*, g*, J*, aerodynamics, actuator limits).
    pub plant: VtolParams,
    /// The controller (with its own nominal model).
    pub controller: HuaVtolController,
    /// The reference.
    pub reference: VtolReference,
    /// The wind.
    pub wind: VtolWind,
    /// x(0) in NED, m (at rest, R = I).
    pub initial_position_m: [f64; 3],
    /// Timing.
    pub simulation: SimulationSpec,
}

impl VtolScenario {
    /// Parses and validates.
    pub fn from_json(file: &str, text: &str) -> Result<Self, ScenarioError> {
        let s: VtolScenario = crate::spec::parse(file, text)?;
        s.validate(file)?;
        Ok(s)
    }

    /// Checks ranges.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let plant = |prefix: &str, e: PlantError| match e {
            PlantError::OutOfRange { field, value, allowed } => ScenarioError::invalid(file, format!("{prefix}{field}"), value, allowed),
            other => ScenarioError::invalid(file, prefix.trim_end_matches('.'), "", other.to_string()),
        };
        self.plant.validate().map_err(|e| plant("plant.", e))?;
        self.controller.nominal.validate().map_err(|e| plant("controller.nominal.", e))?;
        self.controller.gains.validate().map_err(|e| match e {
            ControlError::OutOfRange { field, value, allowed } => {
                ScenarioError::invalid(file, format!("controller.gains.{field}"), value, allowed)
            }
            other => ScenarioError::invalid(file, "controller.gains", "", other.to_string()),
        })?;
        if let airship_control::hua::GammaEstimate::Observer { bandwidth_rad_s } = self.controller.estimate
            && !(bandwidth_rad_s.is_finite() && bandwidth_rad_s > 0.0)
        {
            return Err(ScenarioError::invalid(file, "controller.estimate.bandwidth_rad_s", bandwidth_rad_s, "a finite number > 0"));
        }
        if !self.initial_position_m.iter().all(|x| x.is_finite()) {
            return Err(ScenarioError::invalid(
                file,
                "initial_position_m",
                format!("{:?}", self.initial_position_m),
                "three finite numbers",
            ));
        }
        self.sim_config().map_err(|airship_sim::SimError::OutOfRange { field, value, allowed }| {
            ScenarioError::invalid(file, format!("simulation.{field}"), value, allowed)
        })?;
        Ok(())
    }

    /// Timing.
    pub fn sim_config(&self) -> Result<SimConfig, airship_sim::SimError> {
        let s = &self.simulation;
        SimConfig::try_new(s.t_final_s, s.control_period_s, s.substeps, s.output_interval_s)
    }

    /// The true plant.
    pub fn plant_model(&self) -> VtolModel {
        VtolModel::new(&self.plant).expect("validated")
    }

    /// Initial state: at rest, level.
    pub fn initial_state(&self) -> VtolState {
        VtolState {
            position_i: airship_math::Vec3::from(self.initial_position_m),
            velocity_i: airship_math::Vec3::zeros(),
            rotation: airship_math::Mat3::identity(),
            omega_b: airship_math::Vec3::zeros(),
        }
    }

    /// SHA-256 of the canonical JSON.
    pub fn hash(&self) -> String {
        use sha2::Digest;
        sha2::Sha256::digest(serde_json::to_string(self).expect("serialisable").as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// Any scenario file: the airship (default) or the VTOL (`"vehicle": "vtol"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum AnyScenario {
    /// A hexa-rotor airship scenario.
    Airship(Box<crate::Scenario>),
    /// A ducted-fan VTOL scenario.
    Vtol(Box<VtolScenario>),
}

impl AnyScenario {
    /// Parses either kind, deciding by the top-level `vehicle` key (absent or `"airship"`: airship).
    pub fn from_json(file: &str, text: &str) -> Result<Self, ScenarioError> {
        let is_vtol =
            serde_json::from_str::<serde_json::Value>(text).ok().is_some_and(|v| v.get("vehicle").and_then(|x| x.as_str()) == Some("vtol"));
        if is_vtol {
            Ok(AnyScenario::Vtol(Box::new(VtolScenario::from_json(file, text)?)))
        } else {
            Ok(AnyScenario::Airship(Box::new(crate::Scenario::from_json(file, text)?)))
        }
    }

    /// Reads a file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { file: file.clone(), source })?;
        Self::from_json(&file, &text)
    }
}
