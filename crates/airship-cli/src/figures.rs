//! The figures of a run and of a study, like the papers' Figs. 6-9 and 10-15.

use crate::output::Bands;
use crate::plot::{Band, Figure, GREY, PALETTE, Panel, Series, figure};
use airship_math::euler123_from_attitude;
use airship_scenario::study::{ControllerResult, StatVar};
use airship_sim::Sample;
use anyhow::Result;

/// The palette's colour `k` (cycling).
pub fn line_color(k: usize) -> plotters::style::RGBColor {
    PALETTE[k % PALETTE.len()]
}

fn line(label: &str, xy: Vec<(f64, f64)>, color: usize, dashed: bool) -> Series {
    Series { label: label.into(), xy, color: if dashed { GREY } else { PALETTE[color] }, dashed }
}

/// A figure to draw: its panels are gathered and drawn by one call.
type FigureJob<'a> = Box<dyn Fn() -> Result<Option<Figure>> + Send + Sync + 'a>;

/// `(file name, SVG)` of the figures of one flight, drawn side by side (on the caller's rayon
/// pool), in a fixed order.
pub fn flight_figures(samples: &[Sample], torque_max_nm: Option<[f64; 3]>, faults: &airship_plant::RotorFaults) -> Result<Vec<Figure>> {
    use rayon::prelude::*;
    let t: Vec<f64> = samples.iter().map(|s| s.t_s).collect();
    let t = &t;
    let col = move |f: &dyn Fn(&Sample) -> f64| t.iter().copied().zip(samples.iter().map(f)).collect::<Vec<_>>();
    let closed = samples.first().is_some_and(|s| s.control.is_some());
    let axes = ["x", "y", "z"];
    let position: FigureJob = Box::new(move || {
        let pos: Vec<Panel> = (0..3)
            .map(|i| {
                let mut series = vec![line(&format!("r{} ({})", i + 1, axes[i]), col(&|s| s.position_g[i]), i, false)];
                if closed {
                    series.push(line("command", col(&|s| s.reference_g.map_or(f64::NAN, |r| r[i])), 0, true));
                }
                Panel { y_label: format!("position {} [m]", axes[i]), series, ..Default::default() }
            })
            .collect();
        Ok(Some(fig(
            "fig06_position.svg",
            "Position of the centre of buoyancy in the ground frame (z up), with the reference it is commanded to follow.",
            figure("Position (Santos–Cunha Fig. 6)", "time [s]", &pos)?,
        )))
    });
    let attitude: FigureJob = Box::new(move || {
        let names = ["roll φ", "pitch θ", "yaw ψ"];
        // the commanded attitude's Euler angles, deg, extracted once per sample for the three panels
        let commanded: Vec<[f64; 3]> = if closed {
            samples
                .iter()
                .map(|s| {
                    s.control.map_or([f64::NAN; 3], |c| euler123_from_attitude(&c.attitude_command).as_vector().map(f64::to_degrees).into())
                })
                .collect()
        } else {
            Vec::new()
        };
        let att: Vec<Panel> = (0..3)
            .map(|i| {
                let mut series = vec![line(names[i], col(&|s| s.attitude.as_vector()[i].to_degrees()), i, false)];
                if closed {
                    series.push(line("command", t.iter().zip(&commanded).map(|(&t, a)| (t, a[i])).collect(), 0, true));
                }
                Panel { y_label: format!("{} angle [deg]", names[i]), series, ..Default::default() }
            })
            .collect();
        Ok(Some(fig(
            "fig07_attitude.svg",
            "Euler 1-2-3 attitude angles and the attitude the position controller commands.",
            figure("Attitude, Euler 1-2-3 (Santos–Cunha Fig. 7)", "time [s]", &att)?,
        )))
    });
    let mut jobs = vec![position, attitude];
    if closed {
        jobs.push(Box::new(move || {
            let thrust = Panel {
                y_label: "thrust command [N]".into(),
                series: vec![line("F̄ᶜ", col(&|s| s.control.map_or(f64::NAN, |c| c.thrust_n)), 0, false)],
                ..Default::default()
            };
            Ok(Some(fig(
                "fig08_thrust.svg",
                "Magnitude of the force the controller commands from the rotors.",
                figure("Force magnitude command (Santos–Cunha Fig. 8)", "time [s]", &[thrust])?,
            )))
        }));
        jobs.push(Box::new(move || {
            let torque: Vec<Panel> = (0..3)
                .map(|i| {
                    let mut series =
                        vec![line(&format!("T̄ᶜ{}", i + 1), col(&|s| s.control.map_or(f64::NAN, |c| c.torque_b_nm[i])), i, false)];
                    if let Some(tm) = torque_max_nm {
                        series.push(line("±Tmax", t.iter().map(|&x| (x, tm[i])).collect(), 0, true));
                        series.push(line("", t.iter().map(|&x| (x, -tm[i])).collect(), 0, true));
                    }
                    let mut p = Panel { y_label: format!("torque about body {} [N m]", axes[i]), series, ..Default::default() };
                    // bounds far outside the signal flatten it: show the signal, note the bound in the legend
                    if let Some(tm) = torque_max_nm {
                        let peak = samples.iter().filter_map(|s| s.control).map(|c| c.torque_b_nm[i].abs()).fold(0.0, f64::max);
                        if tm[i] > 5.0 * peak {
                            p.series.truncate(1);
                            p.series[0].label = format!("T̄ᶜ{} (bound ±{} N m)", i + 1, tm[i]);
                        }
                    }
                    p
                })
                .collect();
            Ok(Some(fig(
                "fig09_torque.svg",
                "Body-frame torque the controller commands, with its saturation bounds where they are near the signal.",
                figure("Torque command (Santos–Cunha Fig. 9)", "time [s]", &torque)?,
            )))
        }));
    } else {
        jobs.push(Box::new(move || {
            let rot = Panel {
                y_label: "rotor speed [rad/s]".into(),
                series: (0..6).map(|i| line(&format!("ω{}", i + 1), col(&|s| s.rotor_speeds_rad_s[i]), i, false)).collect(),
                ..Default::default()
            };
            Ok(Some(fig("fig_rotors.svg", "Speeds of the six rotors (open loop).", figure("Rotor speeds", "time [s]", &[rot])?)))
        }));
    }
    jobs.push(Box::new(move || fault_figure(samples, faults)));
    let drawn: Vec<Option<Figure>> = jobs.par_iter().with_max_len(1).map(|job| job()).collect::<Result<_>>()?;
    Ok(drawn.into_iter().flatten().collect())
}

