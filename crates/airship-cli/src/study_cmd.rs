//! `airship uq`: the Monte Carlo study, its files, figures and report.

use crate::atomic::OutputSet;
use crate::intervals::Intervals;
use crate::output::Bands;
use crate::plot::Figure;
use crate::shard_io as shard;
use crate::summary::{ControllerHeadline, FailureDoc, IntervalDoc, PairedDifferences, PriorDoc, RequirementDoc, Settled, StudySummary};
use crate::{Cli, Failure, LONG_VERSION, figures, load_scenario, output, report};
use airship_scenario::ValidatedScenario;
use airship_scenario::shard::Manifest;
use airship_scenario::study::QuantileChoice;
use airship_scenario::study::{ControllerResult, RealizationStatus, StatVar, Study, StudyOptions, StudyResult, block_range};
use airship_uq::convergence::{running_rms, settled_at};
use airship_uq::replicate::IntervalMethod;
use airship_uq::{Prior, QuantileMode, RNG_ALGORITHM, SamplerKind};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Command-line overrides of the scenario's `uq` block.
pub struct Overrides {
    pub samples: Option<usize>,
    pub seed: Option<u64>,
    pub threads: usize,
    pub lanes: Option<usize>,
    pub sampler: Option<String>,
    pub samples_from: Option<PathBuf>,
    pub shard: Option<String>,
    pub resume: bool,
    pub stop_after: Option<usize>,
    pub inject_faults: Vec<usize>,
    pub checkpoint_every_s: f64,
    pub quantiles: Option<QuantileChoice>,
    pub force: bool,
    pub strict: bool,
}

/// What makes two studies the same study, as their `summary.json` records it.
#[derive(Debug, PartialEq)]
struct StudyIdentity {
    scenario_sha256: String,
    seed: u64,
    sampler: String,
    n: u64,
}

impl StudyIdentity {
    fn describe(&self) -> String {
        format!(
            "scenario {}..., seed {}, sampler {}, {} realizations",
            &self.scenario_sha256[..self.scenario_sha256.len().min(12)],
            self.seed,
            self.sampler,
            self.n
        )
    }
}

/// Refuses to write over the outputs of a different study in `out` (unless `force`); the same
/// study's outputs (a rerun) may be replaced. A directory with no `summary.json` is free.
fn check_not_another_study(out: &Path, this: &StudyIdentity, force: bool) -> Result<(), Failure> {
    let path = out.join("summary.json");
    let Ok(text) = std::fs::read_to_string(&path) else { return Ok(()) };
    let v: Value = serde_json::from_str(&text).unwrap_or(Value::Null);
    let there = StudyIdentity {
        scenario_sha256: v["scenario_sha256"].as_str().unwrap_or("").to_string(),
        seed: v["seed"].as_u64().unwrap_or(u64::MAX),
        sampler: v["sampler"].as_str().unwrap_or("").to_string(),
        n: v["requested"].as_u64().unwrap_or(u64::MAX),
    };
    if force || there == *this {
        return Ok(());
    }
    let what = if v["seed"].is_null() {
        "the outputs of something else (not a study of this tool)".to_string()
    } else {
        format!("another study's outputs ({})", there.describe())
    };
    Err(Failure::Input(format!(
        "{}: holds {what}; this run is {}. Choose another --out, or pass --force to replace them",
        out.display(),
        this.describe()
    )))
}

/// Largest over time of `f(cell)` for variable `var`.
fn max_over_time(res: &StudyResult, c: &ControllerResult, var: StatVar, f: impl Fn(&ControllerResult, usize, usize) -> f64) -> f64 {
    (0..res.times.len()).map(|t| f(c, t, var.index())).fold(f64::NEG_INFINITY, f64::max)
}

fn envelope(c: &ControllerResult, t: usize, v: usize) -> f64 {
    let m = c.stats.moments(t, v);
    m.max - m.min
}

/// The convergence metrics (eqs. 61-62) over the successful realizations, in index order.
pub fn convergence(c: &ControllerResult) -> (Vec<f64>, Vec<f64>) {
    let ok: Vec<_> = c.summaries.iter().filter(|s| s.ok()).collect();
    (
        running_rms(&ok.iter().map(|s| s.int_position_sq_m2_s).collect::<Vec<_>>()),
        running_rms(&ok.iter().map(|s| s.int_attitude_sq_rad2_s).collect::<Vec<_>>()),
    )
}

/// Each requirement over the flights of one controller: the flown realizations (all but those
/// whose inputs were refused), how many violated it, P(violation) with its 95% interval (by the
/// study's design, [`Intervals`]).
pub fn requirement_docs(scenario: &ValidatedScenario, c: &ControllerResult, intervals: &Intervals) -> Vec<RequirementDoc> {
    let flown: Vec<_> = c.summaries.iter().filter(|s| !matches!(s.status, RealizationStatus::InputsRefused(_))).collect();
    scenario
        .requirements()
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let events: Vec<(usize, bool)> = flown.iter().map(|s| (s.index, !s.requirements.get(k).is_some_and(|v| v.met()))).collect();
            let violations = events.iter().filter(|e| e.1).count();
            let (bound, threshold) = r.bound();
            RequirementDoc {
                name: r.name.clone(),
                metric: r.metric.name(),
                bound,
                threshold,
                stated: !scenario.scenario().requirements.is_empty(),
                flights: flown.len(),
                violations,
                p_violation: intervals.probability(&events),
            }
        })
        .collect()
}

