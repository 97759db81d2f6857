//! # airship-sim — the closed loop
//!
//! Joins a plant (`airship-plant`), a driver (a controller from `airship-control`, or
//! an open-loop rotor schedule) and a reference trajectory into a sampled-data
//! simulation: the driver is sampled every control period and its rotor commands are
//! held (zero-order hold) over `substeps` RK4 steps of the plant. Output samples are
//! handed to an observer as they are produced, so callers choose whether to store
//! them (a single run) or fold them into statistics (a Monte Carlo study).
//!
//! This crate knows no files, no JSON and no statistics.

#![deny(missing_docs)]

pub mod closed_loop;
pub mod fixtures;
pub mod metrics;
pub mod nominal;
pub mod open_loop;
pub mod reference;
pub mod requirements;
pub mod sensing;
pub mod vtol;
pub mod wind;

pub use airship_control::LoopDriver;
pub use closed_loop::{
    Calm, DIVERGED_POSITION_M, DIVERGED_RATE_RAD_S, DivergenceReason, Driver, LaneDriver, LaneLoop, LaneWinds, MAX_OUTPUT_INTERVALS,
    MAX_STEPS, Observer, PerLane, RunOutcome, RunReport, SO3_TOLERANCE, Sample, SaturationCounts, SimConfig, SimError, WindSource,
    divergence_of, initial_state, preferred_lanes, run_lanes_dispatch, run_lanes_dispatch_dyn,
};
#[cfg(feature = "fly")]
pub use closed_loop::{run, run_in_wind, run_sensed};
pub use metrics::{FlightMetrics, FlightSummary, MetricContext, summarize};
pub use nominal::nominal_model;
pub use open_loop::{RotorSchedule, RotorStep};
pub use reference::{Reference, Waypoint, WaypointPath};
pub use requirements::{Channel, Metric, Requirement, RequirementResult, Verdict};
pub use sensing::{SensorPlan, SensorSpec, SensorSuite};
