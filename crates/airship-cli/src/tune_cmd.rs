//! `airship tune`: the design search of a scenario's `tune` block (`airship_scenario::tune`),
//! written as tuned.json (the scenario with the chosen values, ready to fly), tune.json (the
//! table of the objective and every constraint, start against tuned, on the validation
//! sample), trials.csv (every candidate), fig_tune_convergence.svg and report.html. The search
//! saves every candidate in tune_journal.json as it goes; `--resume` replays it.

use crate::figures::line_color;
use crate::output::{num, sig};
use crate::plot::{Figure, Panel, Series, figure};
use crate::summary::IntervalDoc;
use crate::{Cli, Failure, LONG_VERSION, atomic, load_scenario};
use airship_opt::{Evaluation, Outcome, Phase, Trial};
use airship_scenario::tune::{DesignReport, TuneOptions, Tuning};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// What `airship tune` is asked.
pub struct TuneArgs<'a> {
    /// Scenario file or built-in.
    pub scenario: &'a str,
    /// Overrides of the tune block.
    pub opts: TuneOptions,
    /// Continue from DIR/tune_journal.json.
    pub resume: bool,
    /// Replace another search's journal.
    pub force: bool,
    /// Output directory.
    pub out: &'a Path,
}

const JOURNAL: &str = "tune_journal.json";
const JOURNAL_FORMAT: &str = "airship-tune-journal/1";

/// One trial in the journal, every number as its IEEE-754 bits (exact, infinities included).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrialBits {
    phase: String,
    x: Vec<u64>,
    objective: u64,
    violations: Vec<u64>,
    extra: Vec<u64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JournalDoc {
    format: String,
    identity: String,
    trials: Vec<TrialBits>,
}

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}
fn floats(xs: &[u64]) -> Vec<f64> {
    xs.iter().map(|&b| f64::from_bits(b)).collect()
}

fn to_bits(t: &Trial) -> TrialBits {
    TrialBits {
        phase: t.phase.name().into(),
        x: bits(&t.x),
        objective: t.evaluation.objective.to_bits(),
        violations: bits(&t.evaluation.violations),
        extra: bits(&t.evaluation.extra),
    }
}

/// The journal in `dir`: None if there is none; an error for a damaged or foreign one.
fn read_journal(path: &Path, identity: &str) -> Result<Option<Vec<Trial>>, Failure> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Failure::Input(format!("{}: cannot read: {e}", path.display()))),
    };
    let doc: JournalDoc = serde_json::from_str(&text)
        .map_err(|e| Failure::Input(format!("{}: not a tune journal (damaged or foreign): {e}", path.display())))?;
    if doc.format != JOURNAL_FORMAT {
        return Err(Failure::Input(format!("{}: format '{}', expected '{JOURNAL_FORMAT}'", path.display(), doc.format)));
    }
    if doc.identity != identity {
        return Err(Failure::Input(format!(
            "{}: the journal of another search (another scenario, tune block, --samples or --budget): identity {} here, {} for this one; use another --out, or --force to start afresh",
            path.display(),
            doc.identity,
            identity
        )));
    }
    let mut trials = Vec::with_capacity(doc.trials.len());
    for (i, t) in doc.trials.into_iter().enumerate() {
        let phase = match t.phase.as_str() {
            "start" => Phase::Start,
            "global" => Phase::Global,
            "local" => Phase::Local,
            other => return Err(Failure::Input(format!("{}: trials[{i}].phase = '{other}': one of start, global, local", path.display()))),
        };
        trials.push(Trial {
            x: floats(&t.x),
            phase,
            evaluation: Evaluation { objective: f64::from_bits(t.objective), violations: floats(&t.violations), extra: floats(&t.extra) },
        });
    }
    Ok(Some(trials))
}

#[derive(Serialize)]
struct DecisionDoc {
    pointer: String,
    min: f64,
    max: f64,
    start: f64,
    tuned: f64,
}

#[derive(Serialize)]
struct ConstraintDoc {
    requirement: String,
    max_probability: f64,
    violations: u64,
    p_violation: IntervalDoc,
    met_in_sample: bool,
    demonstrated: bool,
}

