//! The Hua–Hamel–Morin–Samson (2009) controller family for thrust-propelled vehicles
//! ("Control of thrust-propelled underactuated vehicles", INRIA RR-6453), with the
//! choices of docs/reproduction.md.
//!
//! **Frames** (the paper's): inertial `I` is NED (z down), body `B` has the thrust along
//! `-k_B`; `R` is the *active* rotation body -> inertial (`R = D^T` in the convention of
//! `airship-math`), `Rdot = R S(omega)`. A z-up vehicle is adapted by a rotation of pi about
//! x of both frames ([`FrameAdapter`]), not by another copy of the laws.
//!
//! The model (paper eq. 5): `xddot = -u R e3 + gamma_e`, `u = T/m`. Each mode builds the
//! vector `gamma` (in I) and its analytic derivative `gammadot`, and a velocity error `nu`
//! (in B); [`outer_law`] turns them into `u, omega_1, omega_2` (eqs. 7, 11, 22, 23 with the
//! section-4 robustification eqs. 24-30). [`inner_loop_torque`] is eq. (37).
//!
//! Split by the paper's concepts: [`choice`] (the two-way choices as enums), [`gains`] (the gains and shaping functions), [`tuning`]
//! (appendix A.10), [`state`] (modes, estimates, the internal state and what the law sees),
//! [`laws`] (Props. 1-5 with the section-4 robustification, eq. 37, one whole sample),
//! [`observer`] (the internal states' derivatives), [`frame`] (the z-up adapter).

pub mod choice;
pub mod frame;
pub mod gains;
pub mod laws;
pub mod observer;
pub mod state;
pub mod tuning;

pub use choice::{Integrator, ThrustSign};
pub use frame::FrameAdapter;
pub use gains::HuaGains;
pub use laws::{GammaTerms, HuaCommand, gamma_terms, hua_command, inner_loop_torque, integrator_zddot, outer_law, thrust_direction_law};
pub use observer::{gamma_estimate, internal_derivative};
pub use state::{GammaEstimate, HuaInternal, HuaMode, HuaReference, HuaState};
pub use tuning::{TunedGains, a10_polynomials, tune_a10};
