//! What drives each requirement: Sobol' indices of the requirements' margins and violation
//! indicators, and of a few flight metrics, with respect to the scenario's uncertain inputs
//! (or groups of them), by `airship_uq::sensitivity` on the flights of the scenario's driver.
//!
//! The unit-cube coordinates are the design's independent uniforms; a realization's inputs are
//! their image through the priors (and the Gaussian copula, when there is one: the indices are
//! then those of the independent normal scores the copula correlates, not of the correlated
//! inputs, for which Sobol' indices are not defined the usual way). The wind's turbulence is
//! realization 0's for every flight, as in `reliability`.

use super::{RealizationInput, RealizationStatus, RealizationSummary, Study};
use airship_uq::UqError;
use airship_uq::ensemble::par_map_pieces;
use airship_uq::sensitivity::{SobolIndices, check_base, check_design, sobol_indices_of_groups};

/// The level of the bootstrap intervals.
pub const LEVEL: f64 = 0.95;

/// The flight metrics whose indices are computed besides the requirements'.
pub const SENSITIVITY_METRICS: [&str; 3] = ["rms_tracking_error_m", "max_inclination_deg", "max_thrust_cmd_n"];

/// Sobol' indices of a study's outputs.
#[derive(Clone, Debug)]
pub struct Sensitivity {
    /// The outputs: per requirement `NAME margin` and `NAME violated`, then
    /// [`SENSITIVITY_METRICS`].
    pub outputs: Vec<String>,
    /// The groups: a name and the indices of its inputs in the study's input table.
    pub groups: Vec<(String, Vec<usize>)>,
    /// One per output, entries per group.
    pub indices: Vec<OutputIndices>,
    /// Flights flown, `n (groups + 2)`.
    pub flights: usize,
    /// Flights that diverged (they violate every requirement; their metrics may be non-finite).
    pub diverged: usize,
    /// `sobol` (scrambled Sobol' base points) or `mc` (more than 8 inputs: plain Monte Carlo).
    pub design: &'static str,
}

/// An output's indices, or why it has none.
#[derive(Clone, Debug, PartialEq)]
pub enum OutputIndices {
    /// The indices (their intervals may still be undefined: [`SobolIndices::intervals_defined`]).
    Indices(SobolIndices),
    /// Some flight's value is not finite (a diverged flight's margin is -inf, its metrics may
    /// be NaN): nothing to apportion.
    NonFinite,
    /// The output takes one value over the whole design (no flight violates the requirement,
    /// or every one does): no variance to apportion.
    Constant,
}

impl OutputIndices {
    /// The indices, if there are any.
    pub fn indices(&self) -> Option<&SobolIndices> {
        match self {
            OutputIndices::Indices(ix) => Some(ix),
            _ => None,
        }
    }
}

