//! `airship sensitivity`: Sobol' indices of every requirement's margin and violation, and of a
//! few flight metrics, with respect to the scenario's uncertain inputs (`Study::sensitivity`),
//! written as sensitivity.json, sensitivity.csv, a bar chart per requirement and a report page.

use crate::output::{file_stem, num};
use crate::plot::{Band, Figure, GREY, NAME_CHARS, PALETTE, Panel, Series, figure};
use crate::report::esc;
use crate::summary::IntervalDoc;
use crate::{Cli, Failure, LONG_VERSION, atomic, load_scenario};
use airship_scenario::study::{OutputIndices, Sensitivity, Study, StudyOptions};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

#[derive(Serialize)]
struct GroupIndex {
    group: String,
    first_order: IntervalDoc,
    total: IntervalDoc,
}

impl GroupIndex {
    /// First order and total, each as estimate, lower and upper end, formatted by `f`.
    fn six(&self, f: impl Fn(f64) -> String) -> [String; 6] {
        let (a, b) = (&self.first_order, &self.total);
        [a.estimate, a.ci_lo, a.ci_hi, b.estimate, b.ci_lo, b.ci_hi].map(f)
    }
}

#[derive(Serialize)]
struct OutputDoc {
    output: String,
    indices: Option<Vec<GroupIndex>>,
    /// Bootstrap resamples in which the output did not vary (its indices undefined there).
    undefined_resamples: Option<usize>,
    note: Option<String>,
}

/// What a reader must know about an output's indices: none at all, undefined intervals (the
/// output hardly varies over the design), or intervals over fewer resamples than asked for.
fn indices_note(ix: &OutputIndices, bootstrap: usize) -> Option<String> {
    match ix {
        OutputIndices::NonFinite => Some("some flight gave a non-finite value (a diverged flight): no indices".into()),
        OutputIndices::Constant => Some(
            "the output takes one value over the whole design (for a violation indicator: no flight violates, or every one does): no variance to apportion, no indices"
                .into(),
        ),
        OutputIndices::Indices(ix) if !ix.intervals_defined() => Some(format!(
            "the output does not vary in {} of {bootstrap} bootstrap resamples (a violation seen in few flights is the usual cause): no intervals, and the estimates do not rank the inputs",
            ix.undefined_resamples
        )),
        OutputIndices::Indices(ix) if ix.undefined_resamples > 0 => Some(format!(
            "the output does not vary in {} of {bootstrap} bootstrap resamples: the intervals are over the other {}",
            ix.undefined_resamples,
            bootstrap - ix.undefined_resamples
        )),
        OutputIndices::Indices(_) => None,
    }
}

#[derive(Serialize)]
struct SensitivityDoc {
    scenario: String,
    scenario_file: String,
    scenario_sha256: String,
    version: String,
    method: &'static str,
    design: &'static str,
    base_points: usize,
    bootstrap: usize,
    seed: u64,
    flights: usize,
    diverged: usize,
    groups: Vec<(String, Vec<String>)>,
    outputs: Vec<OutputDoc>,
    threads: usize,
    wall_time_s: f64,
}

/// The level of the indices' intervals, as a percentage ("95%").
fn level() -> String {
    format!("{:.0}%", 100.0 * airship_scenario::study::sensitivity::LEVEL)
}

/// Parses `NAME=input1,input2,...`.
pub fn parse_group(s: &str) -> Result<(String, Vec<String>), String> {
    let (name, members) = s.split_once('=').ok_or_else(|| format!("--group {s}: expected NAME=INPUT,INPUT,..."))?;
    let members: Vec<String> = members.split(',').map(|m| m.trim().to_string()).filter(|m| !m.is_empty()).collect();
    if name.trim().is_empty() || members.is_empty() {
        return Err(format!("--group {s}: expected NAME=INPUT,INPUT,... with a name and at least one input"));
    }
    Ok((name.trim().to_string(), members))
}

