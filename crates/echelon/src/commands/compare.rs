//! `echelon compare`: runs several controllers on the identical scenario and tabulates them
//! side by side (compare.csv, compare.json, compare.md), keeping each run's own outputs in
//! `<out>/<controller>/` (scenario.toml, timeseries.csv, summary.json).
//!
//! The controllers are the named entries of [`echelon_scenario::comparison`]; `fixed_time_smc` is
//! the reconstructed \[48\]-type baseline (§17.2), attributed to no paper.

use crate::common::console::outln;
use crate::common::execute::{execute_observed, write_figures};
use crate::common::exit::{exit_for_runs, CliError, CliResult};
use crate::common::input::{load, PlantArg, RecordArgs, ScaleArgs, ScenarioArgs};
use crate::common::output_dir::{ForceArg, OutputDir};
use crate::common::threads::ThreadsArg;
use anyhow::Context;
use clap::builder::PossibleValuesParser;
use clap::Args;
use echelon_report::collect::{Collected, SeriesCollector};
use echelon_report::comparison::{comparison_figures, num, Overlay};
use echelon_scenario::comparison::{entries, scenario_variant};
use echelon_scenario::scenario::{Scenario, ValidatedScenario};
use echelon_sim::engine::Observer;
use echelon_sim::metrics::{AgentSummary, Summary};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `echelon compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The scenario file, presets and settings.
    #[command(flatten)]
    pub input: ScenarioArgs,
    /// Controllers to compare, comma-separated (default: all).
    #[arg(long, value_delimiter = ',', value_name = "NAMES", value_parser = PossibleValuesParser::new(entries()))]
    pub controllers: Vec<String>,
    /// Output directory: the comparison files, and one run directory per controller.
    #[arg(long, default_value = "out/compare")]
    pub out: PathBuf,
    /// Writing into a directory that holds other files.
    #[command(flatten)]
    pub force: ForceArg,
    /// What each run's timeseries.csv holds.
    #[command(flatten)]
    pub record: RecordArgs,
    /// Scale the scenario.
    #[command(flatten)]
    pub scale: ScaleArgs,
    /// The plant.
    #[command(flatten)]
    pub plant: PlantArg,
    /// The worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// One controller's run in compare.json.
#[derive(Debug, Serialize)]
struct ControllerRun<'a> {
    /// Entry name (`proposed`, `fixed_time_smc`, …).
    name: &'a str,
    /// What the controller is.
    description: &'a str,
    /// The run's directory, relative to the comparison directory.
    run_dir: &'a str,
    /// The run's full summary (as its summary.json).
    summary: &'a Summary,
}

/// compare.json.
#[derive(Debug, Serialize)]
struct CompareReport<'a> {
    echelon_version: &'a str,
    /// Scenario name (after presets).
    scenario: &'a str,
    /// Start of the `iae_*_after` window \[s\].
    iae_from: f64,
    /// How the runs relate.
    note: &'a str,
    controllers: Vec<ControllerRun<'a>>,
}

const NOTE: &str = "every controller runs the identical scenario (formation, reference, \
triggers, faults, disturbances; no randomness), with the scenario's guidance, command filters \
and robust-term gains; fixed_time_smc is the reconstructed [48]-type baseline of spec §17.2, \
not the paper's (unidentified) reference [48]";

/// The CSV columns after `controller` and `agent`, each read from a follower's summary.
type Column = (&'static str, fn(&AgentSummary) -> Option<f64>);

const COLUMNS: &[Column] = &[
    ("iae_x", |a| Some(a.tracking.iae_x)),
    ("iae_y", |a| Some(a.tracking.iae_y)),
    ("ise_x", |a| Some(a.tracking.ise_x)),
    ("ise_y", |a| Some(a.tracking.ise_y)),
    ("iae_from", |a| Some(a.tracking.iae_from)),
    ("iae_x_after", |a| Some(a.tracking.iae_x_after)),
    ("iae_y_after", |a| Some(a.tracking.iae_y_after)),
    ("max_ratio_x", |a| Some(a.bound.max_ratio_x)),
    ("max_ratio_y", |a| Some(a.bound.max_ratio_y)),
    ("violation_time", |a| Some(a.bound.violation_time)),
    ("settle_x", |a| a.settle.x),
    ("settle_y", |a| a.settle.y),
    ("settle_speed", |a| a.settle.speed),
    ("settle_heading", |a| a.settle.heading),
    ("heading_events", |a| Some(a.events.heading.count as f64)),
    ("heading_ratio", |a| Some(a.events.heading.ratio)),
    ("heading_mean_interval", |a| a.events.heading.mean),
    ("velocity_events", |a| Some(a.events.velocity.count as f64)),
    ("velocity_ratio", |a| Some(a.events.velocity.ratio)),
    ("velocity_mean_interval", |a| a.events.velocity.mean),
    ("trigger_ratio_mean", |a| Some(a.trigger_ratio_mean)),
    ("effort_thrust", |a| Some(a.effort.thrust)),
    ("effort_torque", |a| Some(a.effort.torque)),
    ("peak_thrust", |a| Some(a.effort.peak_thrust)),
    ("peak_torque", |a| Some(a.effort.peak_torque)),
];

/// compare.csv: one row per controller and follower; empty cells are "never" (settle times)
/// or "fewer than two events" (intervals).
fn csv(runs: &[(&str, Summary)]) -> String {
    let mut s = String::from("controller,agent,status");
    for (name, _) in COLUMNS {
        s.push(',');
        s.push_str(name);
    }
    s.push('\n');
    for (name, summary) in runs {
        for a in &summary.agents {
            let _ = write!(s, "{name},{},{}", a.id, summary.status);
            for (_, value) in COLUMNS {
                match value(a) {
                    Some(v) => {
                        let _ = write!(s, ",{v}");
                    }
                    None => s.push(','),
                }
            }
            s.push('\n');
        }
    }
    s
}

fn settle(v: Option<f64>) -> String {
    v.map_or_else(|| "never".into(), |t| format!("{t:.1}"))
}

fn percent(r: f64) -> String {
    format!("{:.1}", 100.0 * r)
}

/// Fleet totals of one run: (IAE x, IAE y, IAE after x + y, ISE x, ISE y, worst |e|/b,
/// time outside, τ events, T events, ∫T², ∫τ², peak |T|, peak |τ|).
fn fleet_row(name: &str, s: &Summary) -> String {
    let sum = |f: fn(&AgentSummary) -> f64| s.agents.iter().map(f).sum::<f64>();
    let max = |f: fn(&AgentSummary) -> f64| s.agents.iter().map(f).fold(0.0, f64::max);
    format!(
        "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        s.status,
        num(sum(|a| a.tracking.iae_x)),
        num(sum(|a| a.tracking.iae_y)),
        num(sum(|a| a.tracking.iae_x_after + a.tracking.iae_y_after)),
        num(sum(|a| a.tracking.ise_x)),
        num(sum(|a| a.tracking.ise_y)),
        num(max(|a| a.bound.max_ratio_x.max(a.bound.max_ratio_y))),
        num(sum(|a| a.bound.violation_time)),
        sum(|a| a.events.heading.count as f64),
        sum(|a| a.events.velocity.count as f64),
        percent(s.fleet_trigger_ratio_mean),
        num(sum(|a| a.effort.thrust)),
        num(sum(|a| a.effort.torque)),
        num(max(|a| a.effort.peak_thrust)),
        num(max(|a| a.effort.peak_torque)),
    )
}

/// compare.md: what ran, fleet totals, then every follower.
fn markdown(base: &Scenario, runs: &[(&str, Summary)], descriptions: &[&str]) -> String {
    let mut s = String::new();
    let t = &base.time;
    let _ = writeln!(s, "# Controller comparison: scenario `{}`\n", base.name);
    let _ = writeln!(
        s,
        "Horizon {} s, h = {} s, N = {} steps. IAE/ISE: rectangle rule over the N driving steps; \
         \"IAE after\" sums t ≥ {} s (`metrics.iae_from`). Every controller runs the identical \
         scenario (formation, reference, triggers, faults, disturbances; no randomness) with the \
         scenario's guidance, command filters and robust-term gains.\n",
        t.horizon,
        t.h,
        t.steps(),
        base.metrics.iae_from
    );
    for ((name, _), description) in runs.iter().zip(descriptions) {
        let _ = writeln!(s, "- `{name}`: {description}");
    }
    let _ = writeln!(
        s,
        "\n`fixed_time_smc` is the reconstructed [48]-type baseline of spec §17.2; the paper's \
         reference [48] is not identified and this law is attributed to no paper.\n"
    );
    let _ = writeln!(
        s,
        "## Fleet totals (sums over followers; maxima for |e|/b and peaks)\n"
    );
    let _ = writeln!(
        s,
        "| controller | status | IAE x [m·s] | IAE y [m·s] | IAE after x+y [m·s] | ISE x [m²·s] | ISE y [m²·s] | max \\|e\\|/b | outside [s] | τ events | T events | ratio mean [%] | ∫T² | ∫τ² | peak \\|T\\| | peak \\|τ\\| |"
    );
    let _ = writeln!(s, "|{}", "---|".repeat(16));
    for (name, summary) in runs {
        let _ = writeln!(s, "{}", fleet_row(name, summary));
    }
    let _ = writeln!(s, "\n## Per follower\n");
    let _ = writeln!(
        s,
        "| controller | UAV | IAE x | IAE y | IAE x after | IAE y after | ISE x | ISE y | max \\|e_x\\|/b | max \\|e_y\\|/b | outside [s] | settle x / y / u / ψ [s] | τ events (%) | T events (%) | ∫T² | ∫τ² | peak \\|T\\| | peak \\|τ\\| |"
    );
    let _ = writeln!(s, "|{}", "---|".repeat(18));
    for (name, summary) in runs {
        for a in &summary.agents {
            let tr = &a.tracking;
            let _ = writeln!(
                s,
                "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} / {} / {} | {} ({}) | {} ({}) | {} | {} | {} | {} |",
                a.id,
                num(tr.iae_x),
                num(tr.iae_y),
                num(tr.iae_x_after),
                num(tr.iae_y_after),
                num(tr.ise_x),
                num(tr.ise_y),
                num(a.bound.max_ratio_x),
                num(a.bound.max_ratio_y),
                num(a.bound.violation_time),
                settle(a.settle.x),
                settle(a.settle.y),
                settle(a.settle.speed),
                settle(a.settle.heading),
                a.events.heading.count,
                percent(a.events.heading.ratio),
                a.events.velocity.count,
                percent(a.events.velocity.ratio),
                num(a.effort.thrust),
                num(a.effort.torque),
                num(a.effort.peak_thrust),
                num(a.effort.peak_torque),
            );
        }
    }
    let _ = writeln!(
        s,
        "\nτ events: yaw-moment (\"heading\") channel; T events: thrust (\"velocity\") channel; \
         (%) = events / N. Settle: last exit from the tolerance band (docs/metrics.md). Each \
         controller's full outputs are in its own directory."
    );
    s
}

/// Resolves the controller names: all entries when none are given; duplicates are an error.
fn controller_list(requested: &[String]) -> Result<Vec<String>, CliError> {
    if requested.is_empty() {
        return Ok(entries().iter().map(|s| s.to_string()).collect());
    }
    let mut out: Vec<String> = Vec::new();
    for name in requested {
        let name = name.trim().to_string();
        if out.contains(&name) {
            return Err(CliError::Input(format!(
                "controller `{name}` is listed twice in --controllers"
            )));
        }
        out.push(name);
    }
    Ok(out)
}

/// Runs every scenario and writes the comparison files; returns the summaries.
fn compare(
    base: &Scenario,
    variants: &[(String, ValidatedScenario)],
    out: &OutputDir,
) -> anyhow::Result<Vec<Summary>> {
    let mut summaries = Vec::with_capacity(variants.len());
    let mut series = Vec::with_capacity(variants.len());
    for (name, scenario) in variants {
        let dir = out.join(name);
        // Figures need far fewer samples than the CSV: keep about 2000 per agent.
        let every = (scenario.time.steps() / 2000).max(1);
        let mut collector = SeriesCollector::new(every);
        let summary = {
            let mut extra: [&mut dyn Observer; 1] = [&mut collector];
            execute_observed(scenario, &dir, &mut extra)
                .with_context(|| format!("controller {name}"))?
        };
        summaries.push(summary);
        series.push(collector.into_data());
    }
    let runs: Vec<(&str, &Collected)> = variants
        .iter()
        .map(|(n, _)| n.as_str())
        .zip(&series)
        .collect();
    write_figures(
        &comparison_figures(&runs, &Overlay::controllers(&base.name)),
        &out.join("figures"),
    )?;
    let runs: Vec<(&str, Summary)> = variants
        .iter()
        .map(|(n, _)| n.as_str())
        .zip(summaries.iter().cloned())
        .collect();
    let descriptions: Vec<&str> = variants
        .iter()
        .map(|(_, s)| s.controller.description())
        .collect();
    out.write("compare.csv", csv(&runs).as_bytes())?;
    let report = CompareReport {
        echelon_version: env!("CARGO_PKG_VERSION"),
        scenario: &base.name,
        iae_from: base.metrics.iae_from,
        note: NOTE,
        controllers: runs
            .iter()
            .zip(&descriptions)
            .map(|((name, summary), description)| ControllerRun {
                name,
                description,
                run_dir: name,
                summary,
            })
            .collect(),
    };
    let json = serde_json::to_string_pretty(&report)? + "\n";
    out.write("compare.json", json.as_bytes())?;
    out.write(
        "compare.md",
        markdown(base, &runs, &descriptions).as_bytes(),
    )?;
    Ok(summaries)
}

/// The `compare` subcommand.
pub fn run(args: &CompareArgs) -> CliResult {
    let base = load(
        &args.input,
        &args.scale,
        args.plant.plant.as_deref(),
        &args.record,
        args.quiet,
    )?;
    let names = controller_list(&args.controllers)?;
    // Derive and validate every variant before running any.
    let mut variants = Vec::with_capacity(names.len());
    for name in names {
        let s = scenario_variant(&base, &name).map_err(|e| CliError::Input(e.to_string()))?;
        variants.push((name, s));
    }
    let out = args.force.open(&args.out, "compare", args.quiet)?;
    let summaries = args.threads.install(|| compare(&base, &variants, &out))??;
    if !args.quiet {
        outln!(
            "scenario {} · fleet totals (IAE/ISE in m·s, m²·s)",
            base.name
        );
        outln!(
            "{:<24} {:>10} {:>10} {:>10} {:>14} {:>10} {:>10} {:>9} {:>9} {:>8}",
            "controller",
            "status",
            "IAE x",
            "IAE y",
            "IAE after x+y",
            "ISE x",
            "ISE y",
            "τ events",
            "T events",
            "ratio %"
        );
        for ((name, _), s) in variants.iter().zip(&summaries) {
            let sum = |f: fn(&AgentSummary) -> f64| s.agents.iter().map(f).sum::<f64>();
            outln!(
                "{:<24} {:>10} {:>10} {:>10} {:>14} {:>10} {:>10} {:>9} {:>9} {:>8}",
                name,
                s.status,
                num(sum(|a| a.tracking.iae_x)),
                num(sum(|a| a.tracking.iae_y)),
                num(sum(|a| a.tracking.iae_x_after + a.tracking.iae_y_after)),
                num(sum(|a| a.tracking.ise_x)),
                num(sum(|a| a.tracking.ise_y)),
                sum(|a| a.events.heading.count as f64),
                sum(|a| a.events.velocity.count as f64),
                percent(s.fleet_trigger_ratio_mean),
            );
        }
        outln!(
            "(fixed_time_smc: reconstructed [48]-type baseline, §17.2) outputs: {}",
            args.out.display()
        );
    }
    Ok(exit_for_runs(
        variants.iter().map(|(n, _)| n.as_str()).zip(&summaries),
        "tables and outputs",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_list_defaults_to_every_entry_and_rejects_duplicates() {
        assert_eq!(controller_list(&[]).unwrap().len(), entries().len());
        let two = vec!["proposed".to_string(), " fixed_time_smc".to_string()];
        assert_eq!(
            controller_list(&two).unwrap(),
            vec!["proposed", "fixed_time_smc"]
        );
        let dup = vec!["proposed".to_string(), "proposed".to_string()];
        assert!(controller_list(&dup).is_err());
    }

    #[test]
    fn csv_has_one_row_per_controller_and_follower_with_every_column() {
        let base = Scenario {
            time: echelon_scenario::scenario::TimeParams {
                h: 0.01,
                horizon: 0.5,
            },
            ..Scenario::paper()
        };
        let dir = std::env::temp_dir().join(format!("echelon-compare-test-{}", std::process::id()));
        let variants: Vec<(String, ValidatedScenario)> = ["proposed", "fixed_time_smc"]
            .iter()
            .map(|n| (n.to_string(), scenario_variant(&base, n).unwrap()))
            .collect();
        let _ = std::fs::remove_dir_all(&dir);
        let (out, _) = OutputDir::prepare(&dir, "compare", false).unwrap();
        let summaries = compare(&base, &variants, &out).unwrap();
        let text = std::fs::read_to_string(dir.join("compare.csv")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let width = lines[0].split(',').count();
        assert_eq!(width, 3 + COLUMNS.len());
        let followers = summaries[0].agents.len();
        assert_eq!(lines.len(), 1 + 2 * followers);
        for line in &lines[1..] {
            assert_eq!(line.split(',').count(), width, "{line}");
        }
        assert!(lines[1].starts_with("proposed,1,"));
        assert!(lines[1 + followers].starts_with("fixed_time_smc,1,"));
        // The CSV cell equals the run's own summary.json value.
        let run: Summary = serde_json::from_str(
            &std::fs::read_to_string(dir.join("fixed_time_smc/summary.json")).unwrap(),
        )
        .unwrap();
        let iae: f64 = lines[1 + followers]
            .split(',')
            .nth(3)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(iae, run.agents[0].tracking.iae_x);
        assert_eq!(run.controller, "fixed_time_smc");
        let md = std::fs::read_to_string(dir.join("compare.md")).unwrap();
        assert!(md.contains("reconstructed [48]-type baseline"));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).unwrap())
                .unwrap();
        assert_eq!(json["controllers"].as_array().unwrap().len(), 2);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
