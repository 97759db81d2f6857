//! Design under uncertainty (`tune` block, `airship tune`): scenario fields chosen by JSON
//! Pointer within bounds to minimise a risk measure of a requirement's metric over the
//! uncertain inputs, subject to chance constraints on other requirements (docs/tuning.md).
//!
//! Every candidate flies the same realizations (the study's inputs `0..samples` at `uq.seed`:
//! common random numbers), so two candidates differ by their design, not by their draws; the
//! search is `airship_opt::minimize` (particle swarm, then Nelder–Mead). A chance constraint
//! `P(violation) <= alpha` is followed through its empirical margin quantile
//! (`airship_uq::chance_margin`, relative to the threshold's size), which is `>= 0` exactly when
//! at most `alpha n` of the realizations violate it. At the end the start design and the chosen
//! one fly an independent validation sample (another seed), whose intervals say whether the
//! improvement and the constraints hold out of sample.

use crate::spec::Scenario;
#[cfg(feature = "fly")]
use crate::study::{RealizationInput, RealizationStatus, Study, StudyOptions};
use crate::{ScenarioError, ValidatedScenario};
#[cfg(feature = "fly")]
use airship_opt::Trial;
use airship_opt::{Evaluation, SearchBox};
use airship_uq::ci::Interval;
use airship_uq::{RiskMeasure, chance_margin, violation_probability};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One decision variable: a number of the scenario and its bounds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DecisionSpec {
    /// The field, by JSON Pointer (RFC 6901), e.g. `/driver/gains/k1_per_s2/2`; it takes the
    /// decision's value `v`.
    pub pointer: String,
    /// Lower bound.
    pub min: f64,
    /// Upper bound (> min).
    pub max: f64,
    /// Further fields set from the same value, each to `coefficient * v^power` (e.g. the gains a
    /// tuning rule derives from one parameter: Hua's A.10 from lambda_0, docs/tuning.md).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub also: Vec<LinkedField>,
}

/// A field that follows a decision: `coefficient * v^power`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkedField {
    /// The field, by JSON Pointer.
    pub pointer: String,
    /// The coefficient (default 1).
    #[serde(default = "one")]
    pub coefficient: f64,
    /// The power of the decision's value (default 1).
    #[serde(default = "one")]
    pub power: f64,
}

fn one() -> f64 {
    1.0
}

impl DecisionSpec {
    /// Every field the decision sets at value `v`, the primary first.
    pub fn fields(&self, v: f64) -> impl Iterator<Item = (&str, f64)> {
        std::iter::once((self.pointer.as_str(), v))
            .chain(self.also.iter().map(move |l| (l.pointer.as_str(), l.coefficient * v.powf(l.power))))
    }
}

/// What to make small: a risk measure of a requirement's metric.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// The requirement (by name) whose metric is the loss; it must be a `below` one (a diverged
    /// flight's loss is infinite).
    pub requirement: String,
    /// The risk measure of the loss over the uncertain inputs.
    pub risk: RiskMeasure,
}

/// `P(requirement violated) <= max_probability`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChanceConstraintSpec {
    /// The requirement, by name.
    pub requirement: String,
    /// The largest probability of violation allowed, in [0, 1).
    pub max_probability: f64,
}

