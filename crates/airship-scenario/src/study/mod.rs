//! The Monte Carlo study of a scenario (Santos–Cunha sec. 5): realize the uncertain
//! ambient conditions, fly every controller on each realization (common random
//! numbers), fold per-time statistics as the realizations complete, keep one scalar
//! summary per realization.
//!
//! The plant of realization `i` uses the realized densities (helium mass, lift,
//! restoring torque, added mass); every controller keeps its nominal model.
//!
//! This module orchestrates; [`record`] holds what is recorded, [`inputs`] where the
//! realizations come from, and `lanes` how a batch flies in SIMD lanes.

pub mod inputs;
mod lanes;
pub mod record;
pub mod reliability;
pub mod sensitivity;

pub use inputs::{SampleRow, parse_samples_csv};
pub use record::{ControllerResult, RealizationInput, RealizationStatus, RealizationSummary, RequirementValue, StatVar, StudyResult};
pub use reliability::Reliability;
pub use sensitivity::Sensitivity;

use crate::spec::UncertainInput;
use crate::world::World;
use crate::{ScenarioError, ValidatedScenario};
use airship_math::{F64x4, F64x8, MAX_LANES};
use airship_plant::{AirshipModel, AirshipState, PlantKernel};
use airship_sim::wind::WindField;
use airship_sim::{Driver, LaneDriver, RunReport, run_sensed};
use airship_uq::{Design, QuantileMode, SamplerKind, TimeSeriesStats, run_chunked};
use inputs::InputSource;
use lanes::{LaneKernel, fly_in_lanes};
use record::{Judge, Tally};

pub use airship_uq::block_range;

/// How many independent replicates a design of `sampler` (`mc`, `lhs`, `sobol`, `file`) over
/// `n` realizations has, for a scenario asking for `replicates`: that many (at most `n`) for the
/// randomized designs `lhs` and `sobol`, one for independent draws (`mc`) and given rows (`file`).
pub fn design_replicates(sampler: &str, replicates: usize, n: usize) -> usize {
    match sampler {
        "lhs" | "sobol" => airship_uq::Replicates::new(n, replicates).count(),
        _ => 1,
    }
}

/// The user's choice of quantile method (`--quantiles`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuantileChoice {
    /// Keep every value: exact order statistics, whatever the memory.
    Exact,
    /// The index-aligned sketch per cell (bounded memory; rank error in `airship_uq::sketch`).
    Sketch,
}

/// How to run a study (command-line overrides of the scenario's `uq` block).
#[derive(Clone, Debug, Default)]
pub struct StudyOptions {
    /// Number of realizations (overrides `uq.samples`).
    pub samples: Option<usize>,
    /// Seed (overrides `uq.seed`).
    pub seed: Option<u64>,
    /// Sampler (overrides `uq.sampler`).
    pub sampler: Option<SamplerKind>,
    /// Worker threads (default: all cores).
    pub threads: usize,
    /// Run exactly these realizations, in order, instead of sampling (the rows of a
    /// `--samples-from` file, [`parse_samples_csv`]).
    pub samples_from: Option<Vec<SampleRow>>,
    /// Realizations per SIMD batch, 1..=8 (default [`airship_sim::preferred_lanes`]). Results
    /// do not depend on it; 1 flies every realization on its own (the scalar path).
    pub lanes: Option<usize>,
    /// How per-time quantiles are kept (default: exact within `uq.quantile_budget_mib`, else a sketch).
    pub quantiles: Option<QuantileChoice>,
    /// Test hook: these realization indices get a NaN initial velocity, so they diverge
    /// (to check that a failed realization is isolated). Not for production use.
    pub inject_faults: Vec<usize>,
}

/// Largest number of realizations of a study (2^48): far beyond what can be flown, small enough
/// that every count and index derived from it fits.
pub const MAX_SAMPLES: usize = 1 << 48;

/// A study ready to run: the scenario, its realization inputs, its drivers.
pub struct Study {
    scenario: ValidatedScenario,
    inputs: InputSource,
    sampler: String,
    replicates: usize,
    seed: u64,
    mode: QuantileMode,
    chunk: usize,
    threads: usize,
    lanes: usize,
    faults: Vec<usize>,
}

