//! `echelon run`: one scenario, its outputs and a short report beside the paper's values.

use crate::common::console::{fleet_report, report, FLEET_REPORT_ABOVE};
use crate::common::console::{out, outln};
use crate::common::execute::{execute_with, RunOptions};
use crate::common::exit::{CliResult, EXIT_BOUNDS_VIOLATED, EXIT_DIVERGED, EXIT_OK};
use crate::common::input::{load, PlantArg, RecordArgs, ScaleArgs, ScenarioArgs};
use crate::common::output_dir::ForceArg;
use crate::common::progress::Display;
use crate::common::threads::ThreadsArg;
use clap::Args;
use echelon_scenario::scenario::ValidatedScenario;
use echelon_sim::metrics::Summary;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `echelon run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The scenario file, presets and settings.
    #[command(flatten)]
    pub input: ScenarioArgs,
    /// Output directory (see docs/outputs.md for what it holds).
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Writing into a directory that holds other files.
    #[command(flatten)]
    pub force: ForceArg,
    /// What timeseries.csv holds.
    #[command(flatten)]
    pub record: RecordArgs,
    /// Write a generated formation into scenario.toml follower by follower, not as its
    /// generator and seed.
    #[arg(long)]
    pub explicit: bool,
    /// Scale the scenario.
    #[command(flatten)]
    pub scale: ScaleArgs,
    /// The plant.
    #[command(flatten)]
    pub plant: PlantArg,
    /// The worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// Exit with status 4 if any follower leaves its performance bound.
    #[arg(long)]
    pub require_bounds: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Prints a run's console report: the paper-style table for a small formation (the paper's
/// values beside it in the paper's setting), the fleet's statistics and speed for a swarm.
pub(crate) fn print_report(summary: &Summary, scenario: &ValidatedScenario, started: Instant) {
    if summary.agents.len() > FLEET_REPORT_ABOVE {
        out!("{}", fleet_report(summary));
        let wall = started.elapsed().as_secs_f64();
        let agent_steps = summary.steps_completed as f64 * summary.agents.len() as f64;
        outln!(
            "wall time {wall:.2} s ({:.2} M agent-steps/s, {:.0}× real time)",
            agent_steps / wall / 1e6,
            summary.steps_completed as f64 * summary.h / wall
        );
    } else {
        out!("{}", report(summary, scenario.in_papers_setting()));
        if !scenario.plant.is_point_mass() {
            outln!("plant: {}", scenario.plant.description());
        }
    }
}

/// The `run` subcommand.
pub fn run(args: &RunArgs) -> CliResult {
    let scenario = load(
        &args.input,
        &args.scale,
        args.plant.plant.as_deref(),
        &args.record,
        args.quiet,
    )?;
    let options = RunOptions {
        progress: Display::for_stderr(args.quiet),
        explicit_formation: args.explicit,
    };
    let out = args.force.open(&args.out, "run", args.quiet)?;
    let started = Instant::now();
    let summary = args
        .threads
        .install(|| execute_with(&scenario, &out, &options, &mut []))??;
    if !args.quiet {
        print_report(&summary, &scenario, started);
        outln!("outputs: {}", args.out.display());
    }
    if let Some(d) = &summary.divergence {
        eprintln!(
            "run diverged at t = {} s: agent {}, {} ({})",
            d.t, d.agent, d.signal, d.reason
        );
        return Ok(EXIT_DIVERGED);
    }
    if args.require_bounds && !summary.bounds_held {
        eprintln!(
            "bound certification failed: a follower left its performance bound (see summary.json)"
        );
        return Ok(EXIT_BOUNDS_VIOLATED);
    }
    Ok(EXIT_OK)
}
