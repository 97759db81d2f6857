//! # airship-plant — the true vehicle
//!
//! The six-DOF Newton–Euler model of the hexa-rotor airship of Santos & Cunha (2019),
//! section 2, with the errata fixed as docs/model.md lists:
//! rotor first-order lag, the allocation matrix, aerostatic lift and restoring torque,
//! gravity, gyroscopic rotor momentum and the full 6x6 added mass of the oblate
//! spheroid, densities from the ideal-gas law; the state steps by the RK4 of `airship-model`
//! (projected back onto SO(3)). Gamma, the mass and the buoyancy formulas come from
//! `airship-model`, which the controllers' nominal models share.
//!
//! This crate knows nothing of controllers, references, scenarios or files: it maps
//! (state, rotor speed commands) to a state derivative. Frames and sign conventions
//! are those of `airship-math`.

#![deny(missing_docs)]

pub mod added_mass;
pub mod aerostatics;
pub mod atmosphere;
pub mod dynamics;
pub mod error;
pub mod fault;
pub mod params;
pub mod rotor;
pub mod vtol;

pub use added_mass::{AddedMassModel, SpheroidAddedMass};
pub use airship_model::{OdeState, allocation_matrix, rk4_step, translational_mass_kg};
pub use atmosphere::{Atmosphere, R_AIR_J_KG_K, R_HELIUM_J_KG_K};
pub use dynamics::{AirshipModel, AirshipState, AirshipStateDot, PlantKernel, RotorVector, clamp_rotor_commands, hull_drag_force_b};
pub use error::PlantError;
pub use fault::{FaultKind, RotorFault, RotorFaults};
pub use params::{AirshipParams, HullDrag, RotorValues};

/// 6-vector (rotor quantities, or a [force; torque] wrench).
pub type Vec6 = nalgebra::Vector6<f64>;
/// 6x6 matrix (mass matrices in body frame, order `[v_b; Omega_b]`).
pub type Mat6 = nalgebra::Matrix6<f64>;
/// The 4x6 allocation matrix type.
pub type Mat4x6 = nalgebra::Matrix4x6<f64>;
