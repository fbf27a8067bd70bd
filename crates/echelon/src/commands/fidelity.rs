//! `echelon fidelity`: the fidelity gap. Flies one scenario (the embedded paper scenario by
//! default) on both plants, the point mass of §4.1 and the 6-DOF fixed-wing aircraft behind
//! its autopilot, with the identical controller, triggers, faults and disturbances, and puts
//! the same metrics side by side (fidelity.md, fidelity.csv, fidelity.json), with overlaid
//! figures in `figures/` and each plant's own run in `<out>/point_mass/` and
//! `<out>/fixed_wing/` (scenario.toml, timeseries.csv, summary.json, as `echelon run` writes).
//!
//! Exit status as `compare`: 0, 1 (I/O), 2 (bad scenario or command line), 3 (a plant's run
//! diverged; everything up to the divergence is written).

use crate::common::console::FLEET_REPORT_ABOVE;
use crate::common::console::{out, outln};
use crate::common::execute::{execute_observed, write_figures};
use crate::common::exit::{exit_for_runs, CliError, CliResult};
use crate::common::input::{load, RecordArgs, ScaleArgs, ScenarioArgs};
use crate::common::output_dir::{ForceArg, OutputDir};
use crate::common::threads::ThreadsArg;
use anyhow::Context;
use clap::Args;
use echelon_report::collect::{Collected, SeriesCollector};
use echelon_report::comparison::{comparison_figures, event_counts, num, trajectories, Overlay};
use echelon_report::fidelity::{
    self, fleet_aggregation, fleet_rows, follower_ids, follower_rows, markdown_table,
    speed_and_yaw_rate, EnvelopeLimits, FlownRange, FlownRangeObserver, MetricRow, PlantRun,
    PLANTS,
};
use echelon_scenario::scale::ScaleOverrides;
use echelon_scenario::scenario::{Scenario, ValidatedScenario};
use echelon_sim::engine::Observer;
use echelon_sim::metrics::{DivergenceSummary, Summary};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `echelon fidelity`. A scenario file's `[plant]` options (if `fixed_wing`)
/// are kept for the fixed-wing run.
#[derive(Args, Debug)]
pub struct FidelityArgs {
    /// The scenario file, presets and settings.
    #[command(flatten)]
    pub input: ScenarioArgs,
    /// Output directory: the fidelity files, figures/, and one run directory per plant.
    #[arg(long, default_value = "out/fidelity")]
    pub out: PathBuf,
    /// Writing into a directory that holds other files.
    #[command(flatten)]
    pub force: ForceArg,
    /// What each run's timeseries.csv holds.
    #[command(flatten)]
    pub record: RecordArgs,
    /// Scale the scenario (both plants are flown, so there is no --plant).
    #[command(flatten)]
    pub scale: ScaleArgs,
    /// The worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// One plant's run in fidelity.json.
#[derive(Debug, Serialize)]
struct PlantEntry<'a> {
    /// `point_mass` or `fixed_wing` (as `--plant`).
    name: &'a str,
    /// Label in the tables and figures.
    label: &'a str,
    /// What the plant is.
    description: &'a str,
    /// The run's directory, relative to the fidelity directory.
    run_dir: &'a str,
    /// `completed` or `diverged`.
    status: &'a str,
    /// Where and why the run stopped early (null when completed).
    divergence: Option<&'a DivergenceSummary>,
    /// Each follower's speed range and largest |yaw rate| (every step).
    envelopes: &'a [FlownRange],
    /// The run's full summary (as its summary.json).
    summary: &'a Summary,
}

/// A fleet row with how it aggregates the followers.
#[derive(Debug, Serialize)]
struct FleetMetric {
    #[serde(flatten)]
    row: MetricRow,
    /// `sum`, `max`, `min`, `mean` or `latest` over the followers.
    aggregation: &'static str,
}

/// One follower's metrics in fidelity.json.
#[derive(Debug, Serialize)]
struct FollowerEntry {
    id: usize,
    metrics: Vec<MetricRow>,
}

/// fidelity.json.
#[derive(Debug, Serialize)]
struct FidelityReport<'a> {
    echelon_version: &'a str,
    /// Scenario name (after presets).
    scenario: &'a str,
    /// Horizon \[s\], step \[s\] and steps N of the scenario.
    horizon: f64,
    h: f64,
    steps: u64,
    /// How the runs relate.
    note: &'a str,
    /// The aircraft's limits drawn in the envelope figure.
    aircraft_speed_range: Option<(f64, f64)>,
    aircraft_turn_rate_limit: Option<f64>,
    plants: Vec<PlantEntry<'a>>,
    fleet: Vec<FleetMetric>,
    followers: Vec<FollowerEntry>,
}