/// The `tune` block of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// The decision variables (at least one).
    pub decisions: Vec<DecisionSpec>,
    /// The objective.
    pub objective: ObjectiveSpec,
    /// Chance constraints on requirements.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub constraints: Vec<ChanceConstraintSpec>,
    /// Realizations every candidate flies (the study's first ones, at `uq.seed`).
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Flights the search may spend (candidates times `samples`).
    #[serde(default = "default_budget")]
    pub budget_flights: usize,
    /// Realizations of the validation sample flown by the start and the chosen design.
    #[serde(default = "default_validation")]
    pub validation_samples: usize,
    /// Seed of the validation sample (default: `uq.seed + 1`, independent of the search's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_seed: Option<u64>,
    /// Seed of the particle swarm.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Particles of the swarm (>= 2).
    #[serde(default = "default_particles")]
    pub particles: usize,
    /// Share of the candidates for the swarm; the rest refine by Nelder–Mead, in [0, 1].
    #[serde(default = "default_global_share")]
    pub global_share: f64,
    /// Weight of the chance constraints' relative shortfall in the searched cost, in the
    /// objective's unit (> 0).
    #[serde(default = "default_penalty")]
    pub penalty: f64,
    /// Coverage of the reported intervals, in (0, 1).
    #[serde(default = "default_confidence")]
    pub confidence: f64,
    /// Two objectives: the Pareto front of `objective` and this one by a weighted-sum sweep.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pareto: Option<ParetoSpec>,
}

/// The multi-objective mode: `points` searches, the `j`-th minimising
/// `(1 - w) J1 / |J1(start)| + w J2 / |J2(start)|` with `w = j / (points - 1)`, under the same
/// chance constraints, each on `budget_flights / points` flights (the swarm's seed `seed + j`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParetoSpec {
    /// The second objective.
    pub objective: ObjectiveSpec,
    /// Points of the sweep, 2..=21 (the first is the main objective alone, the last the second alone).
    #[serde(default = "default_points")]
    pub points: usize,
}

fn default_points() -> usize {
    5
}

fn default_samples() -> usize {
    100
}
fn default_budget() -> usize {
    20_000
}
fn default_validation() -> usize {
    1000
}
fn default_seed() -> u64 {
    1
}
fn default_particles() -> usize {
    12
}
fn default_global_share() -> f64 {
    0.6
}
fn default_penalty() -> f64 {
    100.0
}
fn default_confidence() -> f64 {
    0.95
}

/// Command-line overrides of the `tune` block.
#[derive(Clone, Debug, Default)]
pub struct TuneOptions {
    /// Flights of the search (overrides `tune.budget_flights`).
    pub budget_flights: Option<usize>,
    /// Realizations per candidate (overrides `tune.samples`).
    pub samples: Option<usize>,
    /// Realizations of the validation sample (overrides `tune.validation_samples`).
    pub validation_samples: Option<usize>,
    /// Worker threads (0: all cores); results do not depend on it.
    pub threads: usize,
    /// Realizations per SIMD batch (default: the machine's); results do not depend on it.
    pub lanes: Option<usize>,
}

/// A requirement's numbers on one sample of realizations.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleOutcome {
    /// The objective's loss per realization flown (`+inf` if diverged), in index order.
    pub losses: Vec<f64>,
    /// Per constraint, the margin per realization flown (`-inf` if diverged).
    pub margins: Vec<Vec<f64>>,
    /// The second objective's loss per realization flown (empty without `pareto`).
    pub second_losses: Vec<f64>,
    /// Realizations that diverged.
    pub diverged: usize,
    /// Realizations whose world could not be built (not flown), and the first reason.
    pub refused: (usize, Option<String>),
}

/// One design judged on a sample: the objective and each constraint with intervals.
#[derive(Clone, Debug, Serialize)]
pub struct DesignReport {
    /// The decision variables' values.
    pub x: Vec<f64>,
    /// Realizations flown.
    pub flown: usize,
    /// Realizations that diverged.
    pub diverged: usize,
    /// The objective's risk measure with its interval, in the metric's unit.
    pub objective: Interval,
    /// The second objective's (with `pareto`).
    pub second: Option<Interval>,
    /// Per constraint: violations, and the Clopper–Pearson interval on their probability.
    pub constraints: Vec<ConstraintReport>,
    /// Why the design could not be flown at all (its scenario is invalid), if so.
    pub invalid: Option<String>,
}