/// With sensors: the estimation error of position and velocity per axis with the Kalman
/// filter's 3-sigma bound, and of attitude (`fig_estimation_error.svg`).
pub fn estimation_figure(records: &[airship_sim::sensing::EstimateRecord]) -> Result<Option<Figure>> {
    if records.is_empty() {
        return Ok(None);
    }
    let axes = ["x", "y", "z"];
    let col = |f: &dyn Fn(&airship_sim::sensing::EstimateRecord) -> f64| records.iter().map(|r| (r.t_s, f(r))).collect::<Vec<_>>();
    let mut panels = Vec::new();
    for i in 0..3 {
        panels.push(Panel {
            y_label: format!("position {} error [m]", axes[i]),
            series: vec![
                line("estimate − truth", col(&|r| r.position_error_g[i]), i, false),
                line("±3σ (filter)", col(&|r| 3.0 * r.position_std_g[i]), 0, true),
                line("", col(&|r| -3.0 * r.position_std_g[i]), 0, true),
            ],
            ..Default::default()
        });
    }
    for i in 0..3 {
        panels.push(Panel {
            y_label: format!("velocity {} error [m/s]", axes[i]),
            series: vec![
                line("estimate − truth", col(&|r| r.velocity_error_g[i]), i, false),
                line("±3σ (filter)", col(&|r| 3.0 * r.velocity_std_g[i]), 0, true),
                line("", col(&|r| -3.0 * r.velocity_std_g[i]), 0, true),
            ],
            ..Default::default()
        });
    }
    panels.push(Panel {
        y_label: "attitude error [deg]".into(),
        series: (0..3).map(|i| line(&format!("about body {}", axes[i]), col(&|r| r.attitude_error_b[i].to_degrees()), i, false)).collect(),
        ..Default::default()
    });
    Ok(Some(fig(
        "fig_estimation_error.svg",
        "What the controller flies on against the truth: the Kalman filter's position and velocity errors with its own 3-sigma bound (about 99.7% of the error should lie inside), and the complementary filter's attitude error.",
        figure("Estimation error", "time [s]", &panels)?,
    )))
}

