//! `echelon campaign`: sweeps and Monte Carlo studies of one base scenario (the campaign file
//! of `echelon_campaign::spec`), run into a crash-safe store, resumed where they stopped.

use crate::common::console::outln;
use crate::common::exit::{CliError, CliResult, EXIT_OK};
use crate::common::output::write_atomic;
use crate::common::output_dir::ForceArg;
use crate::common::progress::{Display, Phase};
use clap::{Args, Subcommand};
use echelon_campaign::plan::Plan;
use echelon_campaign::runner::{self, CampaignError, Options, STORE_FILE};
use echelon_campaign::store::Store;
use echelon_campaign::table;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

pub mod effects;
pub mod heatmap;
pub mod replay;
pub mod report;

/// The exit status of a campaign stopped by Ctrl-C (128 + SIGINT), after storing its runs in
/// flight.
pub const EXIT_INTERRUPTED: u8 = 130;

/// Arguments of `echelon campaign`.
#[derive(Args, Debug)]
pub struct CampaignArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: CampaignCommand,
}

/// The campaign subcommands.
#[derive(Subcommand, Debug)]
pub enum CampaignCommand {
    /// Run a campaign file's runs into its store; rerun the same command to resume.
    Run(RunArgs),
    /// The statistics of a campaign per design point, with figures and an HTML report.
    Report(report::ReportArgs),
    /// Write a campaign's results as one table (a row per run and agent) for pandas, polars
    /// or DuckDB.
    Export(ExportArgs),
    /// Fly one run of a campaign again with every output (its time series), checked against
    /// the stored run.
    Replay(replay::ReplayArgs),
}

/// The formats of `echelon campaign export`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// Apache Parquet (results.parquet).
    Parquet,
    /// Comma-separated text (results.csv).
    Csv,
}

