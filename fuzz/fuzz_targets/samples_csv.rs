//! Any bytes as a `--samples-from` CSV: rows or a clear error, never a panic. Read twice: with
//! the paper's columns only, and with one named input column (`plant.empty_mass_kg`) required.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for names in [Vec::new(), vec!["plant.empty_mass_kg".to_string()]] {
        if let Ok(rows) = airship_scenario::study::parse_samples_csv("fuzz.csv", data, &names) {
            assert!(!rows.is_empty());
            assert!(rows.iter().all(|r| r.temperature_k.is_finite() && r.temperature_k > 0.0 && r.pressure_pa.is_finite() && r.pressure_pa > 0.0));
            assert!(rows.iter().all(|r| r.values.len() == names.len() && r.values.iter().all(|x| x.is_finite())));
        }
    }
});
