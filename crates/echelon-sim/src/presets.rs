//! Named scenario presets (§15.3, §21.4), applied on top of a scenario.

use crate::scenario::{FormationSpec, Scenario, Table1Mode, Table1Preset};
use crate::ConfigError;
use echelon_control::guidance::GuidanceMode;
use echelon_control::proposed::{GainMap, ResolvedLoopGains};

/// Every preset: (name, what it does).
pub const PRESETS: &[(&str, &str)] = &[
    (
        "paper_faithful",
        "the paper's printed laws: paper guidance, gain map A, no optional terms",
    ),
    (
        "robust",
        "robust out-of-bound guidance (A7) and gain map B (A8)",
    ),
    (
        "recover",
        "as robust, plus a pull proportional to the distance beyond b/√2 (returns a vehicle thrown far outside a shrunk bound)",
    ),
    (
        "fault_late",
        "actuator faults start at t_f = 30 s instead of 0 (§12.2); IAE-after measured from 30 s",
    ),
    (
        "table1_default",
        "Table 1 with the minimal sign restoration (A19, the default)",
    ),
    (
        "table1_printed_positions",
        "Table 1 positions as printed; UAV2 starts outside b(0)",
    ),
    ("table1_diamond", "Table 1 as a symmetric diamond"),
    (
        "table1_uav2_furthest",
        "Table 1 with UAV2 furthest from its slot",
    ),
    (
        "calibrated_triggers",
        "trigger γ, φ fitted once to the paper's Table 2 averages (`echelon calibrate`), γ̄ scaled with them",
    ),
];

/// Trigger thresholds of one channel and the robust gain γ̄ that goes with them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibratedChannel {
    /// Relative threshold part γ.
    pub gamma: f64,
    /// Absolute threshold part φ.
    pub phi: f64,
    /// Robust-term gain γ̄ (> γ + φ, §11.1).
    pub robust_gain: f64,
    /// Robust-term smoothing ξ.
    pub robust_xi: f64,
}

/// Yaw-moment ("heading loop") channel of `calibrated_triggers`, found by `echelon calibrate`
/// on the paper-faithful default scenario (docs/deviations.md, "Reproduction and calibration").
/// γ̄ = 1.25·(γ + φ) and ξ = 0.1·(γ̄/0.15)² follow the thresholds by the calibration's rule.
pub const CALIBRATED_YAW: CalibratedChannel = CalibratedChannel {
    gamma: 0.566,
    phi: 0.0566,
    robust_gain: 0.7782499999999998,
    robust_xi: 2.691880277777776,
};

/// Thrust ("velocity loop") channel of `calibrated_triggers`.
/// γ̄ and ξ keep their §11.4 defaults (0.7 > γ + φ = 0.45).
pub const CALIBRATED_THRUST: CalibratedChannel = CalibratedChannel {
    gamma: 0.25,
    phi: 0.2,
    robust_gain: 0.7,
    robust_xi: 0.1,
};

/// The (yaw, thrust) values of the `calibrated_triggers` preset.
pub fn calibrated_triggers() -> (CalibratedChannel, CalibratedChannel) {
    (CALIBRATED_YAW, CALIBRATED_THRUST)
}

/// The scenario `echelon calibrate` fits [`CALIBRATED_YAW`] and [`CALIBRATED_THRUST`] on: the
/// embedded paper scenario (100 s, Table 1 default reading) with `paper_faithful`
/// (docs/deviations.md, "Reproduction and calibration").
pub fn calibration_scenario() -> Scenario {
    let mut s = Scenario::paper();
    apply_preset(&mut s, "paper_faithful").expect("paper_faithful is a known preset");
    s
}

/// Whether `trigger` holds the γ and φ of `calibrated_triggers` in both channels (the values
/// `echelon calibrate` fitted; γ̄ and ξ, which the preset scales with them, are not compared).
pub fn has_calibrated_triggers(trigger: &crate::scenario::TriggerSection) -> bool {
    let same = |t: &echelon_control::trigger::TriggerParams, c: &CalibratedChannel| {
        t.gamma == c.gamma && t.phi == c.phi
    };
    same(&trigger.yaw, &CALIBRATED_YAW) && same(&trigger.thrust, &CALIBRATED_THRUST)
}

