//! The formation controller of a scenario (`[controller]`): the law chosen by `type`, its own
//! parameters, and the cascade block every law shares (guidance, command filters, envelope).
//!
//! In the file both sit in one table, `type` first:
//!
//! ```toml
//! [controller]
//! type = "proposed"          # a registered law (crate::registry)
//! gain_map = "B"             # the law's own keys …
//! [controller.guidance]      # … and the shared cascade block
//! mode = "robust"
//! ```

use crate::registry::{self, ErasedLaw};
use crate::ConfigError;
use echelon_control::guidance::GuidanceParams;
use echelon_control::lanes::LaneController;
use echelon_control::law::{AgentController, Law, RobustTerms};
use echelon_control::trigger::UpdatePolicy;
use echelon_control::{CascadeParams, Envelope, ProposedController};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// The formation controller: a registered law with its parameters, and the cascade block.
pub struct ControllerSpec {
    /// Guidance, command filters and envelope, shared by every law.
    pub cascade: CascadeParams,
    law: Box<dyn ErasedLaw>,
}

impl ControllerSpec {
    /// Law `L` with `params` and the default cascade block.
    pub fn of<L: Law>(params: L::Params) -> Self {
        Self::with_cascade::<L>(CascadeParams::default(), params)
    }

    /// Law `L` with `params` and `cascade`.
    pub fn with_cascade<L: Law>(cascade: CascadeParams, params: L::Params) -> Self {
        Self {
            cascade,
            law: registry::erased_law::<L>(params),
        }
    }

    /// The registered law `name` with its default parameters and `cascade`; `None` when no
    /// such law is registered.
    pub fn named(name: &str, cascade: CascadeParams) -> Option<Self> {
        registry::law(name).map(|entry| Self {
            cascade,
            law: entry.default_params(),
        })
    }

    /// `cascade` with a law's type-erased parameters.
    pub fn from_parts(cascade: CascadeParams, law: Box<dyn ErasedLaw>) -> Self {
        Self { cascade, law }
    }

    /// The law's `type`.
    pub fn name(&self) -> &'static str {
        self.law.name()
    }

    /// Short label used in reports (a law may label its ablations, e.g. `proposed_no_nn`).
    pub fn label(&self) -> &'static str {
        self.law.label()
    }

    /// One line for people: what this controller is.
    pub fn description(&self) -> &'static str {
        self.law.description()
    }

    /// The law's parameters, when they are of type `P`.
    pub fn params<P: 'static>(&self) -> Option<&P> {
        self.law.as_any().downcast_ref()
    }

    /// The law's parameters, mutable, when they are of type `P`.
    pub fn params_mut<P: 'static>(&mut self) -> Option<&mut P> {
        self.law.as_any_mut().downcast_mut()
    }

    /// The law's type-erased parameters.
    pub fn law(&self) -> &dyn ErasedLaw {
        &*self.law
    }

    /// The guidance parameters (every law has them, §7).
    pub fn guidance(&self) -> &GuidanceParams {
        &self.cascade.guidance
    }

    /// Mutable guidance parameters.
    pub fn guidance_mut(&mut self) -> &mut GuidanceParams {
        &mut self.cascade.guidance
    }

    /// The envelope limits of the law's virtual commands (`[controller.envelope]`).
    pub fn envelope(&self) -> &Envelope {
        &self.cascade.envelope
    }

    /// Mutable envelope limits.
    pub fn envelope_mut(&mut self) -> &mut Envelope {
        &mut self.cascade.envelope
    }

    /// The robust-term gains and smoothing of the yaw and thrust channels (§11.1), if the law
    /// has robust terms.
    pub fn robust_terms(&self) -> Option<RobustTerms> {
        self.law.robust_terms()
    }

    /// Replaces the robust terms.
    pub fn set_robust_terms(&mut self, terms: RobustTerms) {
        self.law.set_robust_terms(terms);
    }

    /// The update policy this controller imposes on both actuator channels, if any.
    pub fn forced_update_policy(&self) -> Option<UpdatePolicy> {
        self.law.forced_update_policy()
    }

    /// The same controller with every optional value written out.
    pub fn explicit(&self) -> Self {
        Self {
            cascade: self.cascade,
            law: self.law.explicit(),
        }
    }

    /// Checks the guidance, the law's parameters, then the filters and the envelope, for
    /// step `h`; fields are named relative to `[controller]`.
    pub fn validate(&self, h: f64) -> Result<(), ConfigError> {
        self.cascade.validate_guidance()?;
        self.law.validate(h)?;
        self.cascade.validate_filters_and_envelope(h)
    }

    /// A controller at rest, for a validated scenario; clone it for every agent.
    pub fn build(&self) -> Box<dyn AgentController> {
        self.law.build(&self.cascade)
    }

    /// Controllers at rest for `LANES` (eight) agents at once in the fast arithmetic, if the
    /// law has them; clone it for every group of `LANES` agents.
    pub fn build_lanes(&self) -> Option<Box<dyn LaneController>> {
        self.law.build_lanes(&self.cascade)
    }
}

