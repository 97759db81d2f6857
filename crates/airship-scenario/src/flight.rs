//! One flight of a validated scenario, as `airship simulate` flies it: the plant at the
//! scenario's atmosphere, its driver, its wind (realization 0), every output sample, the flight's
//! summary and its requirements judged. The CLI writes it; other front ends (Python) read it.

use crate::{ScenarioError, ValidatedScenario};
use airship_sim::sensing::EstimateRecord;
use airship_sim::{FlightMetrics, FlightSummary, MetricContext, RequirementResult, RunReport, Sample, Verdict};
use std::time::Instant;

/// What one flight gives.
#[derive(Clone, Debug)]
pub struct Flight {
    /// Every output sample, in time order (up to the divergence, if the run diverged).
    pub samples: Vec<Sample>,
    /// How the run ended, its step and saturation counts.
    pub report: RunReport,
    /// The flight's summary (`summary.json` of `airship simulate`); its wall time is the flight's.
    pub summary: FlightSummary,
    /// Every requirement (stated, or the defaults) judged on this flight.
    pub requirements: Vec<RequirementResult>,
    /// The estimate against the truth at each output sample (empty with perfect sensing).
    pub estimates: Vec<EstimateRecord>,
}

impl Flight {
    /// The requirements this flight failed.
    pub fn failed(&self) -> impl Iterator<Item = &RequirementResult> {
        self.requirements.iter().filter(|v| v.verdict == Verdict::Fail)
    }
}

impl ValidatedScenario {
    /// Flies the scenario once. Errors when its world cannot be built (the plant at the
    /// scenario's atmosphere, or its wind field); a divergence is an outcome in the report.
    pub fn fly(&self) -> Result<Flight, ScenarioError> {
        self.fly_observed(|_| {})
    }

    /// [`ValidatedScenario::fly`], handing each output sample to `on_sample` as soon as it is
    /// recorded, in time order (the samples of [`Flight::samples`], one call each): a caller can
    /// format or stream them while the flight goes on.
    pub fn fly_observed(&self, mut on_sample: impl FnMut(&Sample)) -> Result<Flight, ScenarioError> {
        let unbuildable = |what: &'static str, reason: String| ScenarioError::Unbuildable { file: self.file().to_string(), what, reason };
        let cfg = self.sim_config();
        let plant = self.plant().map_err(|e| unbuildable("plant at the scenario's atmosphere", e.to_string()))?;
        let mut driver = self.driver();
        let reference = self.reference();
        let x0 = self.initial_state(&driver);
        let mut wind = self
            .wind
            .as_ref()
            .map(|w| airship_sim::wind::WindField::try_new(w, 0, cfg.control_period_s()))
            .transpose()
            .map_err(|e| unbuildable("wind", e.to_string()))?;
        let mut samples: Vec<Sample> = Vec::with_capacity(cfg.n_samples());
        let start = Instant::now();
        // the estimates logged at the output samples (every output interval's control periods)
        let per_output = (cfg.output_interval_s() / cfg.control_period_s()).round() as usize;
        let mut sensors = self.sensor_suite(0).map(|s| s.with_log(per_output));
        let report = airship_sim::run_sensed(&plant, &mut driver, reference, &cfg, x0, wind.as_mut(), sensors.as_mut(), |s| {
            on_sample(s);
            samples.push(*s);
        });
        let wall = start.elapsed().as_secs_f64();
        let mut summary = airship_sim::summarize(&samples, reference, &report);
        summary.wall_time_s = wall;
        let mut metrics = FlightMetrics::new(&cfg);
        samples.iter().for_each(|s| metrics.observe(s));
        let ctx = MetricContext {
            report: &report,
            cfg: &cfg,
            reference,
            torque_coeff_nm_per_rad2_s2: self.plant.torque_coeff_nm_per_rad2_s2.each(),
        };
        let requirements = metrics.evaluate(self.requirements(), &ctx);
        let estimates = sensors.map(|s| s.log().to_vec()).unwrap_or_default();
        Ok(Flight { samples, report, summary, requirements, estimates })
    }
}
