//! The laws and plants a scenario can name: `[controller] type = NAME` and `[plant] type =
//! NAME`. Each entry is the type-erased form of a [`Law`] or a [`PlantModel`], made by
//! [`LawEntry::of`] / [`PlantEntry::of`]; the two standard lists below (`standard_laws`, `standard_plants`) are the only place
//! that names them, so a new law or plant is its own file plus one line here.
//!
//! The registry is process-wide and append-only: [`register_law`] and [`register_plant`] add a
//! law or plant of a program's own (a plug-in) before its scenarios are read. Everything that
//! reads scenarios (parsing, diagnostics, comparisons, listings) consults it, so a registered
//! law is a first-class citizen: parsed, validated, compared and described like a built-in one.

use crate::ConfigError;
use echelon_control::baseline::FixedTimeSmcController;
use echelon_control::lanes::LaneController;
use echelon_control::law::{AgentController, Law, RobustTerms};
use echelon_control::trigger::UpdatePolicy;
use echelon_control::{CascadeParams, ProposedController, TimeTriggeredController};
use echelon_model::plant::fixed_wing::FixedWingModel;
use echelon_model::plant::point_mass::PointMassModel;
use echelon_model::plant::{PlantFleet, PlantModel};
use echelon_model::reference::Trajectory;
use serde::de::IntoDeserializer;
use serde::Deserialize;
use std::any::Any;
use std::fmt::Debug;
use std::marker::PhantomData;
use std::path::Path;
use std::sync::{Arc, OnceLock, RwLock};

/// The standard laws, in report order.
fn standard_laws() -> Vec<LawEntry> {
    vec![
        LawEntry::of::<ProposedController>(),
        LawEntry::of::<TimeTriggeredController>(),
        LawEntry::of::<FixedTimeSmcController>(),
    ]
}

/// The standard plants; the first is the default.
fn standard_plants() -> Vec<PlantEntry> {
    vec![
        PlantEntry::of::<PointMassModel>(),
        PlantEntry::of::<FixedWingModel>()
            .with_resolver::<FixedWingModel>(crate::airframe::load_fixed_wing),
    ]
}

// ---------------------------------------------------------------------------------------------
// Laws

/// A law's own parameters with the law they belong to, type-erased (what `[controller]` holds
/// beside the cascade block).
pub trait ErasedLaw: Send + Sync + Debug {
    /// The law's `type`.
    fn name(&self) -> &'static str;
    /// The label of these parameters in reports ([`Law::label`]).
    fn label(&self) -> &'static str;
    /// What the law is ([`Law::description`]).
    fn description(&self) -> &'static str;
    /// Checks the parameters for step `h` ([`Law::validate`]).
    fn validate(&self, h: f64) -> Result<(), ConfigError>;
    /// Every optional value written out ([`Law::explicit`]).
    fn explicit(&self) -> Box<dyn ErasedLaw>;
    /// The robust terms of the two inner loops, if the law has them.
    fn robust_terms(&self) -> Option<RobustTerms>;
    /// Replaces the robust terms.
    fn set_robust_terms(&mut self, terms: RobustTerms);
    /// The update policy the law imposes on both actuator channels, if any.
    fn forced_update_policy(&self) -> Option<UpdatePolicy>;
    /// A controller at rest for these parameters and `cascade` (both validated).
    fn build(&self, cascade: &CascadeParams) -> Box<dyn AgentController>;
    /// Controllers at rest for `LANES` (eight) agents at once in the fast arithmetic ([`Law::lanes`]),
    /// if the law has them.
    fn build_lanes(&self, cascade: &CascadeParams) -> Option<Box<dyn LaneController>>;
    /// The parameters as a TOML table (the law's own keys of `[controller]`).
    fn to_table(&self) -> Result<toml::Table, String>;
    /// The law itself for these parameters ([`Law::base`]: an ablation switched back on).
    fn base(&self) -> Box<dyn ErasedLaw>;
    /// The names of the law's comparison variants.
    fn variant_names(&self) -> Vec<&'static str>;
    /// The law's variant `name` applied to [`ErasedLaw::base`] of these parameters.
    fn variant(&self, name: &str) -> Option<Box<dyn ErasedLaw>>;
    /// A copy.
    fn clone_box(&self) -> Box<dyn ErasedLaw>;
    /// Whether `other` is the same law with equal parameters.
    fn eq_dyn(&self, other: &dyn ErasedLaw) -> bool;
    /// The parameters, for a downcast to `L::Params`.
    fn as_any(&self) -> &dyn Any;
    /// The parameters, mutable, for a downcast to `L::Params`.
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

/// `L::Params` tagged with `L`.
struct LawParams<L: Law> {
    params: L::Params,
    law: PhantomData<fn() -> L>,
}

impl<L: Law> Debug for LawParams<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {:?}", L::NAME, self.params)
    }
}

