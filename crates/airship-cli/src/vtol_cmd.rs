//! `airship simulate` for a VTOL scenario (Hua et al. 2009, sec. 5).

use crate::output::num;
use crate::plot::{GREY, PALETTE, Panel, Series, figure};
use crate::{Cli, Failure, LONG_VERSION};
use airship_scenario::ValidatedVtol;
use airship_sim::RunOutcome;
use airship_sim::vtol::{VtolSample, run_vtol};
use anyhow::anyhow;
use plotters::prelude::*;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

fn timeseries(samples: &[VtolSample]) -> String {
    let mut s = airship_sim::Sample::COLUMNS.join(",");
    s.push('\n');
    for x in samples {
        let a = x.attitude;
        let cols = [
            x.t_s,
            x.position_i.x,
            x.position_i.y,
            x.position_i.z,
            x.reference_i.x,
            x.reference_i.y,
            x.reference_i.z,
            a.roll_rad,
            a.pitch_rad,
            a.yaw_rad,
        ]
        .map(num);
        let _ = writeln!(
            s,
            "{},,,,{},{},{},{},,,,,,,",
            cols.join(","),
            num(x.thrust_n),
            num(x.torque_b.x),
            num(x.torque_b.y),
            num(x.torque_b.z)
        );
    }
    s
}

fn extras(samples: &[VtolSample]) -> String {
    let mut s = String::from(
        "t,wind_x,wind_y,wind_z,gamma_e_x,gamma_e_y,gamma_e_z,gamma_hat_x,gamma_hat_y,gamma_hat_z,omega_d1,omega_d2,omega_d3,u\n",
    );
    for x in samples {
        let v = [
            x.t_s,
            x.wind_i.x,
            x.wind_i.y,
            x.wind_i.z,
            x.gamma_e_true.x,
            x.gamma_e_true.y,
            x.gamma_e_true.z,
            x.gamma_e_hat.x,
            x.gamma_e_hat.y,
            x.gamma_e_hat.z,
            x.command.omega_d.x,
            x.command.omega_d.y,
            x.command.omega_d.z,
            x.command.u,
        ];
        let _ = writeln!(s, "{}", v.map(num).join(","));
    }
    s
}

fn line(label: &str, xy: Vec<(f64, f64)>, c: usize, dashed: bool) -> Series {
    Series { label: label.into(), xy, color: if dashed { GREY } else { PALETTE[c] }, dashed }
}

fn spiral_svg(samples: &[VtolSample]) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for s in samples {
            for p in [s.position_i, s.reference_i] {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
        }
        let mut chart = ChartBuilder::on(&root)
            .caption("Trajectory, altitude up (Hua et al. Fig. 7)", ("sans-serif", 22))
            .margin(20)
            .build_cartesian_3d(lo[0]..hi[0], -hi[2]..-lo[2], lo[1]..hi[1])
            .map_err(|e| anyhow!("{e:?}"))?;
        chart.configure_axes().label_style(("sans-serif", 12)).draw().map_err(|e| anyhow!("{e:?}"))?;
        // plotters' 3-D axes carry no names: each is written beside the edge that carries its
        // ticks, outside the box (in this view x along the front edge, y along the right one,
        // the altitude up the left one; the plotted vertical is -z, whose floor is -hi[2])
        let name = ("sans-serif", 15).into_font().color(&BLACK);
        let (mid, span) = (|i: usize| 0.5 * (lo[i] + hi[i]), |i: usize| hi[i] - lo[i]);
        for (text, at) in [
            ("x [m]", (mid(0), -hi[2], hi[1] + 0.15 * span(1))),
            ("y [m]", (hi[0] + 0.15 * span(0), -hi[2], mid(1))),
            ("altitude −z [m]", (lo[0], -lo[2] + 0.06 * span(2), hi[1])),
        ] {
            chart.draw_series(std::iter::once(Text::new(text, at, name.clone()))).map_err(|e| anyhow!("{e:?}"))?;
        }
        chart
            .draw_series(LineSeries::new(
                samples.iter().map(|s| (s.reference_i.x, -s.reference_i.z, s.reference_i.y)),
                GREY.stroke_width(1),
            ))
            .map_err(|e| anyhow!("{e:?}"))?
            .label("reference")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], GREY));
        chart
            .draw_series(LineSeries::new(
                samples.iter().map(|s| (s.position_i.x, -s.position_i.z, s.position_i.y)),
                PALETTE[0].stroke_width(2),
            ))
            .map_err(|e| anyhow!("{e:?}"))?
            .label("vehicle")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], PALETTE[0]));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        root.present().map_err(|e| anyhow!("{e:?}"))?;
    }
    Ok(svg)
}

