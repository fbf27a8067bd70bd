//! What the simulated agents fly (`[plant] type = ...`): a registered plant kind
//! ([`crate::registry`]) with its options. The point mass of §4.1 is the default and is not
//! written to scenario files.

use crate::registry::{self, ErasedPlant};
use crate::ConfigError;
use echelon_control::Envelope;
use echelon_model::plant::point_mass::PointMassModel;
use echelon_model::plant::{PlantFleet, PlantModel};
use echelon_model::reference::Trajectory;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::path::Path;

/// The plant every simulated agent flies: a registered kind with its options.
pub struct PlantSpec {
    plant: Box<dyn ErasedPlant>,
}

impl PlantSpec {
    /// Plant kind `P` with `params`.
    pub fn of<P: PlantModel>(params: P::Params) -> Self {
        Self {
            plant: registry::erased_plant::<P>(params),
        }
    }

    /// The plant named `name` (a registered kind); keeps `self`'s options when it already is
    /// that kind, else takes the kind's defaults. An unknown name is an error at `plant.type`
    /// listing the known ones.
    pub fn named(&self, name: &str) -> Result<Self, ConfigError> {
        if name == self.name() {
            return Ok(self.clone());
        }
        match registry::plant(name) {
            Some(entry) => Ok(Self {
                plant: entry.default_params(),
            }),
            None => Err(ConfigError::new("plant.type", unknown_plant(name))),
        }
    }

    /// The kind's `type`.
    pub fn name(&self) -> &'static str {
        self.plant.name()
    }

    /// Whether this is the default point mass (not written to scenario files).
    pub fn is_point_mass(&self) -> bool {
        self.name() == PointMassModel::NAME
    }

    /// The options, when they are of type `P`.
    pub fn params<P: 'static>(&self) -> Option<&P> {
        self.plant.as_any().downcast_ref()
    }

    /// The options, mutable, when they are of type `P`.
    pub fn params_mut<P: 'static>(&mut self) -> Option<&mut P> {
        self.plant.as_any_mut().downcast_mut()
    }

    /// What the plant is, for reports.
    pub fn description(&self) -> String {
        self.plant.description()
    }

    /// Checks the options for scenario step `h`.
    pub fn validate(&self, h: f64) -> Result<(), ConfigError> {
        self.plant.validate(h)
    }

    /// What the vehicle can fly, as limits on the law's virtual commands (`None`: no limits).
    pub fn flight_envelope(&self) -> Result<Option<Envelope>, ConfigError> {
        self.plant.flight_envelope()
    }

    /// The limits the law's virtual commands are held in: the flight envelope, unless the
    /// options say not to hold them.
    pub fn command_envelope(&self) -> Result<Option<Envelope>, ConfigError> {
        if self.plant.holds_commands() {
            self.plant.flight_envelope()
        } else {
            Ok(None)
        }
    }

    /// Warnings about valid options unlikely to do what is meant, for a run along
    /// `reference` up to `horizon`.
    pub fn warnings(&self, reference: &Trajectory, horizon: f64) -> Vec<String> {
        self.plant.warnings(reference, horizon)
    }

    /// What the agents of one run share, for a validated scenario of step `h`.
    pub fn fleet(&self, h: f64) -> Result<Box<dyn PlantFleet>, ConfigError> {
        self.plant.fleet(h)
    }

    /// Loads what the options name outside the scenario (an airframe file), relative to
    /// `dir` (the scenario file's directory; `None`: the current directory).
    pub fn resolve(&mut self, dir: Option<&Path>) -> Result<(), ConfigError> {
        match registry::plant(self.name()) {
            Some(entry) => entry.resolve(&mut *self.plant, dir),
            None => Ok(()),
        }
    }
}

impl registry::TableForm for PlantSpec {
    /// The `[plant]` table: `type`, then the options.
    fn to_table(&self) -> Result<toml::Table, String> {
        let mut table = toml::Table::new();
        table.insert("type".into(), toml::Value::String(self.name().into()));
        table.extend(self.plant.to_table()?);
        Ok(table)
    }

    /// Reads a `[plant]` table: `type` names a registered kind (the default when absent,
    /// which then takes no options), the rest are its options.
    fn from_table(mut table: toml::Table) -> Result<Self, String> {
        let entry = match table.remove("type") {
            None => registry::default_plant(),
            Some(toml::Value::String(s)) => {
                registry::plant(&s).ok_or_else(|| unknown_variant(&s))?
            }
            Some(other) => {
                return Err(format!(
                    "invalid type: {}, expected a plant name",
                    other.type_str()
                ))
            }
        };
        Ok(Self {
            plant: entry.parse(table)?,
        })
    }
}

/// serde's message for an unknown `type`, listing the registered plants.
pub fn unknown_variant(name: &str) -> String {
    registry::unknown_type(name, &registry::plant_names())
}

/// The message for an unknown plant name given on the command line.
fn unknown_plant(name: &str) -> String {
    let known: Vec<String> = registry::plant_names()
        .iter()
        .map(|n| format!("`{n}`"))
        .collect();
    let hint = crate::diagnostics::suggest(name, &registry::plant_names())
        .map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default();
    format!(
        "unknown plant `{name}`{hint}; expected one of {}",
        known.join(", ")
    )
}

impl Default for PlantSpec {
    /// The point mass of §4.1.
    fn default() -> Self {
        Self {
            plant: registry::default_plant().default_params(),
        }
    }
}

impl Clone for PlantSpec {
    fn clone(&self) -> Self {
        Self {
            plant: self.plant.clone_box(),
        }
    }
}

impl PartialEq for PlantSpec {
    fn eq(&self, other: &Self) -> bool {
        self.plant.eq_dyn(&*other.plant)
    }
}

impl fmt::Debug for PlantSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "PlantSpec({:?})", self.plant)
    }
}

impl Serialize for PlantSpec {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        registry::serialize_table(self, serializer)
    }
}

impl<'de> Deserialize<'de> for PlantSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        registry::deserialize_table(deserializer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_model::plant::fixed_wing::{FixedWingModel, FixedWingParams};

    /// A plant is chosen by its `type`, its options checked by name and its step limit applied.
    #[test]
    fn plants_are_chosen_by_type_and_checked() {
        let spec = PlantSpec::of::<FixedWingModel>(FixedWingParams::default());
        assert_eq!(spec.validate(0.05).unwrap_err().field, "type");
        assert!(spec.validate(0.01).is_ok());
        let e = PlantSpec::default().named("bogus").unwrap_err();
        assert_eq!(e.field, "plant.type");
        assert!(e.reason.contains("`point_mass`, `fixed_wing`"), "{e}");
        let p: PlantSpec = toml::from_str("type = \"fixed_wing\"\naltitude = 50.0").unwrap();
        assert_eq!(
            p,
            PlantSpec::of::<FixedWingModel>(FixedWingParams {
                altitude: 50.0,
                ..FixedWingParams::default()
            })
        );
        assert!(toml::from_str::<PlantSpec>("type = \"fixed_wing\"\naltitud = 50.0").is_err());
        assert!(toml::from_str::<PlantSpec>("type = \"point_mass\"\naltitude = 50.0").is_err());
        assert!(PlantSpec::default().is_point_mass());
        // Renaming keeps the options of the same kind and resets them for another.
        assert_eq!(p.named("fixed_wing").unwrap(), p);
        assert!(p.named("point_mass").unwrap().is_point_mass());
    }
}
