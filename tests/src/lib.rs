//! Helpers for the whole-system tests in `system/`.

#![deny(missing_docs)]

use airship_scenario::Scenario;

/// The workspace root.
pub fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("root").to_path_buf()
}

/// Loads `scenarios/<name>.json`.
pub fn scenario(name: &str) -> Scenario {
    Scenario::from_file(&root().join("scenarios").join(format!("{name}.json"))).expect("scenario loads")
}