/// A bar chart of one output's indices: per group a first-order bar and a total bar, each
/// with its bootstrap interval as a vertical line; the groups named on the x axis (a name cut
/// there is given whole in the caption).
fn bars(output: &str, r: &Sensitivity, k: usize) -> anyhow::Result<Option<Figure>> {
    let Some(ix) = r.indices[k].indices() else { return Ok(None) };
    let mut bands = Vec::new();
    let mut series = Vec::new();
    for (g, (f, t)) in ix.first.iter().zip(&ix.total).enumerate() {
        let x = (g + 1) as f64;
        for (dx, i, c, label) in [(-0.2, f, PALETTE[0], "first order S"), (0.2, t, PALETTE[1], "total ST")] {
            bands.push(Band {
                label: if g == 0 { label.into() } else { String::new() },
                x: vec![x + dx - 0.17, x + dx + 0.17],
                lo: vec![0.0, 0.0],
                hi: vec![i.estimate.max(0.0); 2],
                color: c,
                alpha: 0.7,
            });
            if !(i.lo.is_finite() && i.hi.is_finite()) {
                continue;
            }
            series.push(Series {
                label: if g == 0 && dx < 0.0 { format!("{} bootstrap interval", level()) } else { String::new() },
                xy: vec![(x + dx, i.lo), (x + dx, i.hi)],
                color: GREY,
                dashed: false,
            });
        }
    }
    let x_names = r.groups.iter().map(|(n, _)| n.clone()).collect();
    let panel = Panel { y_label: "Sobol' index".into(), x_integer: true, x_names, bands, series, ..Default::default() };
    let svg = figure(&format!("What drives {output}"), "input (group)", &[panel])?;
    // the axis cuts long names: those are given whole under the figure
    let cut: Vec<&str> = r.groups.iter().map(|(n, _)| n.as_str()).filter(|n| n.chars().count() > NAME_CHARS).collect();
    let whole = if cut.is_empty() { String::new() } else { format!(" Names cut on the axis, in full: {}.", cut.join(", ")) };
    Ok(Some(Figure {
        file: format!("fig_sensitivity_{}.svg", file_stem(output)),
        caption: format!(
            "Sobol' indices of {output}: first-order (left bar) and total (right bar) per input or group, with {} percentile-bootstrap intervals.{whole}",
            level()
        ),
        svg,
    }))
}