/// Headline figures of one controller.
pub fn headline(res: &StudyResult, c: &ControllerResult, bands: &Bands, scenario: &ValidatedScenario) -> ControllerHeadline {
    let intervals = Intervals::of(res);
    let (dp, da) = convergence(c);
    let deg = 180.0 / std::f64::consts::PI;
    let lm = c.stats.moments(0, StatVar::Lift.index());
    // the lift's per-realization values are not kept (only its folded moments): over a
    // randomized design its interval can only be the as-if-independent one, and says so
    let lift_method = if matches!(res.sampler.as_str(), "lhs" | "sobol") { IntervalMethod::AsIfIndependent } else { IntervalMethod::Clt };
    let lift_ci =
        (lm.count >= 2).then(|| IntervalDoc::by(airship_uq::ci::mean_interval_of(lm.mean(), lm.std(), lm.count, 0.95), lift_method));
    let over =
        |vars: [StatVar; 3], k: f64, f: &dyn Fn(&ControllerResult, usize, usize) -> f64| vars.map(|v| k * max_over_time(res, c, v, f));
    let pos_band = over(StatVar::POSITION, 1.0, &|_, t, v| {
        let (lo, hi) = bands.at(t, v);
        hi - lo
    });
    let pos_env = over(StatVar::POSITION, 1.0, &envelope);
    let att_env = over(StatVar::ATTITUDE_ERROR, deg, &envelope);
    let att_std = over(StatVar::ATTITUDE_ERROR, deg, &|c, t, v| c.stats.moments(t, v).std());
    let torque = over(StatVar::TORQUE_CMD, 1.0, &|c, t, v| {
        let m = c.stats.moments(t, v);
        m.max.abs().max(m.min.abs())
    });
    let tv = StatVar::ThrustCmd.index();
    let thrust_lo = (0..res.times.len()).map(|t| c.stats.moments(t, tv).min).fold(f64::INFINITY, f64::min);
    let thrust_hi = (0..res.times.len()).map(|t| c.stats.moments(t, tv).max).fold(f64::NEG_INFINITY, f64::max);
    let ok: Vec<_> = c.summaries.iter().filter(|s| s.ok()).collect();
    let within: Vec<(usize, bool)> = ok.iter().map(|s| (s.index, s.max_error_last_quarter_m < 0.5)).collect();
    let p_hold = intervals.probability(&within);
    let mean_of = |f: &dyn Fn(&airship_scenario::study::RealizationSummary) -> f64| {
        intervals.mean(&ok.iter().map(|s| (s.index, f(s))).collect::<Vec<_>>())
    };
    ControllerHeadline {
        name: c.name.clone(),
        realizations_ok: ok.len(),
        requirements: requirement_docs(scenario, c, &intervals),
        rms_tracking_error_m: mean_of(&|s| s.rms_tracking_error_m),
        max_error_last_quarter_m: mean_of(&|s| s.max_error_last_quarter_m),
        saturation_fraction_force: mean_of(&|s| s.saturation_fraction[0]),
        saturation_fraction_torque: mean_of(&|s| s.saturation_fraction[1]),
        saturation_fraction_rotor: mean_of(&|s| s.saturation_fraction[2]),
        p_error_last_quarter_below_0_5m: p_hold,
        position_band95_max_m: pos_band,
        position_envelope_max_m: pos_env,
        attitude_error_envelope_max_deg: att_env,
        attitude_error_std_max_deg: att_std,
        thrust_cmd_envelope_max_n: max_over_time(res, c, StatVar::ThrustCmd, envelope),
        thrust_cmd_range_n: [thrust_lo, thrust_hi],
        torque_cmd_max_abs_nm: torque,
        lift_envelope_n: max_over_time(res, c, StatVar::Lift, envelope),
        lift_t0_mean_n: lift_ci,
        delta_p_final: dp.last().copied(),
        delta_a_final: da.last().copied(),
        converged_within_1pct_at_n: Settled { delta_p: settled_at(&dp, 0.01), delta_a: settled_at(&da, 0.01) },
    }
}

/// Closed-form mean of the lift at t = 0 for independent uniform T and P:
/// `V g E[P] E[1/T] / R_air`, `E[1/T] = ln(T2/T1)/(T2 - T1)`; `None` unless both the true
/// temperature and pressure have uniform priors, with no copula and nothing else uncertain that
/// changes the lift (the volume, g); `priors` are `(pointer, truth perturbed, prior)`. (A uniform
/// wind prior is not a pressure: it once was taken for one.)
pub fn lift_mean_closed_form(volume_m3: f64, g: f64, priors: &[(&str, bool, &Prior)], correlated: bool) -> Option<f64> {
    let (mut t, mut p) = (None, None);
    if correlated {
        return None;
    }
    for &(pointer, truth, pr) in priors {
        match (pointer, truth, pr) {
            ("/atmosphere/temperature_k", true, &Prior::Uniform { lo, hi }) => t = Some((hi / lo).ln() / (hi - lo)),
            ("/atmosphere/pressure_pa", true, &Prior::Uniform { lo, hi }) => p = Some(0.5 * (lo + hi)),
            ("/atmosphere/temperature_k" | "/atmosphere/pressure_pa" | "/plant/volume_m3" | "/plant/gravity_m_s2", true, _) => return None,
            _ => {}
        }
    }
    Some(volume_m3 * g * p? * t? / airship_plant::R_AIR_J_KG_K)
}

