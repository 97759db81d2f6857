//! The `airship` command as a user runs it: files written, bits reproduced, bad input refused.

mod common;

use common::*;
use std::path::{Path, PathBuf};

#[test]
fn open_loop_writes_the_spec_timeseries() {
    let out = tmp("open_loop");
    ok(bin()
        .args(["simulate", "--quiet"])
        .arg(root().join("scenarios/open_loop_rotor_step.json"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap());
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2002, "2001 rows plus header");
    assert!(lines[0].starts_with("t_s,x_m,y_m,z_m,x_ref_m,y_ref_m,z_ref_m,roll_rad,pitch_rad,yaw_rad,roll_err_rad"));
    let last: Vec<&str> = lines[2001].split(',').collect();
    assert_eq!(last.len(), 24);
    assert_eq!(last[0], "20.0");
    // open loop: reference, error and command columns empty
    for i in [4, 5, 6, 10, 11, 12, 13, 14, 15, 16] {
        assert_eq!(last[i], "", "column {i}");
    }
    // rotors 1 and 2 were spun up for 2 s: the vehicle climbed and pitched
    let z: f64 = last[3].parse().unwrap();
    assert!(z.abs() > 1e-3);
}

#[test]
fn simulate_writes_summary_and_figures() {
    let out = tmp("nominal");
    ok(bin().args(["simulate", "paper_nominal", "--quiet", "--out"]).arg(&out).output().unwrap());
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["outcome"], "completed");
    assert_eq!(summary["steps"], 60000);
    assert_eq!(summary["ramps"].as_array().unwrap().len(), 3);
    for f in ["fig06_position.svg", "fig07_attitude.svg", "fig08_thrust.svg", "fig09_torque.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(svg.contains("<svg") && svg.contains("<polyline"), "{f}");
    }
}

/// A short version of the paper study (8 realizations, 8 s) as a file.
fn short_study(dir: &Path) -> PathBuf {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(root().join("scenarios/paper_uq.json")).unwrap()).unwrap();
    v["simulation"]["t_final_s"] = 8.0.into();
    v["uq"]["samples"] = 8.into();
    let p = dir.join("short.json");
    std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    p
}

#[test]
fn uq_is_reproducible_across_threads_and_replays() {
    let dir = tmp("uq");
    let scen = short_study(&dir);
    let run = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        ok(bin().arg("uq").arg(&scen).arg("--quiet").arg("--out").arg(&out).args(extra).output().unwrap());
        out
    };
    let a = run("t1", &["--threads", "1"]);
    let b = run("t2", &["--threads", "2"]);
    let stats = |d: &Path| std::fs::read(d.join("stats.csv")).unwrap();
    assert_eq!(stats(&a), stats(&b), "stats.csv differs between 1 and 2 threads");
    let samples = a.join("samples.csv");
    let c = run("replay", &["--samples-from", samples.to_str().unwrap(), "--threads", "2"]);
    assert_eq!(stats(&a), stats(&c), "replay from samples.csv differs");
    for f in ["convergence.csv", "summary.json", "report.html", "fig10_convergence.svg", "fig15_lift.svg"] {
        assert!(a.join(f).exists(), "{f}");
    }
    let conv = std::fs::read_to_string(a.join("convergence.csv")).unwrap();
    assert_eq!(conv.lines().count(), 9);
    let report = std::fs::read_to_string(a.join("report.html")).unwrap();
    assert!(report.contains("<svg") && report.contains("Provenance"));
    // a shortened flight is not the paper's study: no column of the paper's values beside it
    assert!(report.contains("<h2>Headline figures</h2>") && !report.contains("<th>paper</th>"));
    assert!(report.contains("shown only for its own study"));
}

#[test]
fn bad_input_exits_2_naming_file_and_field() {
    let dir = tmp("bad");
    let p = dir.join("bad.json");
    let text = std::fs::read_to_string(root().join("scenarios/paper_nominal.json"))
        .unwrap()
        .replace("\"semi_minor_axis_m\": 0.8", "\"semi_minor_axis_m\": 2.0");
    std::fs::write(&p, text).unwrap();
    let o = bin().arg("validate").arg(&p).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.json") && err.contains("plant.semi_minor_axis_m"), "{err}");
}

