//! Named scenario presets (§15.3, §21.4), applied on top of a scenario ([`Preset`]), and the
//! values `echelon calibrate` fitted for `calibrated_triggers`.

use crate::scenario::{FormationSpec, Scenario, Table1Mode, Table1Preset};
use crate::ConfigError;
use echelon_control::guidance::GuidanceMode;
use echelon_control::law::{RobustTerm, RobustTerms};
use echelon_control::proposed::{GainMap, ProposedParams, ResolvedLoopGains};

/// A named change applied on top of a scenario (`echelon run --preset NAME`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Preset {
    /// The paper's printed laws: paper guidance, gain map A, no optional terms.
    PaperFaithful,
    /// Robust out-of-bound guidance (A7) and gain map B (A8).
    Robust,
    /// As robust, plus a pull proportional to the distance beyond b/√2.
    Recover,
    /// Actuator faults start at t_f = 30 s instead of 0 (§12.2); IAE-after measured from 30 s.
    FaultLate,
    /// Table 1 with the minimal sign restoration (A19, the default).
    Table1Default,
    /// Table 1 positions as printed; UAV2 starts outside b(0).
    Table1PrintedPositions,
    /// Table 1 as a symmetric diamond.
    Table1Diamond,
    /// Table 1 with UAV2 furthest from its slot.
    Table1Uav2Furthest,
    /// Trigger γ, φ fitted once to the paper's Table 2 averages, γ̄ scaled with them (what
    /// the embedded paper scenario holds).
    CalibratedTriggers,
    /// The spec's §11.4 starting trigger values (γ, φ and the robust terms γ̄, ξ of both
    /// channels), before the calibration.
    SpecTriggers,
}

impl Preset {
    /// Every preset, in the order `echelon presets` lists them.
    pub const ALL: [Preset; 10] = [
        Preset::PaperFaithful,
        Preset::Robust,
        Preset::Recover,
        Preset::FaultLate,
        Preset::Table1Default,
        Preset::Table1PrintedPositions,
        Preset::Table1Diamond,
        Preset::Table1Uav2Furthest,
        Preset::CalibratedTriggers,
        Preset::SpecTriggers,
    ];

