//! Open-loop rotor speed schedules (no controller).

use airship_control::Vec6;
use serde::{Deserialize, Serialize};

/// A multiplicative change of some rotors' speed commands over a time window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RotorStep {
    /// Rotor numbers, 1..=6.
    pub rotors: Vec<usize>,
    /// Factor applied to the base command.
    pub factor: f64,
    /// Window start, s (inclusive).
    pub start_s: f64,
    /// Window end, s (exclusive).
    pub end_s: f64,
}

/// Rotor speed commands as a function of time: a base (the hover trim) times the
/// factors of the steps whose window contains `t`.
#[derive(Clone, Debug, PartialEq)]
pub struct RotorSchedule {
    /// Base commands, rad/s.
    pub base_rad_s: Vec6,
    /// Steps.
    pub steps: Vec<RotorStep>,
}

impl RotorSchedule {
    /// Commands at `t_s`.
    pub fn commands_at(&self, t_s: f64) -> Vec6 {
        let mut w = self.base_rad_s;
        for s in &self.steps {
            if t_s >= s.start_s && t_s < s.end_s {
                for &i in &s.rotors {
                    w[i - 1] *= s.factor;
                }
            }
        }
        w
    }
}
