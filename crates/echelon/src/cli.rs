//! The command line: subcommands and their dispatch, errors printed and mapped to the exit
//! statuses of [`crate::common::exit`].

use crate::commands::{calibrate, compare, fidelity, listing, reproduce, run};
use crate::common::exit::CliResult;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// The `echelon` command line.
#[derive(Parser, Debug)]
#[command(
    name = "echelon",
    version,
    about = "Fault-tolerant event-triggered UAV formation control (Ma, Gong & Wang, Drones 2024) and beyond"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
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

/// Runs `command`; returns its exit status, after printing an error if it failed.
pub fn dispatch(command: &Command) -> u8 {
    let result: CliResult = match command {
        Command::Run(args) => run::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Fidelity(args) => fidelity::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Presets => listing::presets(),
        Command::DefaultScenario => listing::default_scenario(),
    };
    match result {
        Ok(status) => status,
        Err(e) => {
            eprintln!("error: {e}");
            e.status()
        }
    }
}

/// The program: parses the command line (clap prints usage errors and exits 2) and runs it.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    ExitCode::from(dispatch(&cli.command))
}
