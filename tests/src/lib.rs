//! Helpers for the whole-system tests in `system/`.

#![deny(missing_docs)]

use airship_scenario::{Scenario, ValidatedScenario};

/// The workspace root.
pub fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("root").to_path_buf()
}

/// Loads and validates `scenarios/<name>.json`.
pub fn scenario(name: &str) -> ValidatedScenario {
    Scenario::from_file(&root().join("scenarios").join(format!("{name}.json"))).expect("scenario loads")
}

/// `scenarios/<name>.json` as written, to edit before validating it again with [`valid`].
pub fn raw(name: &str) -> Scenario {
    scenario(name).into_scenario()
}

/// Validates an edited scenario (a test's own edit must be valid).
pub fn valid(s: Scenario) -> ValidatedScenario {
    s.validate("<test scenario>").expect("the edited scenario is valid")
}