impl<L: Law> LawParams<L> {
    fn boxed(params: L::Params) -> Box<dyn ErasedLaw> {
        Box::new(Self {
            params,
            law: PhantomData,
        })
    }
}

impl<L: Law> ErasedLaw for LawParams<L> {
    fn name(&self) -> &'static str {
        L::NAME
    }
    fn label(&self) -> &'static str {
        L::label(&self.params)
    }
    fn description(&self) -> &'static str {
        L::description(&self.params)
    }
    fn validate(&self, h: f64) -> Result<(), ConfigError> {
        L::validate(&self.params, h)
    }
    fn explicit(&self) -> Box<dyn ErasedLaw> {
        Self::boxed(L::explicit(&self.params))
    }
    fn robust_terms(&self) -> Option<RobustTerms> {
        L::robust_terms(&self.params)
    }
    fn set_robust_terms(&mut self, terms: RobustTerms) {
        self.params = L::with_robust_terms(&self.params, terms);
    }
    fn forced_update_policy(&self) -> Option<UpdatePolicy> {
        L::forced_update_policy()
    }
    fn build(&self, cascade: &CascadeParams) -> Box<dyn AgentController> {
        Box::new(L::new(cascade, &self.params))
    }
    fn build_lanes(&self, cascade: &CascadeParams) -> Option<Box<dyn LaneController>> {
        L::lanes(cascade, &self.params)
    }
    fn to_table(&self) -> Result<toml::Table, String> {
        toml::Table::try_from(&self.params).map_err(|e| e.to_string())
    }
    fn base(&self) -> Box<dyn ErasedLaw> {
        Self::boxed(L::base(&self.params))
    }
    fn variant_names(&self) -> Vec<&'static str> {
        L::variants().iter().map(|v| v.name).collect()
    }
    fn variant(&self, name: &str) -> Option<Box<dyn ErasedLaw>> {
        L::variants().iter().find(|v| v.name == name).map(|v| {
            let mut p = L::base(&self.params);
            (v.apply)(&mut p);
            Self::boxed(p)
        })
    }
    fn clone_box(&self) -> Box<dyn ErasedLaw> {
        Self::boxed(self.params.clone())
    }
    fn eq_dyn(&self, other: &dyn ErasedLaw) -> bool {
        other.name() == L::NAME
            && other
                .as_any()
                .downcast_ref::<L::Params>()
                .is_some_and(|p| *p == self.params)
    }
    fn as_any(&self) -> &dyn Any {
        &self.params
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        &mut self.params
    }
}

/// `params` of law `L`, type-erased.
pub fn erased_law<L: Law>(params: L::Params) -> Box<dyn ErasedLaw> {
    LawParams::<L>::boxed(params)
}

/// A law a scenario can select: its name and how to make, read and check its parameters.
#[derive(Clone, Copy)]
pub struct LawEntry {
    /// The `type` that selects it.
    pub name: &'static str,
    default: fn() -> Box<dyn ErasedLaw>,
    from_table: fn(toml::Table) -> Result<Box<dyn ErasedLaw>, String>,
    probe: fn(toml_edit::Value) -> Option<toml_edit::de::Error>,
}

impl Debug for LawEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LawEntry({})", self.name)
    }
}