/// With rotor faults: the six rotor speeds from 2 s before the first fault to 10 s after it,
/// with the fault and detection instants marked (`fig_rotor_fault.svg`).
fn fault_figure(samples: &[Sample], faults: &airship_plant::RotorFaults) -> Result<Option<Figure>> {
    let Some(first) = faults.iter().map(|(_, f)| f.at_s).min_by(f64::total_cmp) else {
        return Ok(None);
    };
    let (t0, t1) = (first - 2.0, first + 10.0);
    let window: Vec<&Sample> = samples.iter().filter(|s| (t0..=t1).contains(&s.t_s)).collect();
    if window.is_empty() {
        return Ok(None);
    }
    let top = window.iter().flat_map(|s| s.rotor_speeds_rad_s.iter().copied()).fold(0.0, f64::max);
    let mut series: Vec<_> =
        (0..6).map(|i| line(&format!("ω{}", i + 1), window.iter().map(|s| (s.t_s, s.rotor_speeds_rad_s[i])).collect(), i, false)).collect();
    let mut told = Vec::new();
    for (i, f) in faults.iter() {
        series.push(line(&format!("rotor {} fault", i + 1), vec![(f.at_s, 0.0), (f.at_s, top)], 6, true));
        if let Some(d) = f.detected_at_s() {
            told.push(format!("rotor {} at {:.2} s", i + 1, d));
            series.push(line(&format!("rotor {} detected", i + 1), vec![(d, 0.0), (d, top)], 7, true));
        }
    }
    let panel = Panel { y_label: "rotor speed [rad/s]".into(), series, ..Default::default() };
    let caption = format!(
        "Rotor speeds around the fault (t = {:.2} s, dashed); the controller learns of it {}. A rotor switched off spins down with its time constant; after detection the allocation works without it.",
        first,
        if told.is_empty() { "never (detected: false)".to_string() } else { told.join(", ") }
    );
    Ok(Some(fig("fig_rotor_fault.svg", &caption, figure("Rotor speeds around the fault", "time [s]", &[panel])?)))
}

fn fig(file: &str, caption: &str, svg: String) -> Figure {
    Figure { file: file.into(), caption: caption.into(), svg }
}

/// Per output time of variable `name` (scaled by `k`): mean, 2.5% and 97.5% quantiles, min, max.
struct Envelope {
    mean: Vec<(f64, f64)>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    min: Vec<(f64, f64)>,
    max: Vec<(f64, f64)>,
}

fn envelope(times: &[f64], c: &ControllerResult, bands: &Bands, var: StatVar, k: f64) -> Envelope {
    let v = var.index();
    let mut e = Envelope { mean: Vec::new(), lo: Vec::new(), hi: Vec::new(), min: Vec::new(), max: Vec::new() };
    for (ti, &t) in times.iter().enumerate() {
        let m = c.stats.moments(ti, v);
        let (lo, hi) = bands.at(ti, v);
        e.mean.push((t, m.mean() * k));
        e.lo.push(lo * k);
        e.hi.push(hi * k);
        e.min.push((t, m.min * k));
        e.max.push((t, m.max * k));
    }
    e
}

