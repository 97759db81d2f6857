//! How a study flies (the `fly` feature, on by default): the realizations of a chunk flown in
//! parallel batches of SIMD lanes, their records folded into each controller's statistics in
//! index order.

use super::lanes::{LaneKernel, fly_in_lanes};
use super::record::{Judge, Tally};
use super::{ControllerResult, RealizationInput, RealizationStatus, RealizationSummary, StatVar, Study, StudyResult};
use crate::spec::UncertainInput;
use crate::world::World;
use airship_math::{F64x4, F64x8, MAX_LANES};
use airship_plant::{AirshipModel, AirshipState, PlantKernel};
use airship_sim::wind::WindField;
use airship_sim::{Driver, LaneDriver, RunReport, run_sensed};
use airship_uq::{TimeSeriesStats, run_chunked};

impl Study {
    /// Runs realizations `range` (all if `None`); `progress(done, total)` is called in
    /// index order; `stop()` is polled between batches.
    pub fn run(&self, range: Option<std::ops::Range<usize>>, progress: impl Fn(usize, usize), stop: impl Fn() -> bool) -> StudyResult {
        self.run_with_checkpoints(range, progress, stop, |_| {})
    }

    /// [`Study::run`], handing the result so far to `checkpoint` after every chunk (in index
    /// order: the realizations `start..start + completed` it holds are exactly those a run
    /// stopped there would hold), so the caller can save progress that survives a crash.
    pub fn run_with_checkpoints(
        &self,
        range: Option<std::ops::Range<usize>>,
        progress: impl Fn(usize, usize),
        stop: impl Fn() -> bool,
        mut checkpoint: impl FnMut(&StudyResult),
    ) -> StudyResult {
        let range = range.unwrap_or(0..self.len());
        let cfg = self.scenario.sim_config();
        let times: Vec<f64> = (0..cfg.n_samples()).map(|i| cfg.sample_time_s(i)).collect();
        let nv = StatVar::COUNT;
        let mut controllers: Vec<ControllerResult> = self
            .scenario
            .drivers()
            .iter()
            .map(|d| ControllerResult {
                name: d.name().to_string(),
                stats: {
                    let mut st = TimeSeriesStats::new(times.len(), nv, self.mode);
                    st.reserve(range.len());
                    st
                },
                summaries: Vec::new(),
            })
            .collect();
        let total = range.len();
        let first = range.start;
        // lends the statistics so far to `checkpoint` as a result of `done` realizations
        let hand_over = |controllers: &mut Vec<ControllerResult>, done: usize, checkpoint: &mut dyn FnMut(&StudyResult)| {
            let partial = StudyResult {
                times: times.clone(),
                controllers: std::mem::take(controllers),
                sampler: self.sampler.clone(),
                replicates: self.replicates,
                seed: self.seed,
                start: first,
                completed: done,
                requested: total,
                n_total: self.len(),
            };
            checkpoint(&partial);
            *controllers = partial.controllers;
        };
        // work items are batches of up to `lanes` consecutive realizations (flown in SIMD lanes)
        let lanes = self.lanes;
        let batch = |b: usize| first + b * lanes..(first + (b + 1) * lanes).min(range.end);
        let n_batches = total.div_ceil(lanes);
        let chunk = self.chunk.div_ceil(lanes).max(1);
        let batch_inputs = |b: usize| batch(b).map(|i| self.input(i)).collect::<Vec<_>>();
        // per chunk: the batches flown in parallel, then their records folded into each
        // controller's statistics in index order, the cells in groups on the same workers
        let end = run_chunked(
            0..n_batches,
            self.threads,
            chunk,
            |b| self.realize_batch(&batch_inputs(b)),
            |pool, batches, flown| {
                let first_index = batch(batches.start).start;
                let mut flown: Vec<Vec<(RealizationSummary, Vec<f64>)>> = flown.into_iter().flatten().collect();
                for (d, c) in controllers.iter_mut().enumerate() {
                    let records: Vec<Option<&[f64]>> =
                        flown.iter().map(|per_ctl| per_ctl[d].0.ok().then_some(per_ctl[d].1.as_slice())).collect();
                    let folded = pool.install(|| c.stats.fold(first_index as u64, &records)).expect("realizations in index order");
                    let rejected: Vec<usize> = (0..records.len()).filter(|&j| records[j].is_some() && !folded[j]).collect();
                    for j in rejected {
                        flown[j][d].0.status = RealizationStatus::Rejected;
                    }
                }
                for per_ctl in flown {
                    for (c, (s, _)) in controllers.iter_mut().zip(per_ctl) {
                        c.summaries.push(s);
                    }
                }
                let done = batch(batches.end - 1).end - first;
                progress(done, total);
                hand_over(&mut controllers, done, &mut checkpoint);
            },
            stop,
        );
        // first realization not run
        let end = if end == n_batches { range.end } else { batch(end).start };
        StudyResult {
            times,
            controllers,
            sampler: self.sampler.clone(),
            replicates: self.replicates,
            seed: self.seed,
            start: first,
            completed: end - first,
            requested: total,
            n_total: self.len(),
        }
    }

