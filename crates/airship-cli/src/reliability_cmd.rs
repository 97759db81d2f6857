//! `airship reliability`: a requirement's probability of violation by subset simulation
//! (`Study::reliability`), written as reliability.json, levels.csv, a figure of the levels and
//! a report page.

use crate::figures::line_color;
use crate::output::num;
use crate::plot::{Figure, Panel, Series, figure};
use crate::summary::IntervalDoc;
use crate::{Cli, Failure, LONG_VERSION, atomic, load_scenario};
use airship_scenario::study::{Reliability, Study, StudyOptions};
use airship_uq::{SubsetEnd, SubsetOptions, UqError};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// What `airship reliability` is asked.
pub struct ReliabilityArgs<'a> {
    /// Scenario file or built-in.
    pub scenario: &'a str,
    /// Requirement name (None: the first stated one).
    pub requirement: Option<&'a str>,
    /// Subset options.
    pub opts: SubsetOptions,
    /// Seed given on the command line (None: the scenario's uq.seed).
    pub seed: Option<u64>,
    /// Importance-sampling flights after the subset simulation (0: none).
    pub importance: usize,
    /// Worker threads.
    pub threads: usize,
    /// Output directory.
    pub out: &'a Path,
}

#[derive(Serialize)]
struct RequirementRef {
    name: String,
    metric: &'static str,
    unit: &'static str,
    bound: &'static str,
    threshold: f64,
}

#[derive(Serialize)]
struct LevelDoc {
    level: usize,
    threshold_margin: f64,
    conditional_probability: f64,
    gamma: f64,
    cov: f64,
    acceptance: Option<f64>,
    scale: Option<f64>,
}

#[derive(Serialize)]
struct OptionsDoc {
    per_level: usize,
    p0: f64,
    max_levels: usize,
    seed: u64,
    chains: usize,
    chain_length: usize,
}

#[derive(Serialize)]
struct ImportanceDoc {
    method: &'static str,
    p_violation: Option<IntervalDoc>,
    interval: &'static str,
    cov: Option<f64>,
    flights: usize,
    violations: usize,
    centres: usize,
    /// The raw estimate when it exceeded 1 (the estimate and interval are held at 1).
    exceeded_one: Option<f64>,
    not_run: Option<String>,
}

#[derive(Serialize)]
struct ReliabilityDoc {
    scenario: String,
    scenario_file: String,
    scenario_sha256: String,
    version: String,
    requirement: RequirementRef,
    method: &'static str,
    options: OptionsDoc,
    p_violation: IntervalDoc,
    interval: &'static str,
    cov: f64,
    au_beck_cov: f64,
    lineage_cov: f64,
    flights: usize,
    end: &'static str,
    inputs: Vec<String>,
    levels: Vec<LevelDoc>,
    importance_sampling: ImportanceDoc,
    refused_points: usize,
    refused_first: Option<String>,
    threads: usize,
    wall_time_s: f64,
}

const IS_METHOD: &str =
    "importance sampling: a mixture of unit-covariance normals centred at the last level's violations nearest the prior's centre";

/// The warning for an importance-sampling estimate held at 1.
fn exceeded_one_words(raw: f64) -> String {
    format!(
        "warning: the importance-sampling estimate (the mean of the violating draws' weights over all draws) came to {raw:.3e}, above 1, so it is held at 1: its proposal does not fit this event; trust the subset estimate"
    )
}

fn end_name(e: SubsetEnd) -> &'static str {
    match e {
        SubsetEnd::Converged => "converged",
        SubsetEnd::MaxLevels => "max_levels (the estimate is an upper bound)",
        SubsetEnd::Stalled => "stalled: the margin is flat below a level's threshold (the estimate is an upper bound)",
    }
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// `levels.csv`: every point of every level, its margin, its standard-normal coordinates and
/// its inputs' values.
fn levels_csv(r: &Reliability, names: &[String]) -> String {
    let mut s = String::from("level,point,margin");
    for n in names {
        let _ = write!(s, ",u_{n}");
    }
    for n in names {
        let _ = write!(s, ",{n}");
    }
    s.push('\n');
    for (k, (level, values)) in r.result.levels.iter().zip(&r.values).enumerate() {
        for (j, ((u, g), x)) in level.points.iter().zip(&level.values).zip(values).enumerate() {
            let _ = write!(s, "{k},{j},{}", num(*g));
            for v in u.iter().chain(x) {
                let _ = write!(s, ",{}", num(*v));
            }
            s.push('\n');
        }
    }
    s
}