/// `airship sensitivity`.
pub fn sensitivity(
    cli: &Cli,
    scenario_arg: &str,
    groups: &[String],
    n: usize,
    bootstrap: usize,
    seed: Option<u64>,
    threads: usize,
    out: &Path,
) -> Result<(), Failure> {
    let (scenario, file) = load_scenario(scenario_arg)?;
    if scenario.uq.is_none() {
        return Err(Failure::Input(format!("{file}: a uq block with uncertain inputs is needed for sensitivity indices")));
    }
    let groups: Vec<(String, Vec<String>)> = groups.iter().map(|g| parse_group(g)).collect::<Result<_, _>>().map_err(Failure::Input)?;
    let study = Study::new(&scenario, &StudyOptions { threads, seed, ..Default::default() })?;
    // refused sizes and groups are said before "flying ..." (and before --out is made)
    study.sensitivity_groups(&groups, n, bootstrap).map_err(Failure::Input)?;
    let _out_dir = atomic::ensure_out_dir(out)?;
    let start = Instant::now();
    if !cli.quiet && !cli.json {
        errln!("flying the Saltelli design ({n} base points)...");
    }
    let r = study.sensitivity(&groups, n, bootstrap, study.seed()).map_err(Failure::Input)?;
    let wall = start.elapsed().as_secs_f64();
    let table = study.input_table();
    let doc = SensitivityDoc {
        scenario: scenario.name.clone(),
        scenario_file: file,
        scenario_sha256: scenario.hash(),
        version: LONG_VERSION.into(),
        method: "Saltelli design; first order by Saltelli et al. 2010, total by Jansen 1999; percentile bootstrap",
        design: r.design,
        base_points: n,
        bootstrap,
        seed: study.seed(),
        flights: r.flights,
        diverged: r.diverged,
        groups: r.groups.iter().map(|(g, idx)| (g.clone(), idx.iter().map(|&i| table[i].name.clone()).collect())).collect(),
        outputs: r
            .outputs
            .iter()
            .zip(&r.indices)
            .map(|(o, ix)| OutputDoc {
                output: o.clone(),
                indices: ix.indices().map(|ix| {
                    r.groups
                        .iter()
                        .zip(ix.first.iter().zip(&ix.total))
                        .map(|((g, _), (f, t))| GroupIndex { group: g.clone(), first_order: (*f).into(), total: (*t).into() })
                        .collect()
                }),
                undefined_resamples: ix.indices().map(|ix| ix.undefined_resamples),
                note: indices_note(ix, bootstrap),
            })
            .collect(),
        threads: study.threads(),
        wall_time_s: wall,
    };
    let mut csv = String::from("output,group,first_order,first_order_lo,first_order_hi,total,total_lo,total_hi\n");
    for o in &doc.outputs {
        for g in o.indices.iter().flatten() {
            let _ = writeln!(csv, "{},{},{}", o.output, g.group, g.six(num).join(","));
        }
    }
    let mut figs = Vec::new();
    for (k, o) in r.outputs.iter().enumerate() {
        if !o.ends_with(" margin") {
            continue;
        }
        if let Some(f) = bars(o, &r, k).map_err(|e| Failure::Run(format!("figure: {e}")))? {
            figs.push(f);
        }
    }
    let json = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    let mut h = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>sensitivity</title><style>body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:980px;margin:2em auto;color:#222;line-height:1.45}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:4px 10px;text-align:left}th{background:#f3f3f3}</style></head><body>",
    );
    let _ = write!(
        h,
        "<h1>{} — what drives each requirement</h1><p>Sobol' indices of each requirement's margin and violation indicator and of three flight metrics, over the scenario's uncertain inputs ({} design, {} base points, {} flights, {} bootstrap resamples for the {} intervals; {} flights diverged).</p>",
        esc(&doc.scenario),
        doc.design,
        n,
        doc.flights,
        bootstrap,
        level(),
        doc.diverged
    );
    for o in &doc.outputs {
        let _ = write!(h, "<h3>{}</h3>", esc(&o.output));
        if let Some(note) = &o.note {
            let _ = write!(h, "<p><b>{}</b></p>", esc(note));
        }
        if let Some(ix) = &o.indices {
            let _ = write!(h, "<table><tr><th>input or group</th><th>first order [{0}]</th><th>total [{0}]</th></tr>", level());
            for g in ix {
                let [f, f_lo, f_hi, t, t_lo, t_hi] = g.six(|x| if x.is_finite() { format!("{x:.3}") } else { "–".into() });
                let _ = write!(h, "<tr><td>{}</td><td>{f} [{f_lo}, {f_hi}]</td><td>{t} [{t_lo}, {t_hi}]</td></tr>", esc(&g.group));
            }
            h.push_str("</table>");
        }
        if let Some(f) = figs.iter().find(|f| f.file == format!("fig_sensitivity_{}.svg", file_stem(&o.output))) {
            let _ = write!(h, "<figure>{}<figcaption>{}</figcaption></figure>", f.svg, esc(&f.caption));
        }
    }
    let _ = writeln!(h, "<p>airship {} · scenario sha256 <code>{}</code></p></body></html>", doc.version, doc.scenario_sha256);
    let mut set = atomic::OutputSet::new(out)?;
    set.add("sensitivity.json", json.as_bytes())?;
    set.add("sensitivity.csv", csv.as_bytes())?;
    for f in &figs {
        set.add(&f.file, f.svg.as_bytes())?;
    }
    set.add("report.html", h.as_bytes())?;
    set.commit()?;
    if cli.json {
        outln!("{json}");
    } else if !cli.quiet {
        outln!("{}: Sobol' indices from {} flights ({} design) in {wall:.1} s", doc.scenario, doc.flights, doc.design);
        for (o, ix) in doc.outputs.iter().zip(&r.indices) {
            if ix.indices().is_none_or(|ix| !ix.intervals_defined()) {
                outln!("  {:<40} no ranking: {}", o.output, o.note.as_deref().unwrap_or_default());
            } else if let Some(ix) = &o.indices {
                let top = ix.iter().max_by(|a, b| a.total.estimate.total_cmp(&b.total.estimate));
                if let Some(t) = top {
                    outln!(
                        "  {:<40} driven most by {} (total {:.2} [{:.2}, {:.2}])",
                        o.output,
                        t.group,
                        t.total.estimate,
                        t.total.ci_lo,
                        t.total.ci_hi
                    );
                }
            }
        }
        outln!("  outputs in {} (sensitivity.json, sensitivity.csv, fig_sensitivity_*.svg, report.html)", out.display());
    }
    Ok(())
}
