//! `echelon`: run, inspect and reproduce fault-tolerant event-triggered formation scenarios.

mod calibrate;
mod compare;
mod fidelity;
mod output;
mod progress;
mod reproduce;
mod run;
mod scale;
mod table;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Exit status: the run completed (and, with --require-bounds, the bounds held).
pub const EXIT_OK: u8 = 0;
/// Exit status: an I/O or internal error.
pub const EXIT_IO: u8 = 1;
/// Exit status: the scenario (or the command line) is invalid.
pub const EXIT_BAD_SCENARIO: u8 = 2;
/// Exit status: the run diverged (outputs up to the divergence are written).
pub const EXIT_DIVERGED: u8 = 3;
/// Exit status: --require-bounds was given and a follower left its bound.
pub const EXIT_BOUNDS_VIOLATED: u8 = 4;

/// The exit status of a command that flew several named runs (`compare`, `fidelity`,
/// `reproduce`): [`EXIT_DIVERGED`] after naming, on stderr, every run that diverged with where
/// and why; `written` says what was kept. [`EXIT_OK`] when none did.
pub fn exit_for_runs<'a>(
    runs: impl IntoIterator<Item = (&'a str, &'a echelon_sim::metrics::Summary)>,
    written: &str,
) -> u8 {
    let diverged: Vec<String> = runs
        .into_iter()
        .filter_map(|(name, s)| {
            s.divergence.as_ref().map(|d| {
                format!(
                    "{name} (t = {} s, agent {}, {}: {})",
                    d.t, d.agent, d.signal, d.reason
                )
            })
        })
        .collect();
    if diverged.is_empty() {
        return EXIT_OK;
    }
    eprintln!(
        "run diverged for: {} ({written} up to the divergence are written)",
        diverged.join("; ")
    );
    EXIT_DIVERGED
}

#[derive(Parser)]
#[command(
    name = "echelon",
    version,
    about = "Fault-tolerant event-triggered UAV formation control (Ma, Gong & Wang, Drones 2024) and beyond"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario (the embedded paper scenario when no file is given).
    Run(run::RunArgs),
    /// Run several controllers on the identical scenario and tabulate them (exit 3 if any diverged).
    Compare(compare::CompareArgs),
    /// Reproduce the paper: figures, Table 2 and a claim-by-claim report in one directory.
    Reproduce(reproduce::ReproduceArgs),
    /// Fly one scenario on the point mass and on the 6-DOF fixed wing and tabulate the gap
    /// (exit 3 if either diverged).
    Fidelity(fidelity::FidelityArgs),
    /// Fit the trigger parameters once to the paper's Table 2 (preset `calibrated_triggers`).
    Calibrate(calibrate::CalibrateArgs),
    /// List the named presets.
    Presets,
    /// Print the embedded paper scenario as TOML.
    DefaultScenario,
}

/// Paths shared by subcommands.
#[derive(Debug, Clone)]
pub struct OutDir(pub PathBuf);

fn main() -> ExitCode {
    let cli = Cli::parse();
    let code = match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Fidelity(args) => fidelity::run(&args),
        Command::Calibrate(args) => calibrate::run(&args),
        Command::Presets => {
            for (name, what) in echelon_scenario::presets::PRESETS {
                println!("{name:<26} {what}");
            }
            EXIT_OK
        }
        Command::DefaultScenario => {
            print!("{}", echelon_scenario::scenario::PAPER_SCENARIO_TOML);
            EXIT_OK
        }
    };
    ExitCode::from(code)
}