#[test]
fn list_show_and_version() {
    let o = ok(bin().arg("list").output().unwrap());
    let list = String::from_utf8_lossy(&o.stdout);
    for name in ["paper_uq", "paper_nominal", "open_loop_rotor_step"] {
        assert!(list.contains(name));
    }
    let o = ok(bin().args(["show", "paper_nominal"]).output().unwrap());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["name"], "paper_nominal");
    let o = bin().args(["show", "nope"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = ok(bin().arg("--version").output().unwrap());
    assert!(String::from_utf8_lossy(&o.stdout).contains("git"));
}

#[test]
fn vtol_scenarios_run_and_write_the_spec_columns() {
    let out = tmp("vtol");
    ok(bin().args(["simulate", "--quiet"]).arg(root().join("scenarios/hua_sim1_observer.json")).arg("--out").arg(&out).output().unwrap());
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 12002);
    let last: Vec<&str> = lines[12001].split(',').collect();
    assert_eq!(last.len(), 24);
    for i in [10, 11, 12, 17, 18, 23] {
        assert_eq!(last[i], "", "column {i} should be empty for the VTOL");
    }
    let t: f64 = last[13].parse().unwrap();
    assert!(t > 25.0 && t < 40.0, "hover thrust about m* g* |gamma_e|: {t}");
    for f in [
        "hua.csv",
        "summary.json",
        "fig_hua_position_attitude.svg",
        "fig_hua_gamma_e.svg",
        "fig_hua_wind_thrust.svg",
        "fig_hua_trajectory3d.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // a VTOL scenario is refused by `uq` with a clear message
    let o = bin().args(["uq", "hua_sim2_spiral", "--out"]).arg(tmp("vtol_uq")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("VTOL"));
}

/// Issue (what a new user tripped over): unit-less column names, file names as captions, quoted
/// provenance, a comparison study whose summary and figures showed one controller.
#[test]
fn study_outputs_are_labelled_for_people() {
    let dir = tmp("labelled");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(root().join("scenarios/paper_uq_compare.json")).unwrap()).unwrap();
    v["simulation"]["t_final_s"] = 6.0.into();
    v["uq"]["samples"] = 8.into();
    let scen = dir.join("compare.json");
    std::fs::write(&scen, v.to_string()).unwrap();
    let out = dir.join("out");
    let o = ok(bin().arg("uq").arg(&scen).args(["--threads", "2", "--out"]).arg(&out).output().unwrap());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("controller santos_cunha") && stdout.contains("controller hua") && stdout.contains("paired:"), "{stdout}");
    // the convergence metrics with their units; the closed-form lift as a number with its unit
    assert!(stdout.contains(" m s^0.5, delta_a ") && stdout.contains(" rad s^0.5; within 1%"), "{stdout}");
    let closed = stdout.split("; closed form ").nth(1).and_then(|r| r.split(" N").next()).map(str::parse::<f64>);
    assert!(matches!(closed, Some(Ok(l)) if l > 40.0 && l < 70.0), "{stdout}");
    let first_line = |f: &str| std::fs::read_to_string(out.join(f)).unwrap().lines().next().unwrap().to_string();
    assert!(first_line("stats.csv").starts_with("t_s,x_m_mean,x_m_std,x_m_q025"));
    assert!(first_line("stats.csv").contains("thrust_cmd_n_mean") && first_line("stats.csv").ends_with("lift_n_max"));
    assert_eq!(first_line("convergence.csv"), "n,delta_p_m_sqrt_s,delta_a_rad_sqrt_s");
    let samples = first_line("samples.csv");
    assert!(samples.starts_with("realization,temperature_K,pressure_Pa,rho_air_kg_m3,rho_he_kg_m3,status,final_x_m,final_y_m,final_z_m"));
    for f in ["figc_position.svg", "figc_attitude_error.svg", "figc_thrust.svg", "hua/stats.csv"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let overlay = std::fs::read_to_string(out.join("figc_position.svg")).unwrap();
    assert!(overlay.contains("santos_cunha: mean") && overlay.contains("hua: mean"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // every figure has a sentence under it, not just its file name
    let captions: Vec<&str> = html.split("<figcaption>").skip(1).map(|c| c.split("</figcaption>").next().unwrap()).collect();
    assert_eq!(captions.len(), 9, "six study figures and three overlays");
    assert!(captions.iter().all(|c| c.split(" (<code>").next().unwrap().split_whitespace().count() >= 6), "{captions:?}");
    assert!(html.contains("<td>threads, wall time</td><td>2,"), "threads unquoted");
    let fig11 = std::fs::read_to_string(out.join("fig11_position.svg")).unwrap();
    assert!(fig11.contains("position z [m]") && fig11.contains("time [s]"));
    // which interval each estimate carries: CLT / Clopper-Pearson over independent draws, a
    // Student-t over the replicates of an LHS, and "not an error estimate" for one LHS design
    let summary = |d: &Path| -> serde_json::Value { serde_json::from_slice(&std::fs::read(d.join("summary.json")).unwrap()).unwrap() };
    let s = summary(&out);
    assert!(s["intervals"].as_str().unwrap().contains("independent realizations: CLT for means"));
    assert_eq!(s["controllers"][0]["rms_tracking_error_m"]["method"]["kind"], "clt");
    assert_eq!(s["controllers"][0]["p_error_last_quarter_below_0_5m"]["method"]["kind"], "clopper_pearson");
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--sampler", "lhs", "--samples", "32", "--out"]).arg(dir.join("lhs")).output().unwrap());
    let s = summary(&dir.join("lhs"));
    assert!(
        s["intervals"].as_str().unwrap().contains("Student-t intervals over the design's 16 independent replicates"),
        "{}",
        s["intervals"]
    );
    assert_eq!(s["replicates"], 16);
    assert_eq!(s["controllers"][0]["rms_tracking_error_m"]["method"], serde_json::json!({"kind": "student_t", "replicates": 16}));
    let html = std::fs::read_to_string(dir.join("lhs/report.html")).unwrap();
    assert!(html.contains("Student-t over 16 replicates"), "the report's tables name the interval");
    let mut one: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&scen).unwrap()).unwrap();
    one["uq"]["replicates"] = 1.into();
    let one_file = dir.join("one_design.json");
    std::fs::write(&one_file, one.to_string()).unwrap();
    ok(bin()
        .arg("uq")
        .arg(&one_file)
        .args(["--quiet", "--sampler", "lhs", "--samples", "32", "--out"])
        .arg(dir.join("lhs1"))
        .output()
        .unwrap());
    let s = summary(&dir.join("lhs1"));
    assert!(s["intervals"].as_str().unwrap().contains("not valid error estimates"));
    assert_eq!(s["controllers"][0]["rms_tracking_error_m"]["method"]["kind"], "as_if_independent");
    // one realization: no mean with an interval, said in words (it read "- m")
    let o = ok(bin().arg("uq").arg(&scen).args(["--samples", "1", "--out"]).arg(dir.join("one")).output().unwrap());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("RMS tracking error - (too few realizations for a mean with an interval);"), "{stdout}");
    assert!(summary(&dir.join("one"))["controllers"][0]["rms_tracking_error_m"].is_null());
}