impl Study {
    /// Prepares the study of `scenario` (which must have a `uq` block); errors name the
    /// scenario's file or the option.
    pub fn new(scenario: &ValidatedScenario, opts: &StudyOptions) -> Result<Study, ScenarioError> {
        let file = scenario.file();
        let uq = scenario.uq.as_ref().ok_or_else(|| ScenarioError::invalid(file, "uq", "null", "a uq block is needed for a study"))?;
        let priors = scenario.priors();
        let seed = opts.seed.unwrap_or(uq.seed);
        let (inputs, sampler) = if let Some(list) = &opts.samples_from {
            if list.is_empty() {
                return Err(ScenarioError::invalid(file, "--samples-from", 0, "at least one realization"));
            }
            let wind_nominal = scenario.wind.as_ref().map(|w| (w.mean_speed_m_s, w.direction_deg));
            let table = inputs::list_table(priors, wind_nominal.is_some());
            let generic = table.len() - if wind_nominal.is_some() { 4 } else { 2 };
            if let Some(r) = list.iter().find(|r| r.values.len() != generic) {
                return Err(ScenarioError::invalid(
                    file,
                    "--samples-from",
                    format!("{r:?}"),
                    format!("rows with a value for each of the scenario's {generic} uq.uncertain inputs"),
                ));
            }
            (InputSource::List { rows: list.clone(), table, wind_nominal }, "file".to_string())
        } else {
            let n = opts.samples.unwrap_or(uq.samples);
            if !(1..=MAX_SAMPLES).contains(&n) {
                return Err(ScenarioError::invalid(file, "--samples", n, format!("an integer in 1..={MAX_SAMPLES} (2^48)")));
            }
            let kind = opts.sampler.unwrap_or(uq.sampler);
            let design = Design::try_replicated(kind, seed, n, priors.len(), uq.replicates)
                .map_err(|e| ScenarioError::invalid(file, "uq.sampler", kind.name(), e.to_string()))?;
            (InputSource::Design { design, priors: priors.clone() }, kind.name().to_string())
        };
        let drivers = scenario.drivers();
        let cfg = scenario.sim_config();
        let cells = cfg.n_samples() * StatVar::COUNT;
        let mode = match opts.quantiles {
            Some(QuantileChoice::Exact) => QuantileMode::Exact,
            Some(QuantileChoice::Sketch) => QuantileMode::Sketch { k: airship_uq::stats::DEFAULT_SKETCH_K, horizon: inputs.len() as u64 },
            None => QuantileMode::for_budget(cells * drivers.len(), inputs.len(), uq.quantile_budget_mib.saturating_mul(1 << 20)),
        };
        if let Some(l) = opts.lanes.filter(|l| !(1..=MAX_LANES).contains(l)) {
            return Err(ScenarioError::invalid(file, "--lanes", l, "an integer in 1..=8"));
        }
        let threads = if opts.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { opts.threads };
        // never more workers than batches of work
        let lanes = opts.lanes.unwrap_or_else(airship_sim::preferred_lanes);
        let threads = threads.clamp(1, inputs.len().div_ceil(lanes).max(1));
        Ok(Study {
            scenario: scenario.clone(),
            replicates: design_replicates(&sampler, uq.replicates, inputs.len()),
            inputs,
            sampler,
            seed,
            mode,
            chunk: uq.chunk,
            threads,
            lanes,
            faults: opts.inject_faults.clone(),
        })
    }

    /// Every realization's inputs, in index order (computed: O(n) memory; a run never holds
    /// them all, see [`Study::input`]).
    pub fn inputs(&self) -> Vec<RealizationInput> {
        (0..self.len()).map(|i| self.input(i)).collect()
    }
    /// Realization `i`'s inputs: a function of `(seed, i)` (or row `i` of the given list),
    /// drawn when it is flown, so a shard's memory does not grow with the study's size.
    pub fn input(&self, index: usize) -> RealizationInput {
        self.inputs.input(index)
    }
    /// Number of realizations in the whole study.
    pub fn len(&self) -> usize {
        self.inputs.len()
    }
    /// True if the study has no realizations (never: construction refuses it).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The scenario.
    pub fn scenario(&self) -> &ValidatedScenario {
        &self.scenario
    }
    /// Design name (`mc`, `lhs`, `sobol`, `file`).
    pub fn sampler(&self) -> &str {
        &self.sampler
    }
    /// Independent replicates of the design ([`design_replicates`]).
    pub fn replicates(&self) -> usize {
        self.replicates
    }
    /// Seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Controller names, primary first.
    pub fn controller_names(&self) -> Vec<String> {
        self.scenario.drivers().iter().map(|d| d.name().to_string()).collect()
    }
    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }
    /// The quantile mode chosen for the memory budget.
    pub fn quantile_mode(&self) -> QuantileMode {
        self.mode
    }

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

    /// The study's input table: what each value of a [`RealizationInput`] sets.
    pub fn input_table(&self) -> &[UncertainInput] {
        self.inputs.table()
    }

    /// The value `input` gives the field at `pointer` (None if it does not set it).
    pub fn input_value(&self, input: &RealizationInput, pointer: &str) -> Option<f64> {
        self.inputs.table().iter().position(|i| i.pointer == pointer).map(|k| input.values[k])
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

    /// Realizations per SIMD batch (`--lanes`; default [`airship_sim::preferred_lanes`]).
    pub fn lanes(&self) -> usize {
        self.lanes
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
