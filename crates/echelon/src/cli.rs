//! The command line: subcommands and their dispatch, errors printed and mapped to the exit
//! statuses of [`crate::common::exit`].

use crate::commands::{calibrate, campaign, compare, fidelity, listing, reproduce, run};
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
    /// Sweeps and Monte Carlo studies: run a campaign file into a crash-safe store.
    Campaign(campaign::CampaignArgs),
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
        Command::Campaign(args) => campaign::run(args),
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// Every subcommand's long help, with its name.
    fn helps() -> Vec<(String, String, clap::Command)> {
        let mut root = Cli::command();
        root.build();
        let mut out = vec![(
            "echelon".to_string(),
            root.render_long_help().to_string(),
            root.clone(),
        )];
        for sub in root.get_subcommands_mut() {
            let name = sub.get_name().to_string();
            out.push((name, sub.render_long_help().to_string(), sub.clone()));
        }
        out
    }

    /// The help is text, not rustdoc: no escaped brackets or backticks, no intra-doc links
    /// (`[`Item`]`), no leftover `\` of any kind.
    #[test]
    fn help_texts_carry_no_markup_escapes() {
        for (name, help, _) in helps() {
            for bad in ["\\[", "\\]", "\\`", "[`", "`]"] {
                assert!(
                    !help.contains(bad),
                    "`echelon {name} --help` shows {bad:?}:\n{help}"
                );
            }
            assert!(
                !help.contains('\\'),
                "`echelon {name} --help` shows a backslash:\n{help}"
            );
        }
    }

    /// Every `--flag` a subcommand's help mentions is one it accepts (the help once listed
    /// `--plant` for `fidelity`, which refused it).
    #[test]
    fn every_flag_a_help_mentions_is_accepted() {
        for (name, help, cmd) in helps().into_iter().skip(1) {
            let accepted: Vec<String> = cmd
                .get_arguments()
                .filter_map(|a| a.get_long().map(str::to_string))
                .chain(["help".to_string()])
                .collect();
            for word in help.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-')) {
                if let Some(flag) = word.strip_prefix("--") {
                    assert!(
                        accepted.iter().any(|a| a == flag),
                        "`echelon {name} --help` mentions --{flag}, which it does not accept"
                    );
                }
            }
        }
    }
}
