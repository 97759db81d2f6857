//! # airship-scenario — what a user writes, checked before anything runs
//!
//! The JSON scenario format (typed, `deny_unknown_fields`, units in every key), its
//! validation (every error names the file, the field path and the allowed range, or the
//! line and column of a syntax error), its JSON Schema, the built-in scenarios embedded
//! in the binary, and the assembly of a scenario into the closed loop of `airship-sim`
//! and the Monte Carlo study of `airship-uq` ([`study`]).
//!
//! This crate does no file output: writing CSV, figures and reports is the CLI's job.

#![deny(missing_docs)]

pub mod builtin;
pub mod error;
pub mod shard;
pub mod spec;
pub mod study;
pub mod vtol;

pub use error::ScenarioError;
pub use spec::{DriverSpec, ReferenceSpec, Scenario, SimulationSpec, UqInputs, UqSpec};
pub use vtol::{AnyScenario, VtolScenario};
