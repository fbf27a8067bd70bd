//! Named comparison entries: every controller the harness can run on one scenario (§16.4
//! claim 4, Fig. 4, Fig. 15, and ablations of the proposed law).
//!
//! An entry derives its controller from the scenario's own, so every entry runs the identical
//! scenario (formation, reference, triggers, faults, disturbances, metrics) and shares the
//! scenario's guidance, command filters and robust-term gains; only the inner law differs:
//!
//! | entry | controller |
//! |---|---|
//! | `proposed` | the proposed law, event-triggered |
//! | `time_triggered` | the proposed law, actuators updated every step (Fig. 15's reference) |
//! | `fixed_time_smc` | the reconstructed \[48\]-type baseline (§17.2) |
//! | `proposed_no_nn` | proposed, `use_network = false` |
//! | `proposed_no_estimates` | proposed, `use_estimates = false` |
//! | `proposed_no_adaptation` | proposed, both off |
//!
//! The ablations are entries rather than scenario `type`s because they are exactly the
//! proposed law's `use_network` / `use_estimates` flags: a separate `type` would be a second
//! spelling of the same configuration (and could contradict the flags).

use crate::scenario::{ControllerSpec, Scenario};
use crate::ConfigError;
use echelon_control::baseline::FixedTimeSmcParams;
use echelon_control::proposed::ProposedParams;

/// Every comparison entry, in report order (descriptions: [`ControllerSpec::description`]).
pub const CONTROLLERS: &[&str] = &[
    "proposed",
    "time_triggered",
    "fixed_time_smc",
    "proposed_no_nn",
    "proposed_no_estimates",
    "proposed_no_adaptation",
];

/// The proposed-law parameters implied by `spec`: its own when it runs the proposed law,
/// otherwise the defaults with the baseline's guidance, filters and robust-term gains.
fn proposed_basis(spec: &ControllerSpec) -> ProposedParams {
    match spec {
        ControllerSpec::Proposed(p) | ControllerSpec::TimeTriggered(p) => *p,
        ControllerSpec::FixedTimeSmc(b) => {
            let mut p = ProposedParams {
                guidance: b.guidance,
                heading_filter: b.heading_filter,
                yaw_rate_filter: b.yaw_rate_filter,
                speed_filter: b.speed_filter,
                envelope: b.envelope,
                ..ProposedParams::default()
            };
            p.yaw_rate.robust_gain = Some(b.yaw_rate.robust_gain);
            p.yaw_rate.robust_xi = Some(b.yaw_rate.robust_xi);
            p.speed.robust_gain = Some(b.speed.robust_gain);
            p.speed.robust_xi = Some(b.speed.robust_xi);
            p
        }
    }
}

/// The baseline parameters implied by `spec`: its own when it is the baseline, otherwise the
/// §17.2 defaults with the proposed law's guidance, filters and robust-term gains.
fn baseline_basis(spec: &ControllerSpec) -> FixedTimeSmcParams {
    match spec {
        ControllerSpec::FixedTimeSmc(b) => *b,
        ControllerSpec::Proposed(p) | ControllerSpec::TimeTriggered(p) => {
            let mut b = FixedTimeSmcParams {
                guidance: p.guidance,
                heading_filter: p.heading_filter,
                yaw_rate_filter: p.yaw_rate_filter,
                speed_filter: p.speed_filter,
                envelope: p.envelope,
                ..FixedTimeSmcParams::default()
            };
            let (yaw, speed) = (p.yaw_gains(), p.speed_gains());
            b.yaw_rate.robust_gain = yaw.robust_gain;
            b.yaw_rate.robust_xi = yaw.robust_xi;
            b.speed.robust_gain = speed.robust_gain;
            b.speed.robust_xi = speed.robust_xi;
            b
        }
    }
}

