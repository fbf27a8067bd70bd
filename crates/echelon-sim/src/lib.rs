//! The simulated world of Echelon.
pub use echelon_control::config::ConfigError;
pub mod comparison;
pub mod diagnostics;
pub mod disturbance;
pub mod engine;
pub mod fault;
pub mod fixed_wing;
pub mod formation;
pub mod graph;
pub mod metrics;
pub mod paper;
pub mod plant;
pub mod presets;
pub mod record;
pub mod reference;
pub mod scenario;
pub mod session;