    /// Its name on the command line and in scenario names.
    pub fn name(self) -> &'static str {
        match self {
            Preset::PaperFaithful => "paper_faithful",
            Preset::Robust => "robust",
            Preset::Recover => "recover",
            Preset::FaultLate => "fault_late",
            Preset::Table1Default => "table1_default",
            Preset::Table1PrintedPositions => "table1_printed_positions",
            Preset::Table1Diamond => "table1_diamond",
            Preset::Table1Uav2Furthest => "table1_uav2_furthest",
            Preset::CalibratedTriggers => "calibrated_triggers",
            Preset::SpecTriggers => "spec_triggers",
        }
    }

    /// What it does, in one line.
    pub fn description(self) -> &'static str {
        match self {
            Preset::PaperFaithful => {
                "the paper's printed laws: paper guidance, gain map A, no optional terms"
            }
            Preset::Robust => "robust out-of-bound guidance (A7) and gain map B (A8)",
            Preset::Recover => {
                "as robust, plus a pull proportional to the distance beyond b/√2 (returns a vehicle thrown far outside a shrunk bound)"
            }
            Preset::FaultLate => {
                "actuator faults start at t_f = 30 s instead of 0 (§12.2); IAE-after measured from 30 s"
            }
            Preset::Table1Default => "Table 1 with the minimal sign restoration (A19, the default)",
            Preset::Table1PrintedPositions => {
                "Table 1 positions as printed; UAV2 starts outside b(0)"
            }
            Preset::Table1Diamond => "Table 1 as a symmetric diamond",
            Preset::Table1Uav2Furthest => "Table 1 with UAV2 furthest from its slot",
            Preset::CalibratedTriggers => {
                "trigger γ, φ fitted once to the paper's Table 2 averages (`echelon calibrate`), γ̄ scaled with them; the embedded scenario's"
            }
            Preset::SpecTriggers => {
                "the spec's §11.4 starting trigger values and robust terms, before the calibration"
            }
        }
    }

    /// The preset called `name`; an unknown name is an error at `preset` listing the known
    /// ones, with a "did you mean".
    pub fn from_name(name: &str) -> Result<Self, ConfigError> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = Self::ALL.iter().map(|p| p.name()).collect();
                let hint = crate::diagnostics::suggest(name, &known)
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                ConfigError::new(
                    "preset",
                    format!(
                        "unknown preset `{name}`{hint}; known presets: {}",
                        known.join(", ")
                    ),
                )
            })
    }

    /// Applies the preset to `scenario` (not validated here) and, when it changed something,
    /// adds its name to the scenario's name (`paper+robust`).
    pub fn apply(self, scenario: &mut Scenario) {
        let before = scenario.clone();
        let table1 = |preset| FormationSpec::Table1 {
            preset,
            mode: Table1Mode::Interpreted,
        };
        match self {
            // Guidance settings apply to every controller; gain map and cross-term only to a
            // law with the proposed law's parameters (the baseline has neither).
            Preset::PaperFaithful => {
                let g = scenario.controller.guidance_mut();
                g.mode = GuidanceMode::Paper;
                g.frame_rotation = false;
                if let Some(p) = scenario.controller.params_mut::<ProposedParams>() {
                    p.backstep_cross_term = false;
                    set_gain_map(p, GainMap::A);
                }
            }
            Preset::Robust | Preset::Recover => {
                scenario.controller.guidance_mut().mode = if self == Preset::Robust {
                    GuidanceMode::Robust
                } else {
                    GuidanceMode::Recover
                };
                if let Some(p) = scenario.controller.params_mut::<ProposedParams>() {
                    set_gain_map(p, GainMap::B);
                }
            }
            Preset::FaultLate => {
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
            Preset::Table1Default => scenario.formation = table1(Table1Preset::Default),
            Preset::Table1PrintedPositions => {
                scenario.formation = table1(Table1Preset::PrintedPositions)
            }
            Preset::Table1Diamond => scenario.formation = table1(Table1Preset::Diamond),
            Preset::Table1Uav2Furthest => scenario.formation = table1(Table1Preset::Uav2Furthest),
            Preset::CalibratedTriggers => {
                let (yaw, thrust) = calibrated_triggers();
                set_triggers(scenario, yaw, thrust);
            }
            Preset::SpecTriggers => set_triggers(scenario, SPEC_YAW, SPEC_THRUST),
        }
        let name = self.name();
        // What the run would be, not how it is spelt (a gain map's implied gains written out
        // change nothing).
        if scenario.resolved() != before.resolved() && !scenario.name.contains(name) {
            scenario.name = format!("{}+{name}", scenario.name);
        }
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A preset is written as its name.
impl serde::Serialize for Preset {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// A preset is read from its name; an unknown name lists the known ones, with a "did you mean".
impl<'de> serde::Deserialize<'de> for Preset {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        Self::from_name(&name).map_err(|e| serde::de::Error::custom(e.reason))
    }
}

impl std::str::FromStr for Preset {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        Self::from_name(s)
    }
}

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

/// The spec's §11.4 starting values of the yaw channel (preset `spec_triggers`).
pub const SPEC_YAW: CalibratedChannel = CalibratedChannel {
    gamma: 0.1,
    phi: 0.02,
    robust_gain: 0.15,
    robust_xi: 0.1,
};

/// The spec's §11.4 starting values of the thrust channel.
pub const SPEC_THRUST: CalibratedChannel = CalibratedChannel {
    gamma: 0.5,
    phi: 0.1,
    robust_gain: 0.7,
    robust_xi: 0.1,
};

/// Sets both channels' trigger thresholds and the law's robust terms.
fn set_triggers(scenario: &mut Scenario, yaw: CalibratedChannel, thrust: CalibratedChannel) {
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

/// The (yaw, thrust) values of the `calibrated_triggers` preset.
pub fn calibrated_triggers() -> (CalibratedChannel, CalibratedChannel) {
    (CALIBRATED_YAW, CALIBRATED_THRUST)
}

/// The scenario `echelon calibrate` fits [`CALIBRATED_YAW`] and [`CALIBRATED_THRUST`] on: the
/// embedded paper scenario (100 s, Table 1 default reading) with `paper_faithful` and the
/// spec's §11.4 starting triggers (docs/deviations.md, "Reproduction and calibration").
pub fn calibration_scenario() -> Scenario {
    let mut s = Scenario::paper();
    Preset::PaperFaithful.apply(&mut s);
    Preset::SpecTriggers.apply(&mut s);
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

/// Applies the preset called `name` to `scenario` ([`Preset::from_name`], [`Preset::apply`]).
pub fn apply_preset(scenario: &mut Scenario, name: &str) -> Result<(), ConfigError> {
    Preset::from_name(name)?.apply(scenario);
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

    /// `has_calibrated_triggers` recognises the preset by γ and φ of both channels: the
    /// calibration's scenario has the §11.4 values, the preset makes it calibrated, and a change
    /// of one φ in one channel undoes that.
    #[test]
    fn calibrated_triggers_are_recognised_by_gamma_and_phi_of_both_channels() {
        let mut s = calibration_scenario();
        assert!(!has_calibrated_triggers(&s.trigger));
        Preset::CalibratedTriggers.apply(&mut s);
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

    /// Names round-trip, and a misspelt one gets a suggestion.
    #[test]
    fn presets_are_found_by_name() {
        for p in Preset::ALL {
            assert_eq!(Preset::from_name(p.name()).unwrap(), p);
            assert!(!p.description().is_empty());
        }
        let e = Preset::from_name("robsut").unwrap_err();
        assert_eq!(e.field, "preset");
        assert!(e.reason.contains("did you mean `robust`?"), "{e}");
    }
}
