//! Uncertain inputs by JSON Pointer: what validation refuses (naming the pointer) and what a
//! realized world is.

use airship_scenario::{Scenario, UncertainInput};
use serde_json::{Value, json};

fn base() -> Value {
    serde_json::from_str(include_str!("../../../scenarios/paper_uq.json")).unwrap()
}

fn with_uncertain(u: Value) -> Value {
    let mut v = base();
    v["uq"]["uncertain"] = json!([u]);
    v
}

fn refused(v: &Value) -> String {
    match Scenario::from_json("case.json", &v.to_string()) {
        Ok(_) => panic!("accepted: {}", v["uq"]),
        Err(e) => e.to_string(),
    }
}

#[test]
fn pointers_that_reach_no_number_are_refused_naming_the_pointer() {
    let cases = [
        (
            json!({"pointer": "/plant/empty_mass", "prior": {"support": [9.0, 10.0]}}),
            vec!["uq.uncertain[0].pointer", "/plant/empty_mass", "has no 'empty_mass'"],
        ),
        (
            json!({"pointer": "/plant/inertia_kg_m2", "prior": {"support": [1.0, 2.0]}}),
            vec!["/plant/inertia_kg_m2", "a pointer to a number", "an array"],
        ),
        (json!({"pointer": "/driver/type", "prior": {"support": [1.0, 2.0]}}), vec!["/driver/type", "a string"]),
        (
            json!({"pointer": "/simulation/t_final_s", "prior": {"support": [1.0, 2.0]}}),
            vec!["/simulation/t_final_s", "cannot be uncertain"],
        ),
        (json!({"pointer": "plant/empty_mass_kg", "prior": {"support": [9.0, 10.0]}}), vec!["starting with '/'"]),
        (json!({"pointer": "/wind/mean_speed_m_s", "prior": {"support": [0.0, 1.0]}}), vec!["/wind/mean_speed_m_s", "wind block"]),
        (
            json!({"pointer": "/driver/gains/k1_per_s2/2", "prior": {"support": [0.5, 1.0]}, "perturbs": "plant"}),
            vec!["/driver/gains/k1_per_s2/2", "perturbs controller"],
        ),
    ];
    for (u, expect) in cases {
        let m = refused(&with_uncertain(u.clone()));
        assert!(m.starts_with("case.json"), "{m}");
        for e in expect {
            assert!(m.contains(e), "{u}: message lacks '{e}': {m}");
        }
    }
}

