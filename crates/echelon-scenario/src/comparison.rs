//! Comparison entries: every controller the harness can run on one scenario (§16.4 claim 4,
//! Fig. 4, Fig. 15, and ablations of the proposed law), read from the registry: each
//! registered law, then each law's variants ([`echelon_control::Law::variants`]).
//!
//! An entry derives its controller from the scenario's own, so every entry runs the identical
//! scenario (formation, reference, triggers, faults, disturbances, metrics) and shares the
//! scenario's cascade block (guidance, command filters, envelope) and robust-term gains; only
//! the inner law differs. With the standard laws:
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
//! The ablations are variants rather than laws because they are exactly the proposed law's
//! `use_network` / `use_estimates` flags: a separate `type` would be a second spelling of the
//! same configuration (and could contradict the flags).

use crate::registry::{self, ErasedLaw};
use crate::scenario::{ControllerSpec, Scenario, ValidatedScenario};
use crate::ConfigError;

/// Every comparison entry, in report order: the registered laws, then their variants.
pub fn entries() -> Vec<&'static str> {
    let laws = registry::laws();
    let mut names: Vec<&'static str> = laws.iter().map(|l| l.name).collect();
    for l in &laws {
        names.extend(l.default_params().variant_names());
    }
    names
}

/// The law of entry `name` with its parameters, derived from `base`'s: a law (or a variant of
/// a law) whose parameters are of `base`'s type starts from `base`'s parameters; another starts
/// from its defaults and takes `base`'s robust terms. `None` for an unknown name.
fn law_of(base: &ControllerSpec, name: &str) -> Option<Box<dyn ErasedLaw>> {
    for entry in registry::laws() {
        let defaults = entry.default_params();
        let is_law = entry.name == name;
        if !is_law && !defaults.variant_names().contains(&name) {
            continue;
        }
        let same_params = defaults.as_any().type_id() == base.law().as_any().type_id();
        let mut start = if same_params {
            // The entry's own law over `base`'s parameters (downcast-free: the same params
            // type read through the law's entry).
            let table = base.law().to_table().ok()?;
            entry.parse(table).ok()?
        } else {
            let mut d = defaults;
            if let Some(terms) = base.robust_terms() {
                d.set_robust_terms(terms);
            }
            d
        };
        start = if is_law {
            start.base()
        } else {
            start.variant(name)?
        };
        return Some(start);
    }
    None
}

/// The controller of entry `name` derived from `base`; an unknown name is an error listing
/// the known ones (with a "did you mean").
pub fn controller_variant(
    base: &ControllerSpec,
    name: &str,
) -> Result<ControllerSpec, ConfigError> {
    match law_of(base, name) {
        Some(law) => Ok(ControllerSpec::from_parts(base.cascade, law)),
        None => {
            let known = entries();
            let hint = crate::diagnostics::suggest(name, &known)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            Err(ConfigError::new(
                "controllers",
                format!(
                    "unknown controller `{name}`{hint}; known controllers: {}",
                    known.join(", ")
                ),
            ))
        }
    }
}

/// `base` with the controller of entry `name`, validated.
pub fn scenario_variant(base: &Scenario, name: &str) -> Result<ValidatedScenario, ConfigError> {
    Scenario {
        controller: controller_variant(&base.controller, name)?,
        ..base.clone()
    }
    .validated()
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_control::baseline::FixedTimeSmcParams;
    use echelon_control::guidance::GuidanceMode;
    use echelon_control::ProposedParams;

    /// The standard entries, in report order.
    #[test]
    fn entries_are_the_laws_then_their_variants() {
        assert_eq!(
            entries(),
            [
                "proposed",
                "time_triggered",
                "fixed_time_smc",
                "proposed_no_nn",
                "proposed_no_estimates",
                "proposed_no_adaptation"
            ]
        );
    }

    #[test]
    fn every_entry_is_labelled_by_its_name() {
        let base = Scenario::paper();
        for name in entries() {
            let s = scenario_variant(&base, name).unwrap();
            assert_eq!(s.controller.label(), name);
            // Everything but the controller is the base scenario's.
            assert_eq!(
                Scenario {
                    controller: base.controller.clone(),
                    ..s.clone().into_inner()
                },
                base
            );
        }
        let err = scenario_variant(&base, "pid").unwrap_err();
        assert_eq!(err.field, "controllers");
        assert!(err.reason.contains("fixed_time_smc"));
        let err = scenario_variant(&base, "propsed").unwrap_err();
        assert!(err.reason.contains("did you mean `proposed`?"), "{err}");
    }

    #[test]
    fn entries_share_guidance_filters_and_robust_gains() {
        let mut base = Scenario::paper();
        base.controller.cascade.guidance.mode = GuidanceMode::Robust;
        base.controller.cascade.speed_filter.omega_n = 15.0;
        let p = base
            .controller
            .params_mut::<ProposedParams>()
            .expect("the paper scenario runs the proposed law");
        p.yaw_rate.robust_gain = Some(0.2);
        p.speed.robust_xi = Some(0.3);
        let smc = controller_variant(&base.controller, "fixed_time_smc").unwrap();
        let b = smc.params::<FixedTimeSmcParams>().unwrap();
        assert_eq!(smc.guidance().mode, GuidanceMode::Robust);
        assert_eq!(smc.cascade.speed_filter.omega_n, 15.0);
        assert_eq!(b.yaw_rate.robust_gain, 0.2);
        assert_eq!(b.speed.robust_xi, 0.3);
        assert_eq!(b.a1, 0.5, "the baseline's own gains stay at §17.2");
        // And back: the proposed entry derived from the baseline keeps them too.
        let back = controller_variant(&smc, "proposed").unwrap();
        let q = back.params::<ProposedParams>().unwrap();
        assert_eq!(back.guidance(), smc.guidance());
        assert_eq!(q.yaw_gains().robust_gain, 0.2);
        assert_eq!(q.speed_gains().robust_xi, 0.3);
        // Ablation flags of the base never leak into the full law.
        let mut ablated = base.clone();
        if let Some(p) = ablated.controller.params_mut::<ProposedParams>() {
            p.use_network = Some(false);
        }
        let full = controller_variant(&ablated.controller, "time_triggered").unwrap();
        assert_eq!(full.label(), "time_triggered");
        let t = full.params::<ProposedParams>().unwrap();
        assert_eq!((t.use_network, t.use_estimates), (Some(true), Some(true)));
    }
}