/// A panel of mean, 95% band and min/max envelope of one variable (scaled by `k`).
fn stat_panel(times: &[f64], c: &ControllerResult, bands: &Bands, var: StatVar, label: &str, k: f64, color: usize) -> Panel {
    let e = envelope(times, c, bands, var, k);
    Panel {
        y_label: label.into(),
        bands: vec![Band {
            label: "95% band (q2.5–q97.5)".into(),
            x: times.to_vec(),
            lo: e.lo,
            hi: e.hi,
            color: PALETTE[color],
            alpha: 0.3,
        }],
        series: vec![line("mean", e.mean, color, false), line("min / max", e.min, 0, true), line("", e.max, 0, true)],
        ..Default::default()
    }
}

/// A panel overlaying every controller's mean and 95% band of one variable.
fn overlay_panel(times: &[f64], cs: &[ControllerResult], bands: &[Bands], var: StatVar, label: &str, k: f64) -> Panel {
    let mut p = Panel { y_label: label.into(), ..Default::default() };
    for (i, (c, b)) in cs.iter().zip(bands).enumerate() {
        let e = envelope(times, c, b, var, k);
        let color = i % PALETTE.len();
        p.bands.push(Band {
            label: format!("{}: 95% band", c.name),
            x: times.to_vec(),
            lo: e.lo,
            hi: e.hi,
            color: PALETTE[color],
            alpha: 0.25,
        });
        p.series.push(line(&format!("{}: mean", c.name), e.mean, color, false));
    }
    p
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The study figures (Santos–Cunha Figs. 10-15).
pub fn study_figures(times: &[f64], c: &ControllerResult, bands: &Bands, dp: &[f64], da: &[f64]) -> Result<Vec<Figure>> {
    let mut out = Vec::new();
    let n = |d: &[f64]| d.iter().enumerate().map(|(i, &v)| ((i + 1) as f64, v)).collect::<Vec<_>>();
    let conv = [
        Panel {
            y_label: "position metric δp [m √s]".into(),
            series: vec![line("δp (eq. 61)", n(dp), 0, false)],
            x_integer: true,
            ..Default::default()
        },
        Panel {
            y_label: "attitude metric δa [rad √s]".into(),
            series: vec![line("δa (eq. 62)", n(da), 1, false)],
            x_integer: true,
            ..Default::default()
        },
    ];
    out.push(fig(
        "fig10_convergence.svg",
        &format!("{}: the convergence metrics δp and δa (RMS over the first n realizations of the integrated squared position and attitude) against n.", c.name),
        figure("Convergence metrics (Santos–Cunha Fig. 10)", "number of realizations n", &conv)?,
    ));
    let pos: Vec<Panel> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(i, a)| stat_panel(times, c, bands, StatVar::POSITION[i], &format!("position {a} [m]"), 1.0, i))
        .collect();
    out.push(fig(
        "fig11_position.svg",
        &format!("{}: position over the realizations at each output time: mean, 95% band and min / max.", c.name),
        figure("Position statistics (Santos–Cunha Fig. 11)", "time [s]", &pos)?,
    ));
    let att: Vec<Panel> = ["roll", "pitch", "yaw"]
        .iter()
        .enumerate()
        .map(|(i, a)| stat_panel(times, c, bands, StatVar::ATTITUDE_ERROR[i], &format!("{a} error [deg]"), DEG, i))
        .collect();
    out.push(fig(
        "fig12_attitude_error.svg",
        &format!("{}: attitude control error (Euler 1-2-3 angles of the error rotation), mean, 95% band and min / max.", c.name),
        figure("Attitude control error statistics (Santos–Cunha Fig. 12)", "time [s]", &att)?,
    ));
    let tq: Vec<Panel> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(i, a)| stat_panel(times, c, bands, StatVar::TORQUE_CMD[i], &format!("torque about body {a} [N m]"), 1.0, i))
        .collect();
    out.push(fig(
        "fig13_torque.svg",
        &format!("{}: body-frame torque command, mean, 95% band and min / max.", c.name),
        figure("Torque command statistics (Santos–Cunha Fig. 13)", "time [s]", &tq)?,
    ));
    out.push(fig(
        "fig14_thrust.svg",
        &format!("{}: magnitude of the commanded force, mean, 95% band and min / max; its spread follows the lift's.", c.name),
        figure(
            "Force magnitude command statistics (Santos–Cunha Fig. 14)",
            "time [s]",
            &[stat_panel(times, c, bands, StatVar::ThrustCmd, "thrust command [N]", 1.0, 0)],
        )?,
    ));
    out.push(fig(
        "fig15_lift.svg",
        &format!("{}: aerostatic lift (buoyancy minus helium weight) over the realizations.", c.name),
        figure(
            "Aerostatic lift statistics (Santos–Cunha Fig. 15)",
            "time [s]",
            &[stat_panel(times, c, bands, StatVar::Lift, "lift [N]", 1.0, 2)],
        )?,
    ));
    Ok(out)
}