#[derive(Serialize)]
struct DesignDoc {
    flown: usize,
    diverged: usize,
    objective: IntervalDoc,
    #[serde(skip_serializing_if = "Option::is_none")]
    second: Option<IntervalDoc>,
    constraints: Vec<ConstraintDoc>,
    #[serde(skip_serializing_if = "Option::is_none")]
    invalid: Option<String>,
}

impl From<&DesignReport> for DesignDoc {
    fn from(r: &DesignReport) -> Self {
        DesignDoc {
            flown: r.flown,
            diverged: r.diverged,
            objective: r.objective.into(),
            second: r.second.map(Into::into),
            constraints: r
                .constraints
                .iter()
                .map(|c| ConstraintDoc {
                    requirement: c.requirement.clone(),
                    max_probability: c.max_probability,
                    violations: c.violations,
                    p_violation: c.probability.into(),
                    met_in_sample: c.met_in_sample,
                    demonstrated: c.demonstrated,
                })
                .collect(),
            invalid: r.invalid.clone(),
        }
    }
}

#[derive(Serialize)]
struct TuneDoc {
    scenario: String,
    scenario_file: String,
    scenario_sha256: String,
    version: String,
    objective: String,
    objective_unit: String,
    decisions: Vec<DecisionDoc>,
    method: &'static str,
    seed: u64,
    samples_per_candidate: usize,
    candidates_budget: usize,
    candidates_evaluated: usize,
    flights_search: usize,
    stop: String,
    best_candidate: usize,
    validation_samples: usize,
    validation_seed: u64,
    in_sample_start: DesignDoc,
    in_sample_tuned: DesignDoc,
    validation_start: DesignDoc,
    validation_tuned: DesignDoc,
    objective_improved_out_of_sample: bool,
    threads: usize,
    wall_time_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pareto: Option<ParetoDoc>,
}

#[derive(Serialize)]
struct ParetoDoc {
    second_objective: String,
    second_unit: String,
    method: &'static str,
    scales: [f64; 2],
    points: Vec<ParetoPointDoc>,
    non_dominated_candidates: usize,
}

#[derive(Serialize)]
struct ParetoPointDoc {
    search: usize,
    weight: f64,
    x: Vec<f64>,
    candidates: usize,
    in_sample: [f64; 2],
    validation: DesignDoc,
}

const PARETO_METHOD: &str = "weighted-sum sweep: search j minimises (1 - w) J1/|J1(start)| + w J2/|J2(start)|, w = j/(points - 1), under the chance constraints, on its share of the budget; the front is the non-dominated feasible candidates of all searches";

const METHOD: &str = "particle swarm (argmin) then Nelder-Mead (argmin) on common random numbers; chance constraints as margin quantiles in an exact penalty; the answer by the feasibility rule among every candidate";

/// trials.csv: every candidate, in order.
fn trials_csv(out: &Outcome, tuning: &Tuning) -> String {
    let names: Vec<String> = tuning.spec().decisions.iter().map(|d| d.pointer.clone()).collect();
    let cons = tuning.constraint_names();
    let mut s = String::from("candidate,phase");
    for n in &names {
        let _ = write!(s, ",{n}");
    }
    let _ = write!(s, ",objective");
    for c in &cons {
        let _ = write!(s, ",{c}_p_violation,{c}_relative_shortfall");
    }
    s.push_str(",feasible,best_so_far\n");
    let best = out.best_so_far();
    for (i, t) in out.trials.iter().enumerate() {
        let _ = write!(s, "{i},{}", t.phase.name());
        for v in &t.x {
            let _ = write!(s, ",{}", num(*v));
        }
        let _ = write!(s, ",{}", num(t.evaluation.objective));
        for (k, v) in t.evaluation.violations.iter().enumerate() {
            let _ = write!(s, ",{},{}", num(t.evaluation.extra.get(k).copied().unwrap_or(f64::NAN)), num(*v));
        }
        let _ = writeln!(s, ",{},{}", t.evaluation.feasible(), best[i]);
    }
    s
}

