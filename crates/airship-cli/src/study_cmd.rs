//! `airship uq`: the Monte Carlo study, its files, figures and report.

use crate::{Cli, Failure, LONG_VERSION, figures, load_scenario, output, report};
use airship_scenario::study::{ControllerResult, STAT_VARS, Study, StudyOptions, StudyResult};
use airship_uq::ci::{Interval, mean_interval};
use airship_uq::convergence::{running_rms, settled_at};
use airship_uq::{Prior, QuantileMode, RNG_ALGORITHM, SamplerKind};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Command-line overrides of the scenario's `uq` block.
pub struct Overrides {
    pub samples: Option<usize>,
    pub seed: Option<u64>,
    pub threads: usize,
    pub sampler: Option<String>,
    pub samples_from: Option<PathBuf>,
}

fn var(name: &str) -> usize {
    STAT_VARS.iter().position(|v| *v == name).expect("known")
}

/// Largest over time of `f(cell)` for variable `name`.
fn max_over_time(res: &StudyResult, c: &ControllerResult, name: &str, f: impl Fn(&ControllerResult, usize, usize) -> f64) -> f64 {
    (0..res.times.len()).map(|t| f(c, t, var(name))).fold(f64::NEG_INFINITY, f64::max)
}

fn envelope(c: &ControllerResult, t: usize, v: usize) -> f64 {
    let m = c.stats.moments(t, v);
    m.max - m.min
}
fn band(c: &ControllerResult, t: usize, v: usize) -> f64 {
    let q = c.stats.quantiles(t, v, &[0.025, 0.975]);
    q[1] - q[0]
}

/// The convergence metrics (eqs. 61-62) over the successful realizations, in index order.
pub fn convergence(c: &ControllerResult) -> (Vec<f64>, Vec<f64>) {
    let ok: Vec<_> = c.summaries.iter().filter(|s| s.ok()).collect();
    (
        running_rms(&ok.iter().map(|s| s.int_position_sq).collect::<Vec<_>>()),
        running_rms(&ok.iter().map(|s| s.int_attitude_sq).collect::<Vec<_>>()),
    )
}

fn interval_json(i: &Interval) -> Value {
    json!({"estimate": i.estimate, "ci_lo": i.lo, "ci_hi": i.hi, "level": i.level})
}

/// Headline figures of one controller.
pub fn headline(res: &StudyResult, c: &ControllerResult) -> Value {
    let (dp, da) = convergence(c);
    let deg = 180.0 / std::f64::consts::PI;
    let lift0: Vec<f64> = c.stats.values(0, var("lift")).map(|v| v.to_vec()).unwrap_or_default();
    let lift_ci = if lift0.len() >= 2 { Some(mean_interval(&lift0, 0.95)) } else { None };
    let over =
        |names: [&str; 3], k: f64, f: &dyn Fn(&ControllerResult, usize, usize) -> f64| names.map(|a| k * max_over_time(res, c, a, f));
    let pos_band = over(["x", "y", "z"], 1.0, &band);
    let pos_env = over(["x", "y", "z"], 1.0, &envelope);
    let att_env = over(["roll_err", "pitch_err", "yaw_err"], deg, &envelope);
    let att_std = over(["roll_err", "pitch_err", "yaw_err"], deg, &|c, t, v| c.stats.moments(t, v).std());
    let torque = over(["torque_cmd_x", "torque_cmd_y", "torque_cmd_z"], 1.0, &|c, t, v| {
        let m = c.stats.moments(t, v);
        m.max.abs().max(m.min.abs())
    });
    let tv = var("thrust_cmd");
    let thrust_lo = (0..res.times.len()).map(|t| c.stats.moments(t, tv).min).fold(f64::INFINITY, f64::min);
    let thrust_hi = (0..res.times.len()).map(|t| c.stats.moments(t, tv).max).fold(f64::NEG_INFINITY, f64::max);
    json!({
        "name": c.name,
        "realizations_ok": c.summaries.iter().filter(|s| s.ok()).count(),
        "position_band95_max_m": pos_band,
        "position_envelope_max_m": pos_env,
        "attitude_error_envelope_max_deg": att_env,
        "attitude_error_std_max_deg": att_std,
        "thrust_cmd_envelope_max_n": max_over_time(res, c, "thrust_cmd", envelope),
        "thrust_cmd_range_n": [thrust_lo, thrust_hi],
        "torque_cmd_max_abs_nm": torque,
        "lift_envelope_n": max_over_time(res, c, "lift", envelope),
        "lift_t0_mean_n": lift_ci.as_ref().map(interval_json),
        "delta_p_final": dp.last(),
        "delta_a_final": da.last(),
        "converged_within_1pct_at_n": {"delta_p": settled_at(&dp, 0.01), "delta_a": settled_at(&da, 0.01)},
    })
}