    /// Flies every controller on one realization: `(summary, record)` each, where
    /// `record[t * StatVar::COUNT + v.index()]` holds [`StatVar`] `v` at output time `t`.
    pub fn realize(&self, input: &RealizationInput) -> Vec<(RealizationSummary, Vec<f64>)> {
        self.realize_batch(std::slice::from_ref(input)).pop().expect("one realization")
    }

    /// [`Study::realize`] for several realizations, flown in SIMD lanes [`MAX_LANES`] at a time
    /// (bit-identical to one at a time, see `airship_math::lanes`): the plants in lanes, the
    /// Santos–Cunha and Hua laws in lanes, any other controller one scalar law per lane
    /// ([`airship_sim::PerLane`]). A realization whose plant cannot be built is reported, not flown.
    pub fn realize_batch(&self, inputs: &[RealizationInput]) -> Vec<Vec<(RealizationSummary, Vec<f64>)>> {
        if inputs.len() > MAX_LANES {
            return inputs.chunks(MAX_LANES).flat_map(|c| self.realize_batch(c)).collect();
        }
        if inputs.is_empty() {
            return Vec::new();
        }
        let cfg = self.scenario.sim_config();
        let reference = self.scenario.reference();
        let worlds: Vec<Result<(World, Option<WindField>), String>> = inputs.iter().map(|i| self.world(i, &cfg)).collect();
        let mut out: Vec<Vec<(RealizationSummary, Vec<f64>)>> =
            inputs.iter().map(|_| Vec::with_capacity(self.scenario.drivers().len())).collect();
        let ok: Vec<usize> = (0..inputs.len()).filter(|&i| worlds[i].is_ok()).collect();
        let built: Vec<&(World, Option<WindField>)> = worlds.iter().filter_map(|w| w.as_ref().ok()).collect();
        let models: Vec<&AirshipModel> = built.iter().map(|(w, _)| &w.plant).collect();
        // eight lanes for five or more realizations, four for two to four, none for one
        let kernel = match ok.len() {
            5.. => PlantKernel::<F64x8>::gather(&models).map(|k| LaneKernel::Eight(Box::new(k))),
            2..=4 => PlantKernel::<F64x4>::gather(&models).map(|k| LaneKernel::Four(Box::new(k))),
            _ => None,
        };
        let requirements = self.scenario.requirements();
        let believed = built.iter().any(|(w, _)| w.drivers.is_some());
        for (d, spec) in self.scenario.drivers().iter().enumerate() {
            // realization j's driver: the validated one, or the one on its realized belief
            let driver_of = |j: usize| built[j].0.drivers.as_ref().map_or(spec, |ds| &ds[d]);
            let mut tallies: Vec<Option<Tally>> = inputs.iter().map(|_| None).collect();
            let mut reports: Vec<Option<RunReport>> = inputs.iter().map(|_| None).collect();
            let x0 = |i: usize, driver: &Driver| {
                let mut x0 = self.scenario.initial_state(driver);
                if self.faults.contains(&inputs[i].index) {
                    x0.velocity_g.x = f64::NAN;
                }
                x0
            };
            let mut winds: Vec<WindField> = built.iter().filter_map(|(_, w)| w.clone()).collect();
            // each realization's sensors, seeded from its index
            // (on the realization's own sensor plan when an input changes it)
            let mut sensors: Option<Vec<_>> = self
                .scenario
                .sensor_plan()
                .map(|p| ok.iter().zip(&built).map(|(&i, (w, _))| w.sensors.as_ref().unwrap_or(p).suite(inputs[i].index as u64)).collect());
            match &kernel {
                Some(kernel) => {
                    let x0s: Vec<AirshipState> = ok.iter().enumerate().map(|(j, &i)| x0(i, &driver_of(j).build())).collect();
                    let flown = match kernel {
                        LaneKernel::Eight(k) => fly_in_lanes(
                            k,
                            lane_driver(believed, &driver_of, ok.len()),
                            reference,
                            &cfg,
                            &x0s,
                            &mut winds,
                            sensors.as_deref_mut(),
                        ),
                        LaneKernel::Four(k) => fly_in_lanes(
                            k,
                            lane_driver(believed, &driver_of, ok.len()),
                            reference,
                            &cfg,
                            &x0s,
                            &mut winds,
                            sensors.as_deref_mut(),
                        ),
                    };
                    for (&i, (tally, rep)) in ok.iter().zip(flown) {
                        tallies[i] = Some(tally);
                        reports[i] = Some(rep);
                    }
                }
                None => {
                    for (j, &i) in ok.iter().enumerate() {
                        let mut driver = driver_of(j).build();
                        let x = x0(i, &driver);
                        let mut tally = Tally::new(&cfg);
                        let wind = winds.get_mut(j);
                        let suite = sensors.as_mut().map(|s| &mut s[j]);
                        let rep = run_sensed(models[j], &mut driver, reference, &cfg, x, wind, suite, |s| tally.observe(s));
                        tallies[i] = Some(tally);
                        reports[i] = Some(rep);
                    }
                }
            }
            for (i, input) in inputs.iter().enumerate() {
                let base = self.summary_base(input, worlds[i].as_ref().ok().map(|(w, _)| w));
                out[i].push(match (&worlds[i], tallies[i].take(), &reports[i]) {
                    (Ok((w, _)), Some(tally), Some(rep)) => {
                        let judge = Judge { cfg: &cfg, reference, requirements, torque_coeff: w.params.torque_coeff_nm_per_rad2_s2.each() };
                        tally.finish(rep, base, &judge)
                    }
                    (Err(e), ..) => (RealizationSummary { status: RealizationStatus::InputsRefused(e.clone()), ..base }, Vec::new()),
                    _ => unreachable!("every built plant flies"),
                });
            }
        }
        out
    }