/// The objective of every candidate and the best feasible so far, against the flights spent;
/// below, each constraint's empirical probability at the best so far and its limit.
fn convergence_figure(out: &Outcome, tuning: &Tuning) -> anyhow::Result<Figure> {
    let n = tuning.samples() as f64;
    let best = out.best_so_far();
    let x = |i: usize| (i + 1) as f64 * n;
    // candidates far worse than both the start and the answer would squash the scale
    let cap = 2.0 * out.trials[0].evaluation.objective.max(out.best().evaluation.objective);
    let cap = if cap.is_finite() && cap > 0.0 { cap } else { f64::INFINITY };
    let dots = |feasible: bool| -> Vec<(f64, f64)> {
        out.trials
            .iter()
            .enumerate()
            .filter(|(_, t)| t.evaluation.feasible() == feasible && t.evaluation.objective.is_finite() && t.evaluation.objective <= cap)
            .map(|(i, t)| (x(i), t.evaluation.objective))
            .collect()
    };
    let line: Vec<(f64, f64)> = best
        .iter()
        .enumerate()
        .filter(|(_, b)| out.trials[**b].evaluation.feasible() && out.trials[**b].evaluation.objective.is_finite())
        .map(|(i, &b)| (x(i), out.trials[b].evaluation.objective))
        .collect();
    let top = Panel {
        y_label: format!("{} [{}]", tuning.objective_label(), tuning.objective_unit()),
        series: vec![Series { label: "best feasible so far".into(), xy: line, color: line_color(0), dashed: false }],
        scatter: vec![
            Series { label: "feasible candidate".into(), xy: dots(true), color: line_color(1), dashed: false },
            Series { label: "infeasible candidate".into(), xy: dots(false), color: crate::plot::GREY, dashed: false },
        ],
        ..Default::default()
    };
    let mut panels = vec![top];
    let cons = tuning.constraint_names();
    if !cons.is_empty() {
        let mut series = Vec::new();
        for (k, c) in cons.iter().enumerate() {
            let p: Vec<(f64, f64)> = best
                .iter()
                .enumerate()
                .filter_map(|(i, &b)| out.trials[b].evaluation.extra.get(k).filter(|v| v.is_finite()).map(|&v| (x(i), v)))
                .collect();
            series.push(Series { label: format!("P({c} violated) at the best so far"), xy: p, color: line_color(k + 1), dashed: false });
            let alpha = tuning.spec().constraints[k].max_probability;
            let end = x(out.trials.len().saturating_sub(1));
            series.push(Series {
                label: format!("limit {alpha}"),
                xy: vec![(n, alpha), (end, alpha)],
                color: line_color(k + 1),
                dashed: true,
            });
        }
        panels.push(Panel { y_label: "P(violation) in the sample [-]".into(), series, ..Default::default() });
    }
    let svg = figure("Design search", "flights [-]", &panels)?;
    Ok(Figure {
        file: "fig_tune_convergence.svg".into(),
        caption: format!(
            "Every candidate's {} on the {} common realizations (dots, infeasible ones grey; those above {} not shown) and the best feasible so far (line), against the flights spent; below, the chance constraints' empirical probability at the best so far and their limits.",
            tuning.objective_label(),
            tuning.samples(),
            sig(cap, 4)
        ),
        svg,
    })
}

/// The feasible candidates of every search as `(J1, J2)` on the common realizations, and which
/// of them no other candidate dominates (lower or equal in both, lower in one).
/// Points of the objective plane: `(J1, J2)`.
type Points = Vec<(f64, f64)>;

/// Why a search ended, in words; a budget too small to search says the `--budget` (flights at
/// `samples` realizations a candidate) that would.
fn stop_words(stop: airship_opt::StopReason, samples: usize) -> String {
    match stop {
        airship_opt::StopReason::BudgetSpent => "budget spent".into(),
        airship_opt::StopReason::Converged => "Nelder-Mead converged".into(),
        airship_opt::StopReason::BudgetTooSmall { budget, smallest } => format!(
            "budget too small to search: {budget} candidates flew the start alone; a search needs at least {smallest} candidates (--budget {} at {samples} realizations a candidate)",
            smallest.saturating_mul(samples)
        ),
    }
}