/// A chance constraint on one sample.
#[derive(Clone, Debug, Serialize)]
pub struct ConstraintReport {
    /// The requirement.
    pub requirement: String,
    /// The allowed probability.
    pub max_probability: f64,
    /// Realizations violating it.
    pub violations: u64,
    /// Clopper–Pearson interval on the probability of violation.
    pub probability: Interval,
    /// Met in the sample (at most `max_probability n` violations).
    pub met_in_sample: bool,
    /// Demonstrated: the interval's upper end is at most `max_probability`.
    pub demonstrated: bool,
}

/// A tuning problem ready to run.
#[cfg_attr(not(feature = "fly"), allow(dead_code))]
pub struct Tuning {
    scenario: ValidatedScenario,
    spec: TuneSpec,
    base: Value,
    bounds: SearchBox,
    objective: usize,
    second: Option<usize>,
    constraints: Vec<(usize, f64)>,
    samples: usize,
    budget: usize,
    validation_samples: usize,
    threads: usize,
    lanes: Option<usize>,
}

/// Largest number of realizations per candidate or in the validation sample.
pub const MAX_TUNE_SAMPLES: usize = 1 << 24;

/// Checks the `tune` block of a validated scenario; the errors name `tune.` fields.
pub(crate) fn check(scenario: &ValidatedScenario) -> Result<(), ScenarioError> {
    Tuning::new(scenario, &TuneOptions::default()).map(|_| ())
}