/// The closed form of [`lift_mean_closed_form`] for a scenario's priors.
fn lift_closed_form_of(scenario: &airship_scenario::ValidatedScenario) -> Option<f64> {
    let priors = scenario.priors();
    let list: Vec<(&str, bool, &Prior)> = priors.iter().map(|(i, p)| (i.pointer.as_str(), i.perturbs.truth(), p)).collect();
    lift_mean_closed_form(scenario.plant.volume_m3, scenario.plant.gravity_m_s2, &list, priors.joint.copula.is_some())
}

/// Paired differences (controller j minus the primary) of per-realization metrics, on the realizations ok for both.
pub fn paired(res: &StudyResult) -> Vec<PairedDifferences> {
    let intervals = Intervals::of(res);
    let base = &res.controllers[0];
    res.controllers[1..]
        .iter()
        .map(|c| {
            let metric = |f: &dyn Fn(&airship_scenario::study::RealizationSummary) -> f64| {
                let d: Vec<(usize, f64)> = base
                    .summaries
                    .iter()
                    .zip(&c.summaries)
                    .filter(|(a, b)| a.ok() && b.ok())
                    .map(|(a, b)| (a.index, f(b) - f(a)))
                    .collect();
                intervals.mean(&d)
            };
            PairedDifferences {
                controller: c.name.clone(),
                minus: base.name.clone(),
                rms_tracking_error_m: metric(&|s| s.rms_tracking_error_m),
                max_tracking_error_m: metric(&|s| s.max_tracking_error_m),
                max_inclination_deg: metric(&|s| s.max_inclination_deg),
                max_thrust_cmd_n: metric(&|s| s.max_thrust_cmd_n),
                max_error_last_quarter_m: metric(&|s| s.max_error_last_quarter_m),
            }
        })
        .collect()
}

/// Stages one controller's files under `prefix` (empty for the primary, `name/` for the others).
fn write_controller(
    set: &mut OutputSet,
    prefix: &str,
    scenario: &ValidatedScenario,
    res: &StudyResult,
    c: &ControllerResult,
    bands: &Bands,
) -> Result<Vec<Figure>, Failure> {
    let (dp, da) = convergence(c);
    let intervals = Intervals::of(res);
    let columns = extra_columns(scenario);
    // the table (itself written in parallel blocks) beside the figures and the small files
    let (stats, (figs, conv, samples)) = rayon::join(
        || output::stats_csv(&res.times, c, bands),
        || {
            let mut figs = figures::study_figures(&res.times, c, bands, &dp, &da);
            if let (Ok(f), true) = (figs.as_mut(), columns.requirements) {
                match figures::requirement_figures(c, scenario.requirements(), &requirement_docs(scenario, c, &intervals), &intervals) {
                    Ok(r) => f.extend(r),
                    Err(e) => figs = Err(e),
                }
            }
            (figs, output::convergence_csv(&dp, &da), output::samples_csv(c, &columns))
        },
    );
    set.add_pieces(&format!("{prefix}stats.csv"), stats.into_parts())?;
    set.add(&format!("{prefix}convergence.csv"), conv.as_bytes())?;
    set.add(&format!("{prefix}samples.csv"), samples.as_bytes())?;
    let figs = figs?;
    for f in &figs {
        set.add(&format!("{prefix}{}", f.file), f.svg.as_bytes())?;
    }
    Ok(figs)
}

/// The columns `samples.csv` adds for a scenario: one per `uq.uncertain` input (its name), and,
/// for the requirements the scenario states (the default ones are judged in summary.json only,
/// so that the paper's files keep their columns), each requirement's metric and margin.
fn extra_columns(scenario: &ValidatedScenario) -> output::ExtraColumns {
    let inputs = scenario.priors().inputs.iter().filter(|i| i.field.starts_with("uq.uncertain")).map(|i| i.name.clone()).collect();
    let stated = !scenario.scenario().requirements.is_empty();
    let requirements =
        if stated { scenario.requirements().iter().map(|r| (r.value_column(), r.margin_column())).collect() } else { Vec::new() };
    output::ExtraColumns { inputs, requirement_names: requirements, requirements: stated }
}

