//! `echelon reproduce`: runs the paper's scenario in the configurations that matter and writes
//! the figures (Figs. 3, 5–15), Table 2 beside the paper's, and a claim-by-claim report
//! (Markdown and self-contained HTML) into one directory.
//!
//! Every configuration flies the embedded scenario's calibrated triggers (preset
//! `calibrated_triggers`) but `uncalibrated`, which shows what the spec's §11.4 starting values
//! give (preset `spec_triggers`). `--plant fixed_wing` flies
//! every configuration on the 6-DOF aircraft instead of the point mass; the layout is the same
//! and the report says which plant. A configuration that diverges keeps what was recorded up
//! to the stop, the report says where and why, and the exit status is 3 (as `compare`).

use crate::common::console::outln;
use crate::common::execute::execute_observed;
use crate::common::exit::{exit_for_runs, CliError, CliResult};
use crate::common::input::plant_parser;
use crate::common::output_dir::{ForceArg, OutputDir};
use clap::Args;
use echelon_report::claims::{self, Claim, ClaimInputs, FollowerSeriesMetrics, RunContext};
use echelon_report::collect::SeriesCollector;
use echelon_report::figures;
use echelon_report::plot;
use echelon_report::report::{self, CalibrationNote, ConfigReport, FigureRef, ReportInput};
use echelon_report::table2;
use echelon_scenario::load::ScenarioRequest;
use echelon_scenario::plant::PlantSpec;
use echelon_scenario::presets::{calibrated_triggers, Preset};
use echelon_scenario::scale::ScaleOverrides;
use echelon_scenario::scenario::ValidatedScenario;
use echelon_sim::metrics::Summary;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `echelon reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Output directory (figures, table2.*, report.*, and runs/NAME/ per configuration).
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Writing into a directory that holds other files.
    #[command(flatten)]
    pub force: ForceArg,
    /// Write every K-th step to each run's timeseries.csv (figures always use every step).
    #[arg(long, default_value_t = 10, value_name = "K")]
    pub record_every: u64,
    /// Run only the primary configuration (for a quick look; the report says so).
    #[arg(long)]
    pub primary_only: bool,
    /// What every configuration flies: `point_mass` (§4.1, the paper's model) or `fixed_wing`
    /// (the 6-DOF Aerosonde behind its autopilot; docs/architecture.md, "6-DOF plant").
    #[arg(long, value_name = "NAME", default_value = PLANT_POINT_MASS, value_parser = plant_parser())]
    pub plant: String,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The default plant of `--plant`.
const PLANT_POINT_MASS: &str = "point_mass";

/// What the plant `name` is (with its default options: the embedded scenario flies the
/// built-in Aerosonde), for the report and the figure notes.
pub fn plant_description(name: &str) -> String {
    PlantSpec::default()
        .named(name)
        .map(|p| p.description())
        .unwrap_or_else(|_| format!("the plant `{name}`"))
}

/// Which figures a configuration gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Figures {
    /// All of Figs. 3, 5–15.
    All,
    /// Figs. 3, 5 and 6 (formation and errors).
    Formation,
    /// None (table rows only).
    None,
}

/// One configuration of the reproduction.
struct Config {
    name: &'static str,
    description: &'static str,
    presets: &'static [Preset],
    /// Switch off the RBF networks and adaptive estimates (ablation).
    no_adaptation: bool,
    figures: Figures,
    /// Figures of this configuration shown in the report (file stems).
    in_report: &'static [&'static str],
}

const CONFIGS: &[Config] = &[
    Config {
        name: "paper",
        description: "paper-faithful default: printed laws, gain map A, Table 1 default reading, calibrated triggers",
        presets: &[Preset::PaperFaithful, Preset::CalibratedTriggers],
        no_adaptation: false,
        figures: Figures::All,
        in_report: &figures::PAPER_FIGURES,
    },
    Config {
        name: "robust",
        description: "robust out-of-bound guidance (A7) and gain map B (A8), calibrated triggers",
        presets: &[Preset::PaperFaithful, Preset::Robust, Preset::CalibratedTriggers],
        no_adaptation: false,
        figures: Figures::All,
        in_report: &["fig05_x_error", "fig06_y_error"],
    },
    Config {
        name: "recover",
        description: "recover guidance (robust plus a pull proportional to the distance beyond b/√2) and gain map B, calibrated triggers",
        presets: &[Preset::PaperFaithful, Preset::Recover, Preset::CalibratedTriggers],
        no_adaptation: false,
        figures: Figures::Formation,
        in_report: &["fig06_y_error"],
    },
    Config {
        name: "fault_late",
        description: "paper-faithful with the actuator faults starting at t_f = 30 s",
        presets: &[Preset::PaperFaithful, Preset::CalibratedTriggers, Preset::FaultLate],
        no_adaptation: false,
        figures: Figures::All,
        in_report: &["fig09_velocity_estimate", "fig10_yaw_estimate", "fig11_thrust", "fig12_torque"],
    },
    Config {
        name: "table1_default",
        description: "Table 1, minimal sign restoration (the same run as `paper`)",
        presets: &[Preset::PaperFaithful, Preset::CalibratedTriggers, Preset::Table1Default],
        no_adaptation: false,
        figures: Figures::None,
        in_report: &[],
    },
    Config {
        name: "table1_printed_positions",
        description: "Table 1 positions as printed (UAV2 starts outside b(0))",
        presets: &[Preset::PaperFaithful, Preset::CalibratedTriggers, Preset::Table1PrintedPositions],
        no_adaptation: false,
        figures: Figures::Formation,
        in_report: &["fig03_trajectories"],
    },
    Config {
        name: "table1_diamond",
        description: "Table 1 read as a symmetric diamond",
        presets: &[Preset::PaperFaithful, Preset::CalibratedTriggers, Preset::Table1Diamond],
        no_adaptation: false,
        figures: Figures::Formation,
        in_report: &[],
    },
    Config {
        name: "table1_uav2_furthest",
        description: "Table 1 read with UAV2 furthest from its slot",
        presets: &[Preset::PaperFaithful, Preset::CalibratedTriggers, Preset::Table1Uav2Furthest],
        no_adaptation: false,
        figures: Figures::Formation,
        in_report: &[],
    },
    Config {
        name: "no_adaptation",
        description: "ablation: paper-faithful without RBF networks and adaptive estimates",
        presets: &[Preset::PaperFaithful, Preset::CalibratedTriggers],
        no_adaptation: true,
        figures: Figures::None,
        in_report: &[],
    },
    Config {
        name: "uncalibrated",
        description: "paper-faithful with the spec's §11.4 starting trigger values (not calibrated)",
        presets: &[Preset::PaperFaithful, Preset::SpecTriggers],
        no_adaptation: false,
        figures: Figures::Formation,
        in_report: &["fig06_y_error"],
    },
];

/// What one configuration produced.
struct Outcome {
    name: String,
    context: RunContext,
    trapped: Vec<usize>,
    description: String,
    presets: Vec<String>,
    summary: Summary,
    claims: Vec<Claim>,
    metrics: Vec<FollowerSeriesMetrics>,
    figures: Vec<FigureRef>,
}

/// claims.json: every configuration's claims, the series metrics and context they were
/// decided from (with runs/NAME/summary.json, everything `claims::evaluate` read).
#[derive(Serialize)]
struct ClaimsFile<'a> {
    configuration: &'a str,
    claims: &'a [Claim],
    series_metrics: &'a [FollowerSeriesMetrics],
    context: &'a RunContext,
}

/// The scenario of configuration `c` flown on the plant `plant`, every `record_every`-th step
/// recorded, validated.
fn scenario_of(c: &Config, plant: &str, record_every: u64) -> Result<ValidatedScenario, CliError> {
    let request = ScenarioRequest {
        overrides: ScaleOverrides {
            plant: Some(plant.to_string()),
            record_every: Some(record_every),
            ..ScaleOverrides::default()
        },
        ..ScenarioRequest::paper().with_presets(c.presets.iter().copied())
    };
    let draft = request.draft()?.map(|s| {
        if c.no_adaptation {
            if let Some(p) = s.controller.params_mut::<echelon_control::ProposedParams>() {
                p.use_network = Some(false);
                p.use_estimates = Some(false);
            }
            s.name = format!("{}+no_adaptation", s.name);
        }
    });
    Ok(draft.validate()?)
}

fn run_config(
    c: &Config,
    scenario: &ValidatedScenario,
    root: &OutputDir,
    primary: bool,
) -> anyhow::Result<Outcome> {
    let plant = scenario.plant.name();
    let run_dir = root.join("runs").join(c.name);
    let mut collector = SeriesCollector::new(1);
    let summary = execute_observed(scenario, &run_dir, &mut [&mut collector])?;
    let data = collector.into_data();
    let metrics = claims::series_metrics(&data);
    let inputs = ClaimInputs::of_run(scenario, &summary, &metrics);
    let trap = inputs.context.trap_mode;
    let claims = claims::evaluate(&inputs);
    let trapped = claims::trapped(&inputs);
    let context = inputs.context;
    let options = figures::FigureOptions {
        config: format!(
            "{} ({}), plant {plant}",
            c.name,
            c.presets
                .iter()
                .map(|p| p.name())
                .collect::<Vec<_>>()
                .join(" + ")
        ),
        trap,
        fault_onset: Some(scenario.fault.thrust.onset.min(scenario.fault.torque.onset)),
        paper_counts: table2::paper_implied_counts(scenario.time.horizon),
    };
    let all = figures::paper_figures(&data, &options);
    let chosen: Vec<_> = match c.figures {
        Figures::All => all,
        Figures::Formation => all
            .into_iter()
            .filter(|f| {
                ["fig03_trajectories", "fig05_x_error", "fig06_y_error"].contains(&f.name.as_str())
            })
            .collect(),
        Figures::None => Vec::new(),
    };
    let fig_dir = if primary { root } else { &run_dir };
    let prefix = if primary {
        String::new()
    } else {
        format!("runs/{}/", c.name)
    };
    let mut refs = Vec::new();
    for f in &chosen {
        let r = plot::render(f)?;
        fig_dir.write(&format!("{}.png", r.name), &r.png)?;
        fig_dir.write(&format!("{}.svg", r.name), r.svg.as_bytes())?;
        if c.in_report.contains(&r.name.as_str()) {
            refs.push(FigureRef {
                file: format!("{prefix}{}.png", r.name),
                caption: format!("{} — configuration `{}`, plant `{plant}`.", f.title, c.name),
                png: r.png,
            });
        }
    }
    Ok(Outcome {
        name: c.name.to_string(),
        context,
        trapped,
        description: c.description.to_string(),
        presets: c.presets.iter().map(|p| p.to_string()).collect(),
        summary,
        claims,
        metrics,
        figures: refs,
    })
}

/// The configurations to run (all, or the primary one) with their scenarios on `args.plant`,
/// each validated before any runs.
fn plan(args: &ReproduceArgs) -> Result<Vec<(&'static Config, ValidatedScenario)>, CliError> {
    let take = if args.primary_only { 1 } else { CONFIGS.len() };
    CONFIGS
        .iter()
        .take(take)
        .map(|c| {
            scenario_of(c, &args.plant, args.record_every)
                .map(|s| (c, s))
                .map_err(|e| CliError::Input(format!("configuration {}: {e}", c.name)))
        })
        .collect()
}

/// The command line that reproduces `args`, for the report.
fn command_line(args: &ReproduceArgs) -> String {
    let mut command = format!("echelon reproduce --out {}", args.out.display());
    if args.primary_only {
        command.push_str(" --primary-only");
    }
    if args.plant != PLANT_POINT_MASS {
        command.push_str(&format!(" --plant {}", args.plant));
    }
    command
}

/// Runs the planned configurations into `args.out` and writes the figures, tables and report;
/// returns the outcomes (a diverged configuration's summary says where it stopped).
fn reproduce(
    args: &ReproduceArgs,
    plan: &[(&Config, ValidatedScenario)],
    root: &OutputDir,
) -> anyhow::Result<Vec<Outcome>> {
    // Configurations are independent: run them on the available cores, keeping their order.
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, plan.len().max(1));
    let mut slots: Vec<Option<anyhow::Result<Outcome>>> = (0..plan.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let per = plan.len().div_ceil(threads).max(1);
        for (chunk, (out, cs)) in slots.chunks_mut(per).zip(plan.chunks(per)).enumerate() {
            scope.spawn(move || {
                for (j, (slot, (c, scenario))) in out.iter_mut().zip(cs).enumerate() {
                    if !args.quiet {
                        eprintln!("running {} …", c.name);
                    }
                    let primary = chunk == 0 && j == 0;
                    *slot = Some(run_config(c, scenario, root, primary));
                }
            });
        }
    });
    let mut outcomes = Vec::new();
    for slot in slots {
        outcomes.push(slot.unwrap_or_else(|| Err(anyhow::anyhow!("a configuration did not run")))?);
    }
    let runs: Vec<table2::Run<'_>> = outcomes
        .iter()
        .map(|o| table2::Run {
            name: &o.name,
            description: &o.description,
            summary: &o.summary,
        })
        .collect();
    let Some(primary) = runs.first() else {
        anyhow::bail!("no configuration was run");
    };
    let t2_md = table2::markdown(primary, &runs);
    root.write("table2.md", t2_md.as_bytes())?;
    root.write("table2.csv", table2::csv(&runs).as_bytes())?;
    let claims_json: Vec<ClaimsFile<'_>> = outcomes
        .iter()
        .map(|o| ClaimsFile {
            configuration: &o.name,
            claims: &o.claims,
            series_metrics: &o.metrics,
            context: &o.context,
        })
        .collect();
    root.write(
        "claims.json",
        (serde_json::to_string_pretty(&claims_json)? + "\n").as_bytes(),
    )?;
    let (yaw, thrust) = calibrated_triggers();
    let input = ReportInput {
        command: command_line(args),
        version: env!("CARGO_PKG_VERSION").to_string(),
        plant: args.plant.clone(),
        plant_description: plant_description(&args.plant),
        configs: outcomes
            .iter()
            .map(|o| ConfigReport {
                name: o.name.clone(),
                description: o.description.clone(),
                presets: o.presets.clone(),
                summary: &o.summary,
                trap_mode: o.context.trap_mode,
                trapped: o.trapped.clone(),
                claims: o.claims.clone(),
                figures: o.figures.clone(),
            })
            .collect(),
        calibration: CalibrationNote {
            yaw: [yaw.gamma, yaw.phi, yaw.robust_gain, yaw.robust_xi],
            thrust: [
                thrust.gamma,
                thrust.phi,
                thrust.robust_gain,
                thrust.robust_xi,
            ],
        },
        table2_md: t2_md,
    };
    let blocks = report::build(&input);
    root.write("report.md", report::to_markdown(&blocks).as_bytes())?;
    root.write(
        "report.html",
        report::to_html(&blocks, &report::title(&input)).as_bytes(),
    )?;
    Ok(outcomes)
}

/// The `reproduce` subcommand; exit 3 when a configuration diverged, after writing everything
/// recorded up to the stop.
pub fn run(args: &ReproduceArgs) -> CliResult {
    let plan = plan(args)?;
    let root = args.force.open(&args.out, "reproduce", args.quiet)?;
    let outcomes = reproduce(args, &plan, &root)?;
    if !args.quiet {
        if let Some(o) = outcomes.first() {
            outln!("configuration `{}` (plant {}):", o.name, args.plant);
            for c in &o.claims {
                outln!("  {:<15} {}", c.verdict.label(), c.statement);
            }
        }
        outln!("report: {}", args.out.join("report.html").display());
    }
    Ok(exit_for_runs(
        outcomes.iter().map(|o| (o.name.as_str(), &o.summary)),
        "the report, tables and outputs",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_report::claims::TriggerOrigin;

    #[test]
    fn every_configuration_is_valid_and_names_are_unique() {
        let mut names = std::collections::HashSet::new();
        for c in CONFIGS {
            assert!(names.insert(c.name), "duplicate {}", c.name);
            let s = scenario_of(c, PLANT_POINT_MASS, 10).unwrap();
            assert!(s.plant.is_point_mass());
            let fw = scenario_of(c, "fixed_wing", 10).unwrap();
            assert_eq!(fw.plant.name(), "fixed_wing");
            let (yaw, _) = calibrated_triggers();
            if !c.presets.contains(&Preset::SpecTriggers) {
                assert_eq!(s.trigger.yaw.gamma, yaw.gamma, "{}", c.name);
            } else {
                assert_ne!(s.trigger.yaw.gamma, yaw.gamma, "{}", c.name);
            }
            // The claims learn where the trigger values come from: fitted on the paper-faithful
            // default (the point-mass `paper` run and its twin `table1_default`), a prediction
            // everywhere else, and not calibrated in `uncalibrated`.
            let expected = match c.name {
                "paper" | "table1_default" => TriggerOrigin::FittedHere,
                "uncalibrated" => TriggerOrigin::Uncalibrated,
                _ => TriggerOrigin::Calibrated,
            };
            assert_eq!(TriggerOrigin::of(&s), expected, "{}", c.name);
            let on_aircraft = if expected == TriggerOrigin::Uncalibrated {
                expected
            } else {
                TriggerOrigin::Calibrated
            };
            assert_eq!(
                TriggerOrigin::of(&fw),
                on_aircraft,
                "{} (fixed wing)",
                c.name
            );
        }
        assert_eq!(CONFIGS[0].name, "paper");
    }

    #[test]
    fn a_diverged_configuration_still_gets_its_report_saying_where_it_stopped() {
        let dir =
            std::env::temp_dir().join(format!("echelon-reproduce-diverged-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let args = ReproduceArgs {
            out: dir.clone(),
            force: ForceArg::default(),
            record_every: 10,
            primary_only: true,
            plant: "fixed_wing".into(),
            quiet: true,
        };
        let mut plan = plan(&args).unwrap();
        assert_eq!(plan.len(), 1);
        // The aircraft drifts beyond 80 m of its slot within the first seconds.
        let mut s = plan[0].1.clone().into_inner();
        s.time.horizon = 4.0;
        s.divergence.max_position_error = 80.0;
        plan[0].1 = s.validated().unwrap();
        let root = args.force.open(&args.out, "reproduce", true).unwrap();
        let outcomes = reproduce(&args, &plan, &root).unwrap();
        let d = outcomes[0].summary.divergence.clone().expect("it diverges");
        assert!(d.t < 4.0);
        let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
        assert!(md.contains("## Runs that diverged"), "{md}");
        assert!(md.contains(&format!("`paper` stopped at t = {} s", d.t)));
        assert!(md.contains("Plant: `fixed_wing`"));
        for f in [
            "report.html",
            "table2.md",
            "claims.json",
            "fig05_x_error.png",
        ] {
            assert!(dir.join(f).is_file(), "{f} missing");
        }
        let summary: Summary = serde_json::from_str(
            &std::fs::read_to_string(dir.join("runs/paper/summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(summary.status, "diverged");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