impl Tuning {
    /// The tuning problem of `scenario`'s `tune` block with `opts`; errors name the field.
    pub fn new(scenario: &ValidatedScenario, opts: &TuneOptions) -> Result<Tuning, ScenarioError> {
        let file = scenario.file();
        let invalid = |field: String, value: &dyn ToString, allowed: &str| ScenarioError::invalid(file, field, value.to_string(), allowed);
        let bad = |field: String, value: &dyn ToString, allowed: &str| Err(invalid(field, value, allowed));
        let Some(spec) = scenario.scenario().tune.clone() else {
            return bad("tune".into(), &"null", "a tune block (decisions, objective, constraints): docs/tuning.md");
        };
        if scenario.scenario().uq.is_none() {
            return bad("uq".into(), &"null", "a uq block: the uncertain inputs the design is tuned over");
        }
        if spec.decisions.is_empty() {
            return bad("tune.decisions".into(), &"[]", "at least one decision");
        }
        let mut base = value_with_fields(scenario, &spec);
        if let Some(c) = base.pointer_mut("/uq/compare") {
            // only the primary controller is tuned: the comparisons would fly for nothing
            *c = Value::Array(Vec::new());
        }
        let mut seen: Vec<&str> = Vec::new();
        for (i, d) in spec.decisions.iter().enumerate() {
            let fields = std::iter::once((format!("tune.decisions[{i}].pointer"), d.pointer.as_str()))
                .chain(d.also.iter().enumerate().map(|(j, l)| (format!("tune.decisions[{i}].also[{j}].pointer"), l.pointer.as_str())));
            for (field, pointer) in fields {
                let root = pointer.split('/').nth(1).unwrap_or("");
                if !pointer.starts_with('/') || ["uq", "tune", "name", "description", "requirements"].contains(&root) {
                    return bad(field, &pointer, "a JSON Pointer to a number of the scenario outside /uq, /tune and /requirements");
                }
                if !base.pointer(pointer).is_some_and(Value::is_number) {
                    return bad(field, &pointer, "a pointer to a number of the scenario (after defaults)");
                }
                // a search sets real numbers: an integer field (substeps, a seed) would refuse
                // every candidate, so it is refused here, naming the decision
                let mut trial = base.clone();
                if let Some(slot) = trial.pointer_mut(pointer) {
                    *slot = serde_json::json!(slot.as_f64().unwrap_or(0.0) + 0.5);
                }
                if let Err(e) = serde_json::from_value::<Scenario>(trial) {
                    return bad(field, &pointer, &format!("a field that takes any real number (this one does not: {e})"));
                }
                if scenario.priors().at(pointer).is_some() {
                    return bad(field, &pointer, "a field that is not an uncertain input (a decision is chosen, not drawn)");
                }
                if seen.contains(&pointer) {
                    return bad(field, &pointer, "each field set by one decision, once");
                }
                seen.push(pointer);
            }
            for (j, l) in d.also.iter().enumerate() {
                if !(l.coefficient.is_finite() && l.power.is_finite()) {
                    return bad(format!("tune.decisions[{i}].also[{j}].coefficient"), &l.coefficient, "a finite coefficient and power");
                }
            }
            if !(d.min.is_finite() && d.max.is_finite() && d.min < d.max) {
                return bad(format!("tune.decisions[{i}].max"), &d.max, "finite bounds with min < max");
            }
        }
        let req = |name: &str, field: String| {
            scenario.requirements().iter().position(|r| r.name == name).ok_or_else(|| {
                let names: Vec<&str> = scenario.requirements().iter().map(|r| r.name.as_str()).collect();
                ScenarioError::invalid(file, field, name, format!("the name of a requirement of the scenario: {}", names.join(", ")))
            })
        };
        // an objective names a `below` requirement and a risk measure with its level in range
        let objective_of = |o: &ObjectiveSpec, at: &str| -> Result<usize, ScenarioError> {
            let k = req(&o.requirement, format!("{at}.requirement"))?;
            if scenario.requirements()[k].below.is_none() {
                return Err(invalid(format!("{at}.requirement"), &o.requirement, "a requirement with `below` (a loss to make small)"));
            }
            if let Err(allowed) = o.risk.check() {
                return Err(invalid(format!("{at}.risk.level"), &o.risk.label(), allowed));
            }
            Ok(k)
        };
        let objective = objective_of(&spec.objective, "tune.objective")?;
        let mut constraints = Vec::new();
        for (i, c) in spec.constraints.iter().enumerate() {
            let k = req(&c.requirement, format!("tune.constraints[{i}].requirement"))?;
            if !(0.0..1.0).contains(&c.max_probability) {
                return bad(format!("tune.constraints[{i}].max_probability"), &c.max_probability, "a probability in [0, 1)");
            }
            constraints.push((k, c.max_probability));
        }
        let mut second = None;
        if let Some(p) = &spec.pareto {
            let k = objective_of(&p.objective, "tune.pareto.objective")?;
            if !(2..=21).contains(&p.points) {
                return bad("tune.pareto.points".into(), &p.points, "an integer in 2..=21");
            }
            second = Some(k);
        }
        // a size given on the command line is refused as the option, one from the file as its field
        let refused = crate::study::size_refused;
        let samples = opts.samples.unwrap_or(spec.samples);
        let validation_samples = opts.validation_samples.unwrap_or(spec.validation_samples);
        for (given, option, field, n) in [
            (opts.samples.is_some(), "--samples", "tune.samples", samples),
            (opts.validation_samples.is_some(), "--validation-samples", "tune.validation_samples", validation_samples),
        ] {
            if !(1..=MAX_TUNE_SAMPLES).contains(&n) {
                return Err(refused(given, option, file, field, n, format!("an integer in 1..={MAX_TUNE_SAMPLES}")));
            }
        }
        let budget_flights = opts.budget_flights.unwrap_or(spec.budget_flights);
        let budget = budget_flights / samples;
        let points = spec.pareto.as_ref().map_or(1, |p| p.points);
        if budget / points < 2 {
            let allowed = "at least two candidates' flights (2 x tune.samples) per search (tune.pareto.points searches with pareto)";
            return Err(refused(opts.budget_flights.is_some(), "--budget", file, "tune.budget_flights", budget_flights, allowed.into()));
        }
        if let Err(airship_opt::OptError::Option { field, value, allowed }) = airship_opt::check_options(&optimizer_options(&spec, budget))
        {
            return bad(format!("tune.{field}"), &value, allowed);
        }
        if !(spec.confidence > 0.0 && spec.confidence < 1.0) {
            return bad("tune.confidence".into(), &spec.confidence, "a level in (0, 1)");
        }
        crate::study::check_parallelism(opts.threads, opts.lanes)?;
        let bounds = SearchBox::new(spec.decisions.iter().map(|d| d.min).collect(), spec.decisions.iter().map(|d| d.max).collect())
            .map_err(|e| ScenarioError::invalid(file, "tune.decisions", "", e.to_string()))?;
        Ok(Tuning {
            scenario: scenario.clone(),
            spec,
            base,
            bounds,
            objective,
            second,
            constraints,
            samples,
            budget,
            validation_samples,
            threads: opts.threads,
            lanes: opts.lanes,
        })
    }

