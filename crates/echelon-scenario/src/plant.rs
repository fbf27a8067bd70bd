//! What the simulated agents fly (`\[plant\] type = ...`).

use crate::ConfigError;
use echelon_model::fixed_wing::{AirframeChoice, FixedWingParams, MAX_STEP};
use echelon_sixdof::Airframe;
use serde::{Deserialize, Serialize};

/// Which plant every simulated agent flies (`\[plant\] type = ...`).
// `FixedWing` holds its airframe by value (≈ 500 bytes); a scenario has one.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum PlantSpec {
    /// The planar point-mass model of §4.1 (default). Takes no options.
    PointMass {},
    /// The 6-DOF Aerosonde with its autopilot, driven through [`FixedWing`].
    FixedWing(FixedWingParams),
}

impl Default for PlantSpec {
    fn default() -> Self {
        PlantSpec::PointMass {}
    }
}

impl PlantSpec {
    /// Whether this is the point-mass model (the default, not written to scenario files).
    pub fn is_point_mass(&self) -> bool {
        matches!(self, PlantSpec::PointMass {})
    }

    /// The plant named `name` (`point_mass` or `fixed_wing`); keeps `self`'s fixed-wing
    /// options when it already is `fixed_wing`.
    pub fn named(&self, name: &str) -> Result<Self, ConfigError> {
        match (name, self) {
            ("point_mass", _) => Ok(PlantSpec::PointMass {}),
            ("fixed_wing", PlantSpec::FixedWing(p)) => Ok(PlantSpec::FixedWing(p.clone())),
            ("fixed_wing", PlantSpec::PointMass {}) => {
                Ok(PlantSpec::FixedWing(FixedWingParams::default()))
            }
            _ => Err(ConfigError::new(
                "plant.type",
                format!("unknown plant `{name}`; expected `point_mass` or `fixed_wing`"),
            )),
        }
    }

    /// What the plant is, for reports: the point mass, or the 6-DOF aircraft (named when it
    /// is the built-in Aerosonde) behind its autopilot.
    pub fn description(&self) -> String {
        match self {
            PlantSpec::PointMass {} => "the planar point mass of §4.1 (the paper's model)".into(),
            PlantSpec::FixedWing(p) => {
                let aircraft = if p.airframe == AirframeChoice::Loaded(Airframe::aerosonde()) {
                    "Aerosonde"
                } else {
                    "aircraft of the scenario's airframe parameters"
                };
                format!(
                    "the 6-DOF {aircraft} behind its autopilot (docs/architecture.md, \"6-DOF plant\")"
                )
            }
        }
    }

    /// Checks the options for scenario step `h`.
    pub fn validate(&self, h: f64) -> Result<(), ConfigError> {
        match self {
            PlantSpec::PointMass {} => Ok(()),
            PlantSpec::FixedWing(p) => {
                p.validate()?;
                if h > MAX_STEP {
                    return Err(ConfigError::new(
                        "type",
                        format!(
                            "the fixed-wing plant needs time.h ≤ {MAX_STEP} s (the autopilot runs once per step; got h = {h})"
                        ),
                    ));
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plant is chosen by its `type`, its options checked by name and its step limit applied.
    #[test]
    fn plants_are_chosen_by_type_and_checked() {
        let spec = PlantSpec::FixedWing(FixedWingParams::default());
        assert_eq!(spec.validate(0.05).unwrap_err().field, "type");
        assert!(spec.validate(0.01).is_ok());
        assert_eq!(
            PlantSpec::PointMass {}.named("bogus").unwrap_err().field,
            "plant.type"
        );
        let p: PlantSpec = toml::from_str("type = \"fixed_wing\"\naltitude = 50.0").unwrap();
        assert_eq!(
            p,
            PlantSpec::FixedWing(FixedWingParams {
                altitude: 50.0,
                ..FixedWingParams::default()
            })
        );
        assert!(toml::from_str::<PlantSpec>("type = \"fixed_wing\"\naltitud = 50.0").is_err());
    }
}
