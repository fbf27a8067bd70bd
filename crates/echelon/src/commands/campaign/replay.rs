//! `echelon campaign replay FILE RUN`: one run of a campaign flown again as `echelon run`
//! flies a scenario, with every output (scenario.toml, the time series, summary.json), and
//! checked against what the campaign's store holds for it.
//!
//! A campaign keeps metric rows, not time series: a run is a pure function of the campaign
//! file, its identity and the code, so the time series of any run (the worst, a diverged one)
//! is one replay away, and the replay shows it is the run the statistics came from.

use crate::commands::run::print_report;
use crate::common::console::outln;
use crate::common::execute::{execute_with, RunOptions};
use crate::common::exit::{CliError, CliResult, EXIT_DIVERGED, EXIT_NOT_REPRODUCED, EXIT_OK};
use crate::common::input::RecordArgs;
use crate::common::output_dir::ForceArg;
use crate::common::progress::Display;
use crate::common::threads::ThreadsArg;
use clap::Args;
use echelon_campaign::draws::fnv1a;
use echelon_campaign::metrics::{self, MetricRow};
use echelon_campaign::plan::Plan;
use echelon_campaign::runner::STORE_FILE;
use echelon_campaign::store::Store;
use echelon_scenario::scale::ScaleOverrides;
use std::path::{Path, PathBuf};

/// Arguments of `echelon campaign replay`.
#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// The campaign file (TOML).
    pub file: PathBuf,
    /// The run to fly (its index in the campaign, as in the store and the export).
    pub run: u64,
    /// The campaign's directory, whose store the replay is checked against; default
    /// out/campaigns/NAME.
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// Output directory; default DIR/runs/RUN.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Writing into a directory that holds other files.
    #[command(flatten)]
    pub force: ForceArg,
    /// What the time series holds.
    #[command(flatten)]
    pub record: RecordArgs,
    /// The worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The `campaign replay` subcommand.
pub fn run(args: &ReplayArgs) -> CliResult {
    let plan = super::load_plan(&args.file)?;
    let total = plan.run_count();
    if args.run >= total {
        return Err(CliError::Input(format!(
            "run {}: campaign {} has runs 0 to {}",
            args.run,
            plan.spec.name,
            total.saturating_sub(1)
        )));
    }
    let id = plan.run_id(args.run);
    let (scenario, values) = plan.scenario(id);
    let scenario = scenario.map_err(|reason| {
        CliError::Input(format!(
            "run {} of campaign {} has an invalid scenario (stored as invalid): {reason}",
            args.run, plan.spec.name
        ))
    })?;
    let scenario_hash = format!("{:016x}", fnv1a(&scenario.to_toml()));
    // The recording options change what is written, not the run.
    let mut recorded = scenario.into_inner();
    let scenario = ScaleOverrides {
        record_every: args.record.record_every,
        record_agents: (!args.record.record_agents.is_empty())
            .then(|| args.record.record_agents.clone()),
        timeseries: args.record.timeseries,
        ..ScaleOverrides::default()
    }
    .apply(&mut recorded)
    .and_then(|_| recorded.validated())
    .map_err(|e| CliError::Input(format!("`{}` {}", e.field, e.reason)))?;

    let dir = args
        .dir
        .clone()
        .unwrap_or_else(|| Path::new("out/campaigns").join(&plan.spec.name));
    let out_path = args
        .out
        .clone()
        .unwrap_or_else(|| dir.join("runs").join(args.run.to_string()));
    let out = args.force.open(&out_path, "campaign replay", args.quiet)?;
    let started = std::time::Instant::now();
    let options = RunOptions {
        progress: Display::for_stderr(args.quiet),
        explicit_formation: false,
    };
    let summary = args
        .threads
        .install(|| execute_with(&scenario, &out, &options, &mut []))??;
    let rows = metrics::rows(&summary, &plan.metric_keys);
    let check = compare_with_store(&dir, &plan, args.run, &scenario_hash, &rows)?;
    if !args.quiet {
        outln!(
            "campaign {} run {} (point {}, replicate {}, seed {}): {values}",
            plan.spec.name,
            id.run,
            id.point,
            id.replicate,
            plan.seed(id.run)
        );
        print_report(&summary, &scenario, started);
        outln!("outputs: {}", out_path.display());
    }
    match check {
        Check::Reproduced(n) => {
            if !args.quiet {
                outln!("reproduces the stored run: its {n} metric values are equal");
            }
        }
        Check::NotStored(why) => {
            if !args.quiet {
                outln!("not compared: {why}");
            }
        }
        Check::Differs(what) => {
            eprintln!(
                "the replay does not reproduce run {} of the store in {}: {what}",
                args.run,
                dir.display()
            );
            return Ok(EXIT_NOT_REPRODUCED);
        }
    }
    if summary.divergence.is_some() {
        return Ok(EXIT_DIVERGED);
    }
    Ok(EXIT_OK)
}