/// Parses `I/N` (either part may be `env`: the index from `SLURM_ARRAY_TASK_ID` (minus
/// `SLURM_ARRAY_TASK_MIN`), `JOB_COMPLETION_INDEX` or `AWS_BATCH_JOB_ARRAY_INDEX`; the count
/// from `SLURM_ARRAY_TASK_COUNT`).
pub fn parse_shard(spec: &str, env: impl Fn(&str) -> Option<String>) -> Result<(usize, usize), String> {
    let bad = |m: &str| format!("--shard {spec}: {m} (expected I/N with 0 <= I < N, e.g. 3/8, env/8 or env/env)");
    let (i, n) = spec.split_once('/').ok_or_else(|| bad("no '/'"))?;
    let num = |name: &str, v: String| v.trim().parse::<usize>().map_err(|_| bad(&format!("{name} = '{v}' is not a non-negative integer")));
    let count = if n == "env" {
        num("SLURM_ARRAY_TASK_COUNT", env("SLURM_ARRAY_TASK_COUNT").ok_or_else(|| bad("N = env but SLURM_ARRAY_TASK_COUNT is not set"))?)?
    } else {
        num("N", n.to_string())?
    };
    let index = if i == "env" {
        if let Some(v) = env("SLURM_ARRAY_TASK_ID") {
            let min = env("SLURM_ARRAY_TASK_MIN").map(|m| num("SLURM_ARRAY_TASK_MIN", m)).transpose()?.unwrap_or(0);
            num("SLURM_ARRAY_TASK_ID", v)?.checked_sub(min).ok_or_else(|| bad("SLURM_ARRAY_TASK_ID < SLURM_ARRAY_TASK_MIN"))?
        } else if let Some(v) = env("JOB_COMPLETION_INDEX") {
            num("JOB_COMPLETION_INDEX", v)?
        } else if let Some(v) = env("AWS_BATCH_JOB_ARRAY_INDEX") {
            num("AWS_BATCH_JOB_ARRAY_INDEX", v)?
        } else {
            return Err(bad("I = env but none of SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX, AWS_BATCH_JOB_ARRAY_INDEX is set"));
        }
    } else {
        num("I", i.to_string())?
    };
    if count == 0 || index >= count {
        return Err(bad(&format!("index {index} of {count}")));
    }
    Ok((index, count))
}

fn quantile_label(m: QuantileMode) -> String {
    match m {
        QuantileMode::Exact => "exact (numpy linear interpolation)".to_string(),
        QuantileMode::Sketch { k, horizon } => {
            let s = airship_uq::sketch::Schedule::new(k, horizon);
            format!(
                "index-aligned sketch, k = {}, {} levels (rank error at most {:.2}% of n at 99%)",
                s.k(),
                s.levels(),
                100.0 * s.rank_error(horizon)
            )
        }
    }
}

/// Draws of a `--samples-from` file outside the support of the scenario's priors: one message each.
fn outside_support(rows: &[airship_scenario::study::SampleRow], priors: &airship_scenario::Priors) -> Vec<String> {
    let generic: Vec<&str> = priors.inputs.iter().filter(|i| i.field.starts_with("uq.uncertain")).map(|i| i.pointer.as_str()).collect();
    let mut found = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        for (input, prior) in priors.iter() {
            let x = match input.pointer.as_str() {
                p if input.field.starts_with("uq.uncertain") => row.values[generic.iter().position(|g| *g == p).unwrap_or(0)],
                "/atmosphere/temperature_k" => row.temperature_k,
                "/atmosphere/pressure_pa" => row.pressure_pa,
                "/wind/mean_speed_m_s" => match row.wind {
                    Some((s, _)) => s,
                    None => continue,
                },
                "/wind/direction_deg" => match row.wind {
                    Some((_, d)) => d,
                    None => continue,
                },
                _ => continue,
            };
            let (lo, hi) = prior.support();
            if !(lo..=hi).contains(&x) {
                found.push(format!("row {} (realization {i}): {input} = {x} is outside the prior's support [{lo}, {hi}]", i + 2));
            }
        }
    }
    found
}