impl registry::TableForm for ControllerSpec {
    /// The `[controller]` table: `type`, then the guidance, the law's own keys, the filters
    /// and the envelope.
    fn to_table(&self) -> Result<toml::Table, String> {
        let mut cascade = toml::Table::try_from(self.cascade).map_err(|e| e.to_string())?;
        let mut table = toml::Table::new();
        table.insert("type".into(), toml::Value::String(self.name().into()));
        if let Some(g) = cascade.remove("guidance") {
            table.insert("guidance".into(), g);
        }
        table.extend(self.law.to_table()?);
        table.extend(cascade);
        Ok(table)
    }

    /// Reads a `[controller]` table: `type` names a registered law, the cascade keys go to
    /// the shared block and the rest to the law. The error is a message in serde's words.
    fn from_table(mut table: toml::Table) -> Result<Self, String> {
        let name = match table.remove("type") {
            None => return Err("missing field `type`".into()),
            Some(toml::Value::String(s)) => s,
            Some(other) => {
                return Err(format!(
                    "invalid type: {}, expected a law name",
                    other.type_str()
                ))
            }
        };
        let Some(entry) = registry::law(&name) else {
            return Err(unknown_law(&name));
        };
        let mut cascade = toml::Table::new();
        for key in CascadeParams::KEYS {
            if let Some(v) = table.remove(key) {
                cascade.insert(key.into(), v);
            }
        }
        let cascade = CascadeParams::deserialize(toml::Value::Table(cascade))
            .map_err(|e| e.message().to_string())?;
        let law = entry.parse(table)?;
        Ok(Self { cascade, law })
    }
}

/// serde's message for an unknown `type`, listing the registered laws.
pub fn unknown_law(name: &str) -> String {
    registry::unknown_type(name, &registry::law_names())
}

impl Default for ControllerSpec {
    /// The paper's controller, the proposed law (§8–10), with the default cascade block.
    fn default() -> Self {
        Self::of::<ProposedController>(Default::default())
    }
}

impl Clone for ControllerSpec {
    fn clone(&self) -> Self {
        Self {
            cascade: self.cascade,
            law: self.law.clone_box(),
        }
    }
}

impl PartialEq for ControllerSpec {
    fn eq(&self, other: &Self) -> bool {
        self.cascade == other.cascade && self.law.eq_dyn(&*other.law)
    }
}

impl fmt::Debug for ControllerSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ControllerSpec")
            .field("cascade", &self.cascade)
            .field("law", &self.law)
            .finish()
    }
}

impl Serialize for ControllerSpec {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        registry::serialize_table(self, serializer)
    }
}

impl<'de> Deserialize<'de> for ControllerSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        registry::deserialize_table(deserializer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry::TableForm;
    use echelon_control::baseline::{FixedTimeSmcController, FixedTimeSmcParams};
    use echelon_control::ProposedParams;

    /// A controller table round-trips: `type`, the law's keys and the cascade block, and the
    /// law's parameters are reached by their type.
    #[test]
    fn controller_tables_round_trip_through_the_registry() {
        let mut c = ControllerSpec::of::<FixedTimeSmcController>(FixedTimeSmcParams {
            a1: 0.6,
            ..FixedTimeSmcParams::default()
        });
        c.cascade.guidance.k_y = 3.0;
        let table = c.to_table().unwrap();
        assert_eq!(table.keys().next().map(String::as_str), Some("type"));
        assert_eq!(table["type"].as_str(), Some("fixed_time_smc"));
        let back = ControllerSpec::from_table(table).unwrap();
        assert_eq!(back, c);
        assert_eq!(back.params::<FixedTimeSmcParams>().unwrap().a1, 0.6);
        assert!(back.params::<ProposedParams>().is_none());
        assert_eq!(back.guidance().k_y, 3.0);
        // Another law with equal cascade is not equal.
        let other =
            ControllerSpec::with_cascade::<ProposedController>(c.cascade, Default::default());
        assert_ne!(other, c);
    }

    /// Unknown and missing types are refused with serde's words, listing the registered laws.
    #[test]
    fn types_are_checked_against_the_registry() {
        let mut t = toml::Table::new();
        assert_eq!(
            ControllerSpec::from_table(t.clone()).unwrap_err(),
            "missing field `type`"
        );
        t.insert("type".into(), toml::Value::String("pid".into()));
        let e = ControllerSpec::from_table(t).unwrap_err();
        assert!(
            e.starts_with("unknown variant `pid`, expected one of `proposed`, `time_triggered`, `fixed_time_smc`"),
            "{e}"
        );
    }
}