const NOTE: &str = "both plants fly the identical scenario (formation, reference, controller, \
triggers, faults, disturbances; no randomness); point_mass is the planar model of §4.1, \
fixed_wing the 6-DOF aircraft of `[plant] airframe` (the Aerosonde by default) behind its autopilot, driven by the same applied T and τ through \
its reference model (docs/architecture.md, \"6-DOF plant\"); difference = fixed_wing − \
point_mass, ratio = fixed_wing / point_mass (null when undefined)";

/// What one plant's run produced.
struct PlantOutcome {
    summary: Summary,
    envelopes: Vec<FlownRange>,
    series: Collected,
}

/// The aircraft's speed range and turn-rate limit at its lowest speed.
fn aircraft_limits(fw: &Scenario) -> EnvelopeLimits {
    match fw.plant.flight_envelope().ok().flatten() {
        Some(e) => EnvelopeLimits {
            speed: e.speed_min.zip(e.speed_max),
            yaw_rate: e.speed_min.map(|lo| e.yaw_rate_limit(lo)),
        },
        None => EnvelopeLimits::default(),
    }
}

/// The base scenario on each plant of [`PLANTS`], validated.
fn variants(base: &Scenario) -> Result<Vec<ValidatedScenario>, CliError> {
    PLANTS
        .iter()
        .map(|(name, _)| {
            let fail = |e: echelon_scenario::ConfigError| {
                CliError::Input(format!("scenario on the plant {name}: {e}"))
            };
            // As `--plant NAME` would: the same change and the same name.
            let mut s = base.clone();
            let changed = ScaleOverrides {
                plant: Some(name.to_string()),
                ..ScaleOverrides::default()
            }
            .apply(&mut s)
            .map_err(fail)?;
            for c in changed {
                s.name = format!("{}+{c}", s.name);
            }
            s.validated().map_err(fail)
        })
        .collect()
}

/// Runs `scenario` into `dir` with the figures' collector and the envelope observer.
fn fly(scenario: &ValidatedScenario, dir: &OutputDir) -> anyhow::Result<PlantOutcome> {
    // Figures need far fewer samples than the CSV: keep about 2000 per agent (as compare).
    let every = (scenario.time.steps() / 2000).max(1);
    let mut collector = SeriesCollector::new(every);
    let mut envelope = FlownRangeObserver::new();
    let summary = {
        let mut extra: [&mut dyn Observer; 2] = [&mut collector, &mut envelope];
        execute_observed(scenario, dir, &mut extra)?
    };
    Ok(PlantOutcome {
        summary,
        envelopes: envelope.into_envelopes(),
        series: collector.into_data(),
    })
}

/// The status line of one plant's run.
fn status_line(label: &str, s: &Summary) -> String {
    match &s.divergence {
        None => format!(
            "{label}: {} after {} of {} steps",
            s.status, s.steps_completed, s.steps
        ),
        Some(d) => format!(
            "{label}: diverged at t = {} s after {} of {} steps (agent {}, signal `{}`: {}); \
             every number below is what was recorded up to the stop",
            d.t, s.steps_completed, s.steps, d.agent, d.signal, d.reason
        ),
    }
}