/// Arguments of `echelon campaign export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// The campaign's directory (holding campaign.sqlite).
    pub dir: PathBuf,
    /// The file format.
    #[arg(long, value_enum, default_value = "parquet")]
    pub format: ExportFormat,
    /// Output directory; default DIR/export.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Writing into a directory that holds other files.
    #[command(flatten)]
    pub force: ForceArg,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Arguments of `echelon campaign run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The campaign file (TOML).
    pub file: PathBuf,
    /// The campaign's directory (its store, campaign.sqlite, and a copy of the file);
    /// default out/campaigns/NAME.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Runs in parallel (each run is stepped on one thread); default: every core.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Discard a store of another campaign (or of other code) in --out and start again.
    #[arg(long)]
    pub force_new: bool,
    /// Write into an --out that holds other files.
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The `campaign` subcommand.
pub fn run(args: &CampaignArgs) -> CliResult {
    match &args.command {
        CampaignCommand::Run(a) => run_campaign(a),
        CampaignCommand::Report(a) => report::run(a),
        CampaignCommand::Export(a) => export(a),
        CampaignCommand::Replay(a) => replay::run(a),
    }
}

/// Set by Ctrl-C: the runs in flight finish and are stored, no new one starts.
fn stop_flag() -> &'static AtomicBool {
    static STOP: OnceLock<&'static AtomicBool> = OnceLock::new();
    STOP.get_or_init(|| {
        let flag: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
        // Without a handler Ctrl-C kills the process, which the store survives too.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
        flag
    })
}

/// Reads and plans a campaign file (an unreadable file is an I/O error, a bad one an input
/// error naming its place).
pub(crate) fn load_plan(file: &Path) -> Result<Plan, CliError> {
    Plan::load(file).map_err(|e| {
        if e.message.starts_with("cannot read") {
            CliError::Io(e.to_string())
        } else {
            CliError::Input(e.to_string())
        }
    })
}

fn run_campaign(args: &RunArgs) -> CliResult {
    let plan = load_plan(&args.file)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out/campaigns").join(&plan.spec.name));
    if !args.force && !dir.join(STORE_FILE).exists() {
        if let Some(name) = runner::foreign_file(&dir)
            .map_err(|e| CliError::Io(format!("cannot read {}: {e}", dir.display())))?
        {
            return Err(CliError::Input(format!(
                "{} holds files of something else ({name}, …) and no campaign store; choose \
                 an empty or new --out, or pass --force to write beside them",
                dir.display()
            )));
        }
    }
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if jobs == 0 {
        return Err(CliError::Input("--jobs must be at least 1".into()));
    }
    let display = Display::for_stderr(args.quiet);
    let total = plan.run_count();
    let mut phase = Phase::begin(
        &display,
        format!("campaign {}", plan.spec.name),
        Some(total),
    );
    let started = std::time::Instant::now();
    let mut first_stored = None;
    let mut report = |p: runner::Progress| {
        let base = *first_stored.get_or_insert(p.stored);
        phase.update(p.stored, || {
            let secs = started.elapsed().as_secs_f64();
            let rate = if secs > 0.0 {
                (p.stored - base) as f64 / secs
            } else {
                0.0
            };
            format!(
                "{rate:.1} runs/s, {} diverged, {} invalid",
                p.diverged, p.invalid
            )
        });
    };
    let outcome = runner::run(
        &plan,
        &dir,
        Options {
            jobs,
            force_new: args.force_new,
            stop: stop_flag(),
            progress: &mut report,
        },
    )
    .map_err(|e| match e {
        CampaignError::Changed(m) => CliError::Input(m),
        other => CliError::Io(other.to_string()),
    })?;
    drop(phase);
    let copy = dir.join("campaign.toml");
    let text = std::fs::read(&args.file)
        .map_err(|e| CliError::Io(format!("cannot read {}: {e}", args.file.display())))?;
    write_atomic(&copy, &text)
        .map_err(|e| CliError::Io(format!("cannot write {}: {e}", copy.display())))?;
    let p = outcome.progress;
    if !args.quiet {
        outln!(
            "campaign {}: {} of {} runs stored ({} were already), {} diverged and {} invalid in this session, {:.1} s",
            plan.spec.name,
            p.stored,
            p.total,
            outcome.resumed_from,
            p.diverged,
            p.invalid,
            started.elapsed().as_secs_f64()
        );
        outln!("store: {}", dir.join(STORE_FILE).display());
    }
    if outcome.interrupted {
        eprintln!(
            "campaign stopped with {} of {} runs stored; run the same command again to resume",
            p.stored, p.total
        );
        return Ok(EXIT_INTERRUPTED);
    }
    Ok(EXIT_OK)
}

/// Opens the store of the campaign in `dir`.
pub(crate) fn open_store(dir: &Path) -> Result<Store, CliError> {
    let path = dir.join(STORE_FILE);
    if !path.is_file() {
        return Err(CliError::Io(format!(
            "{} holds no campaign store ({STORE_FILE}); run `echelon campaign run FILE --out {}` first",
            dir.display(),
            dir.display()
        )));
    }
    Store::open(&path).map_err(|e| CliError::Io(e.to_string()))
}

fn export(args: &ExportArgs) -> CliResult {
    let store = open_store(&args.dir)?;
    let results = table::results(&store).map_err(|e| CliError::Io(e.to_string()))?;
    let dir = args.out.clone().unwrap_or_else(|| args.dir.join("export"));
    let out = args.force.open(&dir, "campaign export", args.quiet)?;
    let name = match args.format {
        ExportFormat::Csv => {
            out.write("results.csv", results.to_csv().as_bytes())?;
            "results.csv"
        }
        ExportFormat::Parquet => {
            let (file, listing) = out.create("results.parquet")?;
            let file = echelon_columnar::write_table(&results, file).map_err(|e| {
                CliError::Io(format!("cannot write {}: {e}", listing.path().display()))
            })?;
            out.commit(file, listing)?;
            "results.parquet"
        }
    };
    if !args.quiet {
        outln!(
            "{} rows ({} columns): {}",
            results.rows(),
            results.columns.len(),
            dir.join(name).display()
        );
    }
    Ok(EXIT_OK)
}