fn front(tuning: &Tuning, sweeps: &[Outcome]) -> (Points, Points) {
    let n = tuning.constraint_names().len();
    let all: Points = sweeps
        .iter()
        .flat_map(|o| &o.trials)
        .filter(|t| t.evaluation.feasible())
        .filter_map(|t| Some((*t.evaluation.extra.get(n)?, *t.evaluation.extra.get(n + 1)?)))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    let mut nd: Points = all.iter().copied().filter(|&(a, b)| !all.iter().any(|&(c, d)| c <= a && d <= b && (c < a || d < b))).collect();
    nd.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    nd.dedup();
    (all, nd)
}

/// pareto.csv: each search's answer, its weight and decisions, both objectives on the common
/// realizations and, with intervals, on the validation sample.
fn pareto_csv(tuning: &Tuning, doc: &ParetoDoc) -> String {
    let mut s = String::from("search,weight");
    for d in &tuning.spec().decisions {
        let _ = write!(s, ",{}", d.pointer);
    }
    s.push_str(",j1_search,j2_search,j1_validation,j1_lo,j1_hi,j2_validation,j2_lo,j2_hi");
    for c in tuning.constraint_names() {
        let _ = write!(s, ",{c}_violations_validation");
    }
    s.push_str(",feasible_validation\n");
    for p in &doc.points {
        let _ = write!(s, "{},{}", p.search, num(p.weight));
        for v in &p.x {
            let _ = write!(s, ",{}", num(*v));
        }
        let v = &p.validation;
        let j2 = v.second.as_ref();
        let _ = write!(
            s,
            ",{},{},{},{},{},{},{},{}",
            num(p.in_sample[0]),
            num(p.in_sample[1]),
            num(v.objective.estimate),
            num(v.objective.ci_lo),
            num(v.objective.ci_hi),
            num(j2.map_or(f64::NAN, |i| i.estimate)),
            num(j2.map_or(f64::NAN, |i| i.ci_lo)),
            num(j2.map_or(f64::NAN, |i| i.ci_hi))
        );
        for c in &v.constraints {
            let _ = write!(s, ",{}", c.violations);
        }
        let _ = writeln!(s, ",{}", v.constraints.iter().all(|c| c.met_in_sample));
    }
    s
}

/// The front: every feasible candidate, the non-dominated ones joined, and each search's
/// answer on the validation sample with its intervals as a cross.
fn pareto_figure(tuning: &Tuning, sweeps: &[Outcome], doc: &ParetoDoc) -> anyhow::Result<Figure> {
    let (all, nd) = front(tuning, sweeps);
    let mut series = vec![Series { label: "non-dominated candidates (search sample)".into(), xy: nd, color: line_color(0), dashed: false }];
    for p in &doc.points {
        let (o, t) = (&p.validation.objective, p.validation.second.as_ref());
        if let Some(t) = t {
            series.push(Series {
                label: format!("search {} (w = {}), validation 95%", p.search, num(p.weight)),
                xy: vec![
                    (o.ci_lo, t.estimate),
                    (o.ci_hi, t.estimate),
                    (o.estimate, t.estimate),
                    (o.estimate, t.ci_lo),
                    (o.estimate, t.ci_hi),
                ],
                color: line_color(p.search + 1),
                dashed: false,
            });
        }
    }
    // the answers also as dots of their own colour (their intervals are often smaller than a dot)
    let mut scatter = vec![Series { label: "feasible candidate".into(), xy: all, color: crate::plot::GREY, dashed: false }];
    for p in &doc.points {
        if let Some(t) = &p.validation.second {
            let xy = vec![(p.validation.objective.estimate, t.estimate); 4];
            scatter.push(Series { label: String::new(), xy, color: line_color(p.search + 1), dashed: false });
        }
    }
    let panel = Panel { y_label: format!("{} [{}]", doc.second_objective, doc.second_unit), series, scatter, ..Default::default() };
    let svg = figure("Pareto front", &format!("{} [{}]", tuning.objective_label(), tuning.objective_unit()), &[panel])?;
    Ok(Figure {
        file: "fig_pareto_front.svg".into(),
        caption: format!(
            "Both objectives of every feasible candidate of the {} weighted-sum searches on the common realizations (grey), the non-dominated ones joined, and each search's answer on the validation sample (crosses: 95% intervals of each objective).",
            doc.points.len()
        ),
        svg,
    })
}