/// fidelity.md.
fn markdown(
    base: &Scenario,
    presets: &[String],
    runs: &[PlantRun<'_>; 2],
    descriptions: &[String],
    limits: &EnvelopeLimits,
    figures: &[String],
) -> String {
    let mut s = String::new();
    let t = &base.time;
    let _ = writeln!(
        s,
        "# Fidelity gap: scenario `{}` on the point mass and the fixed wing\n",
        base.name
    );
    let _ = writeln!(
        s,
        "Horizon {} s, h = {} s, N = {} steps; presets: {}. Both plants fly the identical \
         scenario (formation, reference, controller `{}`, triggers, faults, disturbances; no \
         randomness). `fixed wing − point mass` and `fixed wing / point mass` compare them; – \
         where undefined.\n",
        t.horizon,
        t.h,
        t.steps(),
        if presets.is_empty() {
            "none".to_string()
        } else {
            presets
                .iter()
                .map(|p| format!("`{p}`"))
                .collect::<Vec<_>>()
                .join(" + ")
        },
        runs[0].summary.controller,
    );
    for (((name, label), run), description) in PLANTS.iter().zip(runs).zip(descriptions) {
        let _ = writeln!(
            s,
            "- **{}** — {description}; outputs in `{name}/`.",
            status_line(label, run.summary),
        );
    }
    if let (Some((lo, hi)), Some(r)) = (limits.speed, limits.yaw_rate) {
        let _ = writeln!(
            s,
            "\nThe aircraft's envelope: speeds in [{lo}, {hi}] m/s, yaw rate at most \
             g·tan(bank limit)/V = {} rad/s at {lo} m/s; the point mass has neither limit.",
            num(r)
        );
    }
    let _ = writeln!(
        s,
        "\n## Fleet totals\n\nSums over the followers for events, effort, IAE and time outside; \
         maxima for |e|/b, tail errors, peaks, highest speed and |r|; the minimum for the \
         lowest speed; the latest follower for settle times (never if any follower never \
         settles); means for the trigger ratios.\n"
    );
    s.push_str(&markdown_table(&fleet_rows(&runs[0], &runs[1])));
    let ids = follower_ids(runs[0].summary, runs[1].summary);
    if ids.len() > FLEET_REPORT_ABOVE {
        let _ = writeln!(
            s,
            "\n{} followers: per-follower tables are in fidelity.csv and fidelity.json only.",
            ids.len()
        );
    } else {
        for id in ids {
            let _ = writeln!(s, "\n## UAV{id}\n");
            s.push_str(&markdown_table(&follower_rows(&runs[0], &runs[1], id)));
        }
    }
    let _ = writeln!(s, "\n## Figures\n");
    for f in figures {
        let _ = writeln!(s, "- `figures/{f}.png` (and `.svg`)");
    }
    if follower_ids(runs[0].summary, runs[1].summary).len() > FLEET_REPORT_ABOVE {
        let _ = writeln!(
            s,
            "\nThe per-follower figures (e_x, e_y, speed and yaw rate) are drawn only for \
             formations of at most {FLEET_REPORT_ABOVE} followers."
        );
    }
    let _ = writeln!(
        s,
        "\nτ events: yaw-moment (\"heading\") channel; T events: thrust (\"velocity\") \
         channel; ratio = events / N. Settle: last exit from the tolerance band; tail: the last \
         `metrics.tail_window` seconds (docs/metrics.md). On the fixed wing T and τ are the \
         inputs of the aircraft's reference model, u is its ground speed and r its planar yaw rate \
         −ψ̇_e. Each plant's full outputs are in its own directory."
    );
    s
}

/// What [`fidelity()`] returns for printing: each plant's summary and envelopes.
type PlantResult = (Summary, Vec<FlownRange>);

/// Runs both plants and writes every file; returns each plant's summary and envelopes.
fn fidelity(
    base: &Scenario,
    presets: &[String],
    variants: &[ValidatedScenario],
    out: &OutputDir,
) -> anyhow::Result<Vec<PlantResult>> {
    let mut outcomes = Vec::with_capacity(variants.len());
    for ((name, _), scenario) in PLANTS.iter().zip(variants) {
        outcomes.push(fly(scenario, &out.join(name)).with_context(|| format!("plant {name}"))?);
    }
    let [pm, fw] = outcomes.as_slice() else {
        anyhow::bail!("expected one run per plant");
    };
    let limits = variants
        .get(1)
        .map(|v| aircraft_limits(v))
        .unwrap_or_default();
    let descriptions: Vec<String> = variants.iter().map(|v| v.plant.description()).collect();
    // Figures: the comparison overlays and the envelope; per-follower panels only for small
    // formations (one panel per follower would make a swarm's figure thousands of pixels tall).
    let labelled: Vec<(&str, &Collected)> = PLANTS
        .iter()
        .map(|(_, label)| *label)
        .zip([&pm.series, &fw.series])
        .collect();
    let overlay = Overlay::plants(&base.name);
    let figs = if pm.summary.agents.len() > FLEET_REPORT_ABOVE {
        vec![
            trajectories(&labelled, &overlay),
            event_counts(&labelled, &overlay),
        ]
    } else {
        let mut f = comparison_figures(&labelled, &overlay);
        f.push(speed_and_yaw_rate(&labelled, &limits, &overlay));
        f
    };
    write_figures(&figs, &out.join("figures"))?;
    let figure_names: Vec<String> = figs.iter().map(|f| f.name.clone()).collect();
    let runs = [
        PlantRun {
            summary: &pm.summary,
            envelopes: &pm.envelopes,
        },
        PlantRun {
            summary: &fw.summary,
            envelopes: &fw.envelopes,
        },
    ];
    out.write("fidelity.csv", fidelity::csv(&runs[0], &runs[1]).as_bytes())?;
    let report = FidelityReport {
        echelon_version: env!("CARGO_PKG_VERSION"),
        scenario: &base.name,
        horizon: base.time.horizon,
        h: base.time.h,
        steps: base.time.steps(),
        note: NOTE,
        aircraft_speed_range: limits.speed,
        aircraft_turn_rate_limit: limits.yaw_rate,
        plants: PLANTS
            .iter()
            .zip([pm, fw])
            .zip(&descriptions)
            .map(|(((name, label), o), description)| PlantEntry {
                name,
                label,
                description,
                run_dir: name,
                status: &o.summary.status,
                divergence: o.summary.divergence.as_ref(),
                envelopes: &o.envelopes,
                summary: &o.summary,
            })
            .collect(),
        fleet: fleet_rows(&runs[0], &runs[1])
            .into_iter()
            .zip(fleet_aggregation())
            .map(|(row, aggregation)| FleetMetric { row, aggregation })
            .collect(),
        followers: follower_ids(&pm.summary, &fw.summary)
            .into_iter()
            .map(|id| FollowerEntry {
                id,
                metrics: follower_rows(&runs[0], &runs[1], id),
            })
            .collect(),
    };
    let json = serde_json::to_string_pretty(&report)? + "\n";
    out.write("fidelity.json", json.as_bytes())?;
    out.write(
        "fidelity.md",
        markdown(base, presets, &runs, &descriptions, &limits, &figure_names).as_bytes(),
    )?;
    Ok(outcomes
        .into_iter()
        .map(|o| (o.summary, o.envelopes))
        .collect())
}

/// The fleet table printed after the run.
fn printed(base: &Scenario, results: &[PlantResult]) -> String {
    let mut s = String::new();
    let [(pm, pm_env), (fw, fw_env)] = results else {
        return s;
    };
    let runs = [
        PlantRun {
            summary: pm,
            envelopes: pm_env,
        },
        PlantRun {
            summary: fw,
            envelopes: fw_env,
        },
    ];
    let _ = writeln!(
        s,
        "scenario {} · controller {} · point mass against fixed wing (fleet totals)",
        base.name, pm.controller
    );
    for ((_, label), summary) in PLANTS.iter().zip([pm, fw]) {
        let _ = writeln!(s, "  {}", status_line(label, summary));
    }
    let _ = writeln!(
        s,
        "{:<34} {:>12} {:>12} {:>12} {:>10}",
        "metric", "point mass", "fixed wing", "fw − pm", "fw / pm"
    );
    let value = |v: Option<f64>, metric: &str| match v {
        Some(x) => num(x),
        None if metric.starts_with("settle") => "never".into(),
        None => "–".into(),
    };
    for r in &fleet_rows(&runs[0], &runs[1]) {
        let label = if r.unit.is_empty() {
            r.label.to_string()
        } else {
            format!("{} [{}]", r.label, r.unit)
        };
        let _ = writeln!(
            s,
            "{:<34} {:>12} {:>12} {:>12} {:>10}",
            label,
            value(r.point_mass, r.metric),
            value(r.fixed_wing, r.metric),
            r.difference.map(num).unwrap_or_else(|| "–".into()),
            r.ratio
                .map(|x| format!("{}×", num(x)))
                .unwrap_or_else(|| "–".into()),
        );
    }
    s
}

/// The `fidelity` subcommand.
pub fn run(args: &FidelityArgs) -> CliResult {
    // The scenario as given (its plant options kept for the fixed-wing run), then both
    // plants' scenarios derived and validated before either runs.
    let base = load(&args.input, &args.scale, None, &args.record, args.quiet)?;
    let variants = variants(&base)?;
    let presets: Vec<String> = args.input.presets.iter().map(|p| p.to_string()).collect();
    let out = args.force.open(&args.out, "fidelity", args.quiet)?;
    let results = args
        .threads
        .install(|| fidelity(&base, &presets, &variants, &out))??;
    if !args.quiet {
        out!("{}", printed(&base, &results));
        outln!(
            "(per follower in fidelity.md) outputs: {}",
            args.out.display()
        );
    }
    Ok(exit_for_runs(
        PLANTS
            .iter()
            .map(|(name, _)| *name)
            .zip(results.iter().map(|(s, _)| s)),
        "tables and outputs",
    ))
}