    /// The `tune` block.
    pub fn spec(&self) -> &TuneSpec {
        &self.spec
    }
    /// Candidates the budget pays for.
    pub fn candidates(&self) -> usize {
        self.budget
    }
    /// Realizations per candidate.
    pub fn samples(&self) -> usize {
        self.samples
    }
    /// Realizations of the validation sample.
    pub fn validation_samples(&self) -> usize {
        self.validation_samples
    }
    /// The validation sample's seed.
    pub fn validation_seed(&self) -> u64 {
        self.spec.validation_seed.unwrap_or_else(|| self.scenario.scenario().uq.as_ref().map_or(0, |u| u.seed.wrapping_add(1)))
    }
    /// The search box.
    pub fn bounds(&self) -> &SearchBox {
        &self.bounds
    }
    /// The scenario's own values of the decisions (the start design).
    pub fn start(&self) -> Vec<f64> {
        self.spec.decisions.iter().map(|d| self.base.pointer(&d.pointer).and_then(Value::as_f64).unwrap_or(f64::NAN)).collect()
    }
    /// The optimizer's settings.
    pub fn optimizer_options(&self) -> airship_opt::Options {
        optimizer_options(&self.spec, self.budget)
    }

    /// The scenario with the decisions at `x` (the comparisons dropped), validated.
    pub fn scenario_at(&self, x: &[f64]) -> Result<ValidatedScenario, ScenarioError> {
        let file = self.scenario.file();
        let mut value = self.base.clone();
        self.write(&mut value, x)?;
        let s: Scenario =
            serde_json::from_value(value).map_err(|e| ScenarioError::invalid(file, "tune.decisions", format!("{x:?}"), e.to_string()))?;
        s.validate(file)
    }

    /// The scenario as a user flies it with the decisions at `x` (comparisons kept), as JSON.
    pub fn tuned_scenario(&self, x: &[f64]) -> Result<Value, ScenarioError> {
        let mut value = value_with_fields(&self.scenario, &self.spec);
        self.write(&mut value, x)?;
        // refuse what would not fly
        let s: Scenario =
            serde_json::from_value(value.clone()).map_err(|e| ScenarioError::invalid(self.scenario.file(), "tune", "", e.to_string()))?;
        s.validate(self.scenario.file())?;
        Ok(value)
    }

    /// Writes the fields of design `x` into a scenario's value; a field whose value is not a
    /// finite number (a negative value to a fractional power) is refused, naming it.
    fn write(&self, value: &mut Value, x: &[f64]) -> Result<(), ScenarioError> {
        for (d, &v) in self.spec.decisions.iter().zip(x) {
            for (p, f) in d.fields(v) {
                let n = serde_json::Number::from_f64(f).ok_or_else(|| {
                    ScenarioError::invalid(self.scenario.file(), format!("tune: {p}"), f, "a finite number at this design")
                })?;
                if let Some(slot) = value.pointer_mut(p) {
                    *slot = Value::Number(n);
                }
            }
        }
        Ok(())
    }

