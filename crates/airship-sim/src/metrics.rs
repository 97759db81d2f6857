//! Figures of one flight: the running metrics a study keeps per realization
//! ([`FlightMetrics`]), and the summary of a single flight ([`summarize`]).

use crate::requirements::{Channel, Metric, Requirement, RequirementResult, Verdict};
use crate::{Reference, RunOutcome, RunReport, Sample, SimConfig};
use airship_math::Vec3;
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
    /// Per ramp and moving axis, of the ramps that end within the flight.
    pub ramps: Vec<RampMetrics>,
    /// Ramps (per moving axis) that end after the flight's last sample: not summarized (their
    /// end, overshoot and settling were never flown; a slow reference was reported as settled
    /// at ramps that had not begun).
    pub ramps_after_flight: usize,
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

/// The running figures of one flight, fed its output samples in order (a study's
/// realization keeps one; nothing in it depends on the samples being stored).
#[derive(Clone, Debug, PartialEq)]
pub struct FlightMetrics {
    /// `|r|^2` at each sample, m^2 (integrated for the convergence metric delta_p, eq. 61).
    position_sq_m2: Vec<f64>,
    /// `|eps|^2` of the Euler 1-2-3 attitude at each sample, rad^2 (for delta_a, eq. 62).
    attitude_sq_rad2: Vec<f64>,
    /// Sum over samples of `|rbar - r|^2`, m^2.
    tracking_error_sq_sum_m2: f64,
    /// Largest `|rbar - r|`, m.
    tracking_error_max_m: f64,
    /// Largest `|rbar - r|` from `late_from_s` on, m.
    tracking_error_late_max_m: f64,
    /// Start of the last quarter of the flight, s.
    late_from_s: f64,
    /// Largest inclination of z_B from the vertical, rad.
    inclination_max_rad: f64,
    /// Largest thrust command, N (-inf before the first sample with a controller).
    thrust_cmd_max_n: f64,
    /// Position at the last sample, m, G.
    last_position_g: Vec3,
    /// Per output sample: time s, `|rbar - r|` m (NaN without a reference), height z m (G is
    /// z-up), inclination rad, thrust command N (NaN without a controller), `omega_i^3` of each
    /// rotor (rad/s)^3: what the windowed metrics of [`crate::requirements::Metric`] are computed from.
    series: Vec<[f64; 11]>,
}

/// What a metric needs besides the samples: the flight's report, timing and reference, and
/// the true rotors' drag coefficient (for the control energy).
#[derive(Clone, Copy, Debug)]
pub struct MetricContext<'a> {
    /// How the flight ended and its saturation counts.
    pub report: &'a RunReport,
    /// The timing.
    pub cfg: &'a SimConfig,
    /// The reference flown.
    pub reference: &'a Reference,
    /// k_tau of each true rotor, N m/(rad/s)^2.
    pub torque_coeff_nm_per_rad2_s2: [f64; 6],
}

const S_T: usize = 0;
const S_ERR: usize = 1;
const S_Z: usize = 2;
const S_INCL: usize = 3;
const S_THRUST: usize = 4;
const S_CUBE: usize = 5;

impl FlightMetrics {
    /// Empty, for a flight of `cfg`'s timing.
    pub fn new(cfg: &SimConfig) -> Self {
        Self::with_horizon(cfg.t_final_s(), cfg.n_samples())
    }

    /// Empty, for a flight to `t_final_s` with room for `n` samples.
    pub fn with_horizon(t_final_s: f64, n: usize) -> Self {
        FlightMetrics {
            position_sq_m2: Vec::with_capacity(n),
            attitude_sq_rad2: Vec::with_capacity(n),
            tracking_error_sq_sum_m2: 0.0,
            tracking_error_max_m: 0.0,
            tracking_error_late_max_m: 0.0,
            late_from_s: 0.75 * t_final_s,
            inclination_max_rad: 0.0,
            thrust_cmd_max_n: f64::NEG_INFINITY,
            last_position_g: Vec3::zeros(),
            series: Vec::with_capacity(n),
        }
    }

