//! `echelon run`: one scenario, its outputs and a short report beside the paper's values.

use crate::output::{write_atomic, AtomicFile};
use crate::{table, EXIT_BAD_SCENARIO, EXIT_BOUNDS_VIOLATED, EXIT_DIVERGED, EXIT_IO, EXIT_OK};
use anyhow::Context;
use clap::Args;
use echelon_sim::engine::{Observer, Simulation};
use echelon_sim::metrics::{MetricsObserver, Summary};
use echelon_sim::presets::apply_preset;
use echelon_sim::record::{CsvRecorder, RecordFilter};
use echelon_sim::scenario::{Scenario, PAPER_SCENARIO_TOML};
use std::fs;
use std::path::{Path, PathBuf};

/// Arguments of `echelon run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file (TOML). Without it, the embedded paper scenario runs.
    pub scenario: Option<PathBuf>,
    /// Apply a named preset on top of the scenario (repeatable; see `echelon presets`).
    #[arg(long = "preset", value_name = "NAME")]
    pub presets: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Write every K-th step to timeseries.csv (the last step is always written).
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub record_every: u64,
    /// Exit with status 4 if any follower leaves its performance bound.
    #[arg(long)]
    pub require_bounds: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Reads the scenario file (or the embedded one) and applies the presets.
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
    let mut scenario =
        Scenario::parse_toml(&text).map_err(|e| format!("scenario {origin}: {e}"))?;
    for name in presets {
        apply_preset(&mut scenario, name).map_err(|e| format!("scenario {origin}: {e}"))?;
    }
    scenario
        .validate()
        .map_err(|e| format!("scenario {origin}: {e}"))?;
    Ok(scenario)
}

/// Runs `scenario`, writing scenario.toml, timeseries.csv and summary.json into `out`.
pub fn execute(scenario: &Scenario, out: &Path, record_every: u64) -> anyhow::Result<Summary> {
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(&out.join("scenario.toml"), scenario.to_toml().as_bytes())
        .context("cannot write scenario.toml")?;
    let mut sim = Simulation::new(scenario)?;
    let csv =
        AtomicFile::create(&out.join("timeseries.csv")).context("cannot create timeseries.csv")?;
    let mut recorder = CsvRecorder::new(
        csv,
        RecordFilter {
            every: record_every,
            agents: Vec::new(),
        },
    );
    let mut metrics = MetricsObserver::new(scenario);
    let status = {
        let mut observers: [&mut dyn Observer; 2] = [&mut recorder, &mut metrics];
        sim.run(&mut observers)
    };
    // Keep what was recorded whatever the outcome.
    recorder
        .finish()
        .and_then(|f| f.commit())
        .context("cannot write timeseries.csv")?;
    let summary = metrics.summary(scenario, &status, &sim.trigger_stats());
    let json = serde_json::to_string_pretty(&summary)? + "\n";
    write_atomic(&out.join("summary.json"), json.as_bytes())
        .context("cannot write summary.json")?;
    Ok(summary)
}

/// The `run` subcommand; returns the exit status.
pub fn run(args: &RunArgs) -> u8 {
    let scenario = match load_scenario(args.scenario.as_deref(), &args.presets) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_SCENARIO;
        }
    };
    let summary = match execute(&scenario, &args.out, args.record_every) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e:#}");
            return EXIT_IO;
        }
    };
    if !args.quiet {
        print!("{}", table::report(&summary));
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