    #[cfg(feature = "fly")]
    /// Flies the design `x` on realizations `0..n` of the study at `seed` (the scenario's own
    /// sampler and inputs): the objective's losses and the constraints' margins.
    pub fn fly(&self, x: &[f64], n: usize, seed: u64) -> Result<SampleOutcome, ScenarioError> {
        let scenario = self.scenario_at(x)?;
        let opts = StudyOptions { samples: Some(n), seed: Some(seed), threads: self.threads, lanes: self.lanes, ..StudyOptions::default() };
        let study = Study::new(&scenario, &opts)?;
        let inputs: Vec<RealizationInput> = (0..n).map(|i| study.input(i)).collect();
        let summaries = airship_uq::ensemble::par_map_pieces(&inputs, study.lanes(), study.threads(), |chunk| {
            study.realize_batch(chunk).into_iter().map(|mut per_ctl| per_ctl.swap_remove(0).0).collect()
        });
        let mut out = SampleOutcome {
            losses: Vec::with_capacity(n),
            margins: vec![Vec::with_capacity(n); self.constraints.len()],
            second_losses: Vec::new(),
            diverged: 0,
            refused: (0, None),
        };
        for s in summaries {
            match &s.status {
                RealizationStatus::InputsRefused(why) => {
                    out.refused.0 += 1;
                    out.refused.1.get_or_insert_with(|| why.clone());
                    continue;
                }
                RealizationStatus::Diverged { .. } => {
                    out.diverged += 1;
                    out.losses.push(f64::INFINITY);
                    if self.second.is_some() {
                        out.second_losses.push(f64::INFINITY);
                    }
                    for m in &mut out.margins {
                        m.push(f64::NEG_INFINITY);
                    }
                    continue;
                }
                RealizationStatus::Ok | RealizationStatus::Rejected => {}
            }
            let loss = |k: usize| {
                let v = s.requirements[k].value;
                if v.is_nan() { f64::INFINITY } else { v }
            };
            out.losses.push(loss(self.objective));
            if let Some(k) = self.second {
                out.second_losses.push(loss(k));
            }
            for (m, &(k, _)) in out.margins.iter_mut().zip(&self.constraints) {
                let v = s.requirements[k].margin;
                m.push(if v.is_nan() { f64::NEG_INFINITY } else { v });
            }
        }
        Ok(out)
    }

    /// The search's view of a sample: the objective (with `weight = Some((w, [s1, s2]))`, the
    /// weighted sum `(1 - w) J1 / s1 + w J2 / s2` of the two), each constraint's relative
    /// shortfall of its margin quantile (`> 0`: violated in the sample), and, kept beside, each
    /// constraint's empirical probability of violation, then `J1` (and `J2` with `pareto`).
    pub fn evaluation(&self, outcome: &SampleOutcome, weight: Option<(f64, [f64; 2])>) -> Evaluation {
        let inf_if_nan = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
        let j1 = inf_if_nan(self.spec.objective.risk.of(&outcome.losses));
        let j2 = self.spec.pareto.as_ref().map(|p| inf_if_nan(p.objective.risk.of(&outcome.second_losses)));
        let mut violations = Vec::new();
        let mut extra = Vec::new();
        for (m, &(k, alpha)) in outcome.margins.iter().zip(&self.constraints) {
            let scale = self.scenario.requirements()[k].bound().1.abs();
            let scale = if scale > 0.0 { scale } else { 1.0 };
            violations.push(-chance_margin(m, alpha) / scale);
            extra.push(violation_probability(m, 0.95).0 as f64 / m.len().max(1) as f64);
        }
        extra.push(j1);
        extra.extend(j2);
        let objective = match (weight, j2) {
            (Some((w, [s1, s2])), Some(j2)) => (1.0 - w) * j1 / s1 + w * j2 / s2,
            _ => j1,
        };
        Evaluation { objective: inf_if_nan(objective), violations, extra }
    }