/// A balloon 20% heavier cannot hover inside the Santos–Cunha force box: `validate` warns
/// before flying, the flight prints FAIL lines naming the violated requirements, summary.json
/// holds the verdicts, and `--check` exits 3 (without it, 0: the flight itself completed).
#[test]
fn a_heavier_balloon_that_cannot_hover_fails_its_requirements_and_check_exits_3() {
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("scenarios/paper_nominal.json")).unwrap()).unwrap();
    let m = s["plant"]["empty_mass_kg"].as_f64().unwrap();
    s["plant"]["empty_mass_kg"] = (1.2 * m).into();
    s["requirements"] = serde_json::json!([
        {"name": "inclination", "metric": "max_inclination_deg", "below": 12},
        {"name": "hold", "metric": "max_tracking_error_m", "window_s": [45, 60], "below": 0.5},
        {"name": "vertical_force_saturation", "metric": "saturated_time_s", "channel": "force_z", "below": 1.0},
        {"name": "floor", "metric": "min_altitude_m", "above": -1.0}
    ]);
    let dir = tmp("heavy");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("heavy.json");
    std::fs::write(&file, s.to_string()).unwrap();
    let v = bin().arg("validate").arg(&file).output().unwrap();
    assert!(v.status.success());
    let warn = String::from_utf8_lossy(&v.stderr);
    assert!(warn.contains("warning") && warn.contains("hover needs") && warn.contains("force_max_n[2]"), "{warn}");
    let out = dir.join("out");
    let plain = bin().arg("simulate").arg(&file).arg("--out").arg(&out).output().unwrap();
    assert_eq!(plain.status.code(), Some(0), "{}", String::from_utf8_lossy(&plain.stderr));
    let text = String::from_utf8_lossy(&plain.stdout);
    for name in ["hold", "vertical_force_saturation", "floor"] {
        assert!(text.lines().any(|l| l.contains("FAIL") && l.contains(name)), "no FAIL line for {name}:\n{text}");
    }
    assert!(text.lines().any(|l| l.contains("PASS") && l.contains("inclination")), "{text}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let reqs = summary["requirements"].as_array().unwrap();
    assert_eq!(reqs.len(), 4);
    let floor = reqs.iter().find(|r| r["name"] == "floor").unwrap();
    assert_eq!(floor["verdict"], "FAIL");
    // margin = value - threshold for an `above` requirement
    let (value, margin) = (floor["value"].as_f64().unwrap(), floor["margin"].as_f64().unwrap());
    assert!((margin - (value + 1.0)).abs() < 1e-12 && value < -1.0, "{floor}");
    let checked = bin().arg("simulate").arg(&file).arg("--check").arg("--out").arg(&out).arg("--quiet").output().unwrap();
    assert_eq!(checked.status.code(), Some(3));
    let e = String::from_utf8_lossy(&checked.stderr);
    assert!(e.contains("requirements failed") && e.contains("floor"), "{e}");
    // the paper's own flight passes its default requirements under --check
    let ok_run = bin().args(["simulate", "paper_nominal", "--check", "--quiet", "--out"]).arg(dir.join("nominal")).output().unwrap();
    assert_eq!(ok_run.status.code(), Some(0), "{}", String::from_utf8_lossy(&ok_run.stderr));
}

