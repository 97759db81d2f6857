//! The controller interface shared by every law.

use crate::Vec6;
use airship_math::{Mat3, Vec3};

/// What a controller measures (perfect state feedback, as in both papers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Position of the CM in G, m.
    pub position_g: Vec3,
    /// Velocity in G, m/s.
    pub velocity_g: Vec3,
    /// Attitude `D = D^{B/G}`.
    pub attitude: Mat3,
    /// Angular velocity in B, rad/s.
    pub angular_velocity_b: Vec3,
}

/// The reference at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSample {
    /// Commanded position `rbar` in G, m.
    pub position_g: Vec3,
    /// Its time derivative in G, m/s.
    pub velocity_g: Vec3,
    /// Its second derivative in G, m/s^2.
    pub acceleration_g: Vec3,
    /// Its third derivative in G, m/s^3 (the Hua laws' analytic gammadot needs it).
    pub jerk_g: Vec3,
    /// Heading command `psibar`, rad.
    pub heading_rad: f64,
}

/// Which saturations were active at one controller sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SaturationFlags {
    /// Force command clamped on G axis x, y, z (eqs. 34-35).
    pub force: [bool; 3],
    /// Torque command clamped on B axis x, y, z (eq. 37).
    pub torque: [bool; 3],
    /// Some rotor command clamped at 0 thrust or at omegabar_max (allocation infeasible).
    pub rotor: bool,
}

/// What a controller returns at one sample: the rotor commands applied to the plant
/// and the intermediate commands, for logging.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// Rotor speed commands omegabar_1..6, rad/s, already clamped to `[0, omegabar_max]`.
    pub rotor_commands_rad_s: Vec6,
    /// Total thrust magnitude command `Fbar^c`, N.
    pub thrust_n: f64,
    /// Torque command `Tbar^c_b`, N m, body frame.
    pub torque_b_nm: Vec3,
    /// Commanded attitude `Dbar^{B/G}`.
    pub attitude_command: Mat3,
    /// Euler 1-2-3 angles of the attitude error `Dtilde = D Dbar^T`, rad.
    pub attitude_error_rad: Vec3,
    /// Saturations active at this sample.
    pub saturation: SaturationFlags,
}

/// A sampled-data flight controller: called once per control period with the
/// measurement at that instant; its output is held until the next call.
pub trait Controller: Send {
    /// Short name, e.g. `"santos_cunha"`.
    fn name(&self) -> &str;
    /// Computes the commands at time `t_s` (and advances any internal state).
    fn update(&mut self, t_s: f64, measurement: &Measurement, reference: &ReferenceSample) -> ControlOutput;
    /// Returns the controller to its state at t = 0.
    fn reset(&mut self);
    /// The rotor commands the controller would hold before its first sample (its t = 0 trim).
    fn initial_rotor_commands(&self) -> Vec6;
}
