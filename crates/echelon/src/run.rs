//! `echelon run`: one scenario, its outputs and a short report beside the paper's values.

use crate::output::{write_atomic, AtomicFile};
use crate::progress::ProgressObserver;
use crate::scale::{
    check_record_agents, fleet_report, scenario_warnings, ScaleArgs, FLEET_REPORT_ABOVE,
};
use crate::{table, EXIT_BAD_SCENARIO, EXIT_BOUNDS_VIOLATED, EXIT_DIVERGED, EXIT_OK};
use anyhow::Context;
use clap::Args;
use echelon_scenario::presets::apply_preset;
use echelon_scenario::scenario::{Scenario, ScenarioError, PAPER_SCENARIO_TOML};
use echelon_sim::engine::{Observer, Parallelism};
use echelon_sim::metrics::Summary;
use echelon_sim::record::RecordFilter;
use echelon_sim::session::run_recorded;
use std::fs;
use std::path::{Path, PathBuf};

/// Arguments of `echelon run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The scenario file and presets.
    #[command(flatten)]
    pub input: crate::scale::ScenarioArgs,
    /// Output directory.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Write every K-th step to timeseries.csv (the last step is always written).
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub record_every: u64,
    /// Write only these agents (vertex ids, comma-separated) to timeseries.csv; default all.
    #[arg(long, value_delimiter = ',', value_name = "IDS")]
    pub record_agents: Vec<usize>,
    /// Scale the scenario (--agents, --horizon, --formation, --graph, --seed) and choose the
    /// worker threads (--threads).
    #[command(flatten)]
    pub scale: ScaleArgs,
    /// Exit with status 4 if any follower leaves its performance bound.
    #[arg(long)]
    pub require_bounds: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Reads the scenario file (or the embedded one), applies the presets and validates the result.
///
/// The error is a message for people: the field's dotted path with its line and column in the
/// file (or a note that the value is a default), what is allowed, a "did you mean" for a
/// misspelt key, variant or preset, and an excerpt of the offending line.
pub fn load_scenario(path: Option<&Path>, presets: &[String]) -> Result<Scenario, String> {
    let (text, origin) = match path {
        Some(p) => (
            fs::read_to_string(p)
                .map_err(|e| format!("cannot read scenario {}: {e}", p.display()))?,
            p.display().to_string(),
        ),
        None => (
            PAPER_SCENARIO_TOML.to_string(),
            "embedded paper scenario".to_string(),
        ),
    };
    // A relative `[plant] airframe` path is relative to the scenario file's directory.
    let parsed = match path {
        Some(p) => Scenario::parse_toml_in(&text, p.parent().unwrap_or(Path::new("."))),
        None => Scenario::parse_toml(&text),
    };
    let mut scenario = parsed.map_err(|e| format!("scenario {origin}: {}", e.explain(&text)))?;
    for name in presets {
        apply_preset(&mut scenario, name).map_err(|e| format!("--preset {name}: {}", e.reason))?;
    }
    scenario.validate().map_err(|e| {
        let after = if presets.is_empty() {
            String::new()
        } else {
            format!(" (after the presets {})", presets.join(", "))
        };
        format!(
            "scenario {origin}{after}: {}",
            ScenarioError::from(e).explain(&text)
        )
    })?;
    Ok(scenario)
}

/// Runs `scenario`, writing scenario.toml, timeseries.csv and summary.json into `out`, with
/// `extra` observers watching the same run (e.g. the figures' collector).
pub fn execute_observed(
    scenario: &Scenario,
    out: &Path,
    record_every: u64,
    extra: &mut [&mut dyn Observer],
) -> anyhow::Result<Summary> {
    let options = RunOptions {
        record: RecordFilter {
            every: record_every,
            agents: Vec::new(),
        },
        progress: false,
    };
    execute_with(scenario, out, &options, extra)
}

/// How a run is recorded and shown.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Which steps and agents go to timeseries.csv.
    pub record: RecordFilter,
    /// Draw a progress bar on stderr (only when it is a terminal and the run is long).
    pub progress: bool,
}

