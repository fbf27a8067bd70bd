//! Running a validated scenario into an output directory: `scenario.toml`, `timeseries.csv`
//! and `summary.json`, written atomically, with any extra observers watching the same run; and
//! writing figures.

use super::output::{write_atomic, AtomicFile};
use super::progress::ProgressObserver;
use anyhow::Context;
use echelon_report::plot::{self, Figure};
use echelon_scenario::scenario::ValidatedScenario;
use echelon_sim::engine::{Observer, Parallelism};
use echelon_sim::metrics::Summary;
use echelon_sim::session::run_recorded;
use std::fs;
use std::path::Path;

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
    out: &Path,
    extra: &mut [&mut dyn Observer],
) -> anyhow::Result<Summary> {
    execute_with(scenario, out, &RunOptions::default(), extra)
}

/// [`execute_observed`] with every recording option.
pub fn execute_with(
    scenario: &ValidatedScenario,
    out: &Path,
    options: &RunOptions,
    extra: &mut [&mut dyn Observer],
) -> anyhow::Result<Summary> {
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    // An earlier run's results must not sit beside this run's scenario.toml: if this run is
    // killed, the directory then holds no summary.json at all rather than a stale one.
    remove_stale_outputs(out)?;
    let scenario_toml = out.join("scenario.toml");
    let text = if options.explicit_formation {
        scenario.to_toml_explicit()
    } else {
        scenario.to_toml()
    };
    write_atomic(&scenario_toml, text.as_bytes())
        .with_context(|| format!("cannot write {}", scenario_toml.display()))?;
    let csv_path = out.join("timeseries.csv");
    let csv = AtomicFile::create(&csv_path)
        .with_context(|| format!("cannot create {}", csv_path.display()))?;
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
    run.recorder
        .finish()
        .and_then(|f| f.commit())
        .with_context(|| format!("cannot write {}", csv_path.display()))?;
    let summary = run.summary;
    let json = serde_json::to_string_pretty(&summary)? + "\n";
    let summary_path = out.join("summary.json");
    write_atomic(&summary_path, json.as_bytes())
        .with_context(|| format!("cannot write {}", summary_path.display()))?;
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

/// Renders `figs` and writes each as PNG and SVG into `dir` (created if missing).
pub fn write_figures(figs: &[Figure], dir: &Path) -> anyhow::Result<()> {
    fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for fig in figs {
        let r = plot::render(fig)?;
        for (ext, bytes) in [("png", r.png.as_slice()), ("svg", r.svg.as_bytes())] {
            let path = dir.join(format!("{}.{ext}", r.name));
            write_atomic(&path, bytes)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    Ok(())
}
