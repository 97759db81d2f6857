//! The figures of a run and of a study, like the papers' Figs. 6-9 and 10-15.

use crate::plot::{Band, GREY, PALETTE, Panel, Series, figure};
use airship_math::euler123_from_attitude;
use airship_scenario::study::{ControllerResult, STAT_VARS};
use airship_sim::Sample;
use anyhow::Result;

fn line(label: &str, xy: Vec<(f64, f64)>, color: usize, dashed: bool) -> Series {
    Series { label: label.into(), xy, color: if dashed { GREY } else { PALETTE[color] }, dashed }
}

/// `(file name, SVG)` of the figures of one flight.
pub fn flight_figures(samples: &[Sample], torque_max_nm: Option<[f64; 3]>) -> Result<Vec<(String, String)>> {
    let t: Vec<f64> = samples.iter().map(|s| s.t_s).collect();
    let col = |f: &dyn Fn(&Sample) -> f64| t.iter().copied().zip(samples.iter().map(f)).collect::<Vec<_>>();
    let closed = samples.first().is_some_and(|s| s.control.is_some());
    let axes = ["x", "y", "z"];
    let mut out = Vec::new();
    let pos: Vec<Panel> = (0..3)
        .map(|i| {
            let mut series = vec![line(&format!("r{} ({})", i + 1, axes[i]), col(&|s| s.position_g[i]), i, false)];
            if closed {
                series.push(line("command", col(&|s| s.reference_g.map_or(f64::NAN, |r| r[i])), 0, true));
            }
            Panel { y_label: format!("{} [m]", axes[i]), series, ..Default::default() }
        })
        .collect();
    out.push(("fig06_position.svg".into(), figure("Position (Santos–Cunha Fig. 6)", "t [s]", &pos)?));
    let names = ["roll φ", "pitch θ", "yaw ψ"];
    let att: Vec<Panel> = (0..3)
        .map(|i| {
            let mut series = vec![line(names[i], col(&|s| s.attitude.as_vector()[i].to_degrees()), i, false)];
            if closed {
                series.push(line(
                    "command",
                    col(&|s| s.control.map_or(f64::NAN, |c| euler123_from_attitude(&c.attitude_command).as_vector()[i].to_degrees())),
                    0,
                    true,
                ));
            }
            Panel { y_label: format!("{} [deg]", names[i]), series, ..Default::default() }
        })
        .collect();
    out.push(("fig07_attitude.svg".into(), figure("Attitude, Euler 1-2-3 (Santos–Cunha Fig. 7)", "t [s]", &att)?));
    if closed {
        let thrust = Panel {
            y_label: "thrust command [N]".into(),
            series: vec![line("F̄ᶜ", col(&|s| s.control.map_or(f64::NAN, |c| c.thrust_n)), 0, false)],
            ..Default::default()
        };
        out.push(("fig08_thrust.svg".into(), figure("Force magnitude command (Santos–Cunha Fig. 8)", "t [s]", &[thrust])?));
        let torque: Vec<Panel> = (0..3)
            .map(|i| {
                let mut series = vec![line(&format!("T̄ᶜ{}", i + 1), col(&|s| s.control.map_or(f64::NAN, |c| c.torque_b_nm[i])), i, false)];
                if let Some(tm) = torque_max_nm {
                    series.push(line("±Tmax", t.iter().map(|&x| (x, tm[i])).collect(), 0, true));
                    series.push(line("", t.iter().map(|&x| (x, -tm[i])).collect(), 0, true));
                }
                let mut p = Panel { y_label: format!("torque {} [N m]", axes[i]), series, ..Default::default() };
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
        out.push(("fig09_torque.svg".into(), figure("Torque command (Santos–Cunha Fig. 9)", "t [s]", &torque)?));
    } else {
        let rot = Panel {
            y_label: "rotor speed [rad/s]".into(),
            series: (0..6).map(|i| line(&format!("ω{}", i + 1), col(&|s| s.rotor_speeds_rad_s[i]), i, false)).collect(),
            ..Default::default()
        };
        out.push(("fig_rotors.svg".into(), figure("Rotor speeds", "t [s]", &[rot])?));
    }
    Ok(out)
}

fn var(name: &str) -> usize {
    STAT_VARS.iter().position(|v| *v == name).expect("known variable")
}

/// A panel of mean, 95% band and min/max envelope of one variable (scaled by `k`).
fn stat_panel(times: &[f64], c: &ControllerResult, name: &str, label: &str, k: f64, color: usize) -> Panel {
    let v = var(name);
    let n = times.len();
    let (mut mean, mut lo, mut hi, mut mn, mut mx) =
        (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    for ti in 0..n {
        let m = c.stats.moments(ti, v);
        let q = c.stats.quantiles(ti, v, &[0.025, 0.975]);
        mean.push((times[ti], m.mean() * k));
        lo.push(q[0] * k);
        hi.push(q[1] * k);
        mn.push(m.min * k);
        mx.push(m.max * k);
    }
    Panel {
        y_label: label.into(),
        bands: vec![Band { label: "95% band (q2.5–q97.5)".into(), x: times.to_vec(), lo, hi, color: PALETTE[color], alpha: 0.3 }],
        series: vec![
            line("mean", mean, color, false),
            line("min / max", times.iter().copied().zip(mn).collect(), 0, true),
            line("", times.iter().copied().zip(mx).collect(), 0, true),
        ],
    }
}

/// `(file name, SVG)` of the study figures (Santos–Cunha Figs. 10-15).
pub fn study_figures(times: &[f64], c: &ControllerResult, dp: &[f64], da: &[f64]) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let n = |d: &[f64]| d.iter().enumerate().map(|(i, &v)| ((i + 1) as f64, v)).collect::<Vec<_>>();
    let conv = [
        Panel { y_label: "δp [m √s]".into(), series: vec![line("position metric (eq. 61)", n(dp), 0, false)], ..Default::default() },
        Panel { y_label: "δa [rad √s]".into(), series: vec![line("attitude metric (eq. 62)", n(da), 1, false)], ..Default::default() },
    ];
    out.push(("fig10_convergence.svg".into(), figure("Convergence metrics (Santos–Cunha Fig. 10)", "number of realizations n", &conv)?));
    let pos: Vec<Panel> = ["x", "y", "z"].iter().enumerate().map(|(i, a)| stat_panel(times, c, a, &format!("{a} [m]"), 1.0, i)).collect();
    out.push(("fig11_position.svg".into(), figure("Position statistics (Santos–Cunha Fig. 11)", "t [s]", &pos)?));
    let att: Vec<Panel> = ["roll_err", "pitch_err", "yaw_err"]
        .iter()
        .enumerate()
        .map(|(i, a)| stat_panel(times, c, a, &format!("{a} [deg]"), 180.0 / std::f64::consts::PI, i))
        .collect();
    out.push(("fig12_attitude_error.svg".into(), figure("Attitude control error statistics (Santos–Cunha Fig. 12)", "t [s]", &att)?));
    let tq: Vec<Panel> = ["torque_cmd_x", "torque_cmd_y", "torque_cmd_z"]
        .iter()
        .enumerate()
        .map(|(i, a)| stat_panel(times, c, a, &format!("{a} [N m]"), 1.0, i))
        .collect();
    out.push(("fig13_torque.svg".into(), figure("Torque command statistics (Santos–Cunha Fig. 13)", "t [s]", &tq)?));
    out.push((
        "fig14_thrust.svg".into(),
        figure(
            "Force magnitude command statistics (Santos–Cunha Fig. 14)",
            "t [s]",
            &[stat_panel(times, c, "thrust_cmd", "thrust command [N]", 1.0, 0)],
        )?,
    ));
    out.push((
        "fig15_lift.svg".into(),
        figure("Aerostatic lift statistics (Santos–Cunha Fig. 15)", "t [s]", &[stat_panel(times, c, "lift", "lift Fᵇ [N]", 1.0, 2)])?,
    ));
    Ok(out)
}
