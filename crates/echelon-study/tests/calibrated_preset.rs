//! The calibrated trigger preset (`calibrated_triggers`) against the outcome its calibration
//! recorded (issue #16), measured with the calibration's own definitions
//! (`echelon_study::calibration`).

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_scenario::paper;
use echelon_scenario::presets::{calibrated_triggers, calibration_scenario, CalibratedChannel};
use echelon_study::calibration::{
    evaluate, paper_fleet_means, ChannelChoice, Evaluation, THRUST_DEFAULT, YAW_DEFAULT,
};

/// The preset's channel as the calibration's choice.
fn choice(c: CalibratedChannel) -> ChannelChoice {
    ChannelChoice {
        gamma: c.gamma,
        phi: c.phi,
        robust_gain: c.robust_gain,
        robust_xi: c.robust_xi,
    }
}

/// The worse loop's |ln(ours/paper)|: the calibration's selection key.
fn worse(e: &Evaluation) -> f64 {
    e.miss(0).max(e.miss(1))
}

/// The values pasted into `CALIBRATED_YAW` / `CALIBRATED_THRUST` still give, on a 100 s run
/// of the calibration's own scenario, the outcome the calibration recorded: the fleet averages
/// of the mean inter-event times that docs/deviations.md ("Remaining mismatch after
/// calibration") states beside the paper's 0.1217 s / 0.1093 s (to its four decimals), and, by
/// the calibration's selection rule (the worse loop's |ln(ours/paper)| is the smallest of
/// every point evaluated, the §11.4 start among them), a worse loop closer to the paper than
/// at the §11.4 start. A change to the controller's numerics that moves the calibrated
/// averages, or an edit of the constants, fails here; `echelon calibrate --check` then says
/// what the search finds.
#[test]
fn the_calibrated_preset_still_meets_the_calibration_outcome() {
    let base = calibration_scenario();
    assert_eq!(base.time.horizon, 100.0, "the calibration runs 100 s");
    let (yaw, thrust) = calibrated_triggers();
    let ours = evaluate(&base, choice(yaw), choice(thrust));
    let start = evaluate(
        &base,
        ChannelChoice::new(YAW_DEFAULT.0, YAW_DEFAULT.1, YAW_DEFAULT),
        ChannelChoice::new(THRUST_DEFAULT.0, THRUST_DEFAULT.1, THRUST_DEFAULT),
    );
    assert_eq!(ours.means.len(), paper::TABLE2.len());
    let paper = paper_fleet_means();
    assert!(
        worse(&ours) < worse(&start),
        "calibrated fleet averages ({:.4}, {:.4}) are no closer to the paper's {paper:?} than \
         the §11.4 start ({:.4}, {:.4})",
        ours.fleet_mean(0),
        ours.fleet_mean(1),
        start.fleet_mean(0),
        start.fleet_mean(1)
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
        let needle = format!(
            "{:.4} s {loop_name} (paper {:.4},",
            ours.fleet_mean(c),
            paper[c]
        );
        assert!(
            para.contains(&needle),
            "the calibrated preset now gives a {loop_name} fleet average of {:.6} s \
             (|ln(ours/paper)| = {:.4}); the calibration recorded in docs/deviations.md \
             says `{para}`, so `CALIBRATED_YAW`/`CALIBRATED_THRUST` are stale or were \
             edited: rerun `echelon calibrate` (`--check`), update presets.rs and the docs",
            ours.fleet_mean(c),
            ours.miss(c)
        );
    }
}
