//! Any bytes as a `--samples-from` CSV: rows or a clear error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(rows) = airship_scenario::study::parse_samples_csv("fuzz.csv", data) {
        assert!(!rows.is_empty());
        assert!(rows.iter().all(|(t, p, _)| t.is_finite() && *t > 0.0 && p.is_finite() && *p > 0.0));
    }
});