/// The levels' points in the plane of the two inputs the last level moved furthest from the
/// prior's centre (in standard-normal units): where the violations are.
fn levels_figure(r: &Reliability, names: &[String], req: &str) -> anyhow::Result<Figure> {
    let last = r.result.levels.last().map(|l| &l.points[..]).unwrap_or(&[]);
    let d = names.len();
    let mut shift: Vec<(usize, f64)> =
        (0..d).map(|j| (j, (last.iter().map(|u| u[j]).sum::<f64>() / last.len().max(1) as f64).abs())).collect();
    shift.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let (a, b) = (shift[0].0, shift.get(1).map_or(shift[0].0, |s| s.0));
    const MAX_DOTS: usize = 400;
    let scatter: Vec<Series> = r
        .values
        .iter()
        .zip(&r.result.levels)
        .enumerate()
        .map(|(k, (xs, l))| {
            let step = xs.len().div_ceil(MAX_DOTS).max(1);
            Series {
                label: format!("level {k}: margin <= {:.5}", l.threshold),
                xy: xs.iter().step_by(step).map(|x| (x[a], x[b])).collect(),
                color: line_color(k),
                dashed: false,
            }
        })
        .collect();
    let panel = Panel { y_label: names[b].clone(), scatter, x_margin: true, ..Default::default() };
    let svg = figure(&format!("Subset levels of {req}"), &names[a], &[panel])?;
    Ok(Figure {
        file: "fig_reliability_levels.svg".into(),
        caption: format!(
            "The points of each level (up to {MAX_DOTS} per level) in the plane of {} and {}, the two inputs the last level moved furthest from the prior's centre; level k holds the flights whose margin is below level k-1's threshold.",
            names[a], names[b]
        ),
        svg,
    })
}

fn report(doc: &ReliabilityDoc, fig: &Figure) -> String {
    let esc = crate::report::esc;
    let mut h = String::new();
    h.push_str("<!doctype html><html><head><meta charset=\"utf-8\"><title>");
    h.push_str(&esc(&doc.scenario));
    h.push_str(" — reliability</title><style>body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:980px;margin:2em auto;color:#222;line-height:1.45}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:4px 10px;text-align:left}th{background:#f3f3f3}code{background:#f5f5f5;padding:1px 4px}</style></head><body>");
    let r = &doc.requirement;
    let p = &doc.p_violation;
    let _ = write!(
        h,
        "<h1>{} — P(violation) of {}</h1><p>Requirement <code>{}</code> {} {} {}. Subset simulation (Au &amp; Beck 2001) on its margin over the scenario's {} uncertain inputs ({}), {} flights per level, p0 = {}, seed {}.</p>",
        esc(&doc.scenario),
        esc(&r.name),
        r.metric,
        r.bound,
        crate::output::readable(r.threshold),
        esc(r.unit),
        doc.inputs.len(),
        esc(&doc.inputs.join(", ")),
        doc.options.per_level,
        doc.options.p0,
        doc.options.seed
    );
    let _ = write!(
        h,
        "<table><tr><th>P(violation)</th><td><b>{:.4e}</b> [{:.4e}, {:.4e}]</td></tr><tr><th>interval</th><td>{}</td></tr><tr><th>c.o.v.</th><td>{:.3} (Au &amp; Beck {:.3}, lineage {:.3})</td></tr><tr><th>flights</th><td>{}</td></tr><tr><th>end</th><td>{}</td></tr><tr><th>wall time</th><td>{:.1} s on {} threads</td></tr></table>",
        p.estimate,
        p.ci_lo,
        p.ci_hi,
        esc(doc.interval),
        doc.cov,
        doc.au_beck_cov,
        doc.lineage_cov,
        doc.flights,
        esc(doc.end),
        doc.wall_time_s,
        doc.threads
    );
    let is = &doc.importance_sampling;
    match (&is.p_violation, &is.not_run) {
        (Some(p), _) => {
            let _ = write!(
                h,
                "<h2>Importance sampling beside it</h2><p>{} ({} centres): P(violation) <b>{:.4e}</b> [{:.4e}, {:.4e}] ({}), c.o.v. {:.3}, {} flights of which {} violated. It is efficient where the violations form one compact region; when they have several branches and the centres sit in only some, it underestimates, and the subset estimate is the one to trust.</p>",
                esc(is.method),
                is.centres,
                p.estimate,
                p.ci_lo,
                p.ci_hi,
                is.interval,
                is.cov.unwrap_or(f64::NAN),
                is.flights,
                is.violations
            );
            if let Some(raw) = is.exceeded_one {
                let _ = write!(h, "<p><b>{}</b></p>", esc(&exceeded_one_words(raw)));
            }
        }
        (None, Some(why)) => {
            let _ = write!(h, "<p>Importance sampling: not run ({}).</p>", esc(why));
        }
        (None, None) => {}
    }
    h.push_str("<h2>Levels</h2><table><tr><th>level</th><th>margin threshold</th><th>conditional probability</th><th>chain correlation γ</th><th>c.o.v.</th><th>acceptance</th></tr>");
    for l in &doc.levels {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{:.5}</td><td>{:.4}</td><td>{:.2}</td><td>{:.3}</td><td>{}</td></tr>",
            l.level,
            l.threshold_margin,
            l.conditional_probability,
            l.gamma,
            l.cov,
            l.acceptance.map_or("–".into(), |a| format!("{a:.2}"))
        );
    }
    h.push_str("</table>");
    let _ = write!(h, "<figure>{}<figcaption>{}</figcaption></figure>", fig.svg, esc(&fig.caption));
    let _ = writeln!(h, "<p>airship {} · scenario sha256 <code>{}</code></p></body></html>", esc(&doc.version), doc.scenario_sha256);
    h
}

