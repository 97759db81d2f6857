//! A requirement's probability of violation by subset simulation: the engine of
//! `airship_uq::subset` on the requirement's margin as the limit state.
//!
//! The scenario's uncertain inputs (`uq.uncertain` and `uq.inputs`) are the coordinates: a
//! standard-normal point `u` maps to the inputs' values by `x_i = F_i^-1(Phi(u_i))`, through the
//! Gaussian copula when there is one (the Nataf / Rosenblatt map of the design). A point's
//! limit-state value is the requirement's margin on the flight of the scenario's driver with
//! those values (`margin <= 0`: violated); a diverged flight violates it (`-inf`), a world that
//! cannot be built from the values is reported and counts as not violated (NaN). The wind's
//! turbulence, if any, is that of realization 0 for every point, so the margin is a function of
//! `u` alone, as the Markov chains need.

use super::{RealizationInput, RealizationStatus, Study};
use airship_uq::ensemble::par_map_pieces;
use airship_uq::subset::unit_of_normal;
use airship_uq::{ImportanceResult, SubsetOptions, SubsetResult, design_points, importance_sampling, subset_simulation};

/// A requirement's subset simulation and what it flew.
#[derive(Clone, Debug)]
pub struct Reliability {
    /// The requirement's index in the scenario's requirements.
    pub requirement: usize,
    /// The subset simulation (points in standard-normal coordinates).
    pub result: SubsetResult,
    /// The inputs' values at each level's points, level by level, point by point.
    pub values: Vec<Vec<Vec<f64>>>,
    /// Points whose world could not be built (counted as not violated), and the first reason.
    pub refused: (usize, Option<String>),
    /// The importance-sampling estimate beside it (around the last level's nearest failures),
    /// or why there is none.
    pub importance: Result<ImportanceResult, String>,
}

/// Centres of the importance-sampling mixture: the last level's failures nearest the origin.
pub const IMPORTANCE_CENTRES: usize = 10;

impl Study {
    /// The inputs' values at standard-normal point `u`.
    pub fn values_at_normal(&self, u: &[f64]) -> Vec<f64> {
        let mut x: Vec<f64> = u.iter().map(|&ui| unit_of_normal(ui)).collect();
        self.scenario.priors().joint.values_at(&mut x);
        x
    }

    /// P(requirement `requirement` violated) by subset simulation with `opts` (its seed is the
    /// chains'; the study's own seed is not used), then, if `importance_draws > 0`, by
    /// importance sampling with that many flights around the last level's
    /// [`IMPORTANCE_CENTRES`] failures nearest the prior's centre (not when level 0 already
    /// reached the violation: the event is not rare, and level 0 is plain Monte Carlo). Each batch of points flies in
    /// SIMD lanes on the study's threads; `progress(flights so far)` is called after each batch.
    /// Errors for a scenario without uncertain inputs, a requirement index out of range, or
    /// options that cannot run.
    pub fn reliability(
        &self,
        requirement: usize,
        opts: &SubsetOptions,
        importance_draws: usize,
        progress: impl Fn(usize) + Sync,
    ) -> Result<Reliability, String> {
        let dim = self.input_table().len();
        if dim == 0 {
            return Err(format!("{}: {}: nothing to be rare in", self.scenario.file(), super::NO_INPUTS));
        }
        let n_req = self.scenario.requirements().len();
        if requirement >= n_req {
            return Err(format!("requirement {requirement}: out of range: 0..{n_req}"));
        }
        opts.chains().map_err(|e| e.to_string())?;
        if importance_draws != 0 {
            airship_uq::importance::check_draws(importance_draws).map_err(|e| format!("{e}, or 0 for none"))?;
        }
        let refused = std::sync::Mutex::new((0usize, None::<String>));
        let flights = std::sync::atomic::AtomicUsize::new(0);
        let lanes = self.lanes;
        let mut margins_of = |batch: &[Vec<f64>]| {
            let inputs: Vec<RealizationInput> =
                batch.iter().map(|u| RealizationInput { index: 0, values: self.values_at_normal(u) }).collect();
            let margins: Vec<f64> = par_map_pieces(&inputs, lanes, self.threads, |chunk| {
                self.realize_batch(chunk)
                    .into_iter()
                    .map(|per_ctl| {
                        let s = &per_ctl[0].0;
                        match &s.status {
                            RealizationStatus::Ok | RealizationStatus::Rejected => {
                                // a margin of exactly 0 passes the requirement: not a failure point
                                let m = s.requirements[requirement].margin;
                                if m == 0.0 { f64::MIN_POSITIVE } else { m }
                            }
                            RealizationStatus::Diverged { .. } => f64::NEG_INFINITY,
                            RealizationStatus::InputsRefused(why) => {
                                if let Ok(mut r) = refused.lock() {
                                    r.0 += 1;
                                    r.1.get_or_insert_with(|| why.clone());
                                }
                                f64::NAN
                            }
                        }
                    })
                    .collect()
            });
            progress(flights.fetch_add(batch.len(), std::sync::atomic::Ordering::SeqCst) + batch.len());
            margins
        };
        let result = subset_simulation(dim, opts, &mut margins_of).map_err(|e| e.to_string())?;
        let importance = match result.levels.last() {
            _ if importance_draws == 0 => Err("not asked for".to_string()),
            _ if result.levels.len() == 1 && result.end == airship_uq::SubsetEnd::Converged => Err(
                "the violation is not rare (P >= p0): the first level's independent flights are plain Monte Carlo, with an exact binomial interval"
                    .to_string(),
            ),
            Some(last) => {
                let centres = design_points(&last.points, &last.values, IMPORTANCE_CENTRES);
                if centres.is_empty() {
                    Err("no violation among the last level's flights: nowhere to centre the proposal".to_string())
                } else {
                    importance_sampling(dim, &centres, importance_draws, opts.seed, &mut margins_of).map_err(|e| e.to_string())
                }
            }
            None => Err("no level".to_string()),
        };
        let values = result.levels.iter().map(|l| l.points.iter().map(|u| self.values_at_normal(u)).collect()).collect();
        Ok(Reliability { requirement, result, values, refused: refused.into_inner().unwrap_or_default(), importance })
    }
}
