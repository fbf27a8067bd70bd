//! Echelon's engine: steps a scenario (`echelon-scenario`) at a fixed step, reference →
//! controllers → triggers → faults → plants ([`engine`]), with observers watching every step:
//! the online metrics of `summary.json` ([`metrics`]), the CSV recorder ([`record`]), and the
//! standard wiring of both ([`session`]).

pub use echelon_control::config::ConfigError;
pub mod decimal;
pub mod engine;
pub mod metrics;
pub mod record;
pub mod session;
