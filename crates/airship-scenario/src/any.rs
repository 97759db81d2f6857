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
        let (file, text) = crate::spec::read_scenario_text(path)?;
        Self::from_json(&file, &text)
    }

    /// A scenario file (when `arg` names an existing path or ends in `.json`) or a built-in by
    /// name, validated, with the name its errors use (the path, or `<built-in NAME>`).
    pub fn load(arg: &str) -> Result<(AnyValidated, String), ScenarioError> {
        let p = std::path::Path::new(arg);
        if p.exists() || arg.ends_with(".json") {
            Ok((Self::from_file(p)?, arg.to_string()))
        } else {
            Ok((crate::builtin::load_any(arg)?, format!("<built-in {arg}>")))
        }
    }

    /// `scenario` with each `(pointer, value)` of `overrides` written into its canonical
    /// document (every field present, defaults filled in), validated again as `file`. A pointer
    /// (RFC 6901) names an existing field, or a new key of an existing object (which validation
    /// refuses if the format has no such field).
    pub fn with_overrides(
        scenario: &AnyValidated,
        file: &str,
        overrides: &[(String, serde_json::Value)],
    ) -> Result<AnyValidated, ScenarioError> {
        let mut doc = scenario.canonical_json();
        for (pointer, value) in overrides {
            write_pointer(&mut doc, pointer, value.clone())
                .map_err(|allowed| ScenarioError::invalid(file, pointer.clone(), value, allowed))?;
        }
        Self::from_json(file, &doc.to_string())
    }
}

/// Writes `value` at `pointer` in `doc`: replaces an existing value, or adds a key to an
/// existing object. The error says what a pointer may name.
fn write_pointer(doc: &mut serde_json::Value, pointer: &str, value: serde_json::Value) -> Result<(), String> {
    const ALLOWED: &str = "a JSON Pointer (RFC 6901, e.g. /plant/empty_mass_kg) to a field of the scenario";
    if !pointer.starts_with('/') {
        return Err(format!("{ALLOWED}: it starts with '/'"));
    }
    if let Some(slot) = doc.pointer_mut(pointer) {
        *slot = value;
        return Ok(());
    }
    let (parent, key) = pointer.rsplit_once('/').unwrap_or(("", pointer));
    let key = key.replace("~1", "/").replace("~0", "~");
    match doc.pointer_mut(parent) {
        Some(serde_json::Value::Object(map)) => {
            map.insert(key, value);
            Ok(())
        }
        _ => Err(format!("{ALLOWED}; {parent} is not an object of this scenario")),
    }
}

impl AnyValidated {
    /// The scenario as the JSON document it deserializes from, every field present (defaults
    /// filled in): the form the study manifest and the scenario hash use.
    pub fn canonical_json(&self) -> serde_json::Value {
        // these plain structs always serialize (no maps with non-string keys)
        match self {
            AnyValidated::Airship(s) => serde_json::to_value(s.scenario()),
            AnyValidated::Vtol(v) => serde_json::to_value(&***v),
        }
        .unwrap_or(serde_json::Value::Null)
    }
}

/// The JSON Schema of the scenario format (airship or VTOL), pretty-printed.
pub fn schema_json() -> String {
    serde_json::to_string_pretty(&schemars::schema_for!(AnyScenario)).unwrap_or_default() + "\n"
}