    /// Adds one output sample (a sample without a reference, as in open loop, adds no
    /// tracking error; one without a controller no thrust).
    #[inline]
    pub fn observe(&mut self, s: &Sample) {
        let a = s.attitude.as_vector();
        self.position_sq_m2.push(s.position_g.norm_squared());
        self.attitude_sq_rad2.push(a.norm_squared());
        if let Some(r) = s.reference_g {
            let e = (r - s.position_g).norm();
            self.tracking_error_sq_sum_m2 += e * e;
            self.tracking_error_max_m = self.tracking_error_max_m.max(e);
            if s.t_s >= self.late_from_s - 1e-9 {
                self.tracking_error_late_max_m = self.tracking_error_late_max_m.max(e);
            }
        }
        let inclination = s.attitude.inclination_rad();
        self.inclination_max_rad = self.inclination_max_rad.max(inclination);
        if let Some(c) = &s.control {
            self.thrust_cmd_max_n = self.thrust_cmd_max_n.max(c.thrust_n);
        }
        self.last_position_g = s.position_g;
        let err = s.reference_g.map_or(f64::NAN, |r| (r - s.position_g).norm());
        let thrust = s.control.as_ref().map_or(f64::NAN, |c| c.thrust_n);
        let w = &s.rotor_speeds_rad_s;
        let c = |i: usize| w[i] * w[i] * w[i];
        self.series.push([s.t_s, err, s.position_g.z, inclination, thrust, c(0), c(1), c(2), c(3), c(4), c(5)]);
    }

    /// The value of `req`'s metric for this flight (docs/requirements.md): NaN when it has no
    /// value (no sample in the window; no reference for a tracking error).
    pub fn value(&self, req: &Requirement, ctx: &MetricContext) -> f64 {
        let (from, to) = req.window_s.map_or((f64::NEG_INFINITY, f64::INFINITY), |[a, b]| (a, b));
        let window = || self.series.iter().filter(move |r| r[S_T] >= from - 1e-9 && r[S_T] <= to + 1e-9);
        // over the window's samples that have the quantity (NaN: none has it)
        let fold = |k: usize, init: f64, f: fn(f64, f64) -> f64| {
            let mut it = window().map(|r| r[k]).filter(|x| !x.is_nan()).peekable();
            if it.peek().is_none() { f64::NAN } else { it.fold(init, f) }
        };
        match req.metric {
            Metric::MaxTrackingErrorM => fold(S_ERR, f64::NEG_INFINITY, f64::max),
            Metric::RmsTrackingErrorM => {
                let (n, sq) = window().fold((0usize, 0.0), |(n, sq), r| (n + 1, sq + r[S_ERR] * r[S_ERR]));
                if n == 0 { f64::NAN } else { (sq / n as f64).sqrt() }
            }
            Metric::FinalPositionErrorM => self.series.last().map_or(f64::NAN, |r| r[S_ERR]),
            Metric::MaxInclinationDeg => fold(S_INCL, f64::NEG_INFINITY, f64::max).to_degrees(),
            Metric::MinAltitudeM => fold(S_Z, f64::INFINITY, f64::min),
            Metric::MaxAltitudeM => fold(S_Z, f64::NEG_INFINITY, f64::max),
            Metric::MaxThrustN => fold(S_THRUST, f64::NEG_INFINITY, f64::max),
            Metric::SaturatedTimeS => {
                let c = &ctx.report.saturation_counts;
                let n = match req.channel {
                    Some(Channel::ForceX) => c.force_axis[0],
                    Some(Channel::ForceY) => c.force_axis[1],
                    Some(Channel::ForceZ) => c.force_axis[2],
                    Some(Channel::Force) => c.force,
                    Some(Channel::TorqueX) => c.torque_axis[0],
                    Some(Channel::TorqueY) => c.torque_axis[1],
                    Some(Channel::TorqueZ) => c.torque_axis[2],
                    Some(Channel::Torque) => c.torque,
                    Some(Channel::Rotor) => c.rotor,
                    None => return f64::NAN,
                };
                n as f64 * ctx.cfg.control_period_s()
            }
            Metric::SettlingTimeS => {
                let ramps = ctx.reference.ramps();
                let Some(k) = req.segment.filter(|k| (1..=ramps.len()).contains(k)) else { return f64::NAN };
                let (start, end) = (ramps[k - 1].1, ramps.get(k).map_or(f64::INFINITY, |r| r.0));
                let band = req.tolerance_m.unwrap_or(SETTLE_BAND_M);
                let after: Vec<&[f64; 11]> = self.series.iter().filter(|r| r[S_T] >= start - 1e-9 && r[S_T] <= end + 1e-9).collect();
                // the first sample from which every later one of the interval is within the band
                match after.iter().rposition(|r| r[S_ERR].is_nan() || r[S_ERR] > band) {
                    None if after.is_empty() => f64::NAN,
                    None => 0.0,
                    Some(i) if i + 1 < after.len() => (after[i + 1][S_T] - start).max(0.0),
                    Some(_) => f64::INFINITY,
                }
            }
            Metric::ControlEnergyJ => {
                let k = &ctx.torque_coeff_nm_per_rad2_s2;
                let power = |r: &[f64; 11]| (0..6).map(|i| k[i] * r[S_CUBE + i]).sum::<f64>();
                let pts: Vec<(f64, f64)> = window().map(|r| (r[S_T], power(r))).collect();
                let integral: f64 = pts.windows(2).map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1)).sum();
                if pts.is_empty() { f64::NAN } else { integral }
            }
        }
    }

    /// Every requirement evaluated on this flight; a diverged flight fails each (margin -inf).
    pub fn evaluate(&self, requirements: &[Requirement], ctx: &MetricContext) -> Vec<RequirementResult> {
        let diverged = !matches!(ctx.report.outcome, RunOutcome::Completed);
        requirements
            .iter()
            .map(|r| {
                let mut res = r.evaluate(self.value(r, ctx));
                if diverged {
                    res.margin = f64::NEG_INFINITY;
                    res.verdict = Verdict::Fail;
                }
                res
            })
            .collect()
    }

    /// `|r|^2` per sample, m^2.
    pub fn position_sq_m2(&self) -> &[f64] {
        &self.position_sq_m2
    }
    /// `|eps|^2` per sample, rad^2.
    pub fn attitude_sq_rad2(&self) -> &[f64] {
        &self.attitude_sq_rad2
    }
    /// RMS of `|rbar - r|` over the samples, m.
    pub fn rms_tracking_error_m(&self) -> f64 {
        (self.tracking_error_sq_sum_m2 / self.position_sq_m2.len().max(1) as f64).sqrt()
    }
    /// Largest `|rbar - r|`, m.
    pub fn max_tracking_error_m(&self) -> f64 {
        self.tracking_error_max_m
    }
    /// Largest `|rbar - r|` over the last quarter of the flight (the final hold), m.
    pub fn max_error_last_quarter_m(&self) -> f64 {
        self.tracking_error_late_max_m
    }
    /// Largest inclination of z_B from the vertical, deg.
    pub fn max_inclination_deg(&self) -> f64 {
        self.inclination_max_rad.to_degrees()
    }
    /// Largest thrust command, N.
    pub fn max_thrust_cmd_n(&self) -> f64 {
        self.thrust_cmd_max_n
    }
    /// Position at the last sample, m, G.
    pub fn final_position_g(&self) -> Vec3 {
        self.last_position_g
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];
const SETTLE_BAND_M: f64 = 0.05;

