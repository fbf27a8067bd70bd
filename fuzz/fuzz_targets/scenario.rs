//! Any bytes as a scenario file: parsing, validation and the diagnostics that explain a
//! refusal must never panic, and whatever validates must serialise and parse back.
#![no_main]

use echelon_scenario::scenario::{Scenario, ScenarioError};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match Scenario::parse_toml(&text) {
        Err(e) => {
            let _ = e.explain(&text);
        }
        Ok(s) => match s.validate() {
            Err(e) => {
                let _ = ScenarioError::Invalid(e).explain(&text);
            }
            Ok(()) => {
                let _ = s.graph();
                let back = Scenario::from_toml(&s.to_toml())
                    .expect("a validated scenario's resolved TOML parses and validates");
                assert_eq!(back, s.resolved(), "the resolved scenario round-trips");
            }
        },
    }
});