/// Runs and writes a VTOL scenario.
pub fn simulate(cli: &Cli, s: &ValidatedVtol, out: &Path) -> Result<(), Failure> {
    let _out_dir = crate::atomic::ensure_out_dir(out)?;
    let cfg = s.sim_config();
    let plant = s.plant_model();
    let mut samples = Vec::with_capacity(cfg.n_samples());
    let start = Instant::now();
    let rep = run_vtol(plant, &s.controller, &s.reference, &s.wind, &cfg, s.initial_state(), |x| samples.push(*x));
    let wall = start.elapsed().as_secs_f64();
    let mut set = crate::atomic::OutputSet::new(out)?;
    set.add("timeseries.csv", timeseries(&samples).as_bytes())?;
    set.add("hua.csv", extras(&samples).as_bytes())?;
    let t: Vec<f64> = samples.iter().map(|x| x.t_s).collect();
    let col = |f: &dyn Fn(&VtolSample) -> f64| t.iter().copied().zip(samples.iter().map(f)).collect::<Vec<_>>();
    let axes = ["x", "y", "z"];
    let mut panels: Vec<Panel> = (0..3)
        .map(|i| Panel {
            y_label: format!("position {} (NED) [m]", axes[i]),
            series: vec![line(axes[i], col(&|x| x.position_i[i]), i, false), line("reference", col(&|x| x.reference_i[i]), 0, true)],
            ..Default::default()
        })
        .collect();
    let names = ["roll", "pitch", "yaw"];
    panels.push(Panel {
        y_label: "attitude angle [deg]".into(),
        series: (0..3).map(|i| line(names[i], col(&|x| x.attitude.as_vector()[i].to_degrees()), i, false)).collect(),
        ..Default::default()
    });
    let mut figs = vec![(
        "fig_hua_position_attitude.svg",
        figure(&format!("{} — position and attitude (Hua et al. Figs. 2-4)", s.name), "time [s]", &panels)?,
    )];
    let wind = Panel {
        y_label: "wind velocity [m/s]".into(),
        series: (0..3).map(|i| line(&format!("ẋ_f,{}", axes[i]), col(&|x| x.wind_i[i]), i, false)).collect(),
        ..Default::default()
    };
    let thrust = Panel { y_label: "thrust T [N]".into(), series: vec![line("T", col(&|x| x.thrust_n), 0, false)], ..Default::default() };
    figs.push(("fig_hua_wind_thrust.svg", figure("Wind and thrust (Hua et al. Figs. 5, 7e)", "time [s]", &[wind, thrust])?));
    let ge: Vec<Panel> = (0..3)
        .map(|i| Panel {
            y_label: format!("apparent acceleration γe,{} [m/s²]", axes[i]),
            series: vec![
                line("real (eq. 36)", col(&|x| x.gamma_e_true[i]), i, false),
                line("estimate used", col(&|x| x.gamma_e_hat[i]), 0, true),
            ],
            ..Default::default()
        })
        .collect();
    figs.push(("fig_hua_gamma_e.svg", figure("Real and estimated apparent acceleration (Hua et al. Fig. 6)", "time [s]", &ge)?));
    figs.push(("fig_hua_trajectory3d.svg", spiral_svg(&samples)?));
    for (n, svg) in &figs {
        set.add(n, svg.as_bytes())?;
    }
    let err: Vec<f64> = samples.iter().map(|x| (x.position_i - x.reference_i).norm()).collect();
    let half = err.len() / 2;
    let doc = json!({
        "scenario": s.name, "scenario_sha256": s.hash(), "version": LONG_VERSION,
        "outcome": match &rep.outcome { RunOutcome::Completed => "completed".to_string(), RunOutcome::Diverged { t_s, reason } => format!("diverged at t = {t_s} s: {reason}") },
        "initial_position_error_m": err.first(),
        "final_position_error_m": err.last(),
        "max_position_error_second_half_m": err[half..].iter().copied().fold(0.0, f64::max),
        "thrust_saturation_fraction": rep.thrust_saturated as f64 / rep.control_samples.max(1) as f64,
        "torque_saturation_fraction": rep.torque_saturated as f64 / rep.control_samples.max(1) as f64,
        "steps": rep.steps, "wall_time_s": wall,
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Run(e.to_string()))? + "\n";
    set.add("summary.json", text.as_bytes())?;
    set.commit()?;
    if cli.json {
        out!("{text}");
    } else if !cli.quiet {
        outln!(
            "{}: {} ({} steps in {wall:.3} s); position error {:.3} m -> {:.4} m; max over the second half {:.4} m; thrust saturated {:.2}% of the time",
            s.name,
            doc["outcome"].as_str().unwrap_or(""),
            rep.steps,
            err[0],
            err[err.len() - 1],
            doc["max_position_error_second_half_m"].as_f64().unwrap_or(0.0),
            100.0 * doc["thrust_saturation_fraction"].as_f64().unwrap_or(0.0)
        );
        outln!("  outputs in {}", out.display());
    }
    match rep.outcome {
        RunOutcome::Completed => Ok(()),
        RunOutcome::Diverged { t_s, reason } => Err(Failure::Run(format!("the run diverged at t = {t_s} s ({reason})"))),
    }
}
