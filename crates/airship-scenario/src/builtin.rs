//! Built-in scenarios, embedded in the binary from `scenarios/`.

use crate::{Scenario, ScenarioError};

/// `(name, JSON text)` of every built-in scenario.
pub const BUILTINS: &[(&str, &str)] = &[
    ("paper_uq", include_str!("../../../scenarios/paper_uq.json")),
    ("paper_nominal", include_str!("../../../scenarios/paper_nominal.json")),
    ("open_loop_rotor_step", include_str!("../../../scenarios/open_loop_rotor_step.json")),
];

/// The default scenario of `airship uq` with no file: the paper's study.
pub const DEFAULT_UQ: &str = "paper_uq";

/// The JSON text of a built-in.
pub fn text(name: &str) -> Result<&'static str, ScenarioError> {
    BUILTINS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t).ok_or_else(|| ScenarioError::UnknownBuiltin(name.to_string()))
}

/// A built-in, parsed and validated.
pub fn load(name: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_json(&format!("<built-in {name}>"), text(name)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_loads() {
        for (name, _) in BUILTINS {
            let s = load(name).unwrap();
            assert_eq!(&s.name, name);
        }
    }
}