impl LawEntry {
    /// The entry of law `L`.
    pub fn of<L: Law>() -> Self {
        Self {
            name: L::NAME,
            default: || LawParams::<L>::boxed(L::Params::default()),
            from_table: |table| {
                L::Params::deserialize(toml::Value::Table(table))
                    .map(LawParams::<L>::boxed)
                    .map_err(|e| e.message().to_string())
            },
            probe: |value| L::Params::deserialize(value.into_deserializer()).err(),
        }
    }

    /// The law with its default parameters.
    pub fn default_params(&self) -> Box<dyn ErasedLaw> {
        (self.default)()
    }

    /// What the law is, with its default parameters.
    pub fn description(&self) -> &'static str {
        self.default_params().description()
    }

    /// Reads the law's own keys of a `[controller]` table (the cascade block and `type`
    /// removed); the error is serde's message.
    pub fn parse(&self, table: toml::Table) -> Result<Box<dyn ErasedLaw>, String> {
        (self.from_table)(table)
    }

    /// Deserialises the law's own keys from a located TOML value, for diagnostics: the error
    /// keeps the span of the offending key or value.
    pub fn probe(&self, value: toml_edit::Value) -> Option<toml_edit::de::Error> {
        (self.probe)(value)
    }
}

// ---------------------------------------------------------------------------------------------
// Plants

/// A plant kind's options with the kind they belong to, type-erased (what `[plant]` holds).
pub trait ErasedPlant: Send + Sync + Debug {
    /// The plant's `type`.
    fn name(&self) -> &'static str;
    /// What the plant is, for reports.
    fn description(&self) -> String;
    /// Checks the options for step `h`.
    fn validate(&self, h: f64) -> Result<(), ConfigError>;
    /// What the vehicle can fly, as limits on the law's commands.
    fn flight_envelope(&self) -> Result<Option<echelon_control::Envelope>, ConfigError>;
    /// Whether the law's commands are held inside the flight envelope.
    fn holds_commands(&self) -> bool;
    /// Warnings about options unlikely to do what is meant.
    fn warnings(&self, reference: &Trajectory, horizon: f64) -> Vec<String>;
    /// What the agents of one run share.
    fn fleet(&self, h: f64) -> Result<Box<dyn PlantFleet>, ConfigError>;
    /// Whether the options are the kind's defaults.
    fn is_default(&self) -> bool;
    /// The options as a TOML table (the keys of `[plant]` but `type`).
    fn to_table(&self) -> Result<toml::Table, String>;
    /// A copy.
    fn clone_box(&self) -> Box<dyn ErasedPlant>;
    /// Whether `other` is the same kind with equal options.
    fn eq_dyn(&self, other: &dyn ErasedPlant) -> bool;
    /// The options, for a downcast to `P::Params`.
    fn as_any(&self) -> &dyn Any;
    /// The options, mutable.
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

/// `P::Params` tagged with `P`.
struct PlantParams<P: PlantModel> {
    params: P::Params,
    kind: PhantomData<fn() -> P>,
}

impl<P: PlantModel> Debug for PlantParams<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {:?}", P::NAME, self.params)
    }
}

impl<P: PlantModel> PlantParams<P> {
    fn boxed(params: P::Params) -> Box<dyn ErasedPlant> {
        Box::new(Self {
            params,
            kind: PhantomData,
        })
    }
}

impl<P: PlantModel> ErasedPlant for PlantParams<P> {
    fn name(&self) -> &'static str {
        P::NAME
    }
    fn description(&self) -> String {
        P::description(&self.params)
    }
    fn validate(&self, h: f64) -> Result<(), ConfigError> {
        P::validate(&self.params, h)
    }
    fn flight_envelope(&self) -> Result<Option<echelon_control::Envelope>, ConfigError> {
        P::flight_envelope(&self.params)
    }
    fn holds_commands(&self) -> bool {
        P::holds_commands(&self.params)
    }
    fn warnings(&self, reference: &Trajectory, horizon: f64) -> Vec<String> {
        P::warnings(&self.params, reference, horizon)
    }
    fn fleet(&self, h: f64) -> Result<Box<dyn PlantFleet>, ConfigError> {
        P::fleet(&self.params, h)
    }
    fn is_default(&self) -> bool {
        self.params == P::Params::default()
    }
    fn to_table(&self) -> Result<toml::Table, String> {
        toml::Table::try_from(&self.params).map_err(|e| e.to_string())
    }
    fn clone_box(&self) -> Box<dyn ErasedPlant> {
        Self::boxed(self.params.clone())
    }
    fn eq_dyn(&self, other: &dyn ErasedPlant) -> bool {
        other.name() == P::NAME
            && other
                .as_any()
                .downcast_ref::<P::Params>()
                .is_some_and(|p| *p == self.params)
    }
    fn as_any(&self) -> &dyn Any {
        &self.params
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        &mut self.params
    }
}

