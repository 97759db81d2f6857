//! # airship-scenario — what a user writes, checked before anything runs
//!
//! The JSON scenario format (typed, `deny_unknown_fields`, units in every key), its
//! validation (every error names the file, the field path and the allowed range, or the
//! line and column of a syntax error), its JSON Schema, the built-in scenarios embedded
//! in the binary, and the assembly of a scenario into the closed loop of `airship-sim`
//! and the Monte Carlo study of `airship-uq` ([`study`]), and the design search over it
//! ([`tune`], with `airship-opt`).
//!
//! This crate does no file output: writing CSV, figures and reports is the CLI's job.
//!
//! Feature `fly` (default): the flying ([`flight`], a study's runs, reliability, sensitivity,
//! the design search's flights). Without it the crate parses, validates, prepares studies and
//! draws their inputs, and reads, writes and merges shards; the fuzz targets build it so (the
//! flight loops, compiled for every lane width and CPU variant, are most of its build time).

#![deny(missing_docs)]

pub mod any;
pub mod builtin;
pub mod error;
#[cfg(feature = "fly")]
pub mod flight;
pub mod shard;
pub mod spec;
pub mod study;
pub mod tune;
pub mod validated;
pub mod vtol;
pub mod world;

pub use any::{AnyScenario, AnyValidated, schema_json};
pub use error::ScenarioError;
#[cfg(feature = "fly")]
pub use flight::Flight;
pub use spec::{
    CorrelationSpec, DriverSpec, FaultSpec, FaultType, MAX_NAME_CHARS, MAX_SCENARIO_BYTES, Perturbs, ReferenceSpec, Scenario,
    SimulationSpec, UncertainInput, UncertainSpec, UqInputs, UqSpec, is_safe_name, safe_name_rule,
};
pub use validated::{Priors, ValidatedDriver, ValidatedScenario};
pub use vtol::{ValidatedVtol, VtolScenario};
pub use world::World;

/// SHA-256 of a value's canonical JSON (serde's field order, defaults filled in), hex.
pub(crate) fn sha256_of_json<T: serde::Serialize>(value: &T) -> String {
    use sha2::Digest;
    // serialising these plain structs cannot fail (no maps with non-string keys); if it ever
    // did, the error text is no 64-digit hash, so it cannot pass for one
    match serde_json::to_string(value) {
        Ok(canon) => sha2::Sha256::digest(canon.as_bytes()).iter().map(|b| format!("{b:02x}")).collect(),
        Err(e) => format!("unhashable: {e}"),
    }
}