/// `airship reliability`: its files, the same bits for one and two threads, and bad input
/// refused with the choices named.
#[test]
fn reliability_writes_its_files_and_refuses_bad_input() {
    let scenario = root().join("scenarios/rare_altitude_offset.json");
    let run = |threads: &str, out: &Path| {
        ok(bin()
            .args([
                "reliability",
                "--quiet",
                "--per-level",
                "40",
                "--p0",
                "0.1",
                "--max-levels",
                "3",
                "--importance",
                "30",
                "--threads",
                threads,
            ])
            .arg(&scenario)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap())
    };
    let (a, b) = (tmp("reliability_1"), tmp("reliability_2"));
    run("1", &a);
    run("2", &b);
    for f in ["reliability.json", "levels.csv", "fig_reliability_levels.svg", "report.html"] {
        assert!(a.join(f).is_file(), "{f}");
    }
    assert_eq!(std::fs::read(a.join("levels.csv")).unwrap(), std::fs::read(b.join("levels.csv")).unwrap());
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(a.join("reliability.json")).unwrap()).unwrap();
    // three levels of 40 flights, the last two from 4 chains of 10 (the seeds are not flown again)
    assert_eq!(doc["flights"], 40 + 2 * 36);
    assert_eq!(doc["levels"].as_array().unwrap().len(), 3);
    assert_eq!(doc["requirement"]["name"], "final_altitude");
    // three levels of 40 cannot reach a 1e-6 event: no violation to centre importance sampling on
    assert_eq!(doc["end"], "max_levels (the estimate is an upper bound)");
    assert!(doc["importance_sampling"]["not_run"].as_str().unwrap().contains("no violation"));
    let levels = std::fs::read_to_string(a.join("levels.csv")).unwrap();
    assert!(levels.starts_with("level,point,margin,u_air_temperature_k,u_air_pressure_pa,air_temperature_k,air_pressure_pa\n"));
    assert_eq!(levels.lines().count(), 1 + 3 * 40);
    let bad = |args: &[&str], needle: &str| {
        let o = bin().arg("reliability").arg(&scenario).args(args).arg("--out").arg(tmp("reliability_bad")).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    };
    bad(&["--requirement", "nope"], "one of: final_altitude");
    bad(&["--p0", "0.7"], "error: --p0: p0 = 0.7: out of range: (0, 0.5]");
    // sizes that would not fit in memory (these aborted the process) or never end
    bad(&["--per-level", "100000000000"], "error: --per-level: per level 100000000000: out of range: 1..=1000000");
    bad(&["--max-levels", "100000"], "error: --max-levels: max levels 100000: out of range: 1..=100");
    bad(&["--importance", "100000000000"], "importance draws 100000000000: out of range");
    bad(&["--p0", "1e-300"], "p0 = 1e-300:");
    bad(&["--per-level", "45"], "error: --per-level/--p0: per level 45 with p0 = 0.1: out of range: N p0 must be a whole number");
    let o = bin().args(["reliability", "paper_nominal", "--out"]).arg(tmp("reliability_nouq")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("a uq block with uncertain inputs is needed"));
}

