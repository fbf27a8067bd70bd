//! The subcommands, each a leaf over [`crate::common`].

pub mod calibrate;
pub mod campaign;
pub mod compare;
pub mod fidelity;
pub mod listing;
pub mod reproduce;
pub mod run;
