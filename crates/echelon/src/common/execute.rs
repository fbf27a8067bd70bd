//! Running a validated scenario into an output directory: `scenario.toml`, `timeseries.csv`
//! and `summary.json`, written atomically, with any extra observers watching the same run; and
//! writing figures.

use super::output_dir::OutputDir;
use super::progress::ProgressObserver;
use anyhow::Context;
use echelon_report::plot::{self, Figure};
use echelon_scenario::scenario::ValidatedScenario;
use echelon_sim::engine::{Observer, Parallelism};
use echelon_sim::metrics::Summary;
use echelon_sim::session::run_recorded;

/// How a run is shown and saved.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Draw a progress bar on stderr (only when it is a terminal and the run is long).
    pub progress: bool,
    /// Write a generated formation into scenario.toml follower by follower instead of as its
    /// generator and seed.
    pub explicit_formation: bool,
}

/// Runs `scenario`, writing scenario.toml, timeseries.csv (the rows its `[record]` chooses)
/// and summary.json into `out`, with `extra` observers watching the same run.
pub fn execute_observed(
    scenario: &ValidatedScenario,
    out: &OutputDir,
    extra: &mut [&mut dyn Observer],
) -> anyhow::Result<Summary> {
    execute_with(scenario, out, &RunOptions::default(), extra)
}

/// [`execute_observed`] with every recording option.
///
/// The directory's earlier outputs were removed by [`OutputDir::prepare`], so a killed run
/// leaves no summary.json at all rather than a stale one beside this run's scenario.toml.
pub fn execute_with(
    scenario: &ValidatedScenario,
    out: &OutputDir,
    options: &RunOptions,
    extra: &mut [&mut dyn Observer],
) -> anyhow::Result<Summary> {
    let text = if options.explicit_formation {
        scenario.to_toml_explicit()
    } else {
        scenario.to_toml()
    };
    out.write("scenario.toml", text.as_bytes())?;
    let (csv, csv_listing) = out.create("timeseries.csv")?;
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
            scenario.record.clone(),
            &mut observers,
        )?
    };
    drop(progress);
    // Keep what was recorded whatever the outcome.
    let csv = run
        .recorder
        .finish()
        .with_context(|| format!("cannot write {}", csv_listing.path().display()))?;
    out.commit(csv, csv_listing)?;
    let summary = run.summary;
    let json = serde_json::to_string_pretty(&summary)? + "\n";
    out.write("summary.json", json.as_bytes())?;
    Ok(summary)
}

/// Renders `figs` and writes each as PNG and SVG into `dir`.
pub fn write_figures(figs: &[Figure], dir: &OutputDir) -> anyhow::Result<()> {
    for fig in figs {
        let r = plot::render(fig)?;
        for (ext, bytes) in [("png", r.png.as_slice()), ("svg", r.svg.as_bytes())] {
            dir.write(&format!("{}.{ext}", r.name), bytes)?;
        }
    }
    Ok(())
}