    #[cfg(feature = "fly")]
    /// What the search calls: design `x` on the common realizations. A design whose scenario
    /// does not validate is as bad as can be (its reason is not an error of the search).
    pub fn evaluate(&self, x: &[f64], weight: Option<(f64, [f64; 2])>) -> Evaluation {
        match self.fly(x, self.samples, self.seed()) {
            Ok(o) => self.evaluation(&o, weight),
            Err(_) => {
                let k = self.constraints.len() + 1 + usize::from(self.second.is_some());
                Evaluation { objective: f64::INFINITY, violations: vec![f64::INFINITY; self.constraints.len()], extra: vec![f64::NAN; k] }
            }
        }
    }

    #[cfg(feature = "fly")]
    fn seed(&self) -> u64 {
        self.scenario.scenario().uq.as_ref().map_or(0, |u| u.seed)
    }

    #[cfg(feature = "fly")]
    /// Runs the search, replaying `journal` first; `on_trial` sees each new trial (to save them).
    pub fn run(&self, journal: &[Trial], on_trial: impl FnMut(&Trial)) -> Result<airship_opt::Outcome, airship_opt::OptError> {
        let start = self.start();
        let start = self.bounds.contains(&start).then_some(start);
        airship_opt::minimize(&self.bounds, start.as_deref(), &self.optimizer_options(), journal, |x| Ok(self.evaluate(x, None)), on_trial)
    }

    /// The weight of search `j` of the Pareto sweep, `j / (points - 1)` (None without `pareto`).
    pub fn sweep_weight(&self, j: usize) -> Option<f64> {
        self.spec.pareto.as_ref().map(|p| j as f64 / (p.points - 1) as f64)
    }

    #[cfg(feature = "fly")]
    /// The objectives' scales of the sweep: `|J1|`, `|J2|` of the start design on the common
    /// realizations (1 where that is 0 or not finite).
    pub fn sweep_scales(&self) -> [f64; 2] {
        let e = self.evaluate(&self.start(), None);
        let n = self.constraints.len();
        let scale = |v: Option<&f64>| v.map(|v| v.abs()).filter(|v| v.is_finite() && *v > 0.0).unwrap_or(1.0);
        [scale(e.extra.get(n)), scale(e.extra.get(n + 1))]
    }

    #[cfg(feature = "fly")]
    /// Search `j` of the Pareto sweep (`pareto.points` of them), on its share of the budget, with
    /// the swarm's seed `seed + j`; like [`Tuning::run`] otherwise.
    pub fn run_sweep(
        &self,
        j: usize,
        scales: [f64; 2],
        journal: &[Trial],
        on_trial: impl FnMut(&Trial),
    ) -> Result<airship_opt::Outcome, airship_opt::OptError> {
        let points = self.spec.pareto.as_ref().map_or(1, |p| p.points);
        let w = self.sweep_weight(j).unwrap_or(0.0);
        let opts =
            airship_opt::Options { seed: self.spec.seed.wrapping_add(j as u64), budget: self.budget / points, ..self.optimizer_options() };
        let start = self.start();
        let start = self.bounds.contains(&start).then_some(start);
        airship_opt::minimize(&self.bounds, start.as_deref(), &opts, journal, |x| Ok(self.evaluate(x, Some((w, scales)))), on_trial)
    }

    /// The Pareto mode's searches (`pareto.points`), 0 without it.
    pub fn sweep_points(&self) -> usize {
        self.spec.pareto.as_ref().map_or(0, |p| p.points)
    }

    /// The second objective's label (with `pareto`).
    pub fn second_label(&self) -> Option<String> {
        let (p, k) = (self.spec.pareto.as_ref()?, self.second?);
        let r = &self.scenario.requirements()[k];
        Some(format!("{} of {} ({})", p.objective.risk.label(), r.name, r.metric.name()))
    }