/// A chance constraint's verdict on a sample.
fn verdict(c: &ConstraintDoc) -> &'static str {
    if c.demonstrated {
        "demonstrated"
    } else if c.met_in_sample {
        "met in sample, not demonstrated"
    } else {
        "violated"
    }
}

fn interval_text(i: &IntervalDoc) -> String {
    format!("{:.5} [{:.5}, {:.5}]", i.estimate, i.ci_lo, i.ci_hi)
}

fn report(doc: &TuneDoc, fig: &Figure, pareto_fig: Option<&Figure>) -> String {
    let esc = crate::report::esc;
    let mut h = String::new();
    h.push_str("<!doctype html><html><head><meta charset=\"utf-8\"><title>");
    h.push_str(&esc(&doc.scenario));
    h.push_str(" — tuning</title><style>body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:980px;margin:2em auto;color:#222;line-height:1.45}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:4px 10px;text-align:left}th{background:#f3f3f3}code{background:#f5f5f5;padding:1px 4px}.bad{color:#b00}</style></head><body>");
    let _ = write!(
        h,
        "<h1>{} — design under uncertainty</h1><p>Minimise <b>{}</b> [{}] over {} decisions, {} candidates of {} budgeted, each on the same {} realizations ({} flights; {}). Stopped: {}. Seed {}.</p>",
        esc(&doc.scenario),
        esc(&doc.objective),
        esc(&doc.objective_unit),
        doc.decisions.len(),
        doc.candidates_evaluated,
        doc.candidates_budget,
        doc.samples_per_candidate,
        doc.flights_search,
        esc(doc.method),
        esc(&doc.stop),
        doc.seed
    );
    h.push_str("<h2>Decisions</h2><table><tr><th>field</th><th>bounds</th><th>start</th><th>tuned</th></tr>");
    for d in &doc.decisions {
        let _ = write!(
            h,
            "<tr><td><code>{}</code></td><td>[{}, {}]</td><td>{}</td><td><b>{}</b></td></tr>",
            esc(&d.pointer),
            d.min,
            d.max,
            d.start,
            sig(d.tuned, 6)
        );
    }
    h.push_str("</table><p>Tuned values to 6 significant digits; <code>tuned.json</code> holds them exactly.</p>");
    let _ = write!(
        h,
        "<h2>Start against tuned</h2><p>95% intervals. The validation sample ({} realizations, seed {}) is independent of the search's.</p><table><tr><th>sample</th><th>design</th><th>{}</th>",
        doc.validation_samples,
        doc.validation_seed,
        esc(&doc.objective)
    );
    for c in &doc.validation_tuned.constraints {
        let _ = write!(h, "<th>P({} violated) ≤ {}</th>", esc(&c.requirement), c.max_probability);
    }
    h.push_str("<th>diverged</th></tr>");
    for (sample, design, d) in [
        ("search", "start", &doc.in_sample_start),
        ("search", "tuned", &doc.in_sample_tuned),
        ("validation", "start", &doc.validation_start),
        ("validation", "tuned", &doc.validation_tuned),
    ] {
        let _ = write!(h, "<tr><td>{sample}</td><td>{design}</td><td>{}</td>", interval_text(&d.objective));
        for c in &d.constraints {
            let verdict = verdict(c);
            let class = if c.met_in_sample { "" } else { " class=\"bad\"" };
            let _ = write!(
                h,
                "<td{class}>{}/{} = {:.4} [{:.4}, {:.4}] — {verdict}</td>",
                c.violations, d.flown, c.p_violation.estimate, c.p_violation.ci_lo, c.p_violation.ci_hi
            );
        }
        let _ = write!(h, "<td>{}</td></tr>", d.diverged);
    }
    h.push_str("</table>");
    let _ = write!(
        h,
        "<p>Out of sample the tuned design's objective interval lies {} the start's.",
        if doc.objective_improved_out_of_sample { "<b>entirely below</b>" } else { "<b>not entirely below</b>" }
    );
    let violated = |d: &DesignDoc| d.constraints.iter().filter(|c| !c.met_in_sample).map(|c| c.requirement.clone()).collect::<Vec<_>>();
    let (vs, vt) = (violated(&doc.validation_start), violated(&doc.validation_tuned));
    if !vs.is_empty() && vt.is_empty() {
        let _ = write!(
            h,
            " The start design violates {} in the validation sample and the tuned one meets every constraint: the difference in the objective is the price of feasibility.",
            esc(&vs.join(", "))
        );
    } else if !vt.is_empty() {
        let _ = write!(h, " <span class=\"bad\">The tuned design violates {} out of sample.</span>", esc(&vt.join(", ")));
    }
    h.push_str("</p>");
    let _ = write!(h, "<figure>{}<figcaption>{}</figcaption></figure>", fig.svg, esc(&fig.caption));
    if let (Some(p), Some(pf)) = (&doc.pareto, pareto_fig) {
        let _ = write!(
            h,
            "<h2>Pareto front: {} against {}</h2><p>{}. {} non-dominated candidates.</p><table><tr><th>search</th><th>w</th><th>{} (validation)</th><th>{} (validation)</th><th>constraints met</th></tr>",
            esc(&doc.objective),
            esc(&p.second_objective),
            esc(p.method),
            p.non_dominated_candidates,
            esc(&doc.objective),
            esc(&p.second_objective)
        );
        for q in &p.points {
            let v = &q.validation;
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                q.search,
                num(q.weight),
                interval_text(&v.objective),
                v.second.as_ref().map_or("–".into(), interval_text),
                if v.constraints.iter().all(|c| c.met_in_sample) { "yes" } else { "<span class=\"bad\">no</span>" }
            );
        }
        let _ = write!(h, "</table><figure>{}<figcaption>{}</figcaption></figure>", pf.svg, esc(&pf.caption));
    }
    let _ = writeln!(
        h,
        "<p>Wall time {:.1} s on {} threads. airship {} · scenario sha256 <code>{}</code></p></body></html>",
        doc.wall_time_s,
        doc.threads,
        esc(&doc.version),
        doc.scenario_sha256
    );
    h
}