/// Closed-form mean of the lift at t = 0 for independent uniform T and P:
/// `V g E[P] E[1/T] / R_air`, `E[1/T] = ln(T2/T1)/(T2 - T1)`.
pub fn lift_mean_closed_form(volume_m3: f64, g: f64, priors: &[(&str, Prior)]) -> Option<f64> {
    let (mut t, mut p) = (None, None);
    for (n, pr) in priors {
        if let Prior::Uniform { lo, hi } = pr {
            match *n {
                "temperature_k" => t = Some((hi / lo).ln() / (hi - lo)),
                _ => p = Some(0.5 * (lo + hi)),
            }
        }
    }
    Some(volume_m3 * g * p? * t? / airship_plant::R_AIR_J_KG_K)
}

/// Paired differences (controller j minus the primary) of per-realization metrics, on the realizations ok for both.
pub fn paired(res: &StudyResult) -> Vec<Value> {
    let base = &res.controllers[0];
    res.controllers[1..]
        .iter()
        .map(|c| {
            let metric = |f: &dyn Fn(&airship_scenario::study::RealizationSummary) -> f64| {
                let d: Vec<f64> =
                    base.summaries.iter().zip(&c.summaries).filter(|(a, b)| a.ok() && b.ok()).map(|(a, b)| f(b) - f(a)).collect();
                if d.len() >= 2 { interval_json(&mean_interval(&d, 0.95)) } else { Value::Null }
            };
            json!({
                "controller": c.name, "minus": base.name,
                "rms_tracking_error_m": metric(&|s| s.rms_tracking_error_m),
                "max_tracking_error_m": metric(&|s| s.max_tracking_error_m),
                "max_inclination_deg": metric(&|s| s.max_inclination_deg),
                "max_thrust_cmd_n": metric(&|s| s.max_thrust_cmd_n),
            })
        })
        .collect()
}

fn write_controller(dir: &Path, res: &StudyResult, c: &ControllerResult) -> Result<Vec<(String, String)>, Failure> {
    std::fs::create_dir_all(dir).map_err(|e| Failure::Input(format!("{}: cannot create: {e}", dir.display())))?;
    output::write_file(&dir.join("stats.csv"), &output::stats_csv(&res.times, c))?;
    let (dp, da) = convergence(c);
    output::write_file(&dir.join("convergence.csv"), &output::convergence_csv(&dp, &da))?;
    output::write_file(&dir.join("samples.csv"), &output::samples_csv(c))?;
    let figs = figures::study_figures(&res.times, c, &dp, &da)?;
    for (name, svg) in &figs {
        output::write_file(&dir.join(name), svg)?;
    }
    Ok(figs)
}

