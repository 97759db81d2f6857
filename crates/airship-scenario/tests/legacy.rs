//! Scenario files written before the Hua keys had units and the two-way choices had names
//! still load, to the same scenario as the current spelling.

use airship_scenario::{AnyScenario, AnyValidated};

/// The shipped file with every renamed key and named choice written the old way.
fn old_spelling(text: &str) -> String {
    let mut s = text.to_string();
    for (new, old) in [
        ("\"sigma\": \"tanh\"", "\"sigma_tanh\": true"),
        ("\"integrator\": \"bounded\"", "\"integral\": true"),
        ("\"integrator\": \"off\"", "\"integral\": false"),
        ("\"thrust\": \"unidirectional\"", "\"unidirectional\": true"),
        ("\"k1_s_per_m\"", "\"k1\""),
        ("\"kz_per_s\"", "\"kz\""),
        ("\"sat_radius_m_s2\"", "\"sat_m\""),
        ("\"tau_m_s2\"", "\"tau\""),
    ] {
        s = s.replace(new, old);
    }
    s
}

#[test]
fn old_hua_scenarios_load_to_the_same_scenario() {
    let files = [
        include_str!("../../../scenarios/paper_nominal_hua.json"),
        include_str!("../../../scenarios/hua_sim1_no_integral.json"),
        include_str!("../../../scenarios/hua_sim2_spiral.json"),
        include_str!("../../../scenarios/paper_uq_compare.json"),
    ];
    for text in files {
        let old = old_spelling(text);
        assert_ne!(old, text, "the file uses the current spelling");
        assert!(old.contains("\"integral\"") || old.contains("\"unidirectional\""));
        let hash = |t: &str| match AnyScenario::from_json("f.json", t).unwrap() {
            AnyValidated::Airship(s) => s.hash(),
            AnyValidated::Vtol(s) => s.hash(),
        };
        assert_eq!(hash(&old), hash(text));
    }
}

#[test]
fn a_choice_that_is_neither_name_nor_boolean_is_refused_with_the_names() {
    let text = include_str!("../../../scenarios/paper_nominal_hua.json").replace("\"integrator\": \"bounded\"", "\"integrator\": \"yes\"");
    let e = AnyScenario::from_json("f.json", &text).unwrap_err().to_string();
    // (inside the tagged `driver` the path stops at `driver`: serde buffers a tagged enum)
    assert!(e.contains("f.json") && e.contains("`yes`") && e.contains("bounded") && e.contains("off"), "{e}");
}
