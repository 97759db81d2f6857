//! Summary figures of one flight (issue "Santos–Cunha flight control system", item 3).

use crate::{Reference, RunReport, Sample};
use serde::Serialize;

/// Tracking figures of one axis around one ramp of the reference.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RampMetrics {
    /// Axis, "x", "y" or "z".
    pub axis: &'static str,
    /// Ramp start, s.
    pub t_start_s: f64,
    /// Ramp end, s.
    pub t_end_s: f64,
    /// Tracking error `rbar - r` on this axis at the ramp's end, m (the ramp's steady-state error when it is long enough).
    pub ramp_error_m: f64,
    /// Largest excursion past the ramp's final value after it ends, m (0 if none).
    pub overshoot_m: f64,
    /// Time after the ramp's end until the axis stays within 5 cm of its final value, s
    /// (None if it has not settled by the end of the window: the next move of this axis or t_f).
    pub settling_time_5cm_s: Option<f64>,
}

/// Fractions of applied control samples with each saturation active.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SaturationFractions {
    /// Force command x, y, z (eqs. 34-35).
    pub force: [f64; 3],
    /// Torque command x, y, z (eq. 37).
    pub torque: [f64; 3],
    /// Rotor clamp (negative thrust or speed above the limit).
    pub rotor: f64,
}

/// Summary of one flight (written as `summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlightSummary {
    /// "completed" or "diverged at t = ... s: reason".
    pub outcome: String,
    /// Per ramp and moving axis.
    pub ramps: Vec<RampMetrics>,
    /// Largest angle between z_B and the vertical, deg.
    pub max_inclination_deg: f64,
    /// Smallest thrust command, N.
    pub thrust_cmd_min_n: Option<f64>,
    /// Largest thrust command, N.
    pub thrust_cmd_max_n: Option<f64>,
    /// Largest |torque command| per body axis, N m.
    pub torque_cmd_max_abs_nm: Option<[f64; 3]>,
    /// Saturation time fractions.
    pub saturation_fraction: Option<SaturationFractions>,
    /// |rbar - r| at t_f, m.
    pub final_position_error_m: Option<f64>,
    /// RK4 steps.
    pub steps: usize,
    /// Wall-clock time of the run, s (filled in by the caller).
    pub wall_time_s: f64,
}

const AXES: [&str; 3] = ["x", "y", "z"];
const SETTLE_BAND_M: f64 = 0.05;

/// Computes the summary from the stored samples of a run.
pub fn summarize(samples: &[Sample], reference: &Reference, report: &RunReport) -> FlightSummary {
    let t_f = samples.last().map_or(0.0, |s| s.t_s);
    let ramps = reference.ramps();
    let mut out = Vec::new();
    for (i, (t0, t1, p0, p1)) in ramps.iter().enumerate() {
        for a in 0..3 {
            if (p1[a] - p0[a]).abs() < 1e-12 {
                continue;
            }
            let window_end = ramps[i + 1..].iter().find(|r| (r.3[a] - r.2[a]).abs() > 1e-12).map_or(t_f, |r| r.0);
            let dir = (p1[a] - p0[a]).signum();
            let at_end = samples.iter().rfind(|s| s.t_s <= *t1 + 1e-9);
            let ramp_error_m = at_end.map_or(f64::NAN, |s| s.reference_g.map_or(p1[a], |r| r[a]) - s.position_g[a]);
            let mut overshoot: f64 = 0.0;
            let mut last_out: Option<f64> = None;
            let mut last_t = *t1;
            for s in samples.iter().filter(|s| s.t_s >= *t1 - 1e-9 && s.t_s <= window_end + 1e-9) {
                let e = s.position_g[a] - p1[a];
                overshoot = overshoot.max(e * dir);
                if e.abs() > SETTLE_BAND_M {
                    last_out = Some(s.t_s);
                }
                last_t = s.t_s;
            }
            let settling = match last_out {
                None => Some(0.0),
                Some(t) if t >= last_t - 1e-9 => None,
                Some(t) => Some(t - t1),
            };
            out.push(RampMetrics {
                axis: AXES[a],
                t_start_s: *t0,
                t_end_s: *t1,
                ramp_error_m,
                overshoot_m: overshoot,
                settling_time_5cm_s: settling,
            });
        }
    }
    let max_incl = samples.iter().map(|s| s.attitude.inclination_rad()).fold(0.0, f64::max).to_degrees();
    let controls: Vec<_> = samples.iter().filter_map(|s| s.control).collect();
    let has_ctl = !controls.is_empty();
    let thrust_min = controls.iter().map(|c| c.thrust_n).reduce(f64::min);
    let thrust_max = controls.iter().map(|c| c.thrust_n).reduce(f64::max);
    let torque_max = has_ctl.then(|| {
        let mut m = [0.0f64; 3];
        for c in &controls {
            for i in 0..3 {
                m[i] = m[i].max(c.torque_b_nm[i].abs());
            }
        }
        m
    });
    let n = report.control_samples.max(1) as f64;
    let c = &report.saturation_counts;
    let saturation = has_ctl.then(|| SaturationFractions {
        force: c.force_axis.map(|k| k as f64 / n),
        torque: c.torque_axis.map(|k| k as f64 / n),
        rotor: c.rotor as f64 / n,
    });
    let final_err = samples.last().and_then(|s| s.reference_g.map(|r| (r - s.position_g).norm()));
    let outcome = report.outcome.to_string();
    FlightSummary {
        outcome,
        ramps: out,
        max_inclination_deg: max_incl,
        thrust_cmd_min_n: thrust_min,
        thrust_cmd_max_n: thrust_max,
        torque_cmd_max_abs_nm: torque_max,
        saturation_fraction: saturation,
        final_position_error_m: final_err,
        steps: report.steps,
        wall_time_s: 0.0,
    }
}