/// A Sobol' design whose replicates (16 by default) are not powers of two: warned about,
/// refused with --strict, with the nearest sizes that are.
/// Issue: a violation found on level 0 (not rare) got the lognormal interval, which passed 1
/// (9 of 10 flights: [0.72, 1.12]), and importance sampling ran after it and reported 1.44.
#[test]
fn a_likely_violation_is_plain_monte_carlo_with_a_probability_interval() {
    let out = tmp("reliability_likely");
    ok(bin()
        .args(["reliability", "--quiet", "--requirement", "hold", "--per-level", "10"])
        .arg(root().join("scenarios/design_envelope.json"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap());
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("reliability.json")).unwrap()).unwrap();
    let levels = std::fs::read_to_string(out.join("levels.csv")).unwrap();
    let margins: Vec<f64> = levels.lines().skip(1).map(|l| l.split(',').nth(2).unwrap().parse().unwrap()).collect();
    let k = margins.iter().filter(|&&m| m <= 0.0).count();
    assert_eq!((doc["levels"].as_array().unwrap().len(), margins.len()), (1, 10));
    assert!(k >= 1, "a likely violation: {k} of 10");
    let p = &doc["p_violation"];
    let (est, lo, hi) = (p["estimate"].as_f64().unwrap(), p["ci_lo"].as_f64().unwrap(), p["ci_hi"].as_f64().unwrap());
    assert_eq!(est, k as f64 / 10.0);
    assert!(lo < est && est <= hi && hi <= 1.0 && (est < hi || k == 10), "{p}");
    assert!(doc["interval"].as_str().unwrap().contains("Clopper-Pearson"), "{}", doc["interval"]);
    assert!(doc["importance_sampling"]["not_run"].as_str().unwrap().contains("not rare"));
}

#[test]
fn strict_refuses_a_sobol_size_that_is_not_a_power_of_two() {
    for (n, advice) in [("40", "use 32 or 64"), ("48", "use 32 or 64"), ("100", "use 64 or 128")] {
        let o =
            bin().args(["uq", "paper_uq", "--sampler", "sobol", "--samples", n, "--strict", "--out"]).arg(tmp("strict")).output().unwrap();
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("refused by --strict") && err.contains(advice), "{n}: {err}");
    }
    let o = ok(bin()
        .args(["uq", "paper_uq", "--sampler", "sobol", "--samples", "16", "--strict", "--quiet", "--out"])
        .arg(tmp("strict_ok"))
        .output()
        .unwrap());
    assert!(o.status.success());
}

