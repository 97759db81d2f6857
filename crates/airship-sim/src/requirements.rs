//! Requirements on a flight: a named limit state `metric below threshold` (or above), its
//! margin (signed distance to the threshold in the metric's unit, >= 0 when met) and its
//! verdict. The metrics are computed in one place, [`crate::FlightMetrics::value`]; the catalogue
//! is [`Metric`].

use crate::{Reference, SimConfig, SimError};
use serde::{Deserialize, Serialize};

/// A per-flight metric; the unit ends each name (docs/requirements.md defines each).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// Largest `|rbar - r|` over the window, m.
    MaxTrackingErrorM,
    /// RMS of `|rbar - r|` over the window's output samples, m.
    RmsTrackingErrorM,
    /// `|rbar - r|` at the last output sample, m.
    FinalPositionErrorM,
    /// Largest angle of z_B from the vertical over the window, deg.
    MaxInclinationDeg,
    /// Smallest height z in G (z up) over the window, m.
    MinAltitudeM,
    /// Largest height z in G over the window, m.
    MaxAltitudeM,
    /// Time with the `channel` clamped (counted per control sample over the whole flight), s.
    SaturatedTimeS,
    /// Largest thrust command over the window, N.
    MaxThrustN,
    /// After the end of move `segment` of the reference (1-based), the time until `|rbar - r|`
    /// stays within `tolerance_m` (default 0.05) up to the next move or t_f, s (infinite if never).
    SettlingTimeS,
    /// `int sum_i k_tau omega_i^3 dt`, the rotors' aerodynamic power (drag torque times speed)
    /// integrated by the trapezoid rule on the output samples over the window, J.
    ControlEnergyJ,
}

impl Metric {
    /// Its JSON name (and the column name in `samples.csv`, with the requirement's name).
    pub fn name(self) -> &'static str {
        match self {
            Metric::MaxTrackingErrorM => "max_tracking_error_m",
            Metric::RmsTrackingErrorM => "rms_tracking_error_m",
            Metric::FinalPositionErrorM => "final_position_error_m",
            Metric::MaxInclinationDeg => "max_inclination_deg",
            Metric::MinAltitudeM => "min_altitude_m",
            Metric::MaxAltitudeM => "max_altitude_m",
            Metric::SaturatedTimeS => "saturated_time_s",
            Metric::MaxThrustN => "max_thrust_n",
            Metric::SettlingTimeS => "settling_time_s",
            Metric::ControlEnergyJ => "control_energy_j",
        }
    }
    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Metric::MaxTrackingErrorM | Metric::RmsTrackingErrorM | Metric::FinalPositionErrorM => "m",
            Metric::MinAltitudeM | Metric::MaxAltitudeM => "m",
            Metric::MaxInclinationDeg => "deg",
            Metric::SaturatedTimeS | Metric::SettlingTimeS => "s",
            Metric::MaxThrustN => "N",
            Metric::ControlEnergyJ => "J",
        }
    }
    fn takes_window(self) -> bool {
        !matches!(self, Metric::FinalPositionErrorM | Metric::SaturatedTimeS | Metric::SettlingTimeS)
    }
}

/// A command channel whose clamping a requirement can bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Force command, G axis x (eqs. 34-35).
    ForceX,
    /// Force command, G axis y.
    ForceY,
    /// Force command, G axis z.
    ForceZ,
    /// Some force axis.
    Force,
    /// Torque command, B axis x (eq. 37).
    TorqueX,
    /// Torque command, B axis y.
    TorqueY,
    /// Torque command, B axis z.
    TorqueZ,
    /// Some torque axis.
    Torque,
    /// Some rotor command (allocation infeasible).
    Rotor,
}

/// A named limit state on a flight metric (`requirements[]` of a scenario).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Requirement {
    /// Its name (in verdicts, `summary.json`, the columns of `samples.csv` and figure file names): 1 to 64 letters, digits, `_`, `-` or `.`, unique ignoring case.
    pub name: String,
    /// The metric.
    pub metric: Metric,
    /// The time window `[from, to]` in s (default: the whole flight), for windowed metrics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_s: Option<[f64; 2]>,
    /// The channel of `saturated_time_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channel: Option<Channel>,
    /// The move of the reference (1-based) for `settling_time_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segment: Option<usize>,
    /// The band of `settling_time_s`, m (default 0.05).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance_m: Option<f64>,
    /// Met when the metric is at most this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub below: Option<f64>,
    /// Met when the metric is at least this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub above: Option<f64>,
}

/// PASS or FAIL.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum Verdict {
    /// The margin is >= 0.
    Pass,
    /// The margin is < 0, or the metric could not be computed (the flight diverged).
    Fail,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Verdict::Pass => "PASS",
            Verdict::Fail => "FAIL",
        })
    }
}

