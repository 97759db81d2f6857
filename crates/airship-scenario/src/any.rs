//! Either kind of scenario file, told apart by its `vehicle` key, and the JSON Schema of both.

use crate::vtol::{ValidatedVtol, VtolScenario};
use crate::{Scenario, ScenarioError, ValidatedScenario};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Any scenario file: the airship (default) or the VTOL (`"vehicle": "vtol"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum AnyScenario {
    /// A hexa-rotor airship scenario.
    Airship(Box<Scenario>),
    /// A ducted-fan VTOL scenario.
    Vtol(Box<VtolScenario>),
}

/// Either kind, validated.
#[derive(Clone, Debug)]
pub enum AnyValidated {
    /// A hexa-rotor airship scenario.
    Airship(Box<ValidatedScenario>),
    /// A ducted-fan VTOL scenario.
    Vtol(Box<ValidatedVtol>),
}

impl AnyScenario {
    /// Parses and validates either kind, deciding by the top-level `vehicle` key (absent or
    /// `"airship"`: airship).
    pub fn from_json(file: &str, text: &str) -> Result<AnyValidated, ScenarioError> {
        let is_vtol =
            serde_json::from_str::<serde_json::Value>(text).ok().is_some_and(|v| v.get("vehicle").and_then(|x| x.as_str()) == Some("vtol"));
        if is_vtol {
            Ok(AnyValidated::Vtol(Box::new(VtolScenario::from_json(file, text)?)))
        } else {
            Ok(AnyValidated::Airship(Box::new(Scenario::from_json(file, text)?)))
        }
    }

    /// Reads and validates a file.
    pub fn from_file(path: &std::path::Path) -> Result<AnyValidated, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { file: file.clone(), source })?;
        Self::from_json(&file, &text)
    }
}

/// The JSON Schema of the scenario format (airship or VTOL), pretty-printed.
pub fn schema_json() -> String {
    serde_json::to_string_pretty(&schemars::schema_for!(AnyScenario)).unwrap_or_default() + "\n"
}