/// One search (the whole one, or search `j` of a Pareto sweep), saved in its journal as it
/// goes: the journal is replayed with `--resume`, refused when foreign unless `--force`.
fn search(
    a: &TuneArgs,
    tuning: &Tuning,
    sweep: Option<(usize, [f64; 2])>,
    bar: &crate::progress::Progress,
    done_before: u64,
) -> Result<Result<Outcome, airship_opt::OptError>, Failure> {
    let (journal_path, identity) = match sweep {
        None => (a.out.join(JOURNAL), tuning.identity()),
        Some((j, _)) => (a.out.join(format!("tune_journal_{j}.json")), format!("{}:sweep {j}", tuning.identity())),
    };
    let journal = match read_journal(&journal_path, &identity) {
        Ok(Some(j)) if a.resume => j,
        // a sweep's later searches may not have started before the interruption
        Ok(None) if a.resume && sweep.is_none_or(|(j, _)| j == 0) => {
            return Err(Failure::Input(format!("--resume: no {} to resume from", journal_path.display())));
        }
        Ok(_) => Vec::new(),
        // --force: another search's (or a damaged) journal is replaced
        Err(_) if a.force && !a.resume => Vec::new(),
        Err(e) => return Err(e),
    };
    let mut saved: Vec<TrialBits> = journal.iter().map(to_bits).collect();
    bar.set(done_before + saved.len() as u64);
    let mut write_error = None;
    let on_trial = |t: &Trial| {
        saved.push(to_bits(t));
        bar.set(done_before + saved.len() as u64);
        let doc = JournalDoc { format: JOURNAL_FORMAT.into(), identity: identity.clone(), trials: std::mem::take(&mut saved) };
        let r = serde_json::to_vec(&doc)
            .map_err(std::io::Error::other)
            .map(|bytes| atomic::write_file_with(&journal_path, |f| std::io::Write::write_all(f, &bytes)));
        saved = doc.trials;
        match r {
            Ok(Ok(())) => {}
            Ok(Err(e)) => write_error = Some(e.to_string()),
            Err(e) => write_error = Some(e.to_string()),
        }
    };
    let outcome = match sweep {
        None => tuning.run(&journal, on_trial),
        Some((j, scales)) => tuning.run_sweep(j, scales, &journal, on_trial),
    };
    if let Some(e) = write_error {
        return Err(Failure::Run(format!("journal {}: {e}", journal_path.display())));
    }
    Ok(outcome)
}

