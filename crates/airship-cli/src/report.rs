//! `report.html`: one self-contained page a reviewer reads without the code.

use crate::plot::Figure;
use crate::summary::{IntervalDoc, StudySummary};
use airship_scenario::Scenario;

/// `s` as HTML text: `&`, `<` and `>` escaped (names and descriptions come from the user).
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A number with `digits` decimals, a dash when there is none.
fn fmt(v: impl Into<Option<f64>>, digits: usize) -> String {
    v.into().map_or_else(|| "–".into(), |x| format!("{x:.digits$}"))
}

/// Three per-axis values with their digits, `sep` between them and `unit` after the last
/// (dashes when there is no value).
fn axes(v: Option<[f64; 3]>, digits: [usize; 3], sep: &str, unit: &str) -> String {
    let cell = |k: usize| fmt(v.map(|v| v[k]), digits[k]);
    format!("{}{sep}{}{sep}{}{unit}", cell(0), cell(1), cell(2))
}

/// `estimate [lo, hi]`, dashes when there is no interval.
fn ci(v: Option<&IntervalDoc>) -> String {
    format!("{} [{}, {}]", fmt(v.map(|i| i.estimate), 4), fmt(v.map(|i| i.ci_lo), 4), fmt(v.map(|i| i.ci_hi), 4))
}

/// Whether the study flies the paper's sec. 5 study (Santos & Cunha 2019; the built-in
/// `paper_uq`): the same vehicle, atmospheres, first controller, reference, timing, wind, faults,
/// sensing and uncertain inputs, whatever its name, sample count, seed, sampler or compared
/// controllers. Only then are the paper's headline values a yardstick for the study's.
fn flies_the_papers_study(s: &Scenario) -> bool {
    let Ok(paper) = airship_scenario::builtin::load(airship_scenario::builtin::DEFAULT_UQ) else { return false };
    let p = paper.scenario();
    let same_inputs = match (&s.uq, &p.uq) {
        (Some(a), Some(b)) => a.inputs == b.inputs && a.uncertain == b.uncertain && a.correlation == b.correlation,
        _ => false,
    };
    same_inputs
        && s.plant == p.plant
        && s.atmosphere == p.atmosphere
        && s.nominal_atmosphere == p.nominal_atmosphere
        && s.driver == p.driver
        && s.reference == p.reference
        && s.simulation == p.simulation
        && s.wind == p.wind
        && s.faults == p.faults
        && s.sensors == p.sensors
}

/// Which interval `v` is, for a table cell ("Student-t over 16 replicates").
fn method(v: &IntervalDoc) -> String {
    v.method.map_or_else(|| "95%".into(), |m| m.describe())
}

