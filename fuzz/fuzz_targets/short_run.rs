//! Any valid scenario runs a few steps to a status without panicking, whatever its numbers.
#![no_main]

use echelon_sim::engine::{Observer, Simulation};
use echelon_sim::metrics::MetricsObserver;
use echelon_scenario::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(mut s) = Scenario::parse_toml(&text) else {
        return;
    };
    if s.validate().is_err() || s.followers().len() > 8 {
        return;
    }
    // At most 20 steps (still valid: the checks that involve the horizon only loosen).
    s.time.horizon = s.time.h * (s.time.steps().min(20) as f64);
    s.metrics.iae_from = s.metrics.iae_from.min(s.time.horizon);
    if s.validate().is_err() {
        return;
    }
    let mut sim = Simulation::new(&s).expect("a validated scenario builds");
    let mut metrics = MetricsObserver::new(&s);
    let status = {
        let mut obs: [&mut dyn Observer; 1] = [&mut metrics];
        sim.run(&mut obs)
    };
    let summary = metrics.summary(&s, &status, &sim.trigger_stats());
    serde_json::to_string(&summary).expect("a summary always serialises");
});
