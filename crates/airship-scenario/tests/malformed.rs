//! The malformed-scenario suite: each broken scenario is refused at load time with a
//! message naming the file, the field path and the allowed range (or the line and
//! column of a syntax error). None may panic.

use airship_scenario::{Scenario, ScenarioError};
use serde_json::Value;

fn base() -> Value {
    serde_json::from_str(include_str!("../../../scenarios/paper_uq.json")).unwrap()
}

fn set(v: &mut Value, path: &str, x: Value) {
    let mut cur = v;
    let parts: Vec<&str> = path.split('.').collect();
    for p in &parts[..parts.len() - 1] {
        cur = match p.parse::<usize>() {
            Ok(i) => &mut cur[i],
            Err(_) => &mut cur[*p],
        };
    }
    let last = parts[parts.len() - 1];
    match last.parse::<usize>() {
        Ok(i) => cur[i] = x,
        Err(_) => cur[last] = x,
    }
}

fn remove(v: &mut Value, path: &str) {
    let (parent, key) = path.rsplit_once('.').unwrap_or(("", path));
    let mut cur = v;
    for p in parent.split('.').filter(|p| !p.is_empty()) {
        cur = &mut cur[p];
    }
    cur.as_object_mut().unwrap().remove(key);
}

fn refused(text: &str) -> String {
    match std::panic::catch_unwind(|| Scenario::from_json("case.json", text)) {
        Ok(Ok(_)) => panic!("accepted:\n{text}"),
        Ok(Err(e)) => {
            let m = e.to_string();
            assert!(m.starts_with("case.json"), "message does not name the file: {m}");
            m
        }
        Err(_) => panic!("panicked on:\n{text}"),
    }
}

