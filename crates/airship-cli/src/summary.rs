//! `summary.json` of a study, as types: built once by `study_cmd`, serialized once, read by
//! the report and the terminal headline from the same fields.
//!
//! Fields are declared in the alphabetical order of their keys, the order in which the file
//! has always listed them.

use airship_scenario::study::RealizationStatus;
use airship_uq::ci::Interval;
use airship_uq::replicate::IntervalMethod;
use serde::Serialize;

/// A 95% (or other) interval as the file writes it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct IntervalDoc {
    /// Upper end.
    pub ci_hi: f64,
    /// Lower end.
    pub ci_lo: f64,
    /// Point estimate.
    pub estimate: f64,
    /// Coverage, e.g. 0.95.
    pub level: f64,
    /// How the interval was computed (a study's means and probabilities say it; see
    /// `crate::intervals`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub method: Option<IntervalMethod>,
}

impl From<Interval> for IntervalDoc {
    fn from(i: Interval) -> Self {
        IntervalDoc { ci_hi: i.hi, ci_lo: i.lo, estimate: i.estimate, level: i.level, method: None }
    }
}

impl IntervalDoc {
    /// The interval with the method that made it.
    pub fn by(i: Interval, method: IntervalMethod) -> Self {
        IntervalDoc { method: Some(method), ..i.into() }
    }
}

/// One requirement over a study's flights.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RequirementDoc {
    /// The requirement's name.
    pub name: String,
    /// Its metric.
    pub metric: &'static str,
    /// `below` or `above`.
    pub bound: &'static str,
    /// The threshold, in the metric's unit.
    pub threshold: f64,
    /// Stated in the scenario (false: one of the default physical requirements).
    pub stated: bool,
    /// Flights judged (every flown realization; a diverged one violates every requirement).
    pub flights: usize,
    /// Flights that violated it.
    pub violations: usize,
    /// P(violation), Clopper–Pearson interval.
    pub p_violation: IntervalDoc,
}

/// Where the convergence metrics settle within 1% of their final value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Settled {
    /// For delta_a (eq. 62), realizations.
    pub delta_a: Option<usize>,
    /// For delta_p (eq. 61), realizations.
    pub delta_p: Option<usize>,
}

/// The headline figures of one controller (units in the keys).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerHeadline {
    /// Per axis (roll, pitch, yaw), the largest over time of max - min of the attitude error, deg.
    pub attitude_error_envelope_max_deg: [f64; 3],
    /// Per axis, the largest over time of the attitude error's standard deviation, deg.
    pub attitude_error_std_max_deg: [f64; 3],
    /// Convergence of the metrics.
    pub converged_within_1pct_at_n: Settled,
    /// delta_a at the last realization, rad sqrt(s).
    pub delta_a_final: Option<f64>,
    /// delta_p at the last realization, m sqrt(s).
    pub delta_p_final: Option<f64>,
    /// The largest over time of max - min of the lift, N.
    pub lift_envelope_n: f64,
    /// Mean lift at t = 0 with its CLT interval, N (`None` below two realizations).
    pub lift_t0_mean_n: Option<IntervalDoc>,
    /// Mean over realizations of the largest error over the last quarter, m.
    pub max_error_last_quarter_m: Option<IntervalDoc>,
    /// The controller's name.
    pub name: String,
    /// P(last-quarter error < 0.5 m), Clopper–Pearson.
    pub p_error_last_quarter_below_0_5m: IntervalDoc,
    /// Per ground axis, the largest over time of the 95% band's width, m.
    pub position_band95_max_m: [f64; 3],
    /// Per ground axis, the largest over time of max - min, m.
    pub position_envelope_max_m: [f64; 3],
    /// Realizations that entered the statistics.
    pub realizations_ok: usize,
    /// Each requirement: how often it was violated.
    pub requirements: Vec<RequirementDoc>,
    /// Mean RMS tracking error, m.
    pub rms_tracking_error_m: Option<IntervalDoc>,
    /// Mean fraction of control samples with some force axis clamped.
    pub saturation_fraction_force: Option<IntervalDoc>,
    /// Mean fraction with some rotor command clamped.
    pub saturation_fraction_rotor: Option<IntervalDoc>,
    /// Mean fraction with some torque axis clamped.
    pub saturation_fraction_torque: Option<IntervalDoc>,
    /// The largest over time of max - min of the thrust command, N.
    pub thrust_cmd_envelope_max_n: f64,
    /// Smallest and largest thrust command of any realization, N.
    pub thrust_cmd_range_n: [f64; 2],
    /// Per body axis, the largest |torque command| of any realization, N m.
    pub torque_cmd_max_abs_nm: [f64; 3],
}

