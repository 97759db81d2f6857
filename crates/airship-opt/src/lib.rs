//! # airship-opt — derivative-free minimisation in a box, under a budget of evaluations
//!
//! The layer beside `airship-uq`: it knows no airship. A problem is a box of decision variables
//! and a function from a point to an [`Evaluation`] (an objective to minimise and constraint
//! violations, `> 0` violated, in units the caller has made comparable). [`minimize`] spends at
//! most a budget of distinct evaluations:
//!
//! 1. the start point (the design the user has), if given;
//! 2. a global search by particle swarm (argmin's `ParticleSwarm`, seeded: Kennedy & Eberhart
//!    1995 with inertia), on a share of the budget;
//! 3. a local refinement by Nelder–Mead (argmin's `NelderMead`, Lagarias et al. 1998
//!    coefficients) from the best point so far, on the rest or until the simplex's costs agree.
//!
//! Both search the unit cube (each variable scaled by its bounds) and minimise the exact
//! penalty `objective + penalty * sum(max(0, violation))`; the answer is chosen among every
//! point evaluated by the feasibility rule (Deb 2000): a feasible point beats an infeasible one,
//! feasible points compare by objective, infeasible ones by total violation. A point outside the
//! box (Nelder–Mead may step out) is evaluated at its projection onto the box, plus a penalty
//! growing with the distance, so the search never leaves the bounds.
//!
//! Everything is sequential and seeded: the same problem and options give the same points in
//! the same order. That makes a [`Trial`] journal a checkpoint: [`minimize`] given the trials
//! of an interrupted run replays them without evaluating (they must be exactly the points the
//! run asks for, in order: anything else is refused) and carries on where it stopped.

#![deny(missing_docs)]

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use std::cell::RefCell;
use std::collections::HashMap;

/// What the problem says of one point.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// The objective to minimise (`+inf`: as bad as can be; NaN is taken as `+inf`).
    pub objective: f64,
    /// One number per constraint: `<= 0` met, `> 0` violated by that much (NaN: violated, `+inf`).
    pub violations: Vec<f64>,
    /// Numbers the caller keeps with the point (not used by the search).
    pub extra: Vec<f64>,
}

impl Evaluation {
    /// Sum of the positive violations (NaN counts as `+inf`).
    pub fn total_violation(&self) -> f64 {
        self.violations.iter().map(|&v| if v.is_nan() { f64::INFINITY } else { v.max(0.0) }).sum()
    }
    /// True if every constraint is met.
    pub fn feasible(&self) -> bool {
        self.total_violation() == 0.0
    }
    /// The objective with NaN as `+inf`.
    fn objective_or_inf(&self) -> f64 {
        if self.objective.is_nan() { f64::INFINITY } else { self.objective }
    }
    /// The exact-penalty cost the searches minimise.
    pub fn penalized(&self, penalty: f64) -> f64 {
        let v = self.total_violation();
        self.objective_or_inf() + if v > 0.0 { penalty * v } else { 0.0 }
    }
    /// True if `self` is better than `other` by the feasibility rule (module docs).
    pub fn better_than(&self, other: &Evaluation) -> bool {
        match (self.feasible(), other.feasible()) {
            (true, false) => true,
            (false, true) => false,
            (true, true) => self.objective_or_inf() < other.objective_or_inf(),
            (false, false) => {
                let (a, b) = (self.total_violation(), other.total_violation());
                a < b || (a == b && self.objective_or_inf() < other.objective_or_inf())
            }
        }
    }
}

/// Which stage asked for a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    /// The start point.
    Start,
    /// The particle swarm.
    Global,
    /// Nelder–Mead.
    Local,
}

impl Phase {
    /// Its name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Start => "start",
            Phase::Global => "global",
            Phase::Local => "local",
        }
    }
}

/// One evaluated point, in the order evaluated.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// The point (inside the box).
    pub x: Vec<f64>,
    /// The stage that asked for it.
    pub phase: Phase,
    /// What the problem said.
    pub evaluation: Evaluation,
}