    /// A realization's summary before its flight: the conditions of its world (the values asked
    /// for where the world could not be built), the values of its `uq.uncertain` inputs.
    fn summary_base(&self, input: &RealizationInput, world: Option<&World>) -> RealizationSummary {
        let s = &self.scenario;
        let mut atm = world.map_or(s.atmosphere, |w| w.atmosphere);
        let mut wind = world.map_or(s.wind.as_ref(), |w| w.wind.as_ref()).map_or((0.0, 0.0), |w| (w.mean_speed_m_s, w.direction_deg));
        if world.is_none() {
            for (inp, &x) in self.inputs.table().iter().zip(&input.values) {
                match inp.pointer.as_str() {
                    "/atmosphere/temperature_k" if inp.perturbs.truth() => atm.temperature_k = x,
                    "/atmosphere/pressure_pa" if inp.perturbs.truth() => atm.pressure_pa = x,
                    "/wind/mean_speed_m_s" => wind.0 = x,
                    "/wind/direction_deg" => wind.1 = x,
                    _ => {}
                }
            }
        }
        let generic: Vec<f64> =
            self.inputs.table().iter().zip(&input.values).filter(|(i, _)| i.field.starts_with("uq.uncertain")).map(|(_, &x)| x).collect();
        RealizationSummary::base(input.index, atm, wind, generic, s.requirements().len())
    }

    /// The world and wind field of a realization, or why they cannot be built from its inputs.
    fn world(&self, input: &RealizationInput, cfg: &airship_sim::SimConfig) -> Result<(World, Option<WindField>), String> {
        let sets: Vec<(&UncertainInput, f64)> = self.inputs.table().iter().zip(input.values.iter().copied()).collect();
        let world = self.scenario.world(&sets)?;
        let wind = match &world.wind {
            None => None,
            Some(spec) => Some(WindField::try_new(spec, input.index as u64, cfg.control_period_s()).map_err(|e| format!("wind: {e}"))?),
        };
        Ok((world, wind))
    }
}

/// The lane driver of a batch of `n` realizations: the validated law in lanes, or, when some
/// realization flies on a realized belief, one scalar driver per lane (lanes past `n` copy the first).
fn lane_driver<'a, T: airship_math::Real>(
    believed: bool,
    driver_of: &impl Fn(usize) -> &'a crate::ValidatedDriver,
    n: usize,
) -> LaneDriver<T> {
    if believed { LaneDriver::per_lane(|l| driver_of(if l < n { l } else { 0 }).build()) } else { LaneDriver::new(|| driver_of(0).build()) }
}