/// Figures overlaying every controller of a comparison study (mean and 95% band of each on the
/// same axes, on the same realizations).
pub fn compare_figures(times: &[f64], cs: &[ControllerResult], bands: &[Bands]) -> Result<Vec<Figure>> {
    let names = cs.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(" and ");
    let pos: Vec<Panel> = ["x", "y", "z"]
        .iter()
        .zip(StatVar::POSITION)
        .map(|(a, v)| overlay_panel(times, cs, bands, v, &format!("position {a} [m]"), 1.0))
        .collect();
    let att: Vec<Panel> = ["roll", "pitch", "yaw"]
        .iter()
        .zip(StatVar::ATTITUDE_ERROR)
        .map(|(a, v)| overlay_panel(times, cs, bands, v, &format!("{a} error [deg]"), DEG))
        .collect();
    let thrust = [overlay_panel(times, cs, bands, StatVar::ThrustCmd, "thrust command [N]", 1.0)];
    Ok(vec![
        fig(
            "figc_position.svg",
            &format!("Position of {names} on the same realizations: mean and 95% band of each."),
            figure("Position: controllers compared", "time [s]", &pos)?,
        ),
        fig(
            "figc_attitude_error.svg",
            &format!("Attitude control error of {names} on the same realizations: mean and 95% band of each."),
            figure("Attitude control error: controllers compared", "time [s]", &att)?,
        ),
        fig(
            "figc_thrust.svg",
            &format!("Thrust command of {names} on the same realizations: mean and 95% band of each."),
            figure("Thrust command: controllers compared", "time [s]", &thrust)?,
        ),
    ])
}

/// One figure per requirement: the empirical CDF of its metric over the flights with a finite
/// value, the threshold as a vertical line, the violation probability in the caption.
pub fn requirement_figures(
    c: &ControllerResult,
    reqs: &[airship_sim::Requirement],
    docs: &[crate::summary::RequirementDoc],
    intervals: &crate::intervals::Intervals,
) -> Result<Vec<Figure>> {
    let mut out = Vec::new();
    for (k, (r, d)) in reqs.iter().zip(docs).enumerate() {
        let mut v: Vec<f64> = c.summaries.iter().filter_map(|s| s.requirements.get(k)).map(|x| x.value).filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let ecdf: Vec<(f64, f64)> =
            v.iter().enumerate().flat_map(|(i, &x)| [(x, i as f64 / n as f64), (x, (i + 1) as f64 / n as f64)]).collect();
        let p = &d.p_violation;
        let panel = Panel {
            y_label: "fraction of flights ≤ value".into(),
            series: vec![
                line(&format!("ECDF of {} ({n} flights)", r.metric.name()), ecdf, 0, false),
                line(
                    &format!("threshold ({} {})", d.bound, crate::output::readable(d.threshold)),
                    vec![(d.threshold, 0.0), (d.threshold, 1.0)],
                    1,
                    true,
                ),
            ],
            x_margin: true,
            ..Default::default()
        };
        let file = format!("fig_requirement_{}.svg", crate::output::file_stem(&r.name));
        out.push(fig(
            &file,
            &format!(
                "{}: requirement {} ({} {} {} {}): empirical CDF of the metric; violated in {} of {} flights, P(violation) {:.4} (95% interval [{:.4}, {:.4}], {}){}.",
                c.name,
                r.name,
                r.metric.name(),
                d.bound,
                crate::output::readable(d.threshold),
                r.metric.unit(),
                d.violations,
                d.flights,
                p.estimate,
                p.ci_lo,
                p.ci_hi,
                p.method.map_or_else(|| "Clopper-Pearson".into(), |m| m.describe()),
                if n < d.flights { format!("; {} flights without a finite value (diverged, or never settled) are not drawn", d.flights - n) } else { String::new() }
            ),
            figure(&format!("Requirement {}", r.name), &format!("{} [{}]", r.metric.name(), r.metric.unit()), &[panel])?,
        ));
        out.push(running_probability_figure(c, k, r, &file, intervals)?);
    }
    Ok(out)
}