pub fn uq(cli: &Cli, arg: &str, out: &Path, o: Overrides) -> Result<(), Failure> {
    let (scenario, file) = load_scenario(arg)?;
    let samples_from = match &o.samples_from {
        Some(p) => Some(output::read_samples_from(p).map_err(Failure::Input)?),
        None => None,
    };
    let sampler = o.sampler.as_deref().map(|s| match s {
        "lhs" => SamplerKind::Lhs,
        "sobol" => SamplerKind::Sobol,
        _ => SamplerKind::Mc,
    });
    let opts = StudyOptions { samples: o.samples, seed: o.seed, sampler, threads: o.threads, samples_from };
    let study = Study::new(&scenario, &file, &opts)?;
    std::fs::create_dir_all(out).map_err(|e| Failure::Input(format!("{}: cannot create: {e}", out.display())))?;
    let n = study.inputs().len();
    let bar = if cli.quiet || cli.json { indicatif::ProgressBar::hidden() } else { indicatif::ProgressBar::new(n as u64) };
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} realizations  {per_sec}  ETA {eta}").expect("template"));
    let start = Instant::now();
    let res = study.run(None, |done, _| bar.set_position(done as u64), || false);
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();

    let mut figs = write_controller(out, &res, &res.controllers[0])?;
    for c in &res.controllers[1..] {
        write_controller(&out.join(&c.name), &res, c)?;
    }
    let priors = scenario.priors(&file)?;
    let closed = lift_mean_closed_form(scenario.plant.volume_m3, scenario.plant.gravity_m_s2, &priors).filter(|_| res.sampler != "file");
    let failures: Vec<Value> = res
        .controllers
        .iter()
        .flat_map(|c| {
            c.summaries.iter().filter(|s| !s.ok()).map(move |s| json!({"controller": c.name, "index": s.index, "status": s.status}))
        })
        .collect();
    let quantiles = match study.quantile_mode() {
        QuantileMode::Exact => "exact (numpy linear interpolation)".to_string(),
        QuantileMode::Sketch { k } => format!("KLL sketch, k = {k} (rank error about {:.1}% of n)", 1.65 * 200.0 / k as f64),
    };
    let priors_json: Vec<Value> = priors.iter().map(|(n, p)| json!({"input": n, "prior": p.describe()})).collect();
    let headlines: Vec<Value> = res.controllers.iter().map(|c| headline(&res, c)).collect();
    let doc = json!({
        "scenario": scenario.name,
        "scenario_file": file,
        "scenario_sha256": scenario.hash(),
        "version": LONG_VERSION,
        "seed": res.seed,
        "sampler": res.sampler,
        "rng": RNG_ALGORITHM,
        "priors": priors_json,
        "requested": res.requested,
        "completed": res.completed,
        "failed": failures.len(),
        "failures": failures,
        "threads": study.threads(),
        "quantiles": quantiles,
        "wall_time_s": wall,
        "lift_t0_mean_closed_form_n": closed,
        "controllers": headlines,
        "paired_differences": paired(&res),
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    output::write_file(&out.join("summary.json"), &text)?;
    figs.sort();
    output::write_file(&out.join("report.html"), &report::study_report(&scenario, &doc, &figs))?;
    if cli.json {
        print!("{text}");
    } else if !cli.quiet {
        print_headline(&doc, out);
    }
    Ok(())
}

fn print_headline(doc: &Value, out: &Path) {
    let c = &doc["controllers"][0];
    let f = |v: &Value| v.as_f64().map_or("-".into(), |x| format!("{x:.4}"));
    println!(
        "{} — {} realizations ({} failed), sampler {}, seed {}, {:.2} s on {} threads",
        doc["scenario"].as_str().unwrap_or(""),
        doc["completed"],
        doc["failed"],
        doc["sampler"].as_str().unwrap_or(""),
        doc["seed"],
        doc["wall_time_s"].as_f64().unwrap_or(0.0),
        doc["threads"]
    );
    println!(
        "  position spread (max over t of max-min):  x {} m   y {} m   z {} m",
        f(&c["position_envelope_max_m"][0]),
        f(&c["position_envelope_max_m"][1]),
        f(&c["position_envelope_max_m"][2])
    );
    println!(
        "  attitude error spread (max-min):          roll {} deg   pitch {} deg   yaw {} deg",
        f(&c["attitude_error_envelope_max_deg"][0]),
        f(&c["attitude_error_envelope_max_deg"][1]),
        f(&c["attitude_error_envelope_max_deg"][2])
    );
    println!(
        "  thrust command range {}..{} N, spread {} N; lift spread {} N",
        f(&c["thrust_cmd_range_n"][0]),
        f(&c["thrust_cmd_range_n"][1]),
        f(&c["thrust_cmd_envelope_max_n"]),
        f(&c["lift_envelope_n"])
    );
    if let Some(l) = c["lift_t0_mean_n"].as_object() {
        println!(
            "  lift at t = 0: mean {} N, 95% CI [{}, {}] N; closed form {} N",
            f(&l["estimate"]),
            f(&l["ci_lo"]),
            f(&l["ci_hi"]),
            f(&doc["lift_t0_mean_closed_form_n"])
        );
    }
    println!(
        "  convergence: delta_p {} , delta_a {}; within 1% of final from n = {} / {}",
        f(&c["delta_p_final"]),
        f(&c["delta_a_final"]),
        c["converged_within_1pct_at_n"]["delta_p"],
        c["converged_within_1pct_at_n"]["delta_a"]
    );
    println!("  outputs in {} (report.html, stats.csv, convergence.csv, samples.csv, summary.json, fig*.svg)", out.display());
}