/// Settings of [`minimize`].
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Seed of the particle swarm.
    pub seed: u64,
    /// Most distinct points evaluated, the start point included (>= 1).
    pub budget: usize,
    /// Particles of the swarm (>= 2).
    pub particles: usize,
    /// Share of the budget (after the start point) for the swarm, in [0, 1]; the rest is
    /// Nelder–Mead's.
    pub global_share: f64,
    /// Weight of the total violation in the searched cost (> 0, finite).
    pub penalty: f64,
    /// Nelder–Mead's first simplex: the best point plus this fraction of each variable's range
    /// along its axis, in (0, 1].
    pub local_step: f64,
    /// Nelder–Mead stops when the standard deviation of its simplex's costs is below this (>= 0).
    pub local_tolerance: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { seed: 1, budget: 200, particles: 12, global_share: 0.6, penalty: 100.0, local_step: 0.1, local_tolerance: 1e-9 }
    }
}

/// Why the search ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// Every evaluation of the budget was spent.
    BudgetSpent,
    /// Nelder–Mead's simplex agreed within the tolerance before the budget ran out.
    Converged,
    /// Nothing was searched beyond the start: the budget paid for neither the swarm (at least
    /// `particles` candidates in its share) nor Nelder–Mead's first simplex (`dim + 1`).
    BudgetTooSmall {
        /// The budget, evaluations.
        budget: usize,
        /// The least budget that searches ([`smallest_searching_budget`]).
        smallest: usize,
    },
}

/// The least budget (evaluations, the start's included when there is one) with which
/// [`minimize`] searches at all: the swarm's share `round((budget - start) global_share)` reaches
/// `particles`, or the start and Nelder–Mead's first simplex of `dim + 1` points fit.
pub fn smallest_searching_budget(opts: &Options, dim: usize, with_start: bool) -> usize {
    let s = usize::from(with_start);
    let simplex = s + dim + 1;
    (s..simplex).find(|&b| swarm_share(opts, b, s) >= opts.particles).unwrap_or(simplex)
}

/// The swarm's share of a budget of which `spent` evaluations are spent (the start).
fn swarm_share(opts: &Options, budget: usize, spent: usize) -> usize {
    ((budget - spent.min(budget)) as f64 * opts.global_share).round() as usize
}

/// The result of [`minimize`].
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Every point evaluated, in order (replayed ones included).
    pub trials: Vec<Trial>,
    /// Index in `trials` of the answer (feasibility rule).
    pub best: usize,
    /// Why it ended.
    pub stop: StopReason,
}

impl Outcome {
    /// The answer.
    pub fn best(&self) -> &Trial {
        &self.trials[self.best]
    }
    /// After each trial, the index of the best trial so far (for a convergence history).
    pub fn best_so_far(&self) -> Vec<usize> {
        let mut best = 0;
        (0..self.trials.len())
            .map(|i| {
                if self.trials[i].evaluation.better_than(&self.trials[best].evaluation) {
                    best = i;
                }
                best
            })
            .collect()
    }
}

/// What [`minimize`] refuses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptError {
    /// A bound pair is not finite with `lower < upper`.
    #[error("decision {index}: bounds [{lower}, {upper}]: need finite lower < upper")]
    Bounds {
        /// The variable.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// No variables.
    #[error("no decision variables")]
    Empty,
    /// An option out of range.
    #[error("{field} = {value}: allowed {allowed}")]
    Option {
        /// The option.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// No start point and a budget that evaluates nothing ([`StopReason::BudgetTooSmall`]).
    #[error("budget = {budget}: too small to evaluate anything without a start point: allowed at least {smallest}")]
    NothingEvaluated {
        /// The budget, evaluations.
        budget: usize,
        /// The least budget that searches ([`smallest_searching_budget`]).
        smallest: usize,
    },
    /// The start point is outside the box or of the wrong length.
    #[error("start point: {0}")]
    Start(String),
    /// A journal that is not this run's beginning.
    #[error("journal entry {at}: the run asks for another point here: the journal is of another problem or other options")]
    Journal {
        /// The first entry that differs.
        at: usize,
    },
    /// The problem's function failed (its message).
    #[error("evaluation failed: {0}")]
    Evaluation(String),
    /// The solver library failed (its message).
    #[error("solver: {0}")]
    Solver(String),
}

/// The box of the decision variables.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchBox {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl SearchBox {
    /// The box `[lower_i, upper_i]`; each pair finite with `lower < upper`.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Result<SearchBox, OptError> {
        if lower.is_empty() {
            return Err(OptError::Empty);
        }
        if lower.len() != upper.len() {
            return Err(OptError::Bounds { index: lower.len().min(upper.len()), lower: f64::NAN, upper: f64::NAN });
        }
        for (index, (&l, &u)) in lower.iter().zip(&upper).enumerate() {
            if !(l.is_finite() && u.is_finite() && l < u) {
                return Err(OptError::Bounds { index, lower: l, upper: u });
            }
        }
        Ok(SearchBox { lower, upper })
    }
    /// Number of variables.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }
    /// The point of unit-cube coordinates `u` (projected onto the cube first).
    pub fn point(&self, u: &[f64]) -> Vec<f64> {
        u.iter().zip(self.lower.iter().zip(&self.upper)).map(|(&ui, (&l, &h))| (l + ui.clamp(0.0, 1.0) * (h - l)).clamp(l, h)).collect()
    }
    /// The unit-cube coordinates of `x`.
    pub fn unit(&self, x: &[f64]) -> Vec<f64> {
        x.iter().zip(self.lower.iter().zip(&self.upper)).map(|(&xi, (&l, &h))| (xi - l) / (h - l)).collect()
    }
    /// True if `x` lies in the box.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.dim() && x.iter().zip(self.lower.iter().zip(&self.upper)).all(|(&xi, (&l, &h))| l <= xi && xi <= h)
    }
}