/// `params` of plant kind `P`, type-erased.
pub fn erased_plant<P: PlantModel>(params: P::Params) -> Box<dyn ErasedPlant> {
    PlantParams::<P>::boxed(params)
}

/// Loads what a plant's options name outside the scenario (an airframe file), relative to
/// the scenario file's directory.
pub type Resolver =
    dyn Fn(&mut dyn ErasedPlant, Option<&Path>) -> Result<(), ConfigError> + Send + Sync;

/// A plant kind a scenario can select: its name and how to make, read and check its options.
#[derive(Clone)]
pub struct PlantEntry {
    /// The `type` that selects it.
    pub name: &'static str,
    default: fn() -> Box<dyn ErasedPlant>,
    from_table: fn(toml::Table) -> Result<Box<dyn ErasedPlant>, String>,
    probe: fn(toml_edit::Value) -> Option<toml_edit::de::Error>,
    resolver: Option<Arc<Resolver>>,
}

impl Debug for PlantEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PlantEntry({})", self.name)
    }
}

impl PlantEntry {
    /// The entry of plant kind `P`.
    pub fn of<P: PlantModel>() -> Self {
        Self {
            name: P::NAME,
            default: || PlantParams::<P>::boxed(P::Params::default()),
            from_table: |table| {
                P::Params::deserialize(toml::Value::Table(table))
                    .map(PlantParams::<P>::boxed)
                    .map_err(|e| e.message().to_string())
            },
            probe: |value| P::Params::deserialize(value.into_deserializer()).err(),
            resolver: None,
        }
    }

    /// The entry with a loader for what `P`'s options name outside the scenario (run right
    /// after parsing, with the scenario file's directory).
    pub fn with_resolver<P: PlantModel>(
        mut self,
        resolve: fn(&mut P::Params, Option<&Path>) -> Result<(), ConfigError>,
    ) -> Self {
        self.resolver = Some(Arc::new(move |plant, dir| {
            match plant.as_any_mut().downcast_mut::<P::Params>() {
                Some(params) => resolve(params, dir),
                None => Ok(()),
            }
        }));
        self
    }

    /// The plant with its default options.
    pub fn default_params(&self) -> Box<dyn ErasedPlant> {
        (self.default)()
    }

    /// Reads the keys of a `[plant]` table (`type` removed); the error is serde's message.
    pub fn parse(&self, table: toml::Table) -> Result<Box<dyn ErasedPlant>, String> {
        (self.from_table)(table)
    }

    /// Deserialises the options from a located TOML value, for diagnostics.
    pub fn probe(&self, value: toml_edit::Value) -> Option<toml_edit::de::Error> {
        (self.probe)(value)
    }