/// Paired differences of one controller against the primary, on the same realizations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairedDifferences {
    /// The controller.
    pub controller: String,
    /// Of the largest last-quarter error, m.
    pub max_error_last_quarter_m: Option<IntervalDoc>,
    /// Of the largest inclination, deg.
    pub max_inclination_deg: Option<IntervalDoc>,
    /// Of the largest thrust command, N.
    pub max_thrust_cmd_n: Option<IntervalDoc>,
    /// Of the largest tracking error, m.
    pub max_tracking_error_m: Option<IntervalDoc>,
    /// The primary controller it is compared with.
    pub minus: String,
    /// Of the RMS tracking error, m.
    pub rms_tracking_error_m: Option<IntervalDoc>,
}

/// A realization left out of the statistics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FailureDoc {
    /// The controller that flew it.
    pub controller: String,
    /// Its index.
    pub realization: usize,
    /// What became of it.
    pub status: RealizationStatus,
}

/// One uncertain input.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PriorDoc {
    /// The input's name.
    pub input: String,
    /// The field it sets (JSON Pointer).
    pub pointer: String,
    /// Whose value it is.
    pub perturbs: airship_scenario::Perturbs,
    /// Its prior, in words.
    pub prior: String,
}

/// `summary.json` of `airship uq` and `airship merge`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudySummary {
    /// Realizations flown to the end by every controller.
    pub completed: usize,
    /// Per controller, the primary first.
    pub controllers: Vec<ControllerHeadline>,
    /// Failed realizations (all controllers).
    pub failed: usize,
    /// Which.
    pub failures: Vec<FailureDoc>,
    /// What the intervals mean for this design.
    pub intervals: String,
    /// The closed-form mean lift at t = 0 for uniform T and P priors, N.
    pub lift_t0_mean_closed_form_n: Option<f64>,
    /// Each other controller minus the primary.
    pub paired_differences: Vec<PairedDifferences>,
    /// The uncertain inputs.
    pub priors: Vec<PriorDoc>,
    /// The Gaussian copula between some inputs, as the scenario states it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub correlation: Option<airship_scenario::CorrelationSpec>,
    /// How quantiles were computed.
    pub quantiles: String,
    /// Independent replicates of the design (1 for `mc` and `file`; see `intervals`).
    pub replicates: usize,
    /// Realizations asked for.
    pub requested: usize,
    /// The random streams.
    pub rng: &'static str,
    /// The sampling design.
    pub sampler: String,
    /// The scenario's name.
    pub scenario: String,
    /// Where it came from.
    pub scenario_file: String,
    /// Its canonical hash.
    pub scenario_sha256: String,
    /// The study's seed.
    pub seed: u64,
    /// Threads, as given.
    pub threads: String,
    /// The tool's version.
    pub version: &'static str,
    /// Wall-clock time of the study, s.
    pub wall_time_s: f64,
    /// Warnings given on stderr.
    pub warnings: Vec<String>,
}

impl StudySummary {
    /// The closed-form mean lift in words, for the terminal and the report: `closed form
    /// 55.6400 N`, or why there is none.
    pub fn lift_closed_form_words(&self) -> String {
        self.lift_t0_mean_closed_form_n.map_or_else(
            || "no closed form (it needs independent uniform priors on the true temperature and pressure, and none on the volume or gravity)".into(),
            |x| format!("closed form {x:.4} N"),
        )
    }
}
