//! Echelon's control law.
pub mod config;