/// The study report: scenario, priors, headline table against the paper, convergence, figures, provenance.
pub fn study_report(s: &Scenario, doc: &StudySummary, figs: &[Figure]) -> String {
    let mut h = String::new();
    h.push_str("<!doctype html><html><head><meta charset=\"utf-8\"><title>");
    h.push_str(&esc(&s.name));
    h.push_str(" — uncertainty study</title><style>body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:980px;margin:2em auto;color:#222;line-height:1.45}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:4px 10px;text-align:left}th{background:#f3f3f3}figure{margin:1.5em 0}figcaption{color:#555;font-size:90%}code{background:#f5f5f5;padding:1px 4px}.ok{color:#0a7d32}.note{color:#8a5a00}</style></head><body>");
    h.push_str(&format!("<h1>{}</h1><p>{}</p>", esc(&s.name), esc(&s.description)));
    h.push_str("<h2>Uncertain inputs</h2><table><tr><th>input</th><th>field</th><th>perturbs</th><th>prior</th></tr>");
    for p in &doc.priors {
        let who = match p.perturbs {
            airship_scenario::Perturbs::Plant => "the true plant",
            airship_scenario::Perturbs::Controller => "the controller's belief",
            airship_scenario::Perturbs::Both => "plant and belief",
        };
        h.push_str(&format!(
            "<tr><td>{}</td><td><code>{}</code></td><td>{who}</td><td>{}</td></tr>",
            esc(&p.input),
            esc(&p.pointer),
            esc(&p.prior)
        ));
    }
    h.push_str("</table><p>The plant flies with the realized values (for the atmosphere: the air and helium densities, so helium mass, lift, restoring torque, added mass); the controller keeps its nominal model unless an input perturbs its belief.</p>");
    if let Some(c) = &doc.correlation {
        let rows: Vec<String> = c.matrix.iter().map(|r| r.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ")).collect();
        h.push_str(&format!(
            "<p>Dependence: a Gaussian copula between {} with the correlation matrix of their normal scores [[{}]] (docs/priors.md).</p>",
            esc(&c.inputs.join(", ")),
            esc(&rows.join("], ["))
        ));
    }
    h.push_str("<h2>Requirements</h2><table><tr><th>controller</th><th>requirement</th><th>metric</th><th>threshold</th><th>violations</th><th>P(violation) [95% interval]</th><th>interval</th></tr>");
    for c in &doc.controllers {
        for r in &c.requirements {
            h.push_str(&format!(
                "<tr><td>{}</td><td>{}{}</td><td><code>{}</code></td><td>{} {}</td><td>{} of {}</td><td>{:.4} [{:.4}, {:.4}]</td><td>{}</td></tr>",
                esc(&c.name),
                esc(&r.name),
                if r.stated { "" } else { " (default)" },
                r.metric,
                r.bound,
                crate::output::readable(r.threshold),
                r.violations,
                r.flights,
                r.p_violation.estimate,
                r.p_violation.ci_lo,
                r.p_violation.ci_hi,
                esc(&method(&r.p_violation))
            ));
        }
    }
    h.push_str(&format!("</table><p class=\"note\">{}. A flight that diverged violates every requirement.</p>", esc(&doc.intervals)));
    let c = doc.controllers.first();
    let lift = c.and_then(|c| c.lift_t0_mean_n.as_ref());
    let rows: [(&str, &str, String); 7] = [
        (
            "spread of r1, r2 (max over t of max−min)",
            "less than 5 cm",
            format!("{} m, {} m", fmt(c.map(|c| c.position_envelope_max_m[0]), 4), fmt(c.map(|c| c.position_envelope_max_m[1]), 4)),
        ),
        ("spread of r3", "about 70 cm", format!("{} m", fmt(c.map(|c| c.position_envelope_max_m[2]), 4))),
        (
            "attitude-error spread (roll, pitch, yaw)",
            "under 0.3°, largest in transients",
            axes(c.map(|c| c.attitude_error_envelope_max_deg), [4, 4, 4], "°, ", "°"),
        ),
        (
            "thrust-command spread",
            "large, follows the lift",
            format!("{} N (lift spread {} N)", fmt(c.map(|c| c.thrust_cmd_envelope_max_n), 3), fmt(c.map(|c| c.lift_envelope_n), 3)),
        ),
        (
            "largest |torque command| (x, y, z)",
            "inside bounds with margin",
            axes(c.map(|c| c.torque_cmd_max_abs_nm), [3, 3, 4], ", ", " N m"),
        ),
        (
            "convergence of δp, δa (within 1% of final)",
            "after about 50 realizations",
            format!(
                "n = {} and {}",
                fmt(c.and_then(|c| c.converged_within_1pct_at_n.delta_p).map(|n| n as f64), 0),
                fmt(c.and_then(|c| c.converged_within_1pct_at_n.delta_a).map(|n| n as f64), 0)
            ),
        ),
        (
            "lift at t = 0: mean and 95% interval",
            "—",
            format!(
                "{} N [{}, {}] ({}); {}",
                fmt(lift.map(|i| i.estimate), 4),
                fmt(lift.map(|i| i.ci_lo), 4),
                fmt(lift.map(|i| i.ci_hi), 4),
                esc(&lift.map_or_else(|| "none".into(), method)),
                esc(&doc.lift_closed_form_words())
            ),
        ),
    ];
    let paper = flies_the_papers_study(s);
    if paper {
        h.push_str(
            "<h2>Headline figures against the paper (sec. 5)</h2><table><tr><th>quantity</th><th>paper</th><th>this study</th></tr>",
        );
    } else {
        h.push_str("<h2>Headline figures</h2><table><tr><th>quantity</th><th>this study</th></tr>");
    }
    for (quantity, in_paper, here) in &rows {
        let paper_cell = if paper { format!("<td>{in_paper}</td>") } else { String::new() };
        h.push_str(&format!("<tr><td>{quantity}</td>{paper_cell}<td>{here}</td></tr>"));
    }
    h.push_str("</table>");
    if !paper {
        h.push_str(&format!(
            "<p class=\"note\">The paper's sec. 5 values are shown only for its own study (the built-in <code>{}</code>: the same vehicle, atmosphere, controller, reference, timing, wind, faults, sensing and uncertain inputs, whatever the sample count, seed or sampler); this scenario differs from it, so they are no yardstick here.</p>",
            airship_scenario::builtin::DEFAULT_UQ
        ));
    }
    let failed = doc.failed;
    h.push_str(&format!(
        "<p class=\"{}\">{} realizations completed, {} failed (failed realizations are listed in <code>summary.json</code> and excluded from every statistic).</p>",
        if failed == 0 { "ok" } else { "note" },
        doc.completed, failed
    ));
    h.push_str("<h2>Per controller</h2><table><tr><th>controller</th><th>RMS tracking error [m]</th><th>max error over the last quarter [m]</th><th>P(last-quarter error &lt; 0.5 m)</th><th>saturation time: force / torque / rotor</th></tr>");
    for c in &doc.controllers {
        h.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {} / {}</td></tr>",
            esc(&c.name),
            ci(c.rms_tracking_error_m.as_ref()),
            ci(c.max_error_last_quarter_m.as_ref()),
            ci(Some(&c.p_error_last_quarter_below_0_5m)),
            fmt(c.saturation_fraction_force.map(|i| i.estimate), 4),
            fmt(c.saturation_fraction_torque.map(|i| i.estimate), 4),
            fmt(c.saturation_fraction_rotor.map(|i| i.estimate), 4)
        ));
    }
    h.push_str(&format!("</table><p>Means and probabilities with their 95% intervals, estimate [lo, hi]: {}.</p>", esc(&doc.intervals)));
    if !doc.paired_differences.is_empty() {
        h.push_str("<h2>Controller comparison (same realizations, paired)</h2><table><tr><th>difference</th><th>RMS tracking error [m]</th><th>max tracking error [m]</th><th>max inclination [deg]</th><th>max thrust [N]</th><th>last-quarter error [m]</th></tr>");
        for d in &doc.paired_differences {
            h.push_str(&format!(
                "<tr><td>{} − {}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&d.controller),
                esc(&d.minus),
                ci(d.rms_tracking_error_m.as_ref()),
                ci(d.max_tracking_error_m.as_ref()),
                ci(d.max_inclination_deg.as_ref()),
                ci(d.max_thrust_cmd_n.as_ref()),
                ci(d.max_error_last_quarter_m.as_ref())
            ));
        }
        h.push_str(&format!(
            "</table><p>Mean paired differences with their 95% intervals, estimate [lo, hi]: {}.</p>",
            esc(&doc.intervals)
        ));
    }
    h.push_str("<h2>Figures</h2><p>Mean (line), 95% band (2.5–97.5% quantiles, shaded) and min / max (dashed) at each output time: the bands show the spread of the realizations, not a confidence interval of the mean. Each requirement's figures state their interval.</p>");
    for f in figs {
        let body = f.svg.find("<svg").map_or(f.svg.as_str(), |i| &f.svg[i..]);
        h.push_str(&format!("<figure>{body}<figcaption>{} (<code>{}</code>)</figcaption></figure>", esc(&f.caption), esc(&f.file)));
    }
    h.push_str(&format!(
        "<h2>Provenance</h2><table><tr><td>tool</td><td>airship {}</td></tr><tr><td>scenario</td><td>{} (<code>{}</code>)</td></tr><tr><td>scenario SHA-256</td><td><code>{}</code></td></tr><tr><td>sampler, seed</td><td>{}, {}</td></tr><tr><td>random streams</td><td>{}</td></tr><tr><td>quantiles</td><td>{}</td></tr><tr><td>threads, wall time</td><td>{}, {:.2} s (results do not depend on the thread count)</td></tr></table>",
        esc(doc.version), esc(&s.name), esc(&doc.scenario_file), esc(&doc.scenario_sha256),
        esc(&doc.sampler), doc.seed, esc(doc.rng), esc(&doc.quantiles), esc(&doc.threads), doc.wall_time_s
    ));
    h.push_str("</body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::flies_the_papers_study;

    /// A shipped scenario file, as written (`scenarios/NAME.json`).
    fn scenario(name: &str) -> airship_scenario::Scenario {
        let path = format!("{}/../../scenarios/{name}.json", env!("CARGO_MANIFEST_DIR"));
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
    }

    #[test]
    fn the_papers_values_are_a_yardstick_for_its_study_only() {
        assert!(flies_the_papers_study(&scenario("paper_uq")));
        // the same world with the Hua law compared beside it
        assert!(flies_the_papers_study(&scenario("paper_uq_compare")));
        // another name, sample count, seed and sampler: still the paper's study
        let mut mine = scenario("paper_uq");
        mine.name = "mine".into();
        let uq = mine.uq.as_mut().unwrap();
        uq.samples = 1000;
        uq.seed = 7;
        uq.sampler = airship_uq::SamplerKind::Sobol;
        assert!(flies_the_papers_study(&mine));
        // a heavier hull, a shorter flight, wind, sensors, rotor faults: other studies
        let mut heavier = scenario("paper_uq");
        heavier.plant.volume_m3 *= 1.01;
        assert!(!flies_the_papers_study(&heavier));
        let mut shorter = scenario("paper_uq");
        shorter.simulation.t_final_s = 10.0;
        assert!(!flies_the_papers_study(&shorter));
        for other in ["paper_uq_wind", "sensor_noise_uq", "rare_altitude_offset", "design_envelope", "rotor_failure"] {
            assert!(!flies_the_papers_study(&scenario(other)), "{other}");
        }
    }
}