pub fn uq(cli: &Cli, arg: &str, out: &Path, o: Overrides) -> Result<(), Failure> {
    let (scenario, file) = load_scenario(arg)?;
    if o.samples_from.is_some() {
        for (flag, given) in [("--samples", o.samples.is_some()), ("--sampler", o.sampler.is_some())] {
            if given {
                return Err(Failure::Input(format!(
                    "{flag} cannot be used with --samples-from: the file's rows are the realizations (their number and design)"
                )));
            }
        }
    }
    if !(o.checkpoint_every_s.is_finite() && o.checkpoint_every_s >= 0.0) {
        return Err(Failure::Input(format!(
            "--checkpoint-every {}: out of range: a number of seconds >= 0 (0: only on a signal)",
            o.checkpoint_every_s
        )));
    }
    let samples_from = match &o.samples_from {
        Some(p) => {
            let names: Vec<String> =
                scenario.priors().inputs.iter().filter(|i| i.field.starts_with("uq.uncertain")).map(|i| i.name.clone()).collect();
            Some(output::read_samples_from(p, &names).map_err(Failure::Input)?)
        }
        None => None,
    };
    let mut warnings = Vec::new();
    if let (Some(rows), Some(p)) = (&samples_from, &o.samples_from) {
        for w in outside_support(rows, scenario.priors()) {
            warnings.push(format!("{}: {w}", p.display()));
        }
    }
    let samples_from_sha = samples_from.as_ref().map(|l| crate::atomic::sha256_hex(format!("{l:?}").as_bytes()));
    let sampler = o.sampler.as_deref().map(|s| match s {
        "lhs" => SamplerKind::Lhs,
        "sobol" => SamplerKind::Sobol,
        _ => SamplerKind::Mc,
    });
    let opts = StudyOptions {
        samples: o.samples,
        seed: o.seed,
        sampler,
        threads: o.threads,
        lanes: o.lanes,
        samples_from,
        inject_faults: o.inject_faults.clone(),
        quantiles: o.quantiles,
    };
    let study = Study::new(&scenario, &opts)?;
    let n = study.len();
    let reps = study.replicates();
    if study.sampler() == "sobol" && !(n.is_multiple_of(reps) && (n / reps).is_power_of_two()) {
        // the nearest sizes whose every replicate is a power of two
        let per = (n / reps).max(1);
        let (lo, hi) = if per.is_power_of_two() {
            (per * reps, 2 * per * reps)
        } else {
            (per.next_power_of_two() / 2 * reps, per.next_power_of_two() * reps)
        };
        let why = format!(
            "--sampler sobol with {n} realizations in {reps} replicate(s): Sobol' points are balanced only in powers of two per replicate (use {} or {})",
            lo.max(reps),
            hi
        );
        if o.strict {
            return Err(Failure::Input(format!("{why}; refused by --strict")));
        }
        warnings.push(why);
    }
    let shard = o.shard.as_deref().map(|s| parse_shard(s, |k| std::env::var(k).ok())).transpose().map_err(Failure::Input)?;
    let range = shard.map_or(0..n, |(i, k)| block_range(i, k, n));
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    if study.threads() > cores {
        warnings.push(format!("--threads {}: more threads than this machine's {cores} cores; the extra ones only wait", study.threads()));
    }
    if !cli.quiet {
        for w in &warnings {
            errln!("warning: {w}");
        }
    }
    let manifest = Manifest {
        version: LONG_VERSION.to_string(),
        scenario: serde_json::to_value(scenario.scenario()).map_err(|e| Failure::Run(e.to_string()))?,
        scenario_sha256: scenario.hash(),
        seed: study.seed(),
        sampler: study.sampler().to_string(),
        rng: RNG_ALGORITHM.to_string(),
        samples_from_sha256: samples_from_sha,
        n_total: n,
        quantile_mode: quantile_label(study.quantile_mode()),
        controllers: study.controller_names(),
    };
    if shard.is_none() {
        let this =
            StudyIdentity { scenario_sha256: scenario.hash(), seed: study.seed(), sampler: study.sampler().to_string(), n: n as u64 };
        check_not_another_study(out, &this, o.force)?;
    }
    let _out_dir = crate::atomic::ensure_out_dir(out)?;
    let ckpt = out.join(match shard {
        Some((i, k)) => format!("checkpoint-{i}-of-{k}.shard"),
        None => "checkpoint.shard".into(),
    });
    let mut prior: Option<airship_scenario::shard::Shard> = None;
    if o.resume && ckpt.exists() {
        let c = shard::read(&ckpt).map_err(Failure::Input)?;
        let diff = manifest.differences(&c.manifest);
        if !diff.is_empty() {
            return Err(Failure::Input(format!("{}: the checkpoint is of a different study: {}", ckpt.display(), diff.join("; "))));
        }
        if c.result.start != range.start || c.result.start + c.result.completed > range.end {
            return Err(Failure::Input(format!(
                "{}: the checkpoint holds realizations {}..{}, this run covers {}..{}",
                ckpt.display(),
                c.result.start,
                c.result.start + c.result.completed,
                range.start,
                range.end
            )));
        }
        prior = Some(c);
    }
    let (done_before, wall_before) = prior.as_ref().map_or((0, 0.0), |p| (p.result.completed, p.wall_time_s));
    let todo = range.start + done_before..range.end;
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        // SIGINT, SIGTERM (Slurm, Kubernetes, systemd) and SIGHUP
        let flag = interrupted.clone();
        let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst));
    }
    let done = std::sync::atomic::AtomicUsize::new(done_before);
    let bar = crate::progress::Progress::new(range.len() as u64, done_before as u64, cli.quiet || cli.json);
    let start = Instant::now();
    // periodic checkpoints: the result so far (with the checkpoint's realizations before it) is
    // written every `checkpoint_every_s` of wall time, so a killed run loses at most that much
    // (an interval too long to represent is never reached: no periodic checkpoint)
    let every = std::time::Duration::try_from_secs_f64(o.checkpoint_every_s).ok().filter(|d| !d.is_zero());
    let mut last_ckpt = Instant::now();
    let mut ckpt_error: Option<String> = None;
    let res = study.run_with_checkpoints(
        Some(todo),
        |k, _| {
            done.store(done_before + k, std::sync::atomic::Ordering::SeqCst);
            bar.set((done_before + k) as u64);
        },
        || {
            interrupted.load(std::sync::atomic::Ordering::SeqCst)
                || o.stop_after.is_some_and(|k| done.load(std::sync::atomic::Ordering::SeqCst) >= k)
        },
        |partial| {
            let Some(every) = every else { return };
            if last_ckpt.elapsed() < every || partial.completed == partial.requested || ckpt_error.is_some() {
                return;
            }
            let wall = wall_before + start.elapsed().as_secs_f64();
            let written = match &prior {
                Some(p) => {
                    let mut whole = p.result.clone();
                    whole.append(partial.clone()).and_then(|()| shard::write(&ckpt, &manifest, &whole, wall))
                }
                None => shard::write(&ckpt, &manifest, partial, wall),
            };
            if let Err(e) = written {
                ckpt_error = Some(e);
            }
            last_ckpt = Instant::now();
        },
    );
    bar.finish();
    if let Some(e) = ckpt_error {
        errln!("warning: periodic checkpoint failed: {e}");
    }
    let wall = wall_before + start.elapsed().as_secs_f64();
    let res = match prior {
        Some(mut p) => {
            p.result.append(res).map_err(Failure::Run)?;
            p.result
        }
        None => res,
    };
    if res.completed < range.len() {
        shard::write(&ckpt, &manifest, &res, wall).map_err(Failure::Run)?;
        return Err(Failure::Interrupted(format!(
            "interrupted after {} of {} realizations; progress saved in {}; run the same command with --resume to continue",
            res.completed,
            range.len(),
            ckpt.display()
        )));
    }
    // a shard whose realizations all failed is still a part of the study: the merge judges the whole
    report_failures(cli, &res, shard.is_none())?;
    let meta = RunMeta {
        file,
        wall_time_s: wall,
        threads: study.threads().to_string(),
        workers: study.threads(),
        quantiles: quantile_label(study.quantile_mode()),
        warnings,
    };
    if let Some((i, k)) = shard {
        let path = out.join(format!("shard-{i}-of-{k}.shard"));
        shard::write(&path, &manifest, &res, wall).map_err(Failure::Run)?;
        if ckpt.exists() {
            let _ = std::fs::remove_file(&ckpt);
        }
        if !cli.quiet {
            outln!("shard {i}/{k}: realizations {}..{} of {n} in {wall:.2} s -> {}", range.start, range.end, path.display());
        }
        return Ok(());
    }
    write_outputs(cli, out, &scenario, &res, &meta)?;
    if ckpt.exists() {
        let _ = std::fs::remove_file(&ckpt);
    }
    Ok(())
}