/// Computes the summary from the stored samples of a run.
pub fn summarize(samples: &[Sample], reference: &Reference, report: &RunReport) -> FlightSummary {
    let t_f = samples.last().map_or(0.0, |s| s.t_s);
    let ramps = reference.ramps();
    let mut out = Vec::new();
    let mut after = 0;
    for (i, (t0, t1, p0, p1)) in ramps.iter().enumerate() {
        for a in 0..3 {
            if (p1[a] - p0[a]).abs() < 1e-12 {
                continue;
            }
            if *t1 > t_f + 1e-9 {
                after += 1;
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
    // as FlightMetrics folds it (from 0), without its per-sample series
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
        ramps_after_flight: after,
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

#[cfg(test)]
mod tests {
    use super::*;
    use airship_math::EulerAngles123;

    fn sample(t_s: f64, x: f64, roll_rad: f64) -> Sample {
        Sample {
            t_s,
            position_g: Vec3::new(x, 0.0, 0.0),
            velocity_g: Vec3::zeros(),
            reference_g: Some(Vec3::new(1.0, 0.0, 0.0)),
            attitude: EulerAngles123 { roll_rad, pitch_rad: 0.0, yaw_rad: 0.5 },
            control: None,
            lift_n: 0.0,
            rotor_speeds_rad_s: nalgebra::Vector6::zeros(),
            wind_g: Vec3::zeros(),
        }
    }

    /// Four samples over 0..3 s toward a reference at x = 1: errors 1, 0.5, 0.25, 0 (RMS
    /// sqrt(1.3125 / 4)), the last quarter from 2.25 s holds only the last error (0), the
    /// inclination is the largest roll (the heading does not enter).
    #[test]
    fn running_figures_of_a_short_flight() {
        let mut m = FlightMetrics::with_horizon(3.0, 4);
        for (i, (x, roll)) in [(0.0, 0.1), (0.5, -0.3), (0.75, 0.2), (1.0, 0.0)].into_iter().enumerate() {
            m.observe(&sample(i as f64, x, roll));
        }
        assert!((m.rms_tracking_error_m() - (1.3125f64 / 4.0).sqrt()).abs() < 1e-15);
        assert_eq!(m.max_tracking_error_m(), 1.0);
        assert_eq!(m.max_error_last_quarter_m(), 0.0);
        assert!((m.max_inclination_deg() - 0.3f64.to_degrees()).abs() < 1e-12);
        assert_eq!(m.position_sq_m2(), &[0.0, 0.25, 0.5625, 1.0]);
        assert_eq!(m.final_position_g(), Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(m.max_thrust_cmd_n(), f64::NEG_INFINITY, "no controller, no thrust");
    }

    fn req(metric: Metric) -> Requirement {
        Requirement {
            name: "r".into(),
            metric,
            window_s: None,
            channel: None,
            segment: None,
            tolerance_m: None,
            below: Some(0.0),
            above: None,
        }
    }

    /// Each catalogue metric on a hand-built flight, against values worked out by hand: the
    /// vehicle at x(t) = t/10 (t = 0..10 s, one sample a second) toward x = 1, at height
    /// z = -t/20, rolled by t/100 rad, every rotor at 100 + 10 t rad/s.
    #[test]
    fn the_metric_catalogue_on_a_flight_worked_out_by_hand() {
        let mut m = FlightMetrics::with_horizon(10.0, 11);
        for k in 0..=10 {
            let t = k as f64;
            let mut s = sample(t, t / 10.0, t / 100.0);
            s.position_g.z = -t / 20.0;
            s.rotor_speeds_rad_s = nalgebra::Vector6::repeat(100.0 + 10.0 * t);
            m.observe(&s);
        }
        let cfg = SimConfig::try_new(10.0, 0.5, 1, 1.0).unwrap();
        let reference = Reference::Point { position_g: Vec3::new(1.0, 0.0, 0.0), heading_rad: 0.0 };
        let mut counts = crate::SaturationCounts::default();
        counts.force_axis[2] = 7;
        counts.rotor = 3;
        let report = RunReport {
            outcome: RunOutcome::Completed,
            steps: 20,
            control_samples: 20,
            saturation_counts: counts,
            final_state: airship_plant::AirshipState::at_rest(Vec3::zeros(), nalgebra::Vector6::zeros()),
        };
        let ctx = MetricContext { report: &report, cfg: &cfg, reference: &reference, torque_coeff_nm_per_rad2_s2: [2e-7; 6] };
        let v = |metric: Metric, window: Option<[f64; 2]>, channel: Option<Channel>| {
            m.value(&Requirement { window_s: window, channel, ..req(metric) }, &ctx)
        };
        // error 1 - t/10 in x and t/20 in z: |e|(t) = sqrt((1 - t/10)^2 + (t/20)^2)
        let e = |t: f64| ((1.0 - t / 10.0).powi(2) + (t / 20.0).powi(2)).sqrt();
        assert!((v(Metric::MaxTrackingErrorM, None, None) - 1.0).abs() < 1e-15);
        assert!((v(Metric::MaxTrackingErrorM, Some([6.0, 10.0]), None) - e(6.0)).abs() < 1e-15);
        let rms = ((6..=10).map(|k| e(k as f64).powi(2)).sum::<f64>() / 5.0).sqrt();
        assert!((v(Metric::RmsTrackingErrorM, Some([6.0, 10.0]), None) - rms).abs() < 1e-15);
        assert!((v(Metric::FinalPositionErrorM, None, None) - 0.5).abs() < 1e-15);
        assert!((v(Metric::MaxInclinationDeg, Some([0.0, 4.0]), None) - 0.04f64.to_degrees()).abs() < 1e-12);
        assert_eq!(v(Metric::MinAltitudeM, None, None), -0.5);
        assert_eq!(v(Metric::MaxAltitudeM, Some([2.0, 3.0]), None), -0.1);
        assert!(v(Metric::MaxThrustN, None, None).is_nan(), "no controller: no thrust");
        assert!(v(Metric::MaxTrackingErrorM, Some([10.5, 11.0]), None).is_nan(), "an empty window has no value");
        // counted control samples times the control period
        assert_eq!(v(Metric::SaturatedTimeS, None, Some(Channel::ForceZ)), 3.5);
        assert_eq!(v(Metric::SaturatedTimeS, None, Some(Channel::Rotor)), 1.5);
        assert_eq!(v(Metric::SaturatedTimeS, None, Some(Channel::TorqueX)), 0.0);
        // k_tau sum_i omega_i^3 = 6 k_tau (100 + 10 t)^3: the trapezoid sum of the samples, and
        // close to the exact integral 6 k_tau (200^4 - 100^4) / 40
        let f = |t: f64| 6.0 * 2e-7 * (100.0 + 10.0 * t).powi(3);
        let trapezoid: f64 = (0..10).map(|k| 0.5 * (f(k as f64) + f(k as f64 + 1.0))).sum();
        let exact = 6.0 * 2e-7 * ((200.0f64).powi(4) - (100.0f64).powi(4)) / 40.0;
        let got = v(Metric::ControlEnergyJ, None, None);
        assert!((got - trapezoid).abs() < 1e-9 * trapezoid, "{got} vs {trapezoid}");
        assert!((got - exact).abs() / exact < 1e-2, "the trapezoid is close to the exact integral: {got} vs {exact}");
    }

    /// Settling after a move: the error enters the band at 3 s for good.
    #[test]
    fn settling_time_is_when_the_error_stays_in_the_band() {
        let path =
            crate::WaypointPath::try_new(Vec3::zeros(), &[crate::Waypoint { position_m: [1.0, 0.0, 0.0], hold_s: 0.0 }], 1.0, 0.0).unwrap();
        let reference = Reference::Waypoints(path);
        let mut m = FlightMetrics::with_horizon(6.0, 7);
        // the move ends at 1 s; then errors 0.5, 0.3, 0.04 (3 s), 0.02, 0.01, 0
        for (k, err) in [0.0, 0.5, 0.3, 0.04, 0.02, 0.01, 0.0].into_iter().enumerate() {
            let mut s = sample(k as f64, 1.0 - err, 0.0);
            s.reference_g = Some(Vec3::new(1.0, 0.0, 0.0));
            m.observe(&s);
        }
        let cfg = SimConfig::try_new(6.0, 0.5, 1, 1.0).unwrap();
        let report = RunReport {
            outcome: RunOutcome::Completed,
            steps: 12,
            control_samples: 12,
            saturation_counts: Default::default(),
            final_state: airship_plant::AirshipState::at_rest(Vec3::zeros(), nalgebra::Vector6::zeros()),
        };
        let ctx = MetricContext { report: &report, cfg: &cfg, reference: &reference, torque_coeff_nm_per_rad2_s2: [0.0; 6] };
        let r = Requirement { segment: Some(1), ..req(Metric::SettlingTimeS) };
        assert_eq!(m.value(&r, &ctx), 2.0, "in the 5 cm band from t = 3 s, 2 s after the move's end");
        let tight = Requirement { tolerance_m: Some(0.005), ..r.clone() };
        assert_eq!(m.value(&tight, &ctx), 5.0);
        let never = Requirement { tolerance_m: Some(1e-9), ..r };
        assert_eq!(m.value(&never, &ctx), 6.0 - 1.0, "the last sample (error 0) is in any band");
        // a diverged flight fails every requirement with margin -inf
        let diverged = RunReport { outcome: RunOutcome::Diverged { t_s: 3.0, reason: crate::DivergenceReason::LeftEnvelope }, ..report };
        let ctx = MetricContext { report: &diverged, ..ctx };
        let res = m.evaluate(&[req(Metric::MaxAltitudeM)], &ctx);
        assert_eq!((res[0].verdict, res[0].margin), (Verdict::Fail, f64::NEG_INFINITY));
    }
}
