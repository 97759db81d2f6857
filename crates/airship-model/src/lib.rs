//! # airship-model — the vehicle model the plant and the controllers share
//!
//! The formulas that both the true plant (`airship-plant`) and a controller's nominal model
//! (`airship-control`) are built from, each written once: the allocation matrix Gamma
//! (Santos–Cunha eqs. 5-6), the minimum-norm allocation (eq. 44) and the hover trim it gives,
//! the rotor speeds from thrusts, the translational mass and the buoyancy (eqs. 7, 11), and
//! the fixed-step RK4 step. The plant evaluates them at the true parameters and densities, a
//! controller at its beliefs; neither imports the other.
//!
//! This crate depends on `airship-math` only. Frames and sign conventions are those of
//! `airship-math`.

#![deny(missing_docs)]

pub mod allocation;
pub mod fault_tolerant;
pub mod geometry;
pub mod mass;
pub mod ode;

pub use allocation::{AllocationError, MinNormAllocator, allocate_min_norm, hover_trim, rotor_commands};
pub use fault_tolerant::{Allocation, FaultTolerantAllocator, HoverMargins, LaneAllocators, allocate_rotor_commands, hover_margins};
pub use geometry::{allocation_matrix, allocation_matrix_per_rotor};
pub use mass::{buoyancy_n, translational_mass_kg};
pub use ode::{OdeState, rk4_step};

/// Six rotor quantities, rotor 1 first.
pub type Vec6 = nalgebra::Vector6<f64>;
/// The 4x6 allocation matrix Gamma.
pub type Mat4x6 = nalgebra::Matrix4x6<f64>;