/// Says on stderr how many realizations failed (and why, for the first few); an error when none
/// of a controller's realizations completed (its statistics would be empty).
fn report_failures(cli: &Cli, res: &StudyResult, fail_if_none_completed: bool) -> Result<(), Failure> {
    for c in &res.controllers {
        let failed: Vec<_> = c.summaries.iter().filter(|s| !s.ok()).collect();
        if failed.is_empty() {
            continue;
        }
        let examples: Vec<String> = failed.iter().take(3).map(|s| format!("realization {}: {}", s.index, s.status)).collect();
        // samples.csv lists the rest, unless nothing is written
        let none_completed = fail_if_none_completed && failed.len() == c.summaries.len();
        let more = match failed.len() {
            0..=3 => String::new(),
            k if none_completed => format!("; and {} more", k - 3),
            k => format!("; and {} more (see samples.csv)", k - 3),
        };
        let msg = format!("{}: {} of {} realizations failed ({}{more})", c.name, failed.len(), c.summaries.len(), examples.join("; "));
        if none_completed {
            return Err(Failure::Run(format!("no realization completed: {msg}; nothing written")));
        }
        if !cli.quiet {
            errln!("warning: {msg}");
        }
    }
    Ok(())
}

/// How a result was obtained, for summary.json and the report.
pub struct RunMeta {
    pub file: String,
    pub wall_time_s: f64,
    pub threads: String,
    /// Worker threads for the outputs' own parallel work (the quantile tables).
    pub workers: usize,
    pub quantiles: String,
    /// Warnings given on stderr, kept in summary.json.
    pub warnings: Vec<String>,
}

