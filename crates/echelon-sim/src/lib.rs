//! The simulated world of Echelon.
pub use echelon_control::config::ConfigError;
