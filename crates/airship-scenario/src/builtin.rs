//! Built-in scenarios, embedded in the binary from `scenarios/`.

use crate::{AnyScenario, AnyValidated, ScenarioError, ValidatedScenario};

/// `(name, JSON text)` of every built-in scenario.
pub const BUILTINS: &[(&str, &str)] = &[
    ("paper_uq", include_str!("../../../scenarios/paper_uq.json")),
    ("paper_nominal", include_str!("../../../scenarios/paper_nominal.json")),
    ("paper_nominal_hua", include_str!("../../../scenarios/paper_nominal_hua.json")),
    ("paper_uq_compare", include_str!("../../../scenarios/paper_uq_compare.json")),
    ("paper_nominal_wind", include_str!("../../../scenarios/paper_nominal_wind.json")),
    ("paper_nominal_wind_hua", include_str!("../../../scenarios/paper_nominal_wind_hua.json")),
    ("paper_uq_wind", include_str!("../../../scenarios/paper_uq_wind.json")),
    ("paper_velocity_hua", include_str!("../../../scenarios/paper_velocity_hua.json")),
    ("paper_velocity_integral_hua", include_str!("../../../scenarios/paper_velocity_integral_hua.json")),
    ("paper_thrust_direction_hua", include_str!("../../../scenarios/paper_thrust_direction_hua.json")),
    ("open_loop_rotor_step", include_str!("../../../scenarios/open_loop_rotor_step.json")),
    ("hua_sim1_no_integral", include_str!("../../../scenarios/hua_sim1_no_integral.json")),
    ("hua_sim1_integral", include_str!("../../../scenarios/hua_sim1_integral.json")),
    ("hua_sim1_observer", include_str!("../../../scenarios/hua_sim1_observer.json")),
    ("hua_sim2_spiral", include_str!("../../../scenarios/hua_sim2_spiral.json")),
    ("tune_santos_cunha", include_str!("../../../scenarios/tune_santos_cunha.json")),
    ("tune_hua", include_str!("../../../scenarios/tune_hua.json")),
    ("tune_pareto", include_str!("../../../scenarios/tune_pareto.json")),
];

/// The default scenario of `airship uq` with no file: the paper's study.
pub const DEFAULT_UQ: &str = "paper_uq";

/// The JSON text of a built-in.
pub fn text(name: &str) -> Result<&'static str, ScenarioError> {
    BUILTINS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t).ok_or_else(|| ScenarioError::UnknownBuiltin(name.to_string()))
}

/// A built-in airship scenario, parsed and validated.
pub fn load(name: &str) -> Result<ValidatedScenario, ScenarioError> {
    match load_any(name)? {
        AnyValidated::Airship(s) => Ok(*s),
        AnyValidated::Vtol(_) => Err(ScenarioError::invalid(
            &format!("<built-in {name}>"),
            "vehicle",
            "vtol",
            "an airship scenario here (VTOL scenarios run with `airship simulate`)",
        )),
    }
}

/// Any built-in, parsed and validated.
pub fn load_any(name: &str) -> Result<AnyValidated, ScenarioError> {
    AnyScenario::from_json(&format!("<built-in {name}>"), text(name)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_loads() {
        for (name, _) in BUILTINS {
            let n = match load_any(name).unwrap() {
                AnyValidated::Airship(s) => s.name.clone(),
                AnyValidated::Vtol(s) => s.name.clone(),
            };
            assert_eq!(&n, name);
        }
    }
}