/// Writes every output of a study (a single run or merged shards) and prints the headline.
pub fn write_outputs(
    cli: &Cli,
    out: &Path,
    scenario: &airship_scenario::ValidatedScenario,
    res: &StudyResult,
    meta: &RunMeta,
) -> Result<(), Failure> {
    let mut set = OutputSet::new(out)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(meta.workers.max(1)).build().map_err(|e| Failure::Run(e.to_string()))?;
    let bands: Vec<Bands> = pool.install(|| res.controllers.iter().map(Bands::of).collect());
    let mut figs = pool.install(|| write_controller(&mut set, "", scenario, res, &res.controllers[0], &bands[0]))?;
    for (c, b) in res.controllers[1..].iter().zip(&bands[1..]) {
        pool.install(|| write_controller(&mut set, &format!("{}/", c.name), scenario, res, c, b))?;
    }
    if res.controllers.len() > 1 {
        let overlays = figures::compare_figures(&res.times, &res.controllers, &bands)?;
        for f in &overlays {
            set.add(&f.file, f.svg.as_bytes())?;
        }
        figs.extend(overlays);
    }
    let priors = scenario.priors();
    let closed = lift_closed_form_of(scenario).filter(|_| res.sampler != "file");
    let failures: Vec<FailureDoc> = res
        .controllers
        .iter()
        .flat_map(|c| {
            c.summaries.iter().filter(|s| !s.ok()).map(move |s| FailureDoc {
                controller: c.name.clone(),
                realization: s.index,
                status: s.status.clone(),
            })
        })
        .collect();
    let doc = StudySummary {
        scenario: scenario.name.clone(),
        scenario_file: meta.file.clone(),
        scenario_sha256: scenario.hash(),
        version: LONG_VERSION,
        seed: res.seed,
        sampler: res.sampler.clone(),
        rng: RNG_ALGORITHM,
        priors: priors
            .iter()
            .map(|(n, p)| PriorDoc { input: n.name.clone(), pointer: n.pointer.clone(), perturbs: n.perturbs, prior: p.describe() })
            .collect(),
        correlation: scenario.uq.as_ref().and_then(|u| u.correlation.clone()),
        requested: res.n_total,
        completed: res.completed,
        failed: failures.len(),
        failures,
        threads: meta.threads.clone(),
        quantiles: meta.quantiles.clone(),
        intervals: Intervals::of(res).note(),
        replicates: res.replicates,
        warnings: meta.warnings.clone(),
        wall_time_s: meta.wall_time_s,
        lift_t0_mean_closed_form_n: closed,
        controllers: res.controllers.iter().zip(&bands).map(|(c, b)| headline(res, c, b, scenario)).collect(),
        paired_differences: paired(res),
    };
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    set.add("summary.json", text.as_bytes())?;
    set.add("report.html", report::study_report(scenario, &doc, &figs).as_bytes())?;
    set.commit()?;
    if cli.json {
        out!("{text}");
    } else if !cli.quiet {
        print_headline(&doc, out);
    }
    Ok(())
}

/// `airship merge`: checks that the shards come from one study and tile `[0, n)` exactly
/// once, then writes the outputs of a single run.
/// The shard files named by `args`: files as given, directories by their `shard-*.shard` files.
fn shard_files(args: &[PathBuf]) -> Result<Vec<PathBuf>, Failure> {
    let mut files = Vec::new();
    for a in args {
        if a.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(a)
                .map_err(|e| Failure::Input(format!("{}: cannot read: {e}", a.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file()
                        && p.extension().is_some_and(|x| x == "shard")
                        && p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("shard-"))
                })
                .collect();
            if found.is_empty() {
                return Err(Failure::Input(format!("{}: a directory with no shard-*.shard file", a.display())));
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(a.clone());
        }
    }
    Ok(files)
}

pub fn merge(cli: &Cli, args: &[PathBuf], out: &Path, force: bool) -> Result<(), Failure> {
    let paths = &shard_files(args)?;
    let mut shards = Vec::new();
    for p in paths {
        shards.push((p.display().to_string(), shard::read(p).map_err(Failure::Input)?));
    }
    let (res, first, wall) = airship_scenario::shard::merge(shards).map_err(Failure::Input)?;
    report_failures(cli, &res, true)?;
    let scenario = first.scenario().map_err(Failure::Input)?;
    let this = StudyIdentity { scenario_sha256: scenario.hash(), seed: res.seed, sampler: res.sampler.clone(), n: res.n_total as u64 };
    check_not_another_study(out, &this, force)?;
    // a --out made here goes again if the outputs then fail to be written
    let _out_dir = crate::atomic::ensure_out_dir(out)?;
    let meta = RunMeta {
        file: format!("merged from {} shards", paths.len()),
        wall_time_s: wall,
        threads: "sharded".into(),
        workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
        quantiles: first.quantile_mode.clone(),
        warnings: Vec::new(),
    };
    write_outputs(cli, out, &scenario, &res, &meta)
}