/// `airship sensitivity`: its files and flight count, and a group naming an unknown input refused.
#[test]
fn sensitivity_writes_its_files_and_refuses_an_unknown_input() {
    let scenario = root().join("scenarios/design_envelope.json");
    let out = tmp("sensitivity");
    ok(bin()
        .args(["sensitivity", "--quiet", "--samples", "4", "--bootstrap", "40", "--group", "air=temperature_k,pressure_pa"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap());
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("sensitivity.json")).unwrap()).unwrap();
    // 15 inputs, two of them grouped: 14 groups, 4 (14 + 2) flights
    assert_eq!(doc["groups"].as_array().unwrap().len(), 14);
    assert_eq!(doc["flights"], 4 * 16);
    assert!(out.join("fig_sensitivity_hold_margin.svg").is_file() && out.join("report.html").is_file());
    // the bars are named under them (they were numbered, the names only in the caption)
    let bars = std::fs::read_to_string(out.join("fig_sensitivity_hold_margin.svg")).unwrap();
    assert!(bars.contains(">\nair\n</text>") && bars.contains(">\nwind_speed_m_s\n</text>"), "the groups' names");
    let csv = std::fs::read_to_string(out.join("sensitivity.csv")).unwrap();
    assert!(csv.starts_with("output,group,first_order,first_order_lo,first_order_hi,total,total_lo,total_hi\n"));
    // an output without indices, or with resamples in which it did not vary, says why (a
    // constant output used to be reported as "some flight gave a non-finite value")
    for o in doc["outputs"].as_array().unwrap() {
        let why = o["note"].as_str().unwrap_or("");
        if o["indices"].is_null() {
            assert!(why.contains("one value over the whole design") || why.contains("non-finite"), "{o}");
            assert!(o["undefined_resamples"].is_null(), "{o}");
        } else if o["undefined_resamples"].as_u64().unwrap() > 0 {
            assert!(why.contains("bootstrap resamples"), "{o}");
        } else {
            assert!(o["note"].is_null(), "{o}");
        }
    }
    let o =
        bin().args(["sensitivity", "--group", "x=no_such_input"]).arg(&scenario).arg("--out").arg(tmp("sensitivity_bad")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("no input named no_such_input; the inputs: temperature_k"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // designs and resamples that would not fit in memory (these aborted the process), and too
    // few resamples for a 95% interval (0 gave the estimate as both ends)
    for (args, needle) in [
        (["--samples", "100000000000"], "--samples 100000000000: out of range"),
        (["--bootstrap", "100000000000"], "--bootstrap 100000000000: out of range"),
        (["--bootstrap", "0"], "--bootstrap 0: out of range: 0 bootstrap resamples are too few for 0.95 percentile intervals: at least 40"),
        (["--samples", "1"], "--samples: 1 base points: out of range: at least 2"),
    ] {
        let o = bin().arg("sensitivity").args(args).arg(&scenario).arg("--out").arg(tmp("sensitivity_bad")).output().unwrap();
        let err = fails(o, 2);
        assert!(err.contains(needle) && !err.contains("flying"), "{args:?}: {err}");
    }
}

/// `airship hover-margins`: the healthy row and one per lost rotor; rotor 1's row has the zero
/// margins the hand derivation gives (+x, -y, +z; docs/faults.md), and a scenario that cannot
/// be built is refused with its file named.
#[test]
fn hover_margins_prints_a_row_per_lost_rotor() {
    let o = ok(bin().args(["hover-margins", "paper_nominal"]).output().unwrap());
    let text = String::from_utf8_lossy(&o.stdout);
    let rows: Vec<&str> = text.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| rotor")).collect();
    assert_eq!(rows.len(), 7, "{text}");
    assert!(rows[0].starts_with("| none | yes |") && rows[0].ends_with("| yes |"), "{}", rows[0]);
    let cells: Vec<&str> = rows[1].split('|').map(str::trim).collect();
    assert_eq!(&cells[1..4], ["1", "yes", "0"], "{}", rows[1]);
    assert_eq!((cells[6], cells[7]), ("0", "0"), "-y and +z lost: {}", rows[1]);
    assert!(cells[4].parse::<f64>().unwrap() > 1.0 && cells[8].parse::<f64>().unwrap() > 0.1, "{}", rows[1]);
    assert_eq!(cells[9], "no");
    let o = bin().args(["hover-margins", "no_such_scenario"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// A fault entry out of range is refused naming its field and the allowed range.
#[test]
fn bad_faults_are_refused_with_their_field() {
    let dir = tmp("bad_faults");
    let base: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("scenarios/rotor_failure.json")).unwrap()).unwrap();
    for (fault, needle) in [
        (serde_json::json!({"rotor": 7, "at_s": 1.0, "type": "off"}), "faults[0].rotor"),
        (serde_json::json!({"rotor": 2, "at_s": -1.0, "type": "off"}), "faults[0].at_s"),
        (serde_json::json!({"rotor": 2, "at_s": 1.0, "type": "loss_of_effectiveness"}), "in [0, 1)"),
        (serde_json::json!({"rotor": 2, "at_s": 1.0, "type": "stuck", "effectiveness": 0.5}), "only for type loss_of_effectiveness"),
        (serde_json::json!({"rotor": 2, "at_s": 1.0, "type": "off", "detection_delay_s": -0.1}), "faults[0].detection_delay_s"),
        (serde_json::json!({"rotor": 2, "at_s": 1.0, "type": "melted"}), "unknown variant"),
    ] {
        let mut s = base.clone();
        s["faults"] = serde_json::json!([fault]);
        let f = dir.join("s.json");
        std::fs::write(&f, s.to_string()).unwrap();
        let o = bin().arg("validate").arg(&f).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{fault}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("s.json") && err.contains(needle), "{fault}: {err}");
    }
    // two faults on one rotor
    let mut s = base.clone();
    s["faults"] = serde_json::json!([{"rotor": 2, "at_s": 1.0, "type": "off"}, {"rotor": 2, "at_s": 2.0, "type": "stuck"}]);
    let f = dir.join("s.json");
    std::fs::write(&f, s.to_string()).unwrap();
    let o = bin().arg("validate").arg(&f).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("each rotor at most once"));
}

/// `simulate` of a scenario with a fault writes the rotor-speed figure around it.
#[test]
fn a_faulty_flight_draws_its_rotor_speeds_around_the_fault() {
    let out = tmp("rotor_failure");
    ok(bin().args(["simulate", "--quiet"]).arg(root().join("scenarios/rotor_failure.json")).arg("--out").arg(&out).output().unwrap());
    let svg = std::fs::read_to_string(out.join("fig_rotor_fault.svg")).unwrap();
    assert!(svg.contains("rotor 1 fault") && svg.contains("rotor 1 detected"));
    // a flight without faults writes no such figure (its outputs are those it always had)
    let healthy = tmp("healthy");
    ok(bin().args(["simulate", "--quiet", "paper_nominal", "--out"]).arg(&healthy).output().unwrap());
    assert!(!healthy.join("fig_rotor_fault.svg").exists());
}

/// `airship tune`: its files; the same tuned values for one and two threads; an interrupted
/// search resumed from its journal ends as the whole one did; a foreign journal is refused.
#[test]
fn tune_writes_its_files_resumes_and_refuses_a_foreign_journal() {
    let dir = tmp("tune_in");
    let text = std::fs::read_to_string(root().join("scenarios/tune_santos_cunha.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["tune"]["decisions"] = serde_json::json!([
        {"pointer": "/driver/gains/k1_per_s2/2", "min": 0.2, "max": 3.0},
        {"pointer": "/driver/gains/k2_per_s/2", "min": 0.5, "max": 6.0}
    ]);
    v["tune"]["particles"] = 4.into();
    let file = dir.join("tune.json");
    std::fs::write(&file, v.to_string()).unwrap();
    let run = |out: &Path, threads: &str, extra: &[&str]| {
        let mut c = bin();
        c.args(["tune", file.to_str().unwrap(), "--budget", "60", "--samples", "5", "--validation-samples", "6", "--threads", threads]);
        c.args(extra).arg("--out").arg(out).output().unwrap()
    };
    let (a, b) = (tmp("tune_1"), tmp("tune_2"));
    ok(run(&a, "1", &[]));
    ok(run(&b, "2", &[]));
    for f in ["tuned.json", "tune.json", "trials.csv", "fig_tune_convergence.svg", "report.html", "tune_journal.json"] {
        assert!(a.join(f).exists(), "{f}");
    }
    assert_eq!(read(&a.join("trials.csv")), read(&b.join("trials.csv")), "the same candidates for 1 and 2 threads");
    assert_eq!(read(&a.join("tuned.json")), read(&b.join("tuned.json")));
    // the tuned scenario flies, and holds the tuned values
    let doc: serde_json::Value = serde_json::from_slice(&read(&a.join("tune.json"))).unwrap();
    let tuned: serde_json::Value = serde_json::from_slice(&read(&a.join("tuned.json"))).unwrap();
    assert_eq!(tuned["driver"]["gains"]["k1_per_s2"][2], doc["decisions"][0]["tuned"]);
    assert_eq!(doc["candidates_evaluated"], 12);
    // a journal cut after 5 candidates resumes to the same search
    let journal: serde_json::Value = serde_json::from_slice(&read(&a.join("tune_journal.json"))).unwrap();
    let mut cut = journal.clone();
    cut["trials"] = serde_json::Value::Array(journal["trials"].as_array().unwrap()[..5].to_vec());
    let c = tmp("tune_resumed");
    std::fs::write(c.join("tune_journal.json"), cut.to_string()).unwrap();
    ok(run(&c, "2", &["--resume"]));
    assert_eq!(read(&c.join("trials.csv")), read(&a.join("trials.csv")));
    // another search's journal (another budget) is refused, naming the file; --force replaces it
    let err = fails(
        {
            let mut c = bin();
            c.args(["tune", file.to_str().unwrap(), "--budget", "50", "--samples", "5", "--validation-samples", "6", "--resume", "--out"]);
            c.arg(&a).output().unwrap()
        },
        2,
    );
    assert!(err.contains("tune_journal.json") && err.contains("another search"), "{err}");
    // a budget of 2 candidates pays for neither the swarm (4 particles) nor Nelder-Mead's first
    // simplex (3 points after the start): said, with the budget that would search
    let small_out = tmp("tune_small");
    let mut small = bin();
    small.args(["tune", file.to_str().unwrap(), "--budget", "10", "--samples", "5", "--validation-samples", "6", "--out"]);
    let o = ok(small.arg(&small_out).output().unwrap());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("warning: budget too small to search") && err.contains("at least 4 candidates (--budget 20 at 5"), "{err}");
    // the summary on stdout names the reason without repeating the warning's sentence
    let summary = String::from_utf8_lossy(&o.stdout);
    assert!(summary.contains("(budget too small to search)") && !summary.contains("--budget 20"), "{summary}");
    let small_doc: serde_json::Value = serde_json::from_slice(&read(&small_out.join("tune.json"))).unwrap();
    assert_eq!(small_doc["candidates_evaluated"], 1);
    assert!(small_doc["stop"].as_str().unwrap().starts_with("budget too small"));
    let err = fails(run(&tmp("tune_none"), "2", &["--resume"]), 2);
    assert!(err.contains("no ") && err.contains("to resume"), "{err}");
    // a damaged journal is refused
    std::fs::write(c.join("tune_journal.json"), b"{\"format\": \"airship-tune-journal/1\", \"identity\": ").unwrap();
    let err = fails(run(&c, "2", &["--resume"]), 2);
    assert!(err.contains("damaged or foreign"), "{err}");
    // the Pareto mode: two searches, their answers in pareto.csv and pareto/, a journal each
    let mut pv = v.clone();
    pv["tune"]["pareto"] =
        serde_json::json!({"objective": {"requirement": "inclination", "risk": {"type": "quantile", "level": 0.9}}, "points": 2});
    let pfile = dir.join("pareto.json");
    std::fs::write(&pfile, pv.to_string()).unwrap();
    let p = tmp("tune_pareto");
    let mut c = bin();
    c.args(["tune", pfile.to_str().unwrap(), "--budget", "60", "--samples", "5", "--validation-samples", "6", "--threads", "2", "--out"]);
    ok(c.arg(&p).output().unwrap());
    let csv = String::from_utf8(read(&p.join("pareto.csv"))).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    for f in ["fig_pareto_front.svg", "pareto/tuned_0.json", "pareto/tuned_1.json", "tune_journal_0.json", "tune_journal_1.json"] {
        assert!(p.join(f).exists(), "{f}");
    }
    // search 0 minimises the main objective alone: it is the answer of tuned.json
    assert_eq!(read(&p.join("pareto/tuned_0.json")), read(&p.join("tuned.json")));
    // a bad tune block names its field
    v["tune"]["decisions"][0]["max"] = 0.0.into();
    std::fs::write(&file, v.to_string()).unwrap();
    let err = fails(run(&tmp("tune_bad"), "1", &[]), 2);
    assert!(err.contains("tune.decisions[0].max"), "{err}");
}