/// `airship tune`.
pub fn tune(cli: &Cli, a: TuneArgs) -> Result<(), Failure> {
    let (scenario, file) = load_scenario(a.scenario)?;
    let tuning = Tuning::new(&scenario, &a.opts)?;
    let _out_dir = atomic::ensure_out_dir(a.out)?;
    let start_time = Instant::now();
    let bar = crate::progress::Progress::of(tuning.candidates() as u64, 0, cli.quiet || cli.json, "candidates");
    // one search, or the Pareto sweep whose first search (the main objective alone) is the answer
    let scales = (tuning.sweep_points() > 0).then(|| tuning.sweep_scales());
    let (outcome, sweeps) = match scales {
        None => (search(&a, &tuning, None, &bar, 0)?, Vec::new()),
        Some(scales) => {
            let mut outs = Vec::new();
            let mut done = 0;
            for j in 0..tuning.sweep_points() {
                let o = search(&a, &tuning, Some((j, scales)), &bar, done)?
                    .map_err(|e| Failure::Run(format!("{file}: tune: sweep {j}: {e}")))?;
                done += o.trials.len() as u64;
                outs.push(o);
            }
            (Ok(outs[0].clone()), outs)
        }
    };
    bar.finish();
    let outcome = outcome.map_err(|e| Failure::Run(format!("{file}: tune: {e}")))?;
    let best = outcome.best().x.clone();
    let start = tuning.start();
    let in_start = tuning.report_in_sample(&start);
    let in_tuned = tuning.report_in_sample(&best);
    let val_start = tuning.report_validation(&start);
    let val_tuned = tuning.report_validation(&best);
    let tuned_json = tuning.tuned_scenario(&best)?;
    let improved = val_tuned.objective.hi < val_start.objective.lo;
    let pareto = if sweeps.is_empty() {
        None
    } else {
        let n = tuning.constraint_names().len();
        let points = sweeps
            .iter()
            .enumerate()
            .map(|(j, o)| {
                let e = &o.best().evaluation;
                ParetoPointDoc {
                    search: j,
                    weight: tuning.sweep_weight(j).unwrap_or(0.0),
                    x: o.best().x.clone(),
                    candidates: o.trials.len(),
                    in_sample: [e.extra.get(n).copied().unwrap_or(f64::NAN), e.extra.get(n + 1).copied().unwrap_or(f64::NAN)],
                    validation: (&tuning.report_validation(&o.best().x)).into(),
                }
            })
            .collect();
        Some(ParetoDoc {
            second_objective: tuning.second_label().unwrap_or_default(),
            second_unit: tuning.second_unit().unwrap_or("").into(),
            method: PARETO_METHOD,
            scales: scales.unwrap_or([1.0, 1.0]),
            points,
            non_dominated_candidates: front(&tuning, &sweeps).1.len(),
        })
    };
    let wall = start_time.elapsed().as_secs_f64();
    let doc = TuneDoc {
        scenario: scenario.name.clone(),
        scenario_file: file.clone(),
        scenario_sha256: scenario.hash(),
        version: LONG_VERSION.into(),
        objective: tuning.objective_label(),
        objective_unit: tuning.objective_unit().into(),
        decisions: tuning
            .spec()
            .decisions
            .iter()
            .zip(start.iter().zip(&best))
            .map(|(d, (&s, &t))| DecisionDoc { pointer: d.pointer.clone(), min: d.min, max: d.max, start: s, tuned: t })
            .collect(),
        method: METHOD,
        seed: tuning.spec().seed,
        samples_per_candidate: tuning.samples(),
        candidates_budget: tuning.candidates(),
        candidates_evaluated: if sweeps.is_empty() { outcome.trials.len() } else { sweeps.iter().map(|o| o.trials.len()).sum() },
        flights_search: tuning.samples()
            * if sweeps.is_empty() { outcome.trials.len() } else { sweeps.iter().map(|o| o.trials.len()).sum() },
        stop: stop_words(outcome.stop, tuning.samples()),
        best_candidate: outcome.best,
        validation_samples: tuning.validation_samples(),
        validation_seed: tuning.validation_seed(),
        in_sample_start: (&in_start).into(),
        in_sample_tuned: (&in_tuned).into(),
        validation_start: (&val_start).into(),
        validation_tuned: (&val_tuned).into(),
        objective_improved_out_of_sample: improved,
        threads: if a.opts.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { a.opts.threads },
        wall_time_s: wall,
        pareto,
    };
    let fig = convergence_figure(&outcome, &tuning).map_err(|e| Failure::Run(format!("figure: {e}")))?;
    let json = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    let tuned_text = serde_json::to_string_pretty(&tuned_json).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    let mut set = atomic::OutputSet::new(a.out)?;
    set.add("tuned.json", tuned_text.as_bytes())?;
    set.add("tune.json", json.as_bytes())?;
    set.add("trials.csv", trials_csv(&outcome, &tuning).as_bytes())?;
    set.add(&fig.file, fig.svg.as_bytes())?;
    let pareto_fig = match &doc.pareto {
        Some(p) => Some(pareto_figure(&tuning, &sweeps, p).map_err(|e| Failure::Run(format!("figure: {e}")))?),
        None => None,
    };
    if let (Some(p), Some(pf)) = (&doc.pareto, &pareto_fig) {
        set.add("pareto.csv", pareto_csv(&tuning, p).as_bytes())?;
        set.add(&pf.file, pf.svg.as_bytes())?;
        for q in &p.points {
            let text = serde_json::to_string_pretty(&tuning.tuned_scenario(&q.x)?).map_err(|e| Failure::Run(e.to_string()))? + "\n";
            set.add(&format!("pareto/tuned_{}.json", q.search), text.as_bytes())?;
        }
    }
    set.add("report.html", report(&doc, &fig, pareto_fig.as_ref()).as_bytes())?;
    set.commit()?;
    let too_small = matches!(outcome.stop, airship_opt::StopReason::BudgetTooSmall { .. });
    if too_small {
        errln!("warning: {}", doc.stop);
    }
    // the warning has just said the whole sentence: the summary names the reason only
    let stop = if too_small { "budget too small to search" } else { doc.stop.as_str() };
    if cli.json {
        outln!("{json}");
    } else if !cli.quiet {
        outln!(
            "{}: {} candidates x {} realizations ({}), best candidate {}",
            scenario.name,
            outcome.trials.len(),
            tuning.samples(),
            stop,
            outcome.best
        );
        for d in &doc.decisions {
            outln!("  {} = {} (start {})", d.pointer, num(d.tuned), d.start);
        }
        outln!(
            "  validation ({} realizations): {} start {}, tuned {}",
            tuning.validation_samples(),
            tuning.objective_label(),
            interval_text(&doc.validation_start.objective),
            interval_text(&doc.validation_tuned.objective)
        );
        for c in &doc.validation_tuned.constraints {
            outln!(
                "  P({} violated) tuned {}/{}: 95% [{:.4}, {:.4}] against {} ({})",
                c.requirement,
                c.violations,
                doc.validation_tuned.flown,
                c.p_violation.ci_lo,
                c.p_violation.ci_hi,
                c.max_probability,
                verdict(c)
            );
        }
        if let Some(p) = &doc.pareto {
            outln!("  Pareto front ({} searches, {} non-dominated candidates), validation:", p.points.len(), p.non_dominated_candidates);
            for q in &p.points {
                outln!(
                    "    w = {}: {} {}, {} {}",
                    num(q.weight),
                    doc.objective,
                    interval_text(&q.validation.objective),
                    p.second_objective,
                    q.validation.second.as_ref().map_or("-".into(), interval_text)
                );
            }
        }
        let files =
            if doc.pareto.is_some() { "pareto.csv, fig_pareto_front.svg, pareto/tuned_J.json, tune_journal_J.json" } else { JOURNAL };
        outln!("  outputs in {} (tuned.json, tune.json, trials.csv, fig_tune_convergence.svg, report.html; {files})", a.out.display());
    }
    Ok(())
}
