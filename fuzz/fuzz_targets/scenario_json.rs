//! Any bytes as a scenario file: parse, validate, and for a valid study prepare it (one
//! realization drawn). Nothing may panic, hang or allocate without bound; errors are values.
#![no_main]

use airship_scenario::study::{Study, StudyOptions};
use airship_scenario::{AnyScenario, AnyValidated};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(AnyValidated::Airship(s)) = AnyScenario::from_json("fuzz.json", text) {
        let _ = s.hash();
        if s.uq.is_some() {
            let opts = StudyOptions { samples: Some(1), threads: 1, ..StudyOptions::default() };
            if let Ok(study) = Study::new(&s, &opts) {
                let _ = study.input(0);
            }
        }
    }
});