/// The controller of entry `name` derived from `base`; an unknown name is an error listing
/// the known ones.
pub fn controller_variant(
    base: &ControllerSpec,
    name: &str,
) -> Result<ControllerSpec, ConfigError> {
    let with_flags = |network: bool, estimates: bool| ProposedParams {
        use_network: Some(network),
        use_estimates: Some(estimates),
        ..proposed_basis(base)
    };
    Ok(match name {
        "proposed" => ControllerSpec::Proposed(with_flags(true, true)),
        "time_triggered" => ControllerSpec::TimeTriggered(with_flags(true, true)),
        "fixed_time_smc" => ControllerSpec::FixedTimeSmc(baseline_basis(base)),
        "proposed_no_nn" => ControllerSpec::Proposed(with_flags(false, true)),
        "proposed_no_estimates" => ControllerSpec::Proposed(with_flags(true, false)),
        "proposed_no_adaptation" => ControllerSpec::Proposed(with_flags(false, false)),
        other => {
            return Err(ConfigError::new(
                "controllers",
                format!(
                    "unknown controller `{other}`; known controllers: {}",
                    CONTROLLERS.join(", ")
                ),
            ))
        }
    })
}

/// `base` with the controller of entry `name`, validated.
pub fn scenario_variant(base: &Scenario, name: &str) -> Result<Scenario, ConfigError> {
    let scenario = Scenario {
        controller: controller_variant(&base.controller, name)?,
        ..base.clone()
    };
    scenario.validate()?;
    Ok(scenario)
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_control::guidance::GuidanceMode;

    #[test]
    fn every_entry_is_labelled_by_its_name() {
        let base = Scenario::paper();
        for name in CONTROLLERS {
            let s = scenario_variant(&base, name).unwrap();
            assert_eq!(s.controller.label(), *name);
            // Everything but the controller is the base scenario's.
            assert_eq!(
                Scenario {
                    controller: base.controller.clone(),
                    ..s.clone()
                },
                base
            );
        }
        let err = scenario_variant(&base, "pid").unwrap_err();
        assert_eq!(err.field, "controllers");
        assert!(err.reason.contains("fixed_time_smc"));
    }

    #[test]
    fn entries_share_guidance_filters_and_robust_gains() {
        let mut base = Scenario::paper();
        let ControllerSpec::Proposed(p) = &mut base.controller else {
            unreachable!("the paper scenario runs the proposed law")
        };
        p.guidance.mode = GuidanceMode::Robust;
        p.speed_filter.omega_n = 15.0;
        p.yaw_rate.robust_gain = Some(0.2);
        p.speed.robust_xi = Some(0.3);
        let smc = controller_variant(&base.controller, "fixed_time_smc").unwrap();
        let ControllerSpec::FixedTimeSmc(b) = &smc else {
            panic!("{smc:?}")
        };
        assert_eq!(b.guidance.mode, GuidanceMode::Robust);
        assert_eq!(b.speed_filter.omega_n, 15.0);
        assert_eq!(b.yaw_rate.robust_gain, 0.2);
        assert_eq!(b.speed.robust_xi, 0.3);
        assert_eq!(b.a1, 0.5, "the baseline's own gains stay at §17.2");
        // And back: the proposed entry derived from the baseline keeps them too.
        let back = controller_variant(&smc, "proposed").unwrap();
        let ControllerSpec::Proposed(q) = &back else {
            panic!("{back:?}")
        };
        assert_eq!(q.guidance, b.guidance);
        assert_eq!(q.yaw_gains().robust_gain, 0.2);
        assert_eq!(q.speed_gains().robust_xi, 0.3);
        // Ablation flags of the base never leak into the full law.
        let mut ablated = base.clone();
        if let Some(p) = ablated.controller.proposed_mut() {
            p.use_network = Some(false);
        }
        let full = controller_variant(&ablated.controller, "time_triggered").unwrap();
        assert_eq!(full.label(), "time_triggered");
        let ControllerSpec::TimeTriggered(t) = &full else {
            panic!("{full:?}")
        };
        assert_eq!((t.use_network, t.use_estimates), (Some(true), Some(true)));
    }
}