/// (what to change, new value, substrings the message must contain)
fn cases() -> Vec<(&'static str, Value, &'static [&'static str])> {
    use serde_json::json;
    vec![
        ("plant.empty_mass_kg", json!(-1.0), &["plant.empty_mass_kg", "> 0"]),
        ("plant.volume_m3", json!(0.0), &["plant.volume_m3", "> 0"]),
        ("plant.semi_minor_axis_m", json!(1.5), &["plant.semi_minor_axis_m", "oblate"]),
        ("plant.semi_major_axis_m", json!(-1.25), &["plant.semi_major_axis_m", "> 0"]),
        ("plant.inertia_kg_m2", json!([2.0, -1.0, 2.0]), &["plant.inertia_kg_m2[1]", "> 0"]),
        ("plant.inertia_kg_m2", json!([2.0, 2.0]), &["plant.inertia_kg_m2", "length 3"]),
        ("plant.rotor_time_constant_s", json!(0.0), &["plant.rotor_time_constant_s", "> 0"]),
        ("plant.thrust_coeff_n_per_rad2_s2", json!(0.0), &["plant.thrust_coeff_n_per_rad2_s2", "> 0"]),
        ("plant.rotor_speed_max_rad_s", json!(-5.0), &["plant.rotor_speed_max_rad_s", "> 0"]),
        ("plant.gravity_m_s2", json!("9.81"), &["plant.gravity_m_s2", "invalid type"]),
        ("plant.added_mass_rotational", json!("fancy"), &["plant.added_mass_rotational", "paper_eq25"]),
        ("plant.mass_kg", json!(3.0), &["plant", "unknown field `mass_kg`"]),
        ("atmosphere.temperature_k", json!(-10.0), &["atmosphere.temperature_k", "> 0"]),
        ("nominal_atmosphere.pressure_pa", json!(0.0), &["nominal_atmosphere.pressure_pa", "> 0"]),
        ("simulation.t_final_s", json!(0.0), &["simulation.t_final_s", "> 0"]),
        ("simulation.t_final_s", json!(-60.0), &["simulation.t_final_s", "> 0"]),
        ("simulation.control_period_s", json!(0.0), &["simulation.control_period_s", "> 0"]),
        ("simulation.substeps", json!(0), &["simulation.substeps", "1..="]),
        ("simulation.substeps", json!(-1), &["simulation.substeps", "invalid value"]),
        ("simulation.output_interval_s", json!(0.0015), &["simulation.output_interval_s", "multiple of control_period_s"]),
        ("simulation.t_final_s", json!(60.005), &["simulation.t_final_s", "multiple of output_interval_s"]),
        ("simulation.dt", json!(0.001), &["simulation", "unknown field `dt`"]),
        ("simulation.t_final_s", json!(1e7), &["simulation.t_final_s", "at most 1000000 output intervals"]),
        ("simulation.control_period_s", json!(1e-300), &["simulation.output_interval_s", "at most 1e10 control periods"]),
        // a sensor field is blamed on itself, not on the first prior (whose extremes are
        // checked on worlds built with the sensors)
        (
            "sensors",
            json!({"seed": 1, "gnss": {"rate_hz": 1e300, "position_noise_m": [0.3, 0.3, 0.5], "bias_m": [0.0, 0.0, 0.0], "latency_s": 0.0},
                   "imu": {"gyro_noise_rad_s": 0.0, "gyro_bias_rad_s": [0.0, 0.0, 0.0], "gyro_bias_walk_rad_s_sqrt_s": 0.0, "accel_noise_m_s2": 0.03}}),
            &["case.json: sensors.gnss.rate_hz = 1e300", "whole number of control periods"],
        ),
        ("driver.type", json!("pid"), &["driver", "unknown variant `pid`"]),
        ("driver.gains.k1_per_s2", json!([0.5, 0.0, 0.7]), &["driver.gains.k1_per_s2[1]", "> 0"]),
        ("driver.gains.torque_max_nm", json!([16.3, 14.1, -0.58]), &["driver.gains.torque_max_nm[2]", "> 0"]),
        ("driver.gains.force_max_n", json!([5.8, -6.0, 54.6]), &["driver.gains.force_max_n[1]", "force_min_n"]),
        ("driver.gains.force_min_n", json!([-5.8, -5.8, -1.0]), &["driver.gains.force_min_n[2]", "> 0"]),
        ("driver.gains.max_inclination_deg", json!(95.0), &["driver.gains.max_inclination_deg", "(0, 90)"]),
        ("reference.speed_m_s", json!(0.0), &["reference.speed_m_s", "> 0"]),
        ("reference.waypoints.0.hold_s", json!(-1.0), &["reference.waypoints[0].hold_s", ">= 0"]),
        ("reference.waypoints.1.position_m", json!([1.0, 2.0]), &["reference", "length 3"]),
        ("reference.type", json!("spiral"), &["reference", "unknown variant `spiral`"]),
        ("uq.samples", json!(0), &["uq.samples", ">= 1"]),
        ("uq.sampler", json!("quasi"), &["uq.sampler", "unknown variant `quasi`"]),
        ("uq.inputs.temperature_k", json!({"support": [313.15, 273.15]}), &["uq.inputs.temperature_k", "min < max"]),
        ("uq.inputs.temperature_k", json!({"support": [-10.0, 313.15]}), &["uq.inputs.temperature_k", "physically possible", "> 0"]),
        ("uq.inputs.pressure_pa", json!({"support": [0.0, 101325.0]}), &["uq.inputs.pressure_pa", "physically possible", "> 0"]),
        (
            "uq.inputs.pressure_pa",
            json!({"support": [78415.0, 101325.0], "mean": 200000.0}),
            &["uq.inputs.pressure_pa", "inside the support"],
        ),
        ("uq.inputs.pressure_pa", json!({"mean": 90000.0, "std": -1.0}), &["uq.inputs.pressure_pa", "std"]),
        ("uq.inputs.pressure_pa", json!({"std": 100.0}), &["uq.inputs.pressure_pa", "state one of"]),
        ("uq.inputs.humidity", json!({"support": [0.0, 1.0]}), &["uq.inputs", "unknown field `humidity`"]),
        ("uq.chunk", json!(0), &["uq.chunk", ">= 1"]),
        ("uq.inputs.wind_speed_m_s", json!({"support": [0.0, 4.0]}), &["uq.inputs.wind_speed_m_s", "wind block"]),
    ]
}

#[test]
fn every_malformed_scenario_is_refused_with_a_precise_message() {
    let cases = cases();
    assert!(cases.len() >= 30);
    for (path, value, expect) in cases {
        let mut v = base();
        set(&mut v, path, value.clone());
        let m = refused(&serde_json::to_string_pretty(&v).unwrap());
        for e in expect {
            assert!(m.contains(e), "case {path} = {value}: message lacks '{e}':\n  {m}");
        }
    }
}

/// Issue (stop 44): `uq.compare` had no bound; each controller in it flies every realization and
/// keeps its own statistics (about 20 MB each at the paper's timing), so a list of a thousand
/// ran out of memory. Sixteen are allowed, seventeen refused, naming the field.
#[test]
fn a_comparison_of_more_than_sixteen_controllers_is_refused() {
    let with = |k: usize| {
        let mut v = base();
        let driver = v["driver"].clone();
        v["uq"]["compare"] = Value::Array(vec![driver; k]);
        serde_json::to_string_pretty(&v).unwrap()
    };
    assert!(Scenario::from_json("case.json", &with(16)).is_ok());
    let m = match Scenario::from_json("case.json", &with(17)) {
        Ok(_) => panic!("17 compared controllers accepted"),
        Err(e) => e.to_string(),
    };
    assert!(m.starts_with("case.json") && m.contains("uq.compare") && m.contains("17 controllers") && m.contains("at most 16"), "{m}");
}

/// Issue (stop 44): requirement names became file names after a lossy rewrite, so "x y" and
/// "x_y" wrote the same figure and the run failed after its last flight; a name with a comma,
/// a quote or a newline went into CSV headers and terminal lines as it was. Names are now
/// letters, digits, `_ - .`, at most 64 characters, unique ignoring case.
#[test]
fn requirement_names_are_safe_file_names_used_once() {
    let with = |names: &[&str]| {
        let mut v = base();
        v["requirements"] =
            Value::Array(names.iter().map(|n| serde_json::json!({"name": n, "metric": "max_inclination_deg", "below": 12.0})).collect());
        serde_json::to_string_pretty(&v).unwrap()
    };
    let long = "r".repeat(64);
    for ok in [&["hold", "hold_2", "Höhe", "a.b-c"][..], &[long.as_str()]] {
        assert!(Scenario::from_json("case.json", &with(ok)).is_ok(), "{ok:?}");
    }
    let too_long = "r".repeat(65);
    for (names, at) in [
        (&["x y"][..], 0),
        (&["a,b"], 0),
        (&["ok", "quo\"te"], 1),
        (&["line\nbreak"], 0),
        (&[""], 0),
        (&[too_long.as_str()], 0),
        (&["a/b"], 0),
        (&["hold", "Hold"], 1),
    ] {
        let m = match Scenario::from_json("case.json", &with(names)) {
            Ok(_) => panic!("{names:?} accepted"),
            Err(e) => e.to_string(),
        };
        assert!(m.contains(&format!("requirements[{at}].name")) && m.contains("letters, digits") && m.contains("ignoring case"), "{m}");
    }
}

/// Issue (stop 44): a decision on an integer field (`/simulation/substeps`) passed validation and
/// then failed as "tune = : out of range: invalid type: floating point" (no decision named),
/// since a search sets real numbers. It is refused at load time, naming the decision.
#[test]
fn a_decision_on_an_integer_field_is_refused_naming_it() {
    let mut v: Value = serde_json::from_str(include_str!("../../../scenarios/tune_santos_cunha.json")).unwrap();
    assert!(Scenario::from_json("case.json", &v.to_string()).is_ok());
    v["tune"]["decisions"][1]["pointer"] = "/simulation/substeps".into();
    let m = refused(&v.to_string());
    assert!(m.contains("tune.decisions[1].pointer") && m.contains("/simulation/substeps") && m.contains("any real number"), "{m}");
}

#[test]
fn syntax_errors_give_line_and_column() {
    let text = include_str!("../../../scenarios/paper_nominal.json").replacen("\"volume_m3\": 5.3,", "\"volume_m3\": 5.3,,", 1);
    let m = refused(&text);
    let line = text.lines().position(|l| l.contains("5.3,,")).unwrap() + 1;
    assert!(m.starts_with(&format!("case.json:{line}:")), "{m}");
    let truncated = &include_str!("../../../scenarios/paper_nominal.json")[..200];
    assert!(refused(truncated).contains("EOF"));
    assert!(refused("").contains("case.json:1:"));
    let m = refused("[]");
    assert!(m.contains("case.json:1:") && m.contains("struct Scenario"), "{m}");
}

#[test]
fn missing_required_fields_are_named() {
    for (path, expect) in
        [("simulation", "missing field `simulation`"), ("driver", "missing field `driver`"), ("uq.seed", "missing field `seed`")]
    {
        let mut v = base();
        remove(&mut v, path);
        let m = refused(&serde_json::to_string(&v).unwrap());
        assert!(m.contains(expect), "{path}: {m}");
    }
    let mut v = base();
    remove(&mut v, "reference");
    assert!(refused(&serde_json::to_string(&v).unwrap()).contains("reference"));
}

#[test]
fn open_loop_study_and_bad_rotor_steps_are_refused() {
    let ol: Value = serde_json::from_str(include_str!("../../../scenarios/open_loop_rotor_step.json")).unwrap();
    let mut v = ol.clone();
    set(&mut v, "driver.steps.0.rotors", serde_json::json!([1, 7]));
    assert!(refused(&v.to_string()).contains("driver.steps[0].rotors"));
    let mut v = ol.clone();
    set(&mut v, "driver.steps.0.end_s", serde_json::json!(0.5));
    assert!(refused(&v.to_string()).contains("driver.steps[0].end_s"));
    let mut v = ol;
    v["uq"] = base()["uq"].clone();
    assert!(refused(&v.to_string()).contains("driver.type"));
    let e = Scenario::from_file(std::path::Path::new("/nonexistent/x.json")).unwrap_err();
    assert!(matches!(e, ScenarioError::Io { .. }) && e.to_string().contains("/nonexistent/x.json"));
    // a stream that never ends is refused after the limit, not read into memory for ever
    for e in [
        Scenario::from_file(std::path::Path::new("/dev/zero")).unwrap_err(),
        airship_scenario::AnyScenario::from_file(std::path::Path::new("/dev/zero")).unwrap_err(),
    ] {
        assert!(
            matches!(e, ScenarioError::TooLarge { limit_bytes: airship_scenario::MAX_SCENARIO_BYTES, .. })
                && e.to_string().contains("/dev/zero"),
            "{e}"
        );
    }
    // a file of exactly the limit is read (and is not JSON); one byte more is refused unparsed
    let dir = std::env::temp_dir().join(format!("airship-large-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let at = dir.join("at_limit.json");
    std::fs::write(&at, vec![b' '; airship_scenario::MAX_SCENARIO_BYTES as usize]).unwrap();
    assert!(matches!(Scenario::from_file(&at).unwrap_err(), ScenarioError::Parse { .. }));
    let over = dir.join("over.json");
    std::fs::write(&over, vec![b' '; airship_scenario::MAX_SCENARIO_BYTES as usize + 1]).unwrap();
    assert!(matches!(Scenario::from_file(&over).unwrap_err(), ScenarioError::TooLarge { .. }));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn wind_blocks_and_wind_priors_are_checked() {
    let w: Value = serde_json::from_str(include_str!("../../../scenarios/paper_uq_wind.json")).unwrap();
    for (path, value, expect) in [
        ("uq.inputs.wind_speed_m_s", serde_json::json!({"support": [-1.0, 4.0]}), "uq.inputs.wind_speed_m_s"),
        ("wind.mean_speed_m_s", serde_json::json!(-2.0), "wind.mean_speed_m_s"),
        ("wind.dryden.length_m", serde_json::json!([30.0, 0.0, 5.0]), "wind.dryden.length_m[1]"),
        ("wind.dryden.sigma_m_s", serde_json::json!([0.3, -0.3, 0.1]), "wind.dryden.sigma_m_s[1]"),
        // a warm-up that would never end, and a filter unstable at the 1 ms control period
        ("wind.dryden.length_m", serde_json::json!([30.0, 1e300, 5.0]), "wind.dryden.length_m[1] = 1e300: out of range: at most"),
        ("wind.dryden.length_m", serde_json::json!([30.0, 30.0, 1e-4]), "wind.dryden.length_m[2] = 0.0001: out of range: more than"),
        // an uncertain length whose highest draw the filter cannot warm up
        (
            "uq.uncertain",
            serde_json::json!([{"pointer": "/wind/dryden/length_m/1", "prior": {"support": [10.0, 1e9]}}]),
            "wind.dryden.length_m[1] = 1000000000: out of range: at most",
        ),
        ("plant.hull_drag.cd_axial", serde_json::json!(-0.7), "plant.hull_drag.cd_axial"),
    ] {
        let mut v = w.clone();
        set(&mut v, path, value);
        let m = refused(&v.to_string());
        assert!(m.contains(expect), "{path}: {m}");
    }
}
