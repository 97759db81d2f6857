//! Which 95% interval a study reports for a mean or a probability, by design: over independent
//! draws (`mc`, `file`), the CLT interval of a mean and the Clopper–Pearson interval of a
//! probability; over a randomized design (`lhs`, `sobol`) split into `R >= 2` independent
//! replicates, the Student-t interval of the replicate estimates (`airship_uq::replicate`); a
//! randomized design of one replicate has no error estimate, and its intervals say so.

use crate::summary::IntervalDoc;
use airship_scenario::study::StudyResult;
use airship_uq::ci::{clopper_pearson, mean_interval};
use airship_uq::replicate::{IntervalMethod, Replicates};

/// The interval rule of one study.
#[derive(Clone, Copy, Debug)]
pub struct Intervals {
    rule: Rule,
}

#[derive(Clone, Copy, Debug)]
enum Rule {
    /// Independent draws.
    Independent,
    /// A randomized design in independent replicates.
    Replicated(Replicates),
    /// One randomized design: intervals computed as if independent, flagged.
    Single,
}

const LEVEL: f64 = 0.95;

impl Intervals {
    /// The rule for a study's result (its design and replicates over all its realizations).
    pub fn of(res: &StudyResult) -> Self {
        let rule = match (res.sampler.as_str(), res.replicates) {
            ("lhs" | "sobol", r) if r >= 2 => Rule::Replicated(Replicates::new(res.n_total, r)),
            ("lhs" | "sobol", _) => Rule::Single,
            _ => Rule::Independent,
        };
        Intervals { rule }
    }

    /// True for a randomized design in replicates.
    pub fn replicated(&self) -> Option<Replicates> {
        match self.rule {
            Rule::Replicated(r) => Some(r),
            _ => None,
        }
    }

    /// The mean of `items` (`(realization index, value)`) with its interval; `None` below two
    /// items (or, replicated, below two replicates holding one).
    pub fn mean(&self, items: &[(usize, f64)]) -> Option<IntervalDoc> {
        let plain = || {
            let v: Vec<f64> = items.iter().map(|p| p.1).collect();
            (v.len() >= 2).then(|| mean_interval(&v, LEVEL))
        };
        match self.rule {
            Rule::Independent => plain().map(|i| IntervalDoc::by(i, IntervalMethod::Clt)),
            Rule::Single => plain().map(|i| IntervalDoc::by(i, IntervalMethod::AsIfIndependent)),
            Rule::Replicated(r) => r.mean_interval(items.iter().copied(), LEVEL).map(|(i, m)| IntervalDoc::by(i, m)),
        }
    }

    /// The proportion of `events` (`(realization index, happened)`) with its interval.
    pub fn probability(&self, events: &[(usize, bool)]) -> IntervalDoc {
        let cp = || clopper_pearson(events.iter().filter(|e| e.1).count() as u64, events.len() as u64, LEVEL);
        match self.rule {
            Rule::Independent => IntervalDoc::by(cp(), IntervalMethod::ClopperPearson),
            Rule::Single => IntervalDoc::by(cp(), IntervalMethod::AsIfIndependent),
            Rule::Replicated(r) => {
                let (i, m) = r.proportion_interval(events.iter().copied(), LEVEL);
                IntervalDoc::by(i, m)
            }
        }
    }

    /// What this study's intervals are, in a sentence (summary.json's `intervals`, the report).
    pub fn note(&self) -> String {
        match self.rule {
            Rule::Independent => "95% intervals over independent realizations: CLT for means, Clopper-Pearson for probabilities (each requirement's P(violation) included)".into(),
            Rule::Replicated(r) => format!(
                "95% Student-t intervals over the design's {} independent replicates (blocks of about {} realizations, each its own randomization; t with R - 1 degrees of freedom on the replicate estimates around the pooled estimate); a probability whose replicates all agree (e.g. no violation at all) gets the Clopper-Pearson interval of its pooled count instead, and says so",
                r.count(),
                r.points() / r.count()
            ),
            Rule::Single => "the design is one randomization (uq.replicates = 1): its CLT and Clopper-Pearson intervals are computed as if the realizations were independent draws and are not valid error estimates (usually too wide; set uq.replicates, e.g. 16, for honest intervals)".into(),
        }
    }
}
