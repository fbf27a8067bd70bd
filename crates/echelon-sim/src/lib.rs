//! The simulated world of Echelon.
pub use echelon_control::config::ConfigError;
pub mod plant;
pub mod reference;
pub mod graph;
pub mod fault;
pub mod disturbance;