/// What the store says of a replay.
enum Check {
    /// The store holds the run, with these many metric values, every one equal.
    Reproduced(usize),
    /// Nothing to compare with, and why.
    NotStored(String),
    /// The store holds the run and something differs (what).
    Differs(String),
}

/// Compares a replay's scenario hash and metric rows with run `run` in `dir`'s store.
fn compare_with_store(
    dir: &Path,
    plan: &Plan,
    run: u64,
    scenario_hash: &str,
    rows: &[MetricRow],
) -> Result<Check, CliError> {
    let path = dir.join(STORE_FILE);
    if !path.is_file() {
        return Ok(Check::NotStored(format!(
            "{} holds no campaign store",
            dir.display()
        )));
    }
    let io = |e: echelon_campaign::store::StoreError| CliError::Io(e.to_string());
    let store = Store::open(&path).map_err(io)?;
    let stored = store.meta().map_err(io)?;
    let meta = plan.meta();
    if stored.spec_hash != meta.spec_hash || stored.code != meta.code {
        return Ok(Check::NotStored(format!(
            "the store in {} is of another campaign file, base scenario or code",
            dir.display()
        )));
    }
    let Some(record) = store.run(run).map_err(io)? else {
        return Ok(Check::NotStored(format!(
            "the store in {} does not hold run {run} yet",
            dir.display()
        )));
    };
    if record.scenario_hash != scenario_hash {
        return Ok(Check::Differs(format!(
            "scenario hash {scenario_hash}, stored {}",
            record.scenario_hash
        )));
    }
    let mut now = rows.to_vec();
    now.sort_by(|a, b| (a.agent, &a.metric).cmp(&(b.agent, &b.metric)));
    let then = store.run_metrics(run).map_err(io)?;
    if let Some(what) = first_difference(&then, &now) {
        return Ok(Check::Differs(what));
    }
    Ok(Check::Reproduced(now.len()))
}

/// The first difference between stored and replayed metric rows (both sorted by agent and
/// metric), values compared bit for bit.
fn first_difference(stored: &[MetricRow], replayed: &[MetricRow]) -> Option<String> {
    let name = |r: &MetricRow| {
        if r.agent == metrics::FLEET {
            format!("fleet {}", r.metric)
        } else {
            format!("UAV{} {}", r.agent, r.metric)
        }
    };
    let bits = |v: Option<f64>| v.map(f64::to_bits);
    for (a, b) in stored.iter().zip(replayed) {
        if (a.agent, &a.metric) != (b.agent, &b.metric) {
            return Some(format!(
                "stored {}, replayed {} in its place",
                name(a),
                name(b)
            ));
        }
        if bits(a.value) != bits(b.value) {
            return Some(format!(
                "{}: stored {:?}, replayed {:?}",
                name(a),
                a.value,
                b.value
            ));
        }
    }
    (stored.len() != replayed.len()).then(|| {
        format!(
            "{} metric values stored, {} replayed",
            stored.len(),
            replayed.len()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(agent: usize, metric: &str, value: Option<f64>) -> MetricRow {
        MetricRow {
            agent,
            metric: metric.into(),
            value,
        }
    }

    #[test]
    fn equal_rows_have_no_difference_and_any_change_is_named() {
        let a = vec![row(0, "bounds_held", Some(1.0)), row(1, "settle.x", None)];
        assert_eq!(first_difference(&a, &a), None);
        let mut b = a.clone();
        b[0].value = Some(1.0 + f64::EPSILON);
        assert!(first_difference(&a, &b)
            .unwrap()
            .starts_with("fleet bounds_held"));
        let mut c = a.clone();
        c[1].value = Some(0.0);
        assert!(first_difference(&a, &c)
            .unwrap()
            .starts_with("UAV1 settle.x"));
        assert!(first_difference(&a, &a[..1])
            .unwrap()
            .contains("2 metric values stored, 1"));
        // -0.0 and 0.0 are different bits, as a changed computation would give.
        let d = vec![row(0, "x", Some(0.0))];
        let e = vec![row(0, "x", Some(-0.0))];
        assert!(first_difference(&d, &e).is_some());
    }
}