impl Study {
    /// The groups a sensitivity design of `n` base points and `bootstrap` resamples would use
    /// (`groups` as given, then each input in none as a group of its own), each a name and the
    /// indices of its inputs in [`Study::input_table`], or why the design cannot run: no
    /// uncertain inputs, fewer than 2 base points, an unknown or repeated input, a group name
    /// that is not [`crate::is_safe_name`], is used twice or is another input's, a design or
    /// bootstrap beyond `airship_uq::sensitivity::check_design`. Nothing is flown, so a caller
    /// can check before it says it starts; [`Study::sensitivity`] calls it first.
    pub fn sensitivity_groups(
        &self,
        groups: &[(String, Vec<String>)],
        n: usize,
        bootstrap: usize,
    ) -> Result<Vec<(String, Vec<usize>)>, String> {
        let table = self.input_table();
        let dim = table.len();
        // the size checks that come before the groups (those after them need the groups)
        let flagged = |e: UqError| match e {
            UqError::NoInputs => format!("{}: {}: nothing to apportion", self.scenario.file(), super::NO_INPUTS),
            UqError::TooFewBasePoints { .. } => format!("--samples: {e}"),
            UqError::DesignTooLarge { .. } => format!("--samples {n}: out of range: {e}"),
            UqError::BootstrapTooLarge { .. } | UqError::TooFewResamples { .. } => format!("--bootstrap {bootstrap}: out of range: {e}"),
            e => e.to_string(),
        };
        check_base(dim, n).map_err(flagged)?;
        let mut taken = vec![false; dim];
        let mut out_groups: Vec<(String, Vec<usize>)> = Vec::new();
        for (g, (name, members)) in groups.iter().enumerate() {
            // a group's name is how its indices are reported: it may not be another group's,
            // nor an input's that is not (alone) in it
            if !crate::is_safe_name(name) {
                return Err(format!("group {name:?}: a name of {} (it names CSV rows and the report's entries)", crate::safe_name_rule()));
            }
            if groups[..g].iter().any(|(other, _)| other == name) {
                return Err(format!("group {name}: two groups have this name"));
            }
            if table.iter().any(|t| &t.name == name) && members.as_slice() != std::slice::from_ref(name) {
                return Err(format!("group {name}: the name of an input, which would then name two groups; name the group otherwise"));
            }
            let mut idx = Vec::new();
            for m in members {
                let i = table.iter().position(|t| &t.name == m).ok_or_else(|| {
                    format!(
                        "group {name}: no input named {m}; the inputs: {}",
                        table.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", ")
                    )
                })?;
                if taken[i] {
                    return Err(format!("group {name}: input {m} is already in a group"));
                }
                taken[i] = true;
                idx.push(i);
            }
            if idx.is_empty() {
                return Err(format!("group {name}: no inputs"));
            }
            out_groups.push((name.clone(), idx));
        }
        for (i, t) in table.iter().enumerate() {
            if !taken[i] {
                out_groups.push((t.name.clone(), vec![i]));
            }
        }
        let index_sets: Vec<Vec<usize>> = out_groups.iter().map(|(_, g)| g.clone()).collect();
        check_design(dim, &index_sets, n, bootstrap, LEVEL).map_err(flagged)?;
        Ok(out_groups)
    }

    /// Sobol' indices (Saltelli design of `n` base points, percentile-bootstrap intervals of
    /// `bootstrap` resamples at 95%) of every requirement's margin and violation indicator and
    /// of [`SENSITIVITY_METRICS`], with respect to `groups` of inputs (each `(name, input
    /// names)`; an input in no group is a group of its own). Errors as
    /// [`Study::sensitivity_groups`], before any flight.
    pub fn sensitivity(&self, groups: &[(String, Vec<String>)], n: usize, bootstrap: usize, seed: u64) -> Result<Sensitivity, String> {
        let out_groups = self.sensitivity_groups(groups, n, bootstrap)?;
        let dim = self.input_table().len();
        let index_sets: Vec<Vec<usize>> = out_groups.iter().map(|(_, g)| g.clone()).collect();
        let reqs = self.scenario.requirements();
        let mut outputs: Vec<String> = Vec::new();
        for r in reqs {
            outputs.push(format!("{} margin", r.name));
            outputs.push(format!("{} violated", r.name));
        }
        outputs.extend(SENSITIVITY_METRICS.iter().map(|s| s.to_string()));
        let metric_at: Vec<usize> = SENSITIVITY_METRICS
            .iter()
            .map(|m| RealizationSummary::METRIC_COLUMNS.iter().position(|c| c == m).expect("a samples.csv metric"))
            .collect();
        let diverged = std::sync::atomic::AtomicUsize::new(0);
        let refused = std::sync::Mutex::new(None::<String>);
        let mut flights = 0usize;
        let result = sobol_indices_of_groups(dim, &index_sets, n, seed, bootstrap, LEVEL, |points| {
            flights += points.len();
            let inputs: Vec<RealizationInput> = points
                .iter()
                .map(|u| {
                    let mut x = u.clone();
                    self.scenario.priors().joint.values_at(&mut x);
                    RealizationInput { index: 0, values: x }
                })
                .collect();
            par_map_pieces(&inputs, self.lanes, self.threads, |chunk| {
                self.realize_batch(chunk)
                    .into_iter()
                    .map(|per_ctl| {
                        let s = &per_ctl[0].0;
                        match &s.status {
                            RealizationStatus::Diverged { .. } => {
                                diverged.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                            }
                            RealizationStatus::InputsRefused(why) => {
                                if let Ok(mut r) = refused.lock() {
                                    r.get_or_insert_with(|| why.clone());
                                }
                            }
                            _ => {}
                        }
                        let mut o = Vec::with_capacity(2 * reqs.len() + metric_at.len());
                        for v in &s.requirements {
                            o.push(v.margin);
                            o.push(if v.met() && s.ok() { 0.0 } else { 1.0 });
                        }
                        let m = s.metrics();
                        o.extend(metric_at.iter().map(|&k| m[k]));
                        o
                    })
                    .collect()
            })
        });
        if let Some(why) = refused.into_inner().ok().flatten() {
            return Err(format!("a design point's world cannot be built ({why}): Sobol' indices need every point flown"));
        }
        let indices = result.map_err(|e| e.to_string())?;
        let indices = indices
            .into_iter()
            .map(|ix| {
                // a non-finite value makes the variance NaN (never 0) and the estimates non-finite
                if ix.variance == 0.0 {
                    OutputIndices::Constant
                } else if ix.first.iter().chain(&ix.total).all(|i| i.estimate.is_finite()) {
                    OutputIndices::Indices(ix)
                } else {
                    OutputIndices::NonFinite
                }
            })
            .collect();
        Ok(Sensitivity {
            outputs,
            groups: out_groups,
            indices,
            flights,
            diverged: diverged.into_inner(),
            design: if 2 * dim <= airship_uq::sobol::MAX_DIM { "sobol" } else { "mc" },
        })
    }
}