/// An impossible prior is shown as the file writes it (its JSON), not as the program's
/// internal record (`Knowledge { support: Some(..), .., probabilities: None }` before).
#[test]
fn an_impossible_prior_is_quoted_as_the_file_writes_it() {
    let m = refused(&with_uncertain(json!({"pointer": "/plant/empty_mass_kg", "prior": {"support": [9.1, 9.7], "mean": 9.4, "std": 5.0}})));
    assert!(m.contains(r#"uq.uncertain[0].prior = {"support":[9.1,9.7],"mean":9.4,"std":5.0}"#), "{m}");
    assert!(!m.contains("Knowledge") && !m.contains("None"), "{m}");
    // the field once, then what is allowed
    assert_eq!(m.matches("uq.uncertain[0].prior").count(), 1, "{m}");
    assert!(m.contains(": out of range: std 5 is too large for mean 9.4 on [9.1, 9.7]"), "{m}");
}

#[test]
fn a_prior_whose_draws_leave_the_field_s_range_is_refused() {
    // a normal empty mass that can draw a negative mass
    let m = refused(&with_uncertain(json!({"pointer": "/plant/empty_mass_kg", "prior": {"mean": 9.0, "std": 2.0}})));
    assert!(m.contains("uq.uncertain[0].prior") && m.contains("/plant/empty_mass_kg") && m.contains("empty_mass_kg"), "{m}");
    assert!(m.contains("> 0"), "{m}");
    // a uniform semi-minor axis reaching beyond the semi-major one (an impossible hull)
    let m = refused(&with_uncertain(json!({"pointer": "/plant/semi_minor_axis_m", "prior": {"support": [0.7, 1.3]}})));
    assert!(m.contains("semi_minor_axis_m") && m.contains("semi_major_axis_m"), "{m}");
    // the same input twice
    let mut v = base();
    v["uq"]["uncertain"] = json!([
        {"pointer": "/plant/cb_offset_m", "prior": {"support": [0.8, 0.9]}},
        {"pointer": "/plant/cb_offset_m", "prior": {"support": [0.8, 0.9]}}
    ]);
    assert!(refused(&v).contains("uncertain once"));
    // a name samples.csv already has
    let m = refused(&with_uncertain(json!({"pointer": "/plant/cb_offset_m", "name": "status", "prior": {"support": [0.8, 0.9]}})));
    assert!(m.contains("uq.uncertain[0].name"), "{m}");
}

#[test]
fn a_correlation_matrix_that_is_not_positive_definite_is_refused() {
    let mut v = base();
    v["uq"]["uncertain"] = json!([
        {"pointer": "/plant/cb_offset_m", "prior": {"support": [0.8, 0.9]}},
        {"pointer": "/plant/empty_mass_kg", "prior": {"support": [9.0, 9.8]}}
    ]);
    v["uq"]["correlation"] = json!({"inputs": ["temperature_k", "plant.cb_offset_m", "/plant/empty_mass_kg"],
        "matrix": [[1.0, 0.9, 0.9], [0.9, 1.0, -0.9], [0.9, -0.9, 1.0]]});
    let m = refused(&v);
    assert!(m.contains("uq.correlation.matrix") && m.contains("not positive definite"), "{m}");
    v["uq"]["correlation"]["inputs"][1] = json!("humidity");
    let m = refused(&v);
    assert!(m.contains("uq.correlation.inputs[1]") && m.contains("humidity"), "{m}");
    // a valid one loads
    v["uq"]["correlation"] = json!({"inputs": ["plant.cb_offset_m", "temperature_k"], "matrix": [[1.0, 0.5], [0.5, 1.0]]});
    Scenario::from_json("ok.json", &v.to_string()).unwrap();
}

/// A realized world holds the values at their pointers: the truth for `plant`, the controller's
/// model for `controller` (its nominal atmosphere for an `/atmosphere` field), both for `both`.
#[test]
fn a_world_takes_each_value_where_its_input_says() {
    let mut v = base();
    v["uq"]["uncertain"] = json!([
        {"pointer": "/plant/empty_mass_kg", "prior": {"support": [9.0, 9.8]}},
        {"pointer": "/plant/volume_m3", "prior": {"support": [5.0, 5.6]}, "perturbs": "controller"},
        {"pointer": "/driver/gains/k1_per_s2/2", "prior": {"support": [0.5, 1.0]}}
    ]);
    let s = Scenario::from_json("w.json", &v.to_string()).unwrap();
    let inputs: Vec<&UncertainInput> = s.priors().inputs.iter().collect();
    assert_eq!(inputs.len(), 5, "temperature and pressure (uq.inputs) first, then uq.uncertain");
    assert_eq!(inputs[2].name, "plant.empty_mass_kg");
    let w = s.world(&[(inputs[2], 9.5), (inputs[3], 5.4), (inputs[4], 0.9), (inputs[1], 99_000.0)]).unwrap();
    assert_eq!(w.params.empty_mass_kg, 9.5);
    assert_eq!(w.params.volume_m3, 5.3, "the belief's volume is not the truth's");
    assert_eq!(w.atmosphere.pressure_pa, 99_000.0);
    assert!(w.drivers.is_some(), "a belief input gives realized drivers");
    let w = s.world(&[(inputs[2], 9.5)]).unwrap();
    assert!(w.drivers.is_none(), "plant-only inputs fly the validated drivers");
    // a world that cannot be built says why
    let e = s.world(&[(inputs[2], -1.0)]).unwrap_err();
    assert!(e.contains("empty_mass_kg"), "{e}");
}

/// One rotor's coefficient, addressed in a file that gives one shared value: the six are spread
/// out and only that rotor's changes; the controller keeps the shared nominal value.
#[test]
fn one_rotor_s_coefficient_can_be_uncertain() {
    let mut v = base();
    v["uq"]["uncertain"] = json!([
        {"pointer": "/plant/thrust_coeff_n_per_rad2_s2/3", "name": "k_f_rotor4", "prior": {"mean": 1.2838e-5, "std": 3e-7}},
        {"pointer": "/plant/rotor_time_constant_s/0", "prior": {"support": [0.008, 0.012]}}
    ]);
    let s = Scenario::from_json("r.json", &v.to_string()).unwrap();
    let inputs: Vec<&UncertainInput> = s.priors().inputs.iter().collect();
    assert_eq!(inputs[3].name, "plant.rotor_time_constant_s[0]");
    let w = s.world(&[(inputs[2], 1.1e-5), (inputs[3], 0.009)]).unwrap();
    assert_eq!(w.params.thrust_coeff_n_per_rad2_s2.each(), [1.2838e-5, 1.2838e-5, 1.2838e-5, 1.1e-5, 1.2838e-5, 1.2838e-5]);
    assert_eq!(w.params.rotor_time_constant_s.each(), [0.009, 0.01, 0.01, 0.01, 0.01, 0.01]);
    assert!(w.drivers.is_none());
    // a negative coefficient for one rotor is refused, naming the rotor
    let e = s.world(&[(inputs[2], -1e-6)]).unwrap_err();
    assert!(e.contains("thrust_coeff_n_per_rad2_s2[3]"), "{e}");
    // the whole shared value and one rotor of it at once: the rotor's pointer reaches into the
    // spread array, the whole one is then not a number
    v["uq"]["uncertain"] = json!([
        {"pointer": "/plant/thrust_coeff_n_per_rad2_s2", "prior": {"support": [1.2e-5, 1.3e-5]}},
        {"pointer": "/plant/thrust_coeff_n_per_rad2_s2/3", "prior": {"support": [1.2e-5, 1.3e-5]}}
    ]);
    assert!(Scenario::from_json("r.json", &v.to_string()).is_err());
}
