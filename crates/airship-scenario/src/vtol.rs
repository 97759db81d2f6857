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
    pub fn from_json(file: &str, text: &str) -> Result<ValidatedVtol, ScenarioError> {
        let s: VtolScenario = crate::spec::parse(file, text)?;
        s.validate(file)
    }

    /// Checks ranges and builds the plant and the timing: the only way to a runnable VTOL
    /// scenario.
    pub fn validate(self, file: &str) -> Result<ValidatedVtol, ScenarioError> {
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
        let s = &self.simulation;
        let config = SimConfig::try_new(s.t_final_s, s.control_period_s, s.substeps, s.output_interval_s).map_err(
            |airship_sim::SimError::OutOfRange { field, value, allowed }| {
                ScenarioError::invalid(file, format!("simulation.{field}"), value, allowed)
            },
        )?;
        let model = VtolModel::new(&self.plant).map_err(|e| plant("plant.", e))?;
        Ok(ValidatedVtol { scenario: self, config, model })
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
        crate::sha256_of_json(self)
    }
}

/// A validated VTOL scenario with its plant and timing built. Reads as the [`VtolScenario`]
/// (`Deref`).
#[derive(Clone, Debug)]
pub struct ValidatedVtol {
    scenario: VtolScenario,
    config: SimConfig,
    model: VtolModel,
}

impl ValidatedVtol {
    /// The timing.
    pub fn sim_config(&self) -> SimConfig {
        self.config
    }
    /// The true plant.
    pub fn plant_model(&self) -> &VtolModel {
        &self.model
    }
    /// The scenario back, to edit and validate again.
    pub fn into_scenario(self) -> VtolScenario {
        self.scenario
    }
}

impl std::ops::Deref for ValidatedVtol {
    type Target = VtolScenario;
    fn deref(&self) -> &VtolScenario {
        &self.scenario
    }
}