    /// The second objective's unit (with `pareto`).
    pub fn second_unit(&self) -> Option<&'static str> {
        self.second.map(|k| self.scenario.requirements()[k].metric.unit())
    }

    #[cfg(feature = "fly")]
    /// Design `x` judged on `n` realizations at `seed` (the validation sample, or the search's).
    pub fn report(&self, x: &[f64], n: usize, seed: u64) -> DesignReport {
        let confidence = self.spec.confidence;
        match self.fly(x, n, seed) {
            Ok(o) => DesignReport {
                x: x.to_vec(),
                flown: o.losses.len(),
                diverged: o.diverged,
                objective: self.spec.objective.risk.estimate(&o.losses, confidence),
                second: self.spec.pareto.as_ref().map(|p| p.objective.risk.estimate(&o.second_losses, confidence)),
                constraints: o
                    .margins
                    .iter()
                    .zip(&self.constraints)
                    .map(|(m, &(k, alpha))| {
                        let (violations, probability) = violation_probability(m, confidence);
                        ConstraintReport {
                            requirement: self.scenario.requirements()[k].name.clone(),
                            max_probability: alpha,
                            violations,
                            probability,
                            met_in_sample: violations as f64 <= alpha * m.len() as f64,
                            demonstrated: probability.hi <= alpha,
                        }
                    })
                    .collect(),
                invalid: None,
            },
            Err(e) => {
                let nan = Interval { estimate: f64::NAN, lo: f64::NAN, hi: f64::NAN, level: confidence };
                DesignReport {
                    x: x.to_vec(),
                    flown: 0,
                    diverged: 0,
                    objective: nan,
                    second: None,
                    constraints: Vec::new(),
                    invalid: Some(e.to_string()),
                }
            }
        }
    }

    #[cfg(feature = "fly")]
    /// [`Tuning::report`] on the search's own realizations.
    pub fn report_in_sample(&self, x: &[f64]) -> DesignReport {
        self.report(x, self.samples, self.seed())
    }

    #[cfg(feature = "fly")]
    /// [`Tuning::report`] on the validation sample.
    pub fn report_validation(&self, x: &[f64]) -> DesignReport {
        self.report(x, self.validation_samples, self.validation_seed())
    }

    /// The requirement names of the constraints, in order.
    pub fn constraint_names(&self) -> Vec<String> {
        self.constraints.iter().map(|&(k, _)| self.scenario.requirements()[k].name.clone()).collect()
    }

    /// The objective's label, e.g. `cvar_0.9 of hold (max_tracking_error_m)`.
    pub fn objective_label(&self) -> String {
        let r = &self.scenario.requirements()[self.objective];
        format!("{} of {} ({})", self.spec.objective.risk.label(), r.name, r.metric.name())
    }

    /// The objective metric's unit.
    pub fn objective_unit(&self) -> &'static str {
        self.scenario.requirements()[self.objective].metric.unit()
    }

    /// A hash of everything that decides the search's points (the scenario, the block and the
    /// overrides), for a journal to prove it belongs to this search.
    pub fn identity(&self) -> String {
        crate::sha256_of_json(&(self.scenario.scenario().hash(), &self.spec, self.samples, self.budget))
    }
}

/// The scenario's value with every field a decision sets made addressable (a shared rotor
/// parameter spread into its six values).
fn value_with_fields(scenario: &ValidatedScenario, spec: &TuneSpec) -> Value {
    let mut base = crate::world::Base::of(scenario.scenario());
    for (p, _) in spec.decisions.iter().flat_map(|d| d.fields(1.0)) {
        base.spread_rotor_value(p);
    }
    base.into_value()
}

fn optimizer_options(spec: &TuneSpec, budget: usize) -> airship_opt::Options {
    airship_opt::Options {
        seed: spec.seed,
        budget,
        particles: spec.particles,
        global_share: spec.global_share,
        penalty: spec.penalty,
        ..airship_opt::Options::default()
    }
}
