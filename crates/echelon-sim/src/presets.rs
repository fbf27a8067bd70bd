//! Named scenario presets (§15.3, §21.4), applied on top of a scenario.

use crate::scenario::{ControllerSpec, FormationSpec, Scenario, Table1Mode, Table1Preset};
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
        "fault_late",
        "actuator faults start at t_f = 30 s instead of 0 (§12.2)",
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
];

/// Applies the preset `name` to `scenario`; an unknown name is an error listing the known ones.
pub fn apply_preset(scenario: &mut Scenario, name: &str) -> Result<(), ConfigError> {
    let table1 = |preset| FormationSpec::Table1 {
        preset,
        mode: Table1Mode::Interpreted,
    };
    match name {
        "paper_faithful" => {
            let ControllerSpec::Proposed(p) = &mut scenario.controller;
            p.guidance.mode = GuidanceMode::Paper;
            p.guidance.frame_rotation = false;
            p.backstep_cross_term = false;
            set_gain_map(p, GainMap::A);
        }
        "robust" => {
            let ControllerSpec::Proposed(p) = &mut scenario.controller;
            p.guidance.mode = GuidanceMode::Robust;
            set_gain_map(p, GainMap::B);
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
        }
        "table1_default" => scenario.formation = table1(Table1Preset::Default),
        "table1_printed_positions" => scenario.formation = table1(Table1Preset::PrintedPositions),
        "table1_diamond" => scenario.formation = table1(Table1Preset::Diamond),
        "table1_uav2_furthest" => scenario.formation = table1(Table1Preset::Uav2Furthest),
        other => {
            let known: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
            return Err(ConfigError::new(
                "preset",
                format!(
                    "unknown preset `{other}`; known presets: {}",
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
