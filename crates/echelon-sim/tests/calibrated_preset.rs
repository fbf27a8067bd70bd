//! The calibrated trigger preset (`calibrated_triggers`) against the outcome its calibration
//! recorded (issue #16).
use echelon_scenario::paper;
use echelon_scenario::presets::apply_preset;
use echelon_scenario::scenario::Scenario;
use echelon_sim::engine::Simulation;
use echelon_sim::metrics::{MetricsObserver, Summary};

// The calibration's target, with the definitions of `echelon calibrate`
// (crates/echelon/src/calibrate.rs: `objective`, `Evaluation::fleet_mean`,
// `paper_fleet_means`, `Evaluation::miss`). That module is in the binary crate, which this
// crate cannot see, so they are restated here, step for step.

/// Mean inter-event times \[s\] per UAV, \[heading, velocity\], as the calibration reads them
/// (`objective`): the follower with id k + 1 for Table 2 row k, fields
/// `events.heading.mean` and `events.velocity.mean`, NaN when missing.
fn per_uav_means(summary: &Summary) -> Vec<[f64; 2]> {
    (0..paper::TABLE2.len())
        .map(|k| {
            let agent = summary.agents.iter().find(|a| a.id == k + 1);
            [
                agent
                    .and_then(|a| a.events.heading.mean)
                    .unwrap_or(f64::NAN),
                agent
                    .and_then(|a| a.events.velocity.mean)
                    .unwrap_or(f64::NAN),
            ]
        })
        .collect()
}

/// The fleet average of each column (`Evaluation::fleet_mean`): the plain mean over UAVs.
fn fleet_means(means: &[[f64; 2]]) -> [f64; 2] {
    let n = means.len() as f64;
    [0, 1].map(|c| means.iter().map(|m| m[c]).sum::<f64>() / n)
}

/// The paper's fleet averages (`paper_fleet_means`): the mean over UAVs of Table 2's
/// averages, 0.1217 s heading and 0.1093 s velocity.
fn paper_fleet_means() -> [f64; 2] {
    let n = paper::TABLE2.len() as f64;
    [
        paper::TABLE2.iter().map(|r| r.heading[2]).sum::<f64>() / n,
        paper::TABLE2.iter().map(|r| r.velocity[2]).sum::<f64>() / n,
    ]
}

/// |ln(ours / paper)| per loop (`Evaluation::miss`), ∞ when undefined.
fn misses(fleet: [f64; 2]) -> [f64; 2] {
    let paper = paper_fleet_means();
    [0, 1].map(|c| {
        if fleet[c].is_finite() && fleet[c] > 0.0 {
            (fleet[c] / paper[c]).ln().abs()
        } else {
            f64::INFINITY
        }
    })
}

/// The calibration's scenario (`base_scenario`: the paper's, 100 s, `paper_faithful`)
/// with `extra` presets applied, run without writing anything; its fleet averages.
fn fleet_means_of(extra: &[&str]) -> [f64; 2] {
    let mut s = Scenario::paper();
    for p in std::iter::once(&"paper_faithful").chain(extra) {
        apply_preset(&mut s, p).unwrap();
    }
    s.validate().unwrap();
    assert_eq!(s.time.horizon, 100.0, "the calibration runs 100 s");
    let mut sim = Simulation::new(&s.clone().validated().unwrap()).unwrap();
    let mut metrics = MetricsObserver::new(&s);
    let status = sim.run(&mut [&mut metrics]);
    let summary = metrics.summary(&s, &status, &sim.trigger_stats());
    assert_eq!(summary.status, "completed");
    fleet_means(&per_uav_means(&summary))
}

/// The values pasted into `CALIBRATED_YAW` / `CALIBRATED_THRUST` still give, on a 100 s run
/// of the calibration's own scenario, the outcome the calibration recorded, measured by
/// its own definitions: the fleet averages of the mean inter-event times that
/// docs/deviations.md ("Remaining mismatch after calibration") states beside the paper's
/// 0.1217 s / 0.1093 s (to its four decimals), and, by the calibration's selection rule
/// (the worse loop's |ln(ours/paper)| is the smallest of every point evaluated, the §11.4
/// start among them), a worse loop no further from the paper than at the §11.4 start.
/// A change to the controller's numerics that moves the calibrated averages, or an edit of
/// the constants, fails here; `echelon calibrate --check` then says what the search finds.
#[test]
fn the_calibrated_preset_still_meets_the_calibration_outcome() {
    let paper = paper_fleet_means();
    let ours = fleet_means_of(&["calibrated_triggers"]);
    let start = fleet_means_of(&[]);
    let (m, m0) = (misses(ours), misses(start));
    let worse = |m: [f64; 2]| m[0].max(m[1]);
    assert!(
        worse(m) < worse(m0),
        "calibrated fleet averages {ours:?} (|ln ratio| {m:?}) are no closer to the \
         paper's {paper:?} than the §11.4 start {start:?} ({m0:?})"
    );
    let doc_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/deviations.md");
    let doc = std::fs::read_to_string(doc_path).unwrap();
    let doc = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    let para = doc
        .split("**Remaining mismatch after calibration.**")
        .nth(1)
        .and_then(|rest| rest.split(';').next())
        .map(str::trim)
        .expect("docs/deviations.md has its \"Remaining mismatch after calibration\"");
    for (c, loop_name) in [(0, "heading"), (1, "velocity")] {
        let needle = format!("{:.4} s {loop_name} (paper {:.4},", ours[c], paper[c]);
        assert!(
            para.contains(&needle),
            "the calibrated preset now gives a {loop_name} fleet average of {:.6} s \
             (|ln(ours/paper)| = {:.4}); the calibration recorded in docs/deviations.md \
             says `{para}`, so `CALIBRATED_YAW`/`CALIBRATED_THRUST` are stale or were \
             edited: rerun `echelon calibrate` (`--check`), update presets.rs and the docs",
            ours[c],
            m[c]
        );
    }
}
