//! The controller interface shared by every law.

use crate::Vec6;
use airship_math::{Real, Vec3};
use nalgebra::{Matrix3, Vector3, Vector6};

/// What a controller measures (perfect state feedback, as in both papers); `T = F64x4` holds
/// four realizations in lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<T: Real = f64> {
    /// Position of the CM in G, m.
    pub position_g: Vector3<T>,
    /// Velocity in G, m/s.
    pub velocity_g: Vector3<T>,
    /// Attitude `D = D^{B/G}`.
    pub attitude: Matrix3<T>,
    /// Angular velocity in B, rad/s.
    pub angular_velocity_b: Vector3<T>,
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

/// Which saturations were active at one controller sample (`B` is `bool`, or a lane mask).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SaturationFlags<B = bool> {
    /// Force command clamped on G axis x, y, z (eqs. 34-35).
    pub force: [B; 3],
    /// Torque command clamped on B axis x, y, z (eq. 37).
    pub torque: [B; 3],
    /// Some rotor command clamped at 0 thrust or at omegabar_max (allocation infeasible).
    pub rotor: B,
}

/// What a controller returns at one sample: the rotor commands applied to the plant
/// and the intermediate commands, for logging.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput<T: Real = f64> {
    /// Rotor speed commands omegabar_1..6, rad/s, already clamped to `[0, omegabar_max]`.
    pub rotor_commands_rad_s: Vector6<T>,
    /// Total thrust magnitude command `Fbar^c`, N.
    pub thrust_n: T,
    /// Torque command `Tbar^c_b`, N m, body frame.
    pub torque_b_nm: Vector3<T>,
    /// Commanded attitude `Dbar^{B/G}`.
    pub attitude_command: Matrix3<T>,
    /// Euler 1-2-3 angles of the attitude error `Dtilde = D Dbar^T`, rad.
    pub attitude_error_rad: Vector3<T>,
    /// Saturations active at this sample.
    pub saturation: SaturationFlags<T::SimdBool>,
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
    /// The loop reports that rotor `rotor` (0-based) now gives only `effectiveness` (in
    /// `[0, 1)`; 0: lost) of its thrust; a controller that can, re-allocates. Default: ignored.
    fn rotor_fault_detected(&mut self, _rotor: usize, _effectiveness: f64) {}
}

/// What a sampled-data loop asks of whatever drives the rotors, for one realization
/// (`T = f64`) or one per SIMD lane (`T = F64x4`, `F64x8`): a law generic over `T` carries
/// out in each lane exactly the operations of its `f64` instance, so the lanes' bits are those
/// of flying alone.
pub trait LoopDriver<T: Real> {
    /// Returns to the state at t = 0.
    fn reset(&mut self);
    /// Commands held before the first sample, rad/s.
    fn initial_commands(&self) -> Vector6<T>;
    /// Rotor commands at a control instant `t_s`, rad/s; a controller also writes its outputs
    /// to `out` (in place: they are large for lanes), an open-loop schedule leaves it `None`.
    fn sample(
        &mut self,
        t_s: f64,
        measurement: &Measurement<T>,
        reference: &ReferenceSample,
        out: &mut Option<ControlOutput<T>>,
    ) -> Vector6<T>;
    /// The loop reports that rotor `rotor` (0-based) now gives only `effectiveness` of its
    /// thrust (0: lost) in the lanes of the bit mask `lanes` (bit `l`: lane `l`; for `f64`,
    /// bit 0), see [`Controller::rotor_fault_detected`]. Default: ignored.
    fn rotor_fault_detected(&mut self, _lanes: u64, _rotor: usize, _effectiveness: f64) {}
}

/// Any [`Controller`] drives one realization.
impl LoopDriver<f64> for dyn Controller {
    fn reset(&mut self) {
        Controller::reset(self);
    }
    fn initial_commands(&self) -> Vec6 {
        self.initial_rotor_commands()
    }
    fn sample(&mut self, t_s: f64, m: &Measurement, r: &ReferenceSample, out: &mut Option<ControlOutput>) -> Vec6 {
        out.insert(self.update(t_s, m, r)).rotor_commands_rad_s
    }
    fn rotor_fault_detected(&mut self, lanes: u64, rotor: usize, effectiveness: f64) {
        if lanes & 1 != 0 {
            Controller::rotor_fault_detected(self, rotor, effectiveness);
        }
    }
}

/// The [`Controller`] of a lane-generic law at `f64`: `update` is the law's own `step` (the
/// sample its [`LoopDriver`] takes), `reset` and the initial commands are its `LoopDriver`'s.
macro_rules! controller_of_lane_law {
    ($law:ident, $name:literal) => {
        impl $crate::Controller for $law {
            fn name(&self) -> &str {
                $name
            }
            fn update(&mut self, _t_s: f64, m: &$crate::Measurement, r: &$crate::ReferenceSample) -> $crate::ControlOutput {
                self.step(m, r)
            }
            fn reset(&mut self) {
                $crate::LoopDriver::<f64>::reset(self);
            }
            fn initial_rotor_commands(&self) -> $crate::Vec6 {
                $crate::LoopDriver::<f64>::initial_commands(self)
            }
            fn rotor_fault_detected(&mut self, rotor: usize, effectiveness: f64) {
                $crate::LoopDriver::<f64>::rotor_fault_detected(self, 1, rotor, effectiveness);
            }
        }
    };
}
pub(crate) use controller_of_lane_law;