/// The evaluations so far and where they come from; shared by both searches.
struct Ledger<'a, F> {
    bounds: &'a SearchBox,
    penalty: f64,
    f: F,
    journal: &'a [Trial],
    sink: &'a mut dyn FnMut(&Trial),
    trials: Vec<Trial>,
    seen: HashMap<Vec<u64>, usize>,
    phase: Phase,
    /// The phase may add trials while `trials.len() < limit`.
    limit: usize,
    /// Calls of the searched cost left before the search is stopped (repeats cost no
    /// evaluation, so a search circling among known points would otherwise never end).
    calls_left: usize,
    error: Option<OptError>,
}

/// Marks the end of a phase's share of the budget (an error to argmin, which stops).
#[derive(Debug)]
struct Spent;
impl std::fmt::Display for Spent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("budget spent")
    }
}
impl std::error::Error for Spent {}

impl<F: FnMut(&[f64]) -> Result<Evaluation, String>> Ledger<'_, F> {
    /// The trial at `x` (in the box): a repeat, a replay of the journal, or a new evaluation.
    fn trial(&mut self, x: Vec<f64>) -> Result<usize, argmin::core::Error> {
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        if let Some(&i) = self.seen.get(&key) {
            return Ok(i);
        }
        if self.trials.len() >= self.limit {
            return Err(Spent.into());
        }
        let at = self.trials.len();
        let (evaluation, new) = match self.journal.get(at) {
            Some(t) if t.x == x && t.phase == self.phase => (t.evaluation.clone(), false),
            Some(_) => {
                self.error = Some(OptError::Journal { at });
                return Err(Spent.into());
            }
            None => match (self.f)(&x) {
                Ok(e) => (e, true),
                Err(msg) => {
                    self.error = Some(OptError::Evaluation(msg));
                    return Err(Spent.into());
                }
            },
        };
        self.trials.push(Trial { x, phase: self.phase, evaluation });
        self.seen.insert(key, at);
        if new {
            (self.sink)(&self.trials[at]);
        }
        Ok(at)
    }

    /// The searched cost at unit-cube point `u`: the penalized cost at its projection, plus the
    /// distance outside the cube (times the penalty, plus one, so that it always grows).
    fn cost(&mut self, u: &[f64]) -> Result<f64, argmin::core::Error> {
        if self.calls_left == 0 {
            return Err(Spent.into());
        }
        self.calls_left -= 1;
        let i = self.trial(self.bounds.point(u))?;
        let outside: f64 = u.iter().map(|&v| (v - v.clamp(0.0, 1.0)).powi(2)).sum::<f64>().sqrt();
        let c = self.trials[i].evaluation.penalized(self.penalty);
        Ok(if outside > 0.0 { c + (1.0 + self.penalty) * outside } else { c })
    }
}

struct Problem<'l, 'a, F>(&'l RefCell<Ledger<'a, F>>);

