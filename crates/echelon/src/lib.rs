//! The `echelon` command-line program as a library: the command line ([`cli`]), what the
//! commands share ([`common`]) and the commands themselves ([`commands`]), so that commands
//! can be tested in-process.

pub mod cli;
pub mod commands;
pub mod common;
