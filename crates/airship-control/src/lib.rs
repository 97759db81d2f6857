//! # airship-control — the flight controllers
//!
//! Control laws that turn a measured state and a reference into rotor speed commands.
//! A controller holds its **own nominal model** ([`NominalAirship`]): masses, densities,
//! geometry as the designer believes them, never the true plant's. This crate depends
//! on `airship-math` and `airship-model` only; it never imports the plant, the closed loop or the UQ engine.
//!
//! - [`santos_cunha`]: the hierarchy of Santos & Cunha (2019) sec. 3 — saturated
//!   position law (eqs. 32-35), attitude-command generation (eqs. 39-42),
//!   feedback-linearised saturated attitude law (eqs. 37-38).
//! - [`allocation`]: minimum-norm allocation (eq. 44) and conversion to clamped rotor speeds
//!   (from `airship-model`, which the plant shares).
//! - [`hua`], [`hua_airship`]: the Hua–Hamel–Morin–Samson family and its airship adaptation.
//! - [`estimation`]: the Kalman filter on position and velocity and the complementary filter
//!   on attitude a controller flies on when sensing is not perfect.
//! - [`Controller`]: the interface every law implements; [`LoopDriver`]: what a closed loop
//!   asks of a law, for one realization or one per SIMD lane.

#![deny(missing_docs)]

pub mod error;
pub mod estimation;
pub mod hua;
pub mod hua_airship;
pub mod interface;
pub mod nominal;
pub mod santos_cunha;

pub use airship_model::allocation;
pub use airship_model::{AllocationError, MinNormAllocator, Vec6};
pub use error::ControlError;
pub use interface::{ControlOutput, Controller, LoopDriver, Measurement, ReferenceSample, SaturationFlags};
pub use nominal::NominalAirship;
pub use santos_cunha::{SantosCunha, SantosCunhaGains};

/// The 4x6 allocation matrix Gamma.
pub type Mat4x6 = airship_model::Mat4x6;