fn print_headline(doc: &StudySummary, out: &Path) {
    let f = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.4}"));
    let n = |v: Option<usize>| v.map_or("null".into(), |x| x.to_string());
    outln!(
        "{} — {} realizations ({} failed), sampler {}, seed {}, {:.2} s on {} threads",
        doc.scenario,
        doc.completed,
        doc.failed,
        doc.sampler,
        doc.seed,
        doc.wall_time_s,
        doc.threads
    );
    if matches!(doc.sampler.as_str(), "lhs" | "sobol") {
        outln!(
            "  95% intervals: {}",
            if doc.replicates >= 2 {
                format!(
                    "Student-t over the design's {} independent replicates (a probability whose replicates all agree: Clopper-Pearson)",
                    doc.replicates
                )
            } else {
                "one design (uq.replicates = 1): computed as if independent, NOT error estimates".into()
            }
        );
    }
    for c in &doc.controllers {
        if doc.controllers.len() > 1 {
            outln!("controller {} ({} realizations ok):", c.name, c.realizations_ok);
        }
        let [x, y, z] = c.position_envelope_max_m.map(Some);
        outln!("  position spread (max over t of max-min):  x {} m   y {} m   z {} m", f(x), f(y), f(z));
        let [r, p, w] = c.attitude_error_envelope_max_deg.map(Some);
        outln!("  attitude error spread (max-min):          roll {} deg   pitch {} deg   yaw {} deg", f(r), f(p), f(w));
        outln!(
            "  thrust command range {}..{} N, spread {} N; lift spread {} N",
            f(Some(c.thrust_cmd_range_n[0])),
            f(Some(c.thrust_cmd_range_n[1])),
            f(Some(c.thrust_cmd_envelope_max_n)),
            f(Some(c.lift_envelope_n))
        );
        let p = &c.p_error_last_quarter_below_0_5m;
        // a mean is given with its interval, and so from two realizations (or replicates) on
        let rms = c
            .rms_tracking_error_m
            .map_or("- (too few realizations for a mean with an interval)".into(), |i| format!("{} m", f(Some(i.estimate))));
        outln!(
            "  RMS tracking error {rms}; P(last-quarter error < 0.5 m) {} [{}, {}]",
            f(Some(p.estimate)),
            f(Some(p.ci_lo)),
            f(Some(p.ci_hi))
        );
        for r in &c.requirements {
            let p = &r.p_violation;
            outln!(
                "  requirement {}{}: {} {} {}: violated in {} of {} flights, P(violation) {} [{}, {}]",
                r.name,
                if r.stated { "" } else { " (default)" },
                r.metric,
                r.bound,
                crate::output::readable(r.threshold),
                r.violations,
                r.flights,
                f(Some(p.estimate)),
                f(Some(p.ci_lo)),
                f(Some(p.ci_hi))
            );
        }
        if let Some(l) = &c.lift_t0_mean_n {
            outln!(
                "  lift at t = 0: mean {} N, 95% CI [{}, {}] N{}; {}",
                f(Some(l.estimate)),
                f(Some(l.ci_lo)),
                f(Some(l.ci_hi)),
                if l.method == Some(IntervalMethod::AsIfIndependent) { " (as if independent: not an error estimate)" } else { "" },
                doc.lift_closed_form_words()
            );
        }
        outln!(
            "  convergence: delta_p {} m s^0.5, delta_a {} rad s^0.5; within 1% of final from n = {} / {}",
            f(c.delta_p_final),
            f(c.delta_a_final),
            n(c.converged_within_1pct_at_n.delta_p),
            n(c.converged_within_1pct_at_n.delta_a)
        );
    }
    for d in &doc.paired_differences {
        let k = d.rms_tracking_error_m;
        outln!(
            "  paired: RMS tracking error of {} minus {}: {} m [{}, {}]",
            d.controller,
            d.minus,
            f(k.map(|i| i.estimate)),
            f(k.map(|i| i.ci_lo)),
            f(k.map(|i| i.ci_hi))
        );
    }
    outln!("  outputs in {} (report.html, stats.csv, convergence.csv, samples.csv, summary.json, fig*.svg)", out.display());
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form against a midpoint quadrature of `E[1/T]`, and only for the inputs it is
    /// for: a uniform wind-speed prior beside a uniform temperature is not a pressure (it was
    /// taken for one, which put a wind speed of a few m/s where 1e5 Pa belonged).
    #[test]
    fn lift_closed_form_only_for_temperature_and_pressure() {
        let (t, p) = (Prior::Uniform { lo: 278.0, hi: 308.0 }, Prior::Uniform { lo: 95_000.0, hi: 105_000.0 });
        let (v, g) = (12.0, 9.81);
        let m = 100_000;
        let inv_t: f64 = (0..m).map(|k| 1.0 / (278.0 + 30.0 * (k as f64 + 0.5) / m as f64)).sum::<f64>() / m as f64;
        let expect = v * g * 100_000.0 * inv_t / airship_plant::R_AIR_J_KG_K;
        const T: &str = "/atmosphere/temperature_k";
        const P: &str = "/atmosphere/pressure_pa";
        let got = lift_mean_closed_form(v, g, &[(T, true, &t), (P, true, &p)], false).unwrap();
        assert!(((got - expect) / expect).abs() < 1e-9, "{got} vs {expect}");
        let wind = Prior::Uniform { lo: 0.0, hi: 5.0 };
        assert_eq!(lift_mean_closed_form(v, g, &[(T, true, &t), ("/wind/mean_speed_m_s", true, &wind)], false), None);
        let with_wind = lift_mean_closed_form(v, g, &[(T, true, &t), (P, true, &p), ("/wind/mean_speed_m_s", true, &wind)], false);
        // an uncertain volume, a copula, or a belief-only temperature: no closed form
        assert_eq!(lift_mean_closed_form(v, g, &[(T, true, &t), (P, true, &p), ("/plant/volume_m3", true, &wind)], false), None);
        assert_eq!(lift_mean_closed_form(v, g, &[(T, true, &t), (P, true, &p)], true), None);
        assert_eq!(lift_mean_closed_form(v, g, &[(T, false, &t), (P, true, &p)], false), None);
        assert_eq!(with_wind, Some(got));
    }
}