/// [`execute_observed`] with every recording option.
pub fn execute_with(
    scenario: &Scenario,
    out: &Path,
    options: &RunOptions,
    extra: &mut [&mut dyn Observer],
) -> anyhow::Result<Summary> {
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    // An earlier run's results must not sit beside this run's scenario.toml: if this run is
    // killed, the directory then holds no summary.json at all rather than a stale one.
    remove_stale_outputs(out)?;
    write_atomic(&out.join("scenario.toml"), scenario.to_toml().as_bytes())
        .context("cannot write scenario.toml")?;
    let csv =
        AtomicFile::create(&out.join("timeseries.csv")).context("cannot create timeseries.csv")?;
    let mut progress = if options.progress {
        let agents = scenario.followers().len();
        ProgressObserver::for_run(scenario.time.steps(), agents, scenario.time.horizon)
    } else {
        None
    };
    let run = {
        let mut observers: Vec<&mut dyn Observer> = Vec::new();
        if let Some(p) = progress.as_mut() {
            observers.push(p);
        }
        observers.extend(extra.iter_mut().map(|o| &mut **o as &mut dyn Observer));
        run_recorded(
            scenario,
            Parallelism::Auto,
            csv,
            options.record.clone(),
            &mut observers,
        )?
    };
    drop(progress);
    // Keep what was recorded whatever the outcome.
    run.recorder
        .finish()
        .and_then(|f| f.commit())
        .context("cannot write timeseries.csv")?;
    let summary = run.summary;
    let json = serde_json::to_string_pretty(&summary)? + "\n";
    write_atomic(&out.join("summary.json"), json.as_bytes())
        .context("cannot write summary.json")?;
    Ok(summary)
}

/// Removes summary.json and timeseries.csv (and leftover `.partial` files) of an earlier run.
fn remove_stale_outputs(out: &Path) -> anyhow::Result<()> {
    for name in [
        "summary.json",
        "timeseries.csv",
        "summary.json.partial",
        "timeseries.csv.partial",
    ] {
        let path = out.join(name);
        match fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(e).with_context(|| format!("cannot remove stale {}", path.display()))
            }
            _ => {}
        }
    }
    Ok(())
}

/// [`load_scenario`] with the scale options applied on top (`run`, `compare`, `fidelity`).
pub fn load_scaled(
    path: Option<&Path>,
    presets: &[String],
    scale: &crate::scale::ScaleArgs,
) -> Result<Scenario, String> {
    let mut scenario = load_scenario(path, presets)?;
    scale.apply(&mut scenario)?;
    Ok(scenario)
}

/// [`load_scaled`] for a subcommand: prints the error (returning the exit status for it) or,
/// unless `quiet`, the scenario's warnings ([`crate::scale::scenario_warnings`]).
pub fn load_for_command(
    input: &crate::scale::ScenarioArgs,
    scale: &crate::scale::ScaleArgs,
    quiet: bool,
) -> Result<Scenario, u8> {
    let scenario = load_scaled(input.scenario.as_deref(), &input.presets, scale).map_err(|e| {
        eprintln!("error: {e}");
        EXIT_BAD_SCENARIO
    })?;
    if !quiet {
        for w in scenario_warnings(&scenario) {
            eprintln!("{w}");
        }
    }
    Ok(scenario)
}

/// The `run` subcommand; returns the exit status.
pub fn run(args: &RunArgs) -> u8 {
    let scenario = match load_for_command(&args.input, &args.scale, args.quiet) {
        Ok(s) => s,
        Err(status) => return status,
    };
    if let Err(e) = check_record_agents(&scenario, &args.record_agents) {
        eprintln!("error: {e}");
        return EXIT_BAD_SCENARIO;
    }
    let options = RunOptions {
        record: RecordFilter {
            every: args.record_every,
            agents: args.record_agents.clone(),
        },
        progress: !args.quiet,
    };
    let started = std::time::Instant::now();
    let summary = match args
        .scale
        .run_or_exit(|| execute_with(&scenario, &args.out, &options, &mut []))
    {
        Ok(value) => value,
        Err(code) => return code,
    };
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
            print!("{}", table::report(&summary));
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
        return EXIT_DIVERGED;
    }
    if args.require_bounds && !summary.bounds_held {
        eprintln!(
            "bound certification failed: a follower left its performance bound (see summary.json)"
        );
        return EXIT_BOUNDS_VIOLATED;
    }
    EXIT_OK
}