/// One requirement evaluated on one flight.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RequirementResult {
    /// The requirement's name.
    pub name: String,
    /// The metric (written by its name).
    pub metric: Metric,
    /// The metric's value (in its unit).
    pub value: f64,
    /// `below` or `above`.
    pub bound: &'static str,
    /// The threshold.
    pub threshold: f64,
    /// Signed distance to the threshold, in the metric's unit: `threshold - value` for `below`,
    /// `value - threshold` for `above`; NaN if the value is not a number.
    pub margin: f64,
    /// The verdict.
    pub verdict: Verdict,
}

impl Requirement {
    /// The column of this requirement's metric in per-realization tables (`samples.csv`):
    /// `NAME_METRIC`.
    pub fn value_column(&self) -> String {
        format!("{}_{}", self.name, self.metric.name())
    }

    /// The column of its margin: `NAME_margin_UNIT` (the margin is in the metric's unit).
    pub fn margin_column(&self) -> String {
        format!("{}_margin_{}", self.name, self.metric.unit().to_lowercase())
    }

    /// Checks the requirement against the flight's timing and reference; the error names the
    /// field (relative to the requirement) and the allowed range.
    pub fn check(&self, cfg: &SimConfig, reference: &Reference) -> Result<(), SimError> {
        let err = |field, value, allowed: &'static str| Err(SimError::OutOfRange { field, value, allowed: allowed.into() });
        match (self.below, self.above) {
            (Some(_), Some(_)) | (None, None) => return err("below", f64::NAN, "exactly one of below and above"),
            (Some(x), None) | (None, Some(x)) if !x.is_finite() => return err("below", x, "a finite threshold"),
            _ => {}
        }
        if let Some([a, b]) = self.window_s {
            if !self.metric.takes_window() {
                return err("window_s", a, "no window: this metric is over the whole flight");
            }
            if !(a.is_finite() && b.is_finite() && 0.0 <= a && a < b && a <= cfg.t_final_s()) {
                return err("window_s", b, "[from, to] with 0 <= from < to and from <= t_final_s");
            }
        }
        if (self.metric == Metric::SaturatedTimeS) != self.channel.is_some() {
            return err("channel", f64::NAN, "a channel (force_x.. torque_z, force, torque, rotor) with saturated_time_s, and only then");
        }
        if self.metric == Metric::SettlingTimeS {
            let moves = reference.ramps().len();
            match self.segment {
                Some(k) if (1..=moves).contains(&k) => {}
                other => return err("segment", other.map_or(f64::NAN, |k| k as f64), "a move of the reference, 1..=its number of moves"),
            }
            if let Some(t) = self.tolerance_m.filter(|t| !(t.is_finite() && *t > 0.0)) {
                return err("tolerance_m", t, "a finite number > 0");
            }
        } else if self.segment.is_some() || self.tolerance_m.is_some() {
            return err("segment", f64::NAN, "segment and tolerance_m only with settling_time_s");
        }
        Ok(())
    }

    /// Its bound, `below` or `above`, and the threshold (NaN if it states neither, which
    /// [`Requirement::check`] refuses).
    pub fn bound(&self) -> (&'static str, f64) {
        match (self.below, self.above) {
            (Some(t), _) => ("below", t),
            (None, Some(t)) => ("above", t),
            (None, None) => ("below", f64::NAN),
        }
    }

    /// The requirement evaluated at metric value `value`.
    pub fn evaluate(&self, value: f64) -> RequirementResult {
        let (bound, threshold) = self.bound();
        let margin = if bound == "above" { value - threshold } else { threshold - value };
        let verdict = if margin >= 0.0 { Verdict::Pass } else { Verdict::Fail };
        RequirementResult { name: self.name.clone(), metric: self.metric, value, bound, threshold, margin, verdict }
    }

    /// The default requirements of a scenario that states none (the physical ones): the
    /// inclination under the controller's bound `phi_max_deg` (if it has one), and each force
    /// axis clamped for at most 5% of the flight `t_final_s`. (Divergence fails every requirement.)
    pub fn defaults(phi_max_deg: Option<f64>, t_final_s: f64) -> Vec<Requirement> {
        let base = |name: &str, metric| Requirement {
            name: name.into(),
            metric,
            window_s: None,
            channel: None,
            segment: None,
            tolerance_m: None,
            below: None,
            above: None,
        };
        let mut out = Vec::new();
        if let Some(phi) = phi_max_deg {
            out.push(Requirement { below: Some(phi), ..base("inclination_within_phi_max", Metric::MaxInclinationDeg) });
        }
        for (name, ch) in
            [("force_x_saturation", Channel::ForceX), ("force_y_saturation", Channel::ForceY), ("force_z_saturation", Channel::ForceZ)]
        {
            out.push(Requirement { channel: Some(ch), below: Some(0.05 * t_final_s), ..base(name, Metric::SaturatedTimeS) });
        }
        out
    }
}
