//! Running a validated scenario into an output directory: `scenario.toml`, `timeseries.csv`
//! and `summary.json`, written atomically, with any extra observers watching the same run; and
//! writing figures.

use super::output::AtomicFile;
use super::output_dir::OutputDir;
use super::progress::{Display, Phase, ProgressObserver, LONG_SUMMARY_FROM};
use anyhow::Context;
use echelon_columnar::ParquetRecorder;
use echelon_report::plot::{self, Figure};
use echelon_scenario::scenario::TimeseriesFormat;
use echelon_scenario::scenario::ValidatedScenario;
use echelon_sim::engine::{Observer, Parallelism};
use echelon_sim::metrics::Summary;
use echelon_sim::record::{columns_for, CsvRecorder};
use echelon_sim::session::run_observed;
use std::io::Write;

/// How a run is shown and saved.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Where its progress is shown (set-up, flying, summary).
    pub progress: Display,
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
    let options = RunOptions {
        progress: Display::Hidden,
        explicit_formation: false,
    };
    execute_with(scenario, out, &options, extra)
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
    let format = scenario.record.format;
    let (file, series_listing) = out.create(format.file_name())?;
    let cannot = |e: std::io::Error| {
        anyhow::Error::new(e).context(format!("cannot write {}", series_listing.path().display()))
    };
    let columns = columns_for(scenario.network.is_some());
    let mut series = match format {
        TimeseriesFormat::Csv => Series::Csv(CsvRecorder::with_columns(
            file,
            scenario.record.clone(),
            columns,
        )),
        TimeseriesFormat::Parquet => Series::Parquet(
            ParquetRecorder::with_columns(
                file,
                scenario.record.clone(),
                columns,
                echelon_columnar::ROW_GROUP,
            )
            .map_err(cannot)?,
        ),
    };
    let agents = scenario.formation.count();
    let display = &options.progress;
    let mut setup = Some(Phase::begin(
        display,
        format!("setting up {agents} followers"),
        Some(agents as u64),
    ));
    let mut setup_progress = |built: usize, total: usize| {
        if let Some(phase) = setup.as_mut() {
            phase.update(built as u64, String::new);
        }
        if built == total {
            setup = None; // the set-up is over
        }
    };
    let mut flying = ProgressObserver::for_run(
        display,
        scenario.time.steps(),
        agents,
        scenario.time.horizon,
    );
    let (_, summary) = {
        let mut observers: Vec<&mut dyn Observer> = vec![series.observer(), &mut flying];
        observers.extend(extra.iter_mut().map(|o| &mut **o as &mut dyn Observer));
        run_observed(
            scenario,
            Parallelism::Auto,
            &mut observers,
            &mut setup_progress,
        )?
    };
    // Ends the summary's phase (or a diverged run's flying one).
    drop(flying);
    // Keep what was recorded whatever the outcome.
    let file = series.finish().map_err(cannot)?;
    out.commit(file, series_listing)?;
    // Streamed: a 10⁶-follower summary is 1.6 GB of JSON, which need not be held in memory.
    let writing =
        (agents >= LONG_SUMMARY_FROM).then(|| Phase::long(display, "writing summary.json"));
    let (mut file, listing) = out.create("summary.json")?;
    serde_json::to_writer_pretty(&mut file, &summary)
        .map_err(std::io::Error::from)
        .and_then(|()| file.write_all(b"\n"))
        .with_context(|| format!("cannot write {}", listing.path().display()))?;
    out.commit(file, listing)?;
    drop(writing);
    Ok(summary)
}

/// The time-series recorder of a run, in the scenario's `[record] format`.
// One per run: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Series {
    Csv(CsvRecorder<AtomicFile>),
    Parquet(ParquetRecorder<AtomicFile>),
}

impl Series {
    fn observer(&mut self) -> &mut dyn Observer {
        match self {
            Series::Csv(r) => r,
            Series::Parquet(r) => r,
        }
    }

    fn finish(self) -> std::io::Result<AtomicFile> {
        match self {
            Series::Csv(r) => r.finish(),
            Series::Parquet(r) => r.finish(),
        }
    }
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
