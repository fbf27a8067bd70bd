//! `echelon run`: one scenario, its outputs and a short report beside the paper's values.

use crate::common::console::{fleet_report, report, FLEET_REPORT_ABOVE};
use crate::common::execute::{execute_with, RunOptions};
use crate::common::exit::{CliResult, EXIT_BOUNDS_VIOLATED, EXIT_DIVERGED, EXIT_OK};
use crate::common::input::{check_record_agents, load, PlantArg, ScaleArgs, ScenarioArgs};
use crate::common::threads::ThreadsArg;
use clap::Args;
use echelon_sim::record::RecordFilter;
use std::path::PathBuf;

/// Arguments of `echelon run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The scenario file, presets and settings.
    #[command(flatten)]
    pub input: ScenarioArgs,
    /// Output directory.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Write every K-th step to timeseries.csv (the last step is always written).
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub record_every: u64,
    /// Write only these agents (vertex ids, comma-separated) to timeseries.csv; default all.
    #[arg(long, value_delimiter = ',', value_name = "IDS")]
    pub record_agents: Vec<usize>,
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

/// The `run` subcommand.
pub fn run(args: &RunArgs) -> CliResult {
    let scenario = load(
        &args.input,
        &args.scale,
        args.plant.plant.as_deref(),
        args.quiet,
    )?;
    check_record_agents(&scenario, &args.record_agents)?;
    let options = RunOptions {
        record: RecordFilter {
            every: args.record_every,
            agents: args.record_agents.clone(),
        },
        progress: !args.quiet,
    };
    let started = std::time::Instant::now();
    let summary = args
        .threads
        .install(|| execute_with(&scenario, &args.out, &options, &mut []))??;
    if !args.quiet {
        if summary.agents.len() > FLEET_REPORT_ABOVE {
            print!("{}", fleet_report(&summary));
            let wall = started.elapsed().as_secs_f64();
            let agent_steps = summary.steps_completed as f64 * summary.agents.len() as f64;
            println!(
                "wall time {wall:.2} s ({:.2} M agent-steps/s, {:.0}× real time)",
                agent_steps / wall / 1e6,
                summary.steps_completed as f64 * summary.h / wall
            );
        } else {
            print!("{}", report(&summary));
            if !scenario.plant.is_point_mass() {
                println!("plant: {}", scenario.plant.description());
            }
        }
        println!("outputs: {}", args.out.display());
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
