//! `airship tune`: the design search of a scenario's `tune` block (`airship_scenario::tune`),
//! written as tuned.json (the scenario with the chosen values, ready to fly), tune.json (the
//! table of the objective and every constraint, start against tuned, on the validation
//! sample), trials.csv (every candidate), fig_tune_convergence.svg and report.html. The search
//! saves every candidate in tune_journal.json as it goes; `--resume` replays it.

use crate::figures::line_color;
use crate::output::num;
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
    stop: &'static str,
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
}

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
            num(cap)
        ),
        svg,
    })
}

fn interval_text(i: &IntervalDoc) -> String {
    format!("{:.5} [{:.5}, {:.5}]", i.estimate, i.ci_lo, i.ci_hi)
}

fn report(doc: &TuneDoc, fig: &Figure) -> String {
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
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
        doc.stop,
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
            num(d.tuned)
        );
    }
    h.push_str("</table>");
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
            let verdict = if c.demonstrated {
                "demonstrated"
            } else if c.met_in_sample {
                "met in sample, not demonstrated"
            } else {
                "violated"
            };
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

/// `airship tune`.
pub fn tune(cli: &Cli, a: TuneArgs) -> Result<(), Failure> {
    let (scenario, file) = load_scenario(a.scenario)?;
    let tuning = Tuning::new(&scenario, &a.opts)?;
    let identity = tuning.identity();
    let journal_path = a.out.join(JOURNAL);
    let journal = match read_journal(&journal_path, &identity) {
        Ok(Some(j)) if a.resume => j,
        Ok(None) if a.resume => return Err(Failure::Input(format!("--resume: no {} to resume from", journal_path.display()))),
        Ok(_) => Vec::new(),
        // --force: another search's (or a damaged) journal is replaced
        Err(_) if a.force && !a.resume => Vec::new(),
        Err(e) => return Err(e),
    };
    std::fs::create_dir_all(a.out).map_err(|e| Failure::Run(format!("{}: cannot create: {e}", a.out.display())))?;
    let start_time = Instant::now();
    let bar = crate::progress::Progress::of(tuning.candidates() as u64, journal.len() as u64, cli.quiet || cli.json, "candidates");
    let mut saved: Vec<TrialBits> = journal.iter().map(to_bits).collect();
    let mut write_error = None;
    let outcome = tuning.run(&journal, |t| {
        saved.push(to_bits(t));
        bar.set(saved.len() as u64);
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
    });
    bar.finish();
    if let Some(e) = write_error {
        return Err(Failure::Run(format!("journal: {e}")));
    }
    let outcome = outcome.map_err(|e| Failure::Run(format!("{file}: tune: {e}")))?;
    let best = outcome.best().x.clone();
    let start = tuning.start();
    let in_start = tuning.report_in_sample(&start);
    let in_tuned = tuning.report_in_sample(&best);
    let val_start = tuning.report_validation(&start);
    let val_tuned = tuning.report_validation(&best);
    let wall = start_time.elapsed().as_secs_f64();
    let tuned_json = tuning.tuned_scenario(&best)?;
    let improved = val_tuned.objective.hi < val_start.objective.lo;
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
        candidates_evaluated: outcome.trials.len(),
        flights_search: outcome.trials.len() * tuning.samples(),
        stop: match outcome.stop {
            airship_opt::StopReason::BudgetSpent => "budget spent",
            airship_opt::StopReason::Converged => "Nelder-Mead converged",
        },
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
    };
    let fig = convergence_figure(&outcome, &tuning).map_err(|e| Failure::Run(format!("figure: {e}")))?;
    let json = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    let tuned_text = serde_json::to_string_pretty(&tuned_json).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    let mut set = atomic::OutputSet::new(a.out)?;
    set.add("tuned.json", tuned_text.as_bytes())?;
    set.add("tune.json", json.as_bytes())?;
    set.add("trials.csv", trials_csv(&outcome, &tuning).as_bytes())?;
    set.add(&fig.file, fig.svg.as_bytes())?;
    set.add("report.html", report(&doc, &fig).as_bytes())?;
    set.commit()?;
    if cli.json {
        outln!("{json}");
    } else if !cli.quiet {
        outln!(
            "{}: {} candidates x {} realizations ({}), best candidate {}",
            scenario.name,
            outcome.trials.len(),
            tuning.samples(),
            doc.stop,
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
                if c.demonstrated {
                    "demonstrated"
                } else if c.met_in_sample {
                    "met in sample, not demonstrated"
                } else {
                    "violated"
                }
            );
        }
        outln!("  outputs in {} (tuned.json, tune.json, trials.csv, fig_tune_convergence.svg, report.html; {JOURNAL})", a.out.display());
    }
    Ok(())
}
