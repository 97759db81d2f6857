//! The Monte Carlo study of a scenario (Santos–Cunha sec. 5): realize the uncertain
//! ambient conditions, fly every controller on each realization (common random
//! numbers), fold per-time statistics as the realizations complete, keep one scalar
//! summary per realization.
//!
//! The plant of realization `i` uses the realized densities (helium mass, lift,
//! restoring torque, added mass); every controller keeps its nominal model.
//!
//! This module prepares a study and says what it is made of; [`record`] holds what is
//! recorded, [`inputs`] where the realizations come from, `fly` how a study flies (its chunks
//! in parallel) and `lanes` how a batch flies in SIMD lanes. Without the crate's `fly` feature
//! (the fuzz targets: parsing, validation, shards) a study is prepared and its inputs drawn,
//! but nothing flies.

#[cfg(feature = "fly")]
mod fly;
pub mod inputs;
#[cfg(feature = "fly")]
mod lanes;
pub mod record;
#[cfg(feature = "fly")]
pub mod reliability;
#[cfg(feature = "fly")]
pub mod sensitivity;

pub use inputs::{SampleRow, parse_samples_csv};
pub use record::{ControllerResult, RealizationInput, RealizationStatus, RealizationSummary, RequirementValue, StatVar, StudyResult};
#[cfg(feature = "fly")]
pub use reliability::Reliability;
#[cfg(feature = "fly")]
pub use sensitivity::{OutputIndices, Sensitivity};

use crate::spec::UncertainInput;
use crate::{ScenarioError, ValidatedScenario};
use airship_math::MAX_LANES;
use airship_uq::{Design, QuantileMode, SamplerKind};
use inputs::InputSource;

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
    /// Worker threads (0: all cores; at most [`MAX_THREADS`]).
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

/// What a study that needs uncertain inputs says of a scenario without any (after the file,
/// before its reason).
#[cfg(feature = "fly")]
const NO_INPUTS: &str = "no uncertain inputs (uq.uncertain or uq.inputs)";

/// Most worker threads a run may ask for (each is an OS thread with its own stack).
pub const MAX_THREADS: usize = 1024;

/// A size `value` outside `allowed`: refused as the command line's `option` when it was given
/// there, as the scenario file's `field` when it came from the file.
pub(crate) fn size_refused(given: bool, option: &'static str, file: &str, field: &str, value: usize, allowed: String) -> ScenarioError {
    if given { ScenarioError::bad_option(option, value, allowed) } else { ScenarioError::invalid(file, field, value, allowed) }
}

/// Refuses a `--threads` beyond [`MAX_THREADS`] (0 is all cores) and a `--lanes` outside
/// `1..=MAX_LANES`, naming the option: the checks every run's options share (studies, tuning).
pub(crate) fn check_parallelism(threads: usize, lanes: Option<usize>) -> Result<(), ScenarioError> {
    if threads > MAX_THREADS {
        return Err(ScenarioError::bad_option("--threads", threads, format!("0 (all cores) or an integer in 1..={MAX_THREADS}")));
    }
    if let Some(l) = lanes.filter(|l| !(1..=MAX_LANES).contains(l)) {
        return Err(ScenarioError::bad_option("--lanes", l, format!("an integer in 1..={MAX_LANES}")));
    }
    Ok(())
}

/// A study ready to run: the scenario, its realization inputs, its drivers.
#[cfg_attr(not(feature = "fly"), allow(dead_code))]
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
                    format!("a row with {} values", r.values.len()),
                    format!("rows with a value for each of the scenario's {generic} uq.uncertain inputs"),
                ));
            }
            (InputSource::List { rows: list.clone(), table, wind_nominal }, "file".to_string())
        } else {
            let n = opts.samples.unwrap_or(uq.samples);
            if !(1..=MAX_SAMPLES).contains(&n) {
                let allowed = format!("an integer in 1..={MAX_SAMPLES} (2^48)");
                return Err(size_refused(opts.samples.is_some(), "--samples", file, "uq.samples", n, allowed));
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
        check_parallelism(opts.threads, opts.lanes)?;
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

    /// The study's input table: what each value of a [`RealizationInput`] sets.
    pub fn input_table(&self) -> &[UncertainInput] {
        self.inputs.table()
    }

    /// The value `input` gives the field at `pointer` (None if it does not set it).
    pub fn input_value(&self, input: &RealizationInput, pointer: &str) -> Option<f64> {
        self.inputs.table().iter().position(|i| i.pointer == pointer).map(|k| input.values[k])
    }

    /// Realizations per SIMD batch (`--lanes`; default [`airship_sim::preferred_lanes`]).
    pub fn lanes(&self) -> usize {
        self.lanes
    }
}
