//! `echelon presets` and `echelon default-scenario`.

use crate::common::console::{out, outln};
use crate::common::exit::{CliResult, EXIT_OK};
use echelon_scenario::presets::Preset;
use echelon_scenario::scenario::PAPER_SCENARIO_TOML;

/// Prints every preset with what it does.
pub fn presets() -> CliResult {
    for p in Preset::ALL {
        outln!("{:<26} {}", p.name(), p.description());
    }
    Ok(EXIT_OK)
}

/// Prints the embedded paper scenario.
pub fn default_scenario() -> CliResult {
    out!("{PAPER_SCENARIO_TOML}");
    Ok(EXIT_OK)
}
