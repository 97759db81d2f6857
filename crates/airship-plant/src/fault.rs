//! Rotor faults of the true plant: a rotor switched off, stuck, or losing effectiveness at a
//! given time. The plant is the truth; a controller learns of a fault only when the loop tells
//! it (after the fault's detection delay, or never).
//!
//! - **Off**: from the fault on, the rotor's speed command is zero, so its speed decays with
//!   its own time constant (eq. 4 with `omegabar = 0`): `omega(t) = omega_0 exp(-(t - t_f)/tau)`.
//! - **Stuck**: the rotor keeps the speed it had at the fault (its command is held at
//!   `omega(t_f) / k_omega`, so eq. 4 gives `omegadot = 0` to round-off), whatever is commanded.
//! - **Loss of effectiveness** `e in [0, 1)`: its thrust and drag torque coefficients are
//!   scaled by `e` (eqs. 2-3: `f = e k_f omega^2`, `tau = e k_tau omega^2`); the speed follows
//!   the command as before.
//!
//! A fault takes effect at the first control instant at or after its time (the loop's
//! resolution, 10 ms in the paper), and so does its detection.

/// What happens to a rotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// Commanded to zero speed from the fault on.
    Off,
    /// Held at its speed at the fault.
    Stuck,
    /// Thrust and torque coefficients scaled by `effectiveness` in `[0, 1)`.
    LossOfEffectiveness {
        /// Remaining fraction of thrust and torque.
        effectiveness: f64,
    },
}

impl FaultKind {
    /// The fraction of the rotor's thrust a controller that knows of the fault can still
    /// command: 0 for a rotor off or stuck (a stuck rotor's constant thrust is not at its
    /// disposal), `e` for a loss of effectiveness.
    pub fn usable_effectiveness(&self) -> f64 {
        match self {
            FaultKind::Off | FaultKind::Stuck => 0.0,
            FaultKind::LossOfEffectiveness { effectiveness } => *effectiveness,
        }
    }
}

/// One rotor's fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorFault {
    /// Time of the fault, s (>= 0).
    pub at_s: f64,
    /// What happens.
    pub kind: FaultKind,
    /// Delay after which the controller is told, s; `None`: never.
    pub detection_delay_s: Option<f64>,
}

impl RotorFault {
    /// The time the controller learns of it, s (`None`: never).
    pub fn detected_at_s(&self) -> Option<f64> {
        self.detection_delay_s.map(|d| self.at_s + d)
    }
}

/// The fault schedule of a vehicle: at most one fault per rotor (rotor 1 first).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RotorFaults {
    /// Rotor `i`'s fault, if any (index 0 is rotor 1).
    pub rotors: [Option<RotorFault>; 6],
}

impl RotorFaults {
    /// No fault at all (every flight before faults existed).
    pub fn none() -> Self {
        RotorFaults::default()
    }
    /// True if some rotor has a fault.
    pub fn any(&self) -> bool {
        self.rotors.iter().any(Option::is_some)
    }
    /// The faults, as `(rotor index 0..6, fault)`.
    pub fn iter(&self) -> impl Iterator<Item = (usize, &RotorFault)> {
        self.rotors.iter().enumerate().filter_map(|(i, f)| f.as_ref().map(|f| (i, f)))
    }
}
