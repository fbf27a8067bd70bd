//! What every command shares: loading the scenario (`input`), running it into an output
//! directory (`execute`, `output`, `output_dir`, `progress`), the printed report (`console`), the worker
//! threads (`threads`) and the exit statuses and error type (`exit`). Commands
//! (`crate::commands`) use these and nothing of each other.

pub mod console;
pub mod execute;
pub mod exit;
pub mod input;
pub mod output;
pub mod output_dir;
pub mod progress;
pub mod threads;