/// The running estimate of P(requirement `k` violated) over the realizations in index order,
/// with its 95% interval, so a reader sees when the estimate settles and how wide the interval
/// still is: over independent draws, Clopper–Pearson at up to 400 values of n; over a randomized
/// design in replicates, the Student-t interval after each complete replicate (from the second
/// on: a single replicate has no spread), since a part of one replicate is not a design.
fn running_probability_figure(
    c: &ControllerResult,
    k: usize,
    r: &airship_sim::Requirement,
    ecdf_file: &str,
    intervals: &crate::intervals::Intervals,
) -> Result<Figure> {
    // the realizations requirement_docs counts: every flown one (a diverged one violates)
    let events: Vec<(usize, bool)> = c
        .summaries
        .iter()
        .filter(|s| !matches!(s.status, airship_scenario::study::RealizationStatus::InputsRefused(_)))
        .map(|s| (s.index, !s.requirements.get(k).is_some_and(|v| v.met())))
        .collect();
    let n = events.len();
    // prefix lengths at which the interval is drawn
    let ends: Vec<usize> = match intervals.replicated() {
        Some(rep) => (1..rep.count())
            .map(|q| rep.range(q).end)
            .map(|end| events.partition_point(|e| e.0 < end))
            .filter(|&m| m > 0)
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect(),
        None => {
            let step = n.div_ceil(400).max(1);
            (1..=n).filter(|m| m % step == 0 || *m == n).collect()
        }
    };
    let (mut x, mut lo, mut hi, mut est) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for m in ends {
        let ci = intervals.probability(&events[..m]);
        x.push(m as f64);
        lo.push(ci.ci_lo);
        hi.push(ci.ci_hi);
        est.push((m as f64, ci.estimate));
    }
    let (what, label) = if intervals.replicated().is_some() {
        (
            "after each complete replicate of the design, and its 95% interval (Student-t over the replicates so far; Clopper–Pearson of the pooled count where they all agree)",
            "95% interval over the replicates so far",
        )
    } else {
        ("after the first n flights (in index order), and its 95% Clopper–Pearson interval", "95% Clopper–Pearson interval")
    };
    let panel = Panel {
        y_label: "P(violation)".into(),
        x_integer: n <= 10,
        bands: vec![Band { label: label.into(), x, lo, hi, color: PALETTE[0], alpha: 0.25 }],
        series: vec![line("running estimate", est, 0, false)],
        ..Default::default()
    };
    Ok(fig(
        &ecdf_file.replace(".svg", "_running.svg"),
        &format!(
            "{}: requirement {}: the estimate of P(violation) {what}; the study stops being informative when the band no longer narrows enough to matter.",
            c.name, r.name
        ),
        figure(&format!("Requirement {}: P(violation) as flights accrue", r.name), "flights n", &[panel])?,
    ))
}