    /// Loads what the options name outside the scenario, relative to `dir`.
    pub fn resolve(
        &self,
        plant: &mut dyn ErasedPlant,
        dir: Option<&Path>,
    ) -> Result<(), ConfigError> {
        match &self.resolver {
            Some(r) => r(plant, dir),
            None => Ok(()),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Sections read and written through the registry

/// A scenario section whose TOML form is a table naming a registered entry by `type`
/// (`[controller]`, `[plant]`): serde goes through [`TableForm::to_table`] and
/// [`TableForm::from_table`].
pub trait TableForm: Sized {
    /// The section's table.
    fn to_table(&self) -> Result<toml::Table, String>;
    /// Reads the section's table; the error is a message in serde's words.
    fn from_table(table: toml::Table) -> Result<Self, String>;
}

/// `Serialize` of a [`TableForm`].
pub(crate) fn serialize_table<T: TableForm, S: serde::Serializer>(
    section: &T,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::Error as _;
    use serde::Serialize as _;
    section
        .to_table()
        .map_err(S::Error::custom)?
        .serialize(serializer)
}

/// `Deserialize` of a [`TableForm`].
pub(crate) fn deserialize_table<'de, T: TableForm, D: serde::Deserializer<'de>>(
    deserializer: D,
) -> Result<T, D::Error> {
    use serde::de::Error as _;
    let table = toml::Table::deserialize(deserializer)?;
    T::from_table(table).map_err(D::Error::custom)
}

/// serde's message for a `type` naming nothing registered: `unknown variant `x`, expected one
/// of `a`, `b``.
pub(crate) fn unknown_type(name: &str, known: &[&str]) -> String {
    let known: Vec<String> = known.iter().map(|n| format!("`{n}`")).collect();
    format!(
        "unknown variant `{name}`, expected one of {}",
        known.join(", ")
    )
}

// ---------------------------------------------------------------------------------------------
// The registry

struct Registry {
    laws: Vec<LawEntry>,
    plants: Vec<PlantEntry>,
}

fn registry() -> &'static RwLock<Registry> {
    static REGISTRY: OnceLock<RwLock<Registry>> = OnceLock::new();
    REGISTRY.get_or_init(|| {
        RwLock::new(Registry {
            laws: standard_laws(),
            plants: standard_plants(),
        })
    })
}

fn read<T>(f: impl FnOnce(&Registry) -> T) -> T {
    // A writer panicking mid-registration leaves the lists as they were (a push is atomic
    // for readers), so a poisoned lock is still consistent.
    let guard = registry().read().unwrap_or_else(|e| e.into_inner());
    f(&guard)
}

/// Every law a scenario can select, in report order.
pub fn laws() -> Vec<LawEntry> {
    read(|r| r.laws.clone())
}

/// The law called `name`.
pub fn law(name: &str) -> Option<LawEntry> {
    read(|r| r.laws.iter().find(|l| l.name == name).copied())
}

/// The names of every law.
pub fn law_names() -> Vec<&'static str> {
    read(|r| r.laws.iter().map(|l| l.name).collect())
}

/// Every plant kind a scenario can select; the first is the default.
pub fn plants() -> Vec<PlantEntry> {
    read(|r| r.plants.clone())
}

/// The plant kind called `name`.
pub fn plant(name: &str) -> Option<PlantEntry> {
    read(|r| r.plants.iter().find(|p| p.name == name).cloned())
}

/// The names of every plant kind.
pub fn plant_names() -> Vec<&'static str> {
    read(|r| r.plants.iter().map(|p| p.name).collect())
}

/// The default plant kind (the point mass).
pub fn default_plant() -> PlantEntry {
    read(|r| r.plants[0].clone())
}

/// Why a law or plant could not be registered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("a {what} called `{name}` is already registered")]
pub struct RegistryError {
    /// `law` or `plant`.
    pub what: &'static str,
    /// The name taken.
    pub name: &'static str,
}

/// Adds a law of the program's own; its name must be new.
pub fn register_law(entry: LawEntry) -> Result<(), RegistryError> {
    let mut r = registry().write().unwrap_or_else(|e| e.into_inner());
    if r.laws.iter().any(|l| l.name == entry.name) {
        return Err(RegistryError {
            what: "law",
            name: entry.name,
        });
    }
    r.laws.push(entry);
    Ok(())
}

/// Adds a plant kind of the program's own; its name must be new.
pub fn register_plant(entry: PlantEntry) -> Result<(), RegistryError> {
    let mut r = registry().write().unwrap_or_else(|e| e.into_inner());
    if r.plants.iter().any(|p| p.name == entry.name) {
        return Err(RegistryError {
            what: "plant",
            name: entry.name,
        });
    }
    r.plants.push(entry);
    Ok(())
}