/// `airship reliability`.
pub fn reliability(cli: &Cli, a: ReliabilityArgs) -> Result<(), Failure> {
    let (scenario, file) = load_scenario(a.scenario)?;
    if scenario.uq.is_none() {
        return Err(Failure::Input(format!("{file}: a uq block with uncertain inputs is needed for a reliability estimate")));
    }
    let _out_dir = atomic::ensure_out_dir(a.out)?;
    let reqs = scenario.requirements();
    let names: Vec<&str> = reqs.iter().map(|r| r.name.as_str()).collect();
    let k = match a.requirement {
        Some(n) => names
            .iter()
            .position(|x| *x == n)
            .ok_or_else(|| Failure::Input(format!("--requirement {n}: no such requirement in {file}; one of: {}", names.join(", "))))?,
        None if !scenario.scenario().requirements.is_empty() => 0,
        None => {
            return Err(Failure::Input(format!(
                "{file} states no requirement: name one of the default ones with --requirement ({})",
                names.join(", ")
            )));
        }
    };
    let study = Study::new(&scenario, &StudyOptions { threads: a.threads, seed: a.seed, ..Default::default() })?;
    let opts = SubsetOptions { seed: study.seed(), ..a.opts };
    let (nc, ns) = opts.chains().map_err(|e| {
        use airship_uq::SubsetOption::*;
        let flag = match &e {
            UqError::BadSubsetOption { option: PerLevel, .. } => "--per-level",
            UqError::BadSubsetOption { option: P0, .. } => "--p0",
            UqError::BadSubsetOption { option: PerLevelAndP0, .. } => "--per-level/--p0",
            UqError::BadSubsetOption { option: MaxLevels, .. } => "--max-levels",
            // the CLI has no flag for the rest
            _ => "subset options",
        };
        Failure::Input(format!("{flag}: {e}"))
    })?;
    // the chains bound both factors; --importance is checked by the run itself
    let most = (opts.per_level + (opts.max_levels - 1) * (opts.per_level - nc)).saturating_add(a.importance);
    // the run ends at the level that reaches the threshold, mostly before the last one
    let bar = crate::progress::Progress::at_most(most as u64, cli.quiet || cli.json, "flights");
    let start = Instant::now();
    let r = study.reliability(k, &opts, a.importance, |flights| bar.set(flights as u64)).map_err(Failure::Input)?;
    bar.finish();
    let wall = start.elapsed().as_secs_f64();
    let input_names: Vec<String> = study.input_table().iter().map(|i| i.name.clone()).collect();
    let req = &reqs[k];
    let (bound, threshold) = req.bound();
    let res = &r.result;
    let doc = ReliabilityDoc {
        scenario: scenario.name.clone(),
        scenario_file: file.clone(),
        scenario_sha256: scenario.hash(),
        version: LONG_VERSION.into(),
        requirement: RequirementRef { name: req.name.clone(), metric: req.metric.name(), unit: req.metric.unit(), bound, threshold },
        method: "subset simulation (Au & Beck 2001), adaptive conditional sampling (Papaioannou et al. 2015)",
        options: OptionsDoc {
            per_level: opts.per_level,
            p0: opts.p0,
            max_levels: opts.max_levels,
            seed: opts.seed,
            chains: nc,
            chain_length: ns,
        },
        p_violation: res.probability.into(),
        interval: res.interval.describe(),
        cov: res.cov,
        au_beck_cov: res.au_beck_cov,
        lineage_cov: res.lineage_cov,
        flights: res.evaluations,
        end: end_name(res.end),
        inputs: input_names.clone(),
        levels: res
            .levels
            .iter()
            .enumerate()
            .map(|(i, l)| LevelDoc {
                level: i,
                threshold_margin: l.threshold,
                conditional_probability: l.conditional_probability,
                gamma: l.gamma,
                cov: l.cov,
                acceptance: finite(l.acceptance),
                scale: finite(l.scale),
            })
            .collect(),
        importance_sampling: match &r.importance {
            Ok(is) => ImportanceDoc {
                method: IS_METHOD,
                p_violation: Some(is.probability.into()),
                interval: "95%, central limit theorem on the weighted indicator, held within [0, 1]",
                cov: Some(is.cov),
                flights: is.evaluations,
                violations: is.failures,
                centres: is.centres.len(),
                exceeded_one: is.exceeded_one,
                not_run: None,
            },
            Err(why) => ImportanceDoc {
                method: IS_METHOD,
                p_violation: None,
                interval: "",
                cov: None,
                flights: 0,
                violations: 0,
                centres: 0,
                exceeded_one: None,
                not_run: Some(why.clone()),
            },
        },
        refused_points: r.refused.0,
        refused_first: r.refused.1.clone(),
        threads: study.threads(),
        wall_time_s: wall,
    };
    let fig = levels_figure(&r, &input_names, &req.name).map_err(|e| Failure::Run(format!("figure: {e}")))?;
    let json = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    let mut set = atomic::OutputSet::new(a.out)?;
    set.add("reliability.json", json.as_bytes())?;
    set.add("levels.csv", levels_csv(&r, &input_names).as_bytes())?;
    set.add(&fig.file, fig.svg.as_bytes())?;
    set.add("report.html", report(&doc, &fig).as_bytes())?;
    set.commit()?;
    if cli.json {
        outln!("{json}");
    } else if !cli.quiet {
        let p = &res.probability;
        outln!(
            "{}: P({} violated) = {:.3e}, 95% [{:.3e}, {:.3e}], c.o.v. {:.2}; {} flights, {} levels, {} ({wall:.1} s)",
            scenario.name,
            req.name,
            p.estimate,
            p.lo,
            p.hi,
            res.cov,
            res.evaluations,
            res.levels.len(),
            end_name(res.end)
        );
        match &r.importance {
            Ok(is) => {
                outln!(
                    "  importance sampling beside it: {:.3e}, 95% [{:.3e}, {:.3e}], c.o.v. {:.2}; {} flights around {} violations",
                    is.probability.estimate,
                    is.probability.lo,
                    is.probability.hi,
                    is.cov,
                    is.evaluations,
                    is.centres.len()
                );
                if let Some(raw) = is.exceeded_one {
                    outln!("  {}", exceeded_one_words(raw));
                }
            }
            Err(why) if a.importance > 0 => outln!("  importance sampling not run: {why}"),
            Err(_) => {}
        }
        if r.refused.0 > 0 {
            outln!("  {} points could not be flown (counted as not violated): {}", r.refused.0, r.refused.1.as_deref().unwrap_or(""));
        }
        outln!("  outputs in {} (reliability.json, levels.csv, fig_reliability_levels.svg, report.html)", a.out.display());
    }
    Ok(())
}
