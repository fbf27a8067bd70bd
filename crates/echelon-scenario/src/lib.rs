//! Echelon's scenario format: every parameter of a run ([`scenario::Scenario`], with the
//! spec's defaults), read from TOML with errors that name the field, its line and column
//! ([`diagnostics`]), named presets ([`presets`]), command-line scaling ([`scale`]),
//! validation, the airframe files a fixed-wing plant names ([`airframe`]), the comparison
//! entries derived from one scenario ([`comparison`]), and the paper's own scenario and
//! reported values ([`paper`]).

pub use echelon_control::config::ConfigError;
pub mod airframe;
pub mod comparison;
pub mod controller;
pub mod diagnostics;
pub mod load;
pub mod paper;
pub mod parse;
pub mod plant;
pub mod presets;
pub mod registry;
pub mod scale;
pub mod scenario;
pub mod settings;