impl<F: FnMut(&[f64]) -> Result<Evaluation, String>> CostFunction for Problem<'_, '_, F> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, argmin::core::Error> {
        self.0.borrow_mut().cost(u)
    }
}

/// Calls of the searched cost allowed per evaluation of the budget (module docs: repeats).
const CALLS_PER_EVALUATION: usize = 20;

/// True if the error is the end of a phase's budget.
fn spent(e: &argmin::core::Error) -> bool {
    e.downcast_ref::<Spent>().is_some()
}

/// Checks the options: the first out of range as [`OptError::Option`].
pub fn check_options(opts: &Options) -> Result<(), OptError> {
    let bad = |field, value: f64, allowed| Err(OptError::Option { field, value, allowed });
    if opts.budget == 0 {
        return bad("budget", 0.0, "at least 1 evaluation");
    }
    if opts.particles < 2 {
        return bad("particles", opts.particles as f64, "at least 2");
    }
    if !(0.0..=1.0).contains(&opts.global_share) {
        return bad("global_share", opts.global_share, "a fraction in [0, 1]");
    }
    if !(opts.penalty.is_finite() && opts.penalty > 0.0) {
        return bad("penalty", opts.penalty, "a finite number > 0");
    }
    if !(opts.local_step > 0.0 && opts.local_step <= 1.0) {
        return bad("local_step", opts.local_step, "a fraction in (0, 1]");
    }
    if !(opts.local_tolerance.is_finite() && opts.local_tolerance >= 0.0) {
        return bad("local_tolerance", opts.local_tolerance, "a finite number >= 0");
    }
    Ok(())
}

/// Minimises `f` over `bounds` (module docs) from `start` (evaluated first, if given), replaying
/// `journal` (the trials of an interrupted run of the same problem and options) before calling
/// `f`; `on_trial` sees each new trial as it is made (to save a journal). `f` returns an
/// evaluation, or a message that stops the search with [`OptError::Evaluation`].
pub fn minimize(
    bounds: &SearchBox,
    start: Option<&[f64]>,
    opts: &Options,
    journal: &[Trial],
    f: impl FnMut(&[f64]) -> Result<Evaluation, String>,
    mut on_trial: impl FnMut(&Trial),
) -> Result<Outcome, OptError> {
    check_options(opts)?;
    let d = bounds.dim();
    if let Some(x) = start.filter(|x| !bounds.contains(x)) {
        return Err(OptError::Start(format!("{x:?} is not a point of the box (length {d}, within the bounds)")));
    }
    let ledger = RefCell::new(Ledger {
        bounds,
        penalty: opts.penalty,
        f,
        journal,
        sink: &mut on_trial,
        trials: Vec::new(),
        seen: HashMap::new(),
        phase: Phase::Start,
        limit: 1,
        calls_left: opts.budget.saturating_mul(CALLS_PER_EVALUATION),
        error: None,
    });
    let fail = |ledger: &RefCell<Ledger<'_, _>>| ledger.borrow_mut().error.take();
    if let Some(x) = start {
        let r = ledger.borrow_mut().trial(x.to_vec());
        if let Some(e) = fail(&ledger) {
            return Err(e);
        }
        r.map_err(|e| OptError::Solver(e.to_string()))?;
    }
    // the swarm's share
    let after_start = ledger.borrow().trials.len();
    let global = swarm_share(opts, opts.budget, after_start);
    let swarm_runs = global >= opts.particles;
    // what a search that never started says
    let unsearched = || {
        if swarm_runs {
            StopReason::BudgetSpent
        } else {
            StopReason::BudgetTooSmall { budget: opts.budget, smallest: smallest_searching_budget(opts, d, start.is_some()) }
        }
    };
    if swarm_runs {
        {
            let mut l = ledger.borrow_mut();
            l.phase = Phase::Global;
            l.limit = after_start + global;
        }
        let swarm = ParticleSwarm::new((vec![0.0; d], vec![1.0; d]), opts.particles)
            .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(opts.seed));
        let run = Executor::new(Problem(&ledger), swarm).configure(|s| s.max_iters(u64::MAX)).run();
        if let Some(e) = fail(&ledger) {
            return Err(e);
        }
        if let Err(e) = run.as_ref().map(|_| ()).map_err(|e| (spent(e), e.to_string()))
            && !e.0
        {
            return Err(OptError::Solver(e.1));
        }
    }
    // Nelder–Mead from the best so far (the box's centre if nothing was evaluated yet)
    let mut stop = StopReason::BudgetSpent;
    {
        let mut l = ledger.borrow_mut();
        l.phase = Phase::Local;
        l.limit = opts.budget;
    }
    let here = ledger.borrow().trials.len();
    if here < opts.budget {
        let centre = {
            let l = ledger.borrow();
            best_index(&l.trials).map_or(vec![0.5; d], |b| bounds.unit(&l.trials[b].x))
        };
        let mut simplex = vec![centre.clone()];
        for k in 0..d {
            let mut v = centre.clone();
            // step inwards from a face of the cube
            v[k] += if v[k] + opts.local_step <= 1.0 { opts.local_step } else { -opts.local_step };
            simplex.push(v);
        }
        // the simplex is evaluated here, where an error is an error (argmin's Nelder–Mead unwraps
        // its first costs); with too little budget left for it, the search ends instead
        let fits = here + simplex.len() <= opts.budget && ledger.borrow().calls_left > 2 * simplex.len();
        if !fits {
            let trials = ledger.into_inner().trials;
            return finish(trials, journal.len(), unsearched());
        }
        for v in &simplex {
            let r = ledger.borrow_mut().cost(v);
            if let Some(e) = fail(&ledger) {
                return Err(e);
            }
            if r.is_err() {
                let trials = ledger.into_inner().trials;
                return finish(trials, journal.len(), StopReason::BudgetSpent);
            }
        }
        let solver = NelderMead::new(simplex).with_sd_tolerance(opts.local_tolerance).map_err(|e| OptError::Solver(e.to_string()))?;
        let run = Executor::new(Problem(&ledger), solver).configure(|s| s.max_iters(u64::MAX)).run();
        if let Some(e) = fail(&ledger) {
            return Err(e);
        }
        match run {
            Ok(res) if !res.state().get_termination_status().terminated() => {}
            Ok(_) => stop = StopReason::Converged,
            Err(e) if spent(&e) => {}
            Err(e) => return Err(OptError::Solver(e.to_string())),
        }
    } else {
        stop = unsearched();
    }
    finish(ledger.into_inner().trials, journal.len(), stop)
}