/// Applies the preset `name` to `scenario`; an unknown name is an error listing the known ones.
pub fn apply_preset(scenario: &mut Scenario, name: &str) -> Result<(), ConfigError> {
    let table1 = |preset| FormationSpec::Table1 {
        preset,
        mode: Table1Mode::Interpreted,
    };
    match name {
        // Guidance settings apply to every controller; gain map and cross-term only to the
        // proposed law (the baseline has neither).
        "paper_faithful" => {
            let g = scenario.controller.guidance_mut();
            g.mode = GuidanceMode::Paper;
            g.frame_rotation = false;
            if let Some(p) = scenario.controller.proposed_mut() {
                p.backstep_cross_term = false;
                set_gain_map(p, GainMap::A);
            }
        }
        "robust" | "recover" => {
            scenario.controller.guidance_mut().mode = if name == "robust" {
                GuidanceMode::Robust
            } else {
                GuidanceMode::Recover
            };
            if let Some(p) = scenario.controller.proposed_mut() {
                set_gain_map(p, GainMap::B);
            }
        }
        "fault_late" => {
            let mut faults = vec![&mut scenario.fault];
            if let FormationSpec::Explicit { followers } = &mut scenario.formation {
                faults.extend(followers.iter_mut().filter_map(|f| f.fault.as_mut()));
            }
            for f in faults {
                f.thrust.onset = 30.0;
                f.torque.onset = 30.0;
            }
            // Measure the IAE after the fault (metrics `iae_*_after`).
            scenario.metrics.iae_from = 30.0;
        }
        "table1_default" => scenario.formation = table1(Table1Preset::Default),
        "table1_printed_positions" => scenario.formation = table1(Table1Preset::PrintedPositions),
        "table1_diamond" => scenario.formation = table1(Table1Preset::Diamond),
        "table1_uav2_furthest" => scenario.formation = table1(Table1Preset::Uav2Furthest),
        "calibrated_triggers" => {
            let (yaw, thrust) = calibrated_triggers();
            scenario.trigger.yaw.gamma = yaw.gamma;
            scenario.trigger.yaw.phi = yaw.phi;
            scenario.trigger.thrust.gamma = thrust.gamma;
            scenario.trigger.thrust.phi = thrust.phi;
            if let Some(p) = scenario.controller.proposed_mut() {
                p.yaw_rate.robust_gain = Some(yaw.robust_gain);
                p.speed.robust_gain = Some(thrust.robust_gain);
                p.yaw_rate.robust_xi = Some(yaw.robust_xi);
                p.speed.robust_xi = Some(thrust.robust_xi);
            }
            if let crate::scenario::ControllerSpec::FixedTimeSmc(b) = &mut scenario.controller {
                b.yaw_rate.robust_gain = yaw.robust_gain;
                b.speed.robust_gain = thrust.robust_gain;
                b.yaw_rate.robust_xi = yaw.robust_xi;
                b.speed.robust_xi = thrust.robust_xi;
            }
        }
        other => {
            let known: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
            let hint = crate::diagnostics::suggest(other, &known)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            return Err(ConfigError::new(
                "preset",
                format!(
                    "unknown preset `{other}`{hint}; known presets: {}",
                    known.join(", ")
                ),
            ));
        }
    }
    if !scenario.name.contains(name) {
        scenario.name = format!("{}+{name}", scenario.name);
    }
    Ok(())
}

/// Sets the gain map and the speed-loop gains it determines, so the map wins over values an
/// earlier resolution wrote out.
fn set_gain_map(p: &mut echelon_control::proposed::ProposedParams, map: GainMap) {
    let d = ResolvedLoopGains::speed_default(map);
    p.gain_map = map;
    p.speed.est_gain = Some(d.estimator.gain);
    p.speed.feedback = Some(d.feedback);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Simulation;
    use crate::metrics::{MetricsObserver, Summary};
    use crate::paper;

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
        let mut sim = Simulation::new(&s).unwrap();
        let mut metrics = MetricsObserver::new(&s);
        let status = sim.run(&mut [&mut metrics]);
        let summary = metrics.summary(&s, &status, &sim.trigger_stats());
        assert_eq!(summary.status, "completed");
        fleet_means(&per_uav_means(&summary))
    }

    /// `has_calibrated_triggers` recognises the preset by γ and φ of both channels: the
    /// calibration's scenario has the §11.4 values, the preset makes it calibrated, and a change
    /// of one φ in one channel undoes that.
    #[test]
    fn calibrated_triggers_are_recognised_by_gamma_and_phi_of_both_channels() {
        let mut s = calibration_scenario();
        assert!(!has_calibrated_triggers(&s.trigger));
        apply_preset(&mut s, "calibrated_triggers").unwrap();
        assert!(has_calibrated_triggers(&s.trigger));
        for yaw in [true, false] {
            let mut t = s.trigger;
            if yaw {
                t.yaw.phi *= 1.001;
            } else {
                t.thrust.gamma *= 1.001;
            }
            assert!(!has_calibrated_triggers(&t));
        }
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
}
