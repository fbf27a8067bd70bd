//! Named scenario presets (§15.3, §21.4), applied on top of a scenario.

use crate::scenario::{FormationSpec, Scenario, Table1Mode, Table1Preset};
use crate::ConfigError;
use echelon_control::guidance::GuidanceMode;
use echelon_control::law::{RobustTerm, RobustTerms};
use echelon_control::proposed::{GainMap, ProposedParams, ResolvedLoopGains};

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
            if let Some(p) = scenario.controller.params_mut::<ProposedParams>() {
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
            if let Some(p) = scenario.controller.params_mut::<ProposedParams>() {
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
            scenario.controller.set_robust_terms(RobustTerms {
                yaw: RobustTerm {
                    gain: yaw.robust_gain,
                    xi: yaw.robust_xi,
                },
                thrust: RobustTerm {
                    gain: thrust.robust_gain,
                    xi: thrust.robust_xi,
                },
            });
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