/// The outcome of the trials made; a journal longer than the run is not this run's.
fn finish(trials: Vec<Trial>, journal: usize, stop: StopReason) -> Result<Outcome, OptError> {
    if trials.len() < journal {
        return Err(OptError::Journal { at: trials.len() });
    }
    let best = best_index(&trials).ok_or(match stop {
        StopReason::BudgetTooSmall { budget, smallest } => OptError::NothingEvaluated { budget, smallest },
        _ => OptError::Option { field: "budget", value: 0.0, allowed: "at least 1 evaluation" },
    })?;
    Ok(Outcome { trials, best, stop })
}

/// The best trial by the feasibility rule (the first of equals).
fn best_index(trials: &[Trial]) -> Option<usize> {
    (0..trials.len()).reduce(|b, i| if trials[i].evaluation.better_than(&trials[b].evaluation) { i } else { b })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn plain(objective: f64) -> Evaluation {
        Evaluation { objective, violations: Vec::new(), extra: Vec::new() }
    }

    /// A budget one below [`smallest_searching_budget`] flies the start alone and says so; that
    /// budget itself searches (candidates beyond the start), for either search coming first.
    #[test]
    fn a_budget_too_small_to_search_says_so() {
        let f = |x: &[f64]| Ok(plain(x.iter().map(|v| v * v).sum()));
        for dim in [1, 2, 5] {
            let b = SearchBox::new(vec![-1.0; dim], vec![1.0; dim]).unwrap();
            let start = vec![0.5; dim];
            for (particles, global_share) in [(12, 0.6), (2, 0.6), (3, 1.0), (4, 0.0)] {
                for with_start in [true, false] {
                    let base = Options { particles, global_share, ..Options::default() };
                    let smallest = smallest_searching_budget(&base, dim, with_start);
                    let run = |budget| {
                        let opts = Options { budget, ..base.clone() };
                        minimize(&b, with_start.then_some(&start[..]), &opts, &[], f, |_| {})
                    };
                    let case = format!("dim {dim}, {particles} particles, share {global_share}, start {with_start}: smallest {smallest}");
                    if smallest > 1 {
                        let budget = smallest - 1;
                        match run(budget) {
                            Ok(out) => {
                                assert!(with_start, "{case}");
                                assert_eq!(out.stop, StopReason::BudgetTooSmall { budget, smallest }, "{case}");
                                assert_eq!(out.trials.len(), 1, "{case}: the start alone");
                            }
                            // without a start nothing is evaluated: no answer to give
                            Err(e) => assert_eq!((with_start, e), (false, OptError::NothingEvaluated { budget, smallest }), "{case}"),
                        }
                    }
                    let out = run(smallest).unwrap();
                    assert!(!matches!(out.stop, StopReason::BudgetTooSmall { .. }), "{case}");
                    assert!(out.trials.len() > usize::from(with_start), "{case}");
                }
            }
        }
    }

    #[test]
    fn rosenbrock_reaches_its_minimum_within_the_budget() {
        // minimum 0 at (1, 1); the box [-2, 2]^2 holds it off-centre
        let b = SearchBox::new(vec![-2.0, -2.0], vec![2.0, 2.0]).unwrap();
        let opts = Options { budget: 600, seed: 3, ..Options::default() };
        let f = |x: &[f64]| Ok(plain((1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2)));
        let out = minimize(&b, Some(&[-1.5, 1.5]), &opts, &[], f, |_| {}).unwrap();
        let x = &out.best().x;
        assert!(out.trials.len() <= 600);
        assert!((x[0] - 1.0).abs() < 1e-3 && (x[1] - 1.0).abs() < 2e-3, "{x:?} after {} trials", out.trials.len());
    }

    #[test]
    fn quadratic_with_a_linear_constraint_reaches_the_projection() {
        // min |x - c|^2 s.t. a.x <= b: x* = c - ((a.c - b)/|a|^2) a when a.c > b
        let c = [1.0, 2.0, 0.5];
        let a = [1.0, 1.0, 1.0];
        let bnd = 1.5;
        let excess = (c.iter().zip(&a).map(|(c, a)| c * a).sum::<f64>() - bnd) / 3.0;
        let truth: Vec<f64> = c.iter().zip(&a).map(|(c, a)| c - excess * a).collect();
        let b = SearchBox::new(vec![-3.0; 3], vec![3.0; 3]).unwrap();
        let f = |x: &[f64]| {
            let objective = x.iter().zip(&c).map(|(x, c)| (x - c).powi(2)).sum();
            Ok(Evaluation { objective, violations: vec![x.iter().sum::<f64>() - bnd], extra: Vec::new() })
        };
        let opts = Options { budget: 800, seed: 11, ..Options::default() };
        let out = minimize(&b, None, &opts, &[], f, |_| {}).unwrap();
        let best = out.best();
        assert!(best.evaluation.feasible());
        for (x, t) in best.x.iter().zip(&truth) {
            assert!((x - t).abs() < 2e-3, "{:?} vs {truth:?}", best.x);
        }
    }

    /// The integral `int_0^T (q x^2 + r u^2) dt` of the double integrator `x'' = u` under
    /// `u = -k1 x - k2 x'` from `x(0) = 1, x'(0) = 0`, by RK4 (step 1e-3 s, T = 30 s).
    fn lqr_cost(k: &[f64], q: f64, r: f64) -> f64 {
        let h = 1e-3;
        let f = |s: [f64; 3]| {
            let u = -k[0] * s[0] - k[1] * s[1];
            [s[1], u, q * s[0] * s[0] + r * u * u]
        };
        let mut s = [1.0, 0.0, 0.0];
        for _ in 0..30_000 {
            let a = f(s);
            let b = f([s[0] + h / 2.0 * a[0], s[1] + h / 2.0 * a[1], 0.0]);
            let c = f([s[0] + h / 2.0 * b[0], s[1] + h / 2.0 * b[1], 0.0]);
            let d = f([s[0] + h * c[0], s[1] + h * c[1], 0.0]);
            for i in 0..3 {
                s[i] += h / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]);
            }
        }
        s[2]
    }

    #[test]
    fn linear_closed_loop_reaches_the_riccati_gain() {
        // CARE of x'' = u with Q = diag(q, 0), R = r: k1 = sqrt(q/r), k2 = sqrt(2 k1); the LQR gain
        // minimises the cost from every initial state, so from x(0) = (1, 0) too
        let (q, r) = (4.0f64, 1.0f64);
        let k1 = (q / r).sqrt();
        let truth = [k1, (2.0 * k1).sqrt()];
        let b = SearchBox::new(vec![0.1, 0.1], vec![10.0, 10.0]).unwrap();
        let opts = Options { budget: 150, seed: 5, ..Options::default() };
        let out = minimize(&b, Some(&[1.0, 1.0]), &opts, &[], |k: &[f64]| Ok(plain(lqr_cost(k, q, r))), |_| {}).unwrap();
        let k = &out.best().x;
        assert_relative_eq!(k[0], truth[0], max_relative = 5e-3);
        assert_relative_eq!(k[1], truth[1], max_relative = 5e-3);
        // the optimal cost x0' P x0 = p11 = sqrt(2) q^(3/4) r^(1/4) for x0 = (1, 0)
        let p11 = 2.0f64.sqrt() * q.powf(0.75) * r.powf(0.25);
        assert_relative_eq!(out.best().evaluation.objective, p11, max_relative = 1e-5);
    }

    #[test]
    fn same_seed_same_points_and_a_journal_replays() {
        let b = SearchBox::new(vec![-1.0; 3], vec![1.0; 3]).unwrap();
        let f = |x: &[f64]| Ok(plain(x.iter().enumerate().map(|(i, v)| (i as f64 + 1.0) * (v - 0.3).powi(2)).sum()));
        let opts = Options { budget: 90, seed: 9, ..Options::default() };
        let a = minimize(&b, Some(&[0.0; 3]), &opts, &[], f, |_| {}).unwrap();
        let again = minimize(&b, Some(&[0.0; 3]), &opts, &[], f, |_| {}).unwrap();
        assert_eq!(a.trials, again.trials);
        // an interrupted run's first 40 trials replay without evaluating, and the end is the same
        let mut calls = 0;
        let resumed = minimize(
            &b,
            Some(&[0.0; 3]),
            &opts,
            &a.trials[..40],
            |x: &[f64]| {
                calls += 1;
                f(x)
            },
            |_| {},
        )
        .unwrap();
        assert_eq!(resumed.trials, a.trials);
        assert_eq!(calls, a.trials.len() - 40);
        // another seed's journal is refused
        let other = minimize(&b, Some(&[0.0; 3]), &Options { seed: 10, ..opts.clone() }, &[], f, |_| {}).unwrap();
        let err = minimize(&b, Some(&[0.0; 3]), &opts, &other.trials[..30], f, |_| {}).unwrap_err();
        assert!(matches!(err, OptError::Journal { .. }), "{err}");
    }

    #[test]
    fn refuses_bad_input_and_stays_in_the_box() {
        assert!(matches!(SearchBox::new(vec![1.0], vec![1.0]), Err(OptError::Bounds { index: 0, .. })));
        assert!(matches!(SearchBox::new(vec![], vec![]), Err(OptError::Empty)));
        let b = SearchBox::new(vec![0.0, 0.0], vec![1.0, 1.0]).unwrap();
        let f = |x: &[f64]| Ok(plain(-(x[0] + x[1])));
        assert!(matches!(minimize(&b, Some(&[2.0, 0.0]), &Options::default(), &[], f, |_| {}), Err(OptError::Start(_))));
        let bad = Options { penalty: f64::NAN, ..Options::default() };
        assert!(matches!(minimize(&b, None, &bad, &[], f, |_| {}), Err(OptError::Option { field: "penalty", .. })));
        // the optimum sits at a corner: found, and no point evaluated outside the box
        let out = minimize(&b, None, &Options { budget: 120, ..Options::default() }, &[], f, |_| {}).unwrap();
        assert!(out.trials.iter().all(|t| b.contains(&t.x)));
        assert_relative_eq!(out.best().evaluation.objective, -2.0, epsilon = 1e-6);
        let stopped = minimize(&b, None, &Options::default(), &[], |_: &[f64]| Err("no".to_string()), |_| {}).unwrap_err();
        assert_eq!(stopped, OptError::Evaluation("no".into()));
    }
}
