//! The scenario of a command: a file (or the embedded paper scenario), presets, `--set`
//! settings and the scaling options, turned into one [`ScenarioRequest`] and loaded through the
//! scenario pipeline (validated once); and the warnings printed about a valid scenario.

use super::exit::CliError;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::Args;
use echelon_model::formation::{DesiredMotion, FormationPattern, GraphPattern};
use echelon_scenario::load::{ScenarioRequest, ScenarioSource};
use echelon_scenario::presets::Preset;
use echelon_scenario::registry;
use echelon_scenario::scale::ScaleOverrides;
use echelon_scenario::scenario::{Arithmetic, Scenario, TimeseriesFormat, ValidatedScenario};
use echelon_scenario::settings::Setting;
use std::path::PathBuf;

/// The scenario of `run`, `compare` and `fidelity`: a file (or the embedded paper scenario),
/// the presets and the settings applied on top of it.
#[derive(Args, Debug, Clone, Default)]
pub struct ScenarioArgs {
    /// Scenario file (TOML). Without it, the embedded paper scenario runs.
    pub scenario: Option<PathBuf>,
    /// Apply a named preset on top of the scenario (repeatable, in order; see `echelon presets`).
    #[arg(long = "preset", value_name = "NAME", value_parser = preset_parser())]
    pub presets: Vec<Preset>,
    /// Set any scenario key by its dotted path, after the presets (repeatable), e.g.
    /// `--set controller.heading.k1=5` or `--set controller.guidance.mode=robust`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = Setting::parse)]
    pub settings: Vec<Setting>,
}

/// Options that scale the scenario (`run`, `compare`, `fidelity`).
#[derive(Args, Debug, Clone, Default)]
pub struct ScaleArgs {
    /// Fly N followers: the formation becomes a generated one (pattern `v` and the star graph
    /// unless --formation / --graph say otherwise).
    #[arg(long, value_name = "N")]
    pub agents: Option<usize>,
    /// Horizon T_end in seconds (a whole number of steps h).
    #[arg(long, value_name = "SECONDS")]
    pub horizon: Option<f64>,
    /// Formation pattern of a generated formation.
    #[arg(long, value_name = "NAME", value_parser = pattern_parser())]
    pub formation: Option<FormationPattern>,
    /// Communication graph. An explicit or Table 1 formation is re-wired onto it, keeping
    /// every slot.
    #[arg(long, value_name = "NAME", value_parser = graph_parser())]
    pub graph: Option<GraphPattern>,
    /// Seed of a generated formation (the `random` pattern and the start spread).
    #[arg(long, value_name = "SEED")]
    pub seed: Option<u64>,
    /// How a follower tracking another follower sees its desired point move: `neighbour`
    /// (that follower's heading and speed, §7.1) or `relayed` (the reference's, relayed down
    /// the graph; keeps deep chains stable). Sets `tracking.desired_motion`.
    #[arg(long, value_name = "NAME", value_parser = motion_parser())]
    pub desired_motion: Option<DesiredMotion>,
    /// Evaluate the control law eight agents per call in SIMD lanes with Echelon's own
    /// transcendental functions: faster, deterministic, within a few units in the last place
    /// of the exact arithmetic per step (docs/performance.md, "Fast arithmetic"). Sets
    /// `engine.arithmetic = "fast"`.
    #[arg(long, conflicts_with = "exact")]
    pub fast: bool,
    /// The exact arithmetic (the default): one agent at a time in f64 with the platform's libm.
    /// Sets `engine.arithmetic = "exact"`, e.g. over a scenario file that asks for "fast".
    #[arg(long)]
    pub exact: bool,
}

/// What a run writes to `timeseries.csv` (`run`, `compare`, `fidelity`): sets `[record]`,
/// which the saved scenario keeps, so a replay writes the same rows.
#[derive(Args, Debug, Clone, Default)]
pub struct RecordArgs {
    /// Write every K-th step to timeseries.csv (the last step is always written; at least 1).
    /// Sets `record.every`.
    #[arg(long, value_name = "K")]
    pub record_every: Option<u64>,
    /// Write only these agents (vertex ids, comma-separated) to timeseries.csv; default all.
    /// Sets `record.agents`.
    #[arg(long, value_delimiter = ',', value_name = "IDS")]
    pub record_agents: Vec<usize>,
    /// The time series' file: `csv` (timeseries.csv, the default) or `parquet`
    /// (timeseries.parquet, the same columns, smaller and faster to write). Sets `record.format`.
    #[arg(long, value_name = "FORMAT", value_parser = timeseries_parser())]
    pub timeseries: Option<TimeseriesFormat>,
}

fn timeseries_parser() -> impl TypedValueParser<Value = TimeseriesFormat> {
    PossibleValuesParser::new(TimeseriesFormat::ALL.map(TimeseriesFormat::name)).map(|s| {
        TimeseriesFormat::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .unwrap_or_default()
    })
}

/// `--plant`: what every agent flies (`run`, `compare`, `reproduce`).
#[derive(Args, Debug, Clone, Default)]
pub struct PlantArg {
    /// What the agents fly: `point_mass` (§4.1) or `fixed_wing` (the 6-DOF Aerosonde behind
    /// its autopilot; docs/architecture.md, "6-DOF plant"). Sets `plant.type`.
    #[arg(long, value_name = "NAME", value_parser = plant_parser())]
    pub plant: Option<String>,
}

fn preset_parser() -> impl TypedValueParser<Value = Preset> {
    PossibleValuesParser::new(Preset::ALL.map(Preset::name)).try_map(|s| Preset::from_name(&s))
}

fn pattern_parser() -> impl TypedValueParser<Value = FormationPattern> {
    PossibleValuesParser::new(FormationPattern::ALL.map(|(n, _)| n))
        .try_map(|s| FormationPattern::from_name(&s))
}

fn graph_parser() -> impl TypedValueParser<Value = GraphPattern> {
    PossibleValuesParser::new(GraphPattern::ALL.map(|(n, _)| n))
        .try_map(|s| GraphPattern::from_name(&s))
}

fn motion_parser() -> impl TypedValueParser<Value = DesiredMotion> {
    PossibleValuesParser::new(["neighbour", "relayed"]).map(|s| match s.as_str() {
        "relayed" => DesiredMotion::Relayed,
        _ => DesiredMotion::Neighbour,
    })
}

/// The registered plants (a plug-in registered before the command line is parsed is one).
pub fn plant_parser() -> PossibleValuesParser {
    PossibleValuesParser::new(registry::plant_names())
}

impl ScaleArgs {
    /// The overrides these options describe, with `plant` and `record` (when given).
    pub fn overrides(&self, plant: Option<&str>, record: &RecordArgs) -> ScaleOverrides {
        ScaleOverrides {
            count: self.agents,
            pattern: self.formation,
            graph: self.graph,
            seed: self.seed,
            horizon: self.horizon,
            desired_motion: self.desired_motion,
            plant: plant.map(str::to_string),
            record_every: record.record_every,
            record_agents: (!record.record_agents.is_empty()).then(|| record.record_agents.clone()),
            timeseries: record.timeseries,
            arithmetic: if self.fast {
                Some(Arithmetic::Fast)
            } else if self.exact {
                Some(Arithmetic::Exact)
            } else {
                None
            },
        }
    }
}

impl ScenarioArgs {
    /// The request for this scenario with `scale`, `plant` and `record` applied after the
    /// presets.
    pub fn request(
        &self,
        scale: &ScaleArgs,
        plant: Option<&str>,
        record: &RecordArgs,
    ) -> ScenarioRequest {
        ScenarioRequest {
            source: match &self.scenario {
                Some(path) => ScenarioSource::File(path.clone()),
                None => ScenarioSource::Paper,
            },
            presets: self.presets.clone(),
            settings: self.settings.clone(),
            overrides: scale.overrides(plant, record),
        }
    }
}

/// Loads the scenario of a command (validated once) and prints its warnings unless `quiet`.
pub fn load(
    input: &ScenarioArgs,
    scale: &ScaleArgs,
    plant: Option<&str>,
    record: &RecordArgs,
    quiet: bool,
) -> Result<ValidatedScenario, CliError> {
    let scenario = input.request(scale, plant, record).load()?;
    if !quiet {
        for w in warnings(&scenario) {
            eprintln!("{w}");
        }
    }
    Ok(scenario)
}

/// Graphs deeper than this, with `desired_motion = "neighbour"`, get a warning: heading
/// transients grow along each hop (docs/architecture.md, "Multi-hop formations").
pub const DEEP_GRAPH: usize = 5;

/// A warning for a deep graph whose desired points move with the neighbours, or None.
pub fn deep_graph_warning(scenario: &Scenario) -> Option<String> {
    if scenario.tracking.desired_motion != DesiredMotion::Neighbour {
        return None;
    }
    let depth = scenario.graph().ok()?.max_depth();
    (depth > DEEP_GRAPH).then(|| {
        format!(
            "warning: the graph is {depth} hops deep and desired points move with their \
             neighbours (tracking.desired_motion = \"neighbour\"); chains deeper than about \
             {DEEP_GRAPH} hops amplify heading transients and leave their bounds. \
             --desired-motion relayed keeps them stable (docs/architecture.md)"
        )
    })
}

/// Every warning `run`, `compare` and `fidelity` print about a valid scenario that is
/// unlikely to do what is meant: a deep graph, and what the plant warns about.
pub fn warnings(scenario: &Scenario) -> Vec<String> {
    let mut warnings: Vec<String> = deep_graph_warning(scenario).into_iter().collect();
    warnings.extend(
        scenario
            .plant
            .warnings(&scenario.leader.trajectory, scenario.time.horizon),
    );
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_model::plant::fixed_wing::{DrydenParams, FixedWingModel, FixedWingParams};
    use echelon_scenario::plant::PlantSpec;

    fn load_with(scale: ScaleArgs, plant: Option<&str>) -> Result<ValidatedScenario, CliError> {
        ScenarioArgs::default()
            .request(&scale, plant, &RecordArgs::default())
            .load()
            .map_err(CliError::from)
    }

    /// The options become one request; the loaded scenario has them, and a deep chain is
    /// warned about unless desired points relay the reference's motion.
    #[test]
    fn options_are_applied_and_deep_graphs_warned_about() {
        let s = load_with(
            ScaleArgs {
                agents: Some(30),
                graph: Some(GraphPattern::Tree),
                horizon: Some(2.0),
                ..ScaleArgs::default()
            },
            None,
        )
        .unwrap();
        assert_eq!(s.followers().len(), 30);
        assert_eq!(s.time.steps(), 200);
        // A 30-follower binary tree is 5 hops deep: no warning; a chain is 30.
        assert!(deep_graph_warning(&s).is_none());
        let chain = ScaleArgs {
            agents: Some(30),
            graph: Some(GraphPattern::Chain),
            horizon: Some(2.0),
            ..ScaleArgs::default()
        };
        let s = load_with(chain.clone(), None).unwrap();
        assert!(deep_graph_warning(&s).unwrap().contains("30 hops deep"));
        let relayed = ScaleArgs {
            desired_motion: Some(DesiredMotion::Relayed),
            ..chain
        };
        assert!(deep_graph_warning(&load_with(relayed, None).unwrap()).is_none());
        let e = load_with(
            ScaleArgs {
                agents: Some(0),
                ..ScaleArgs::default()
            },
            None,
        )
        .unwrap_err();
        assert!(e.to_string().contains("formation.count"), "{e}");
        assert_eq!(e.status(), crate::common::exit::EXIT_BAD_INPUT);
    }

    /// `--plant` switches the plant; the fixed-wing plant refuses steps the autopilot was not
    /// designed for; the plant's warnings are printed with the scenario's.
    #[test]
    fn the_plant_is_chosen_by_name_and_warns() {
        let s = load_with(ScaleArgs::default(), Some("fixed_wing")).unwrap();
        assert_eq!(
            s.plant,
            PlantSpec::of::<FixedWingModel>(FixedWingParams::default())
        );
        assert!(warnings(&s).is_empty());
        let turbulent = ScenarioArgs {
            settings: vec![Setting::parse("plant.turbulence = {}").unwrap()],
            ..ScenarioArgs::default()
        };
        let s = turbulent
            .request(
                &ScaleArgs::default(),
                Some("fixed_wing"),
                &RecordArgs::default(),
            )
            .load()
            .unwrap();
        assert_eq!(
            s.plant.params::<FixedWingParams>().unwrap().turbulence,
            Some(DrydenParams::default())
        );
        let w = warnings(&s);
        assert!(w.len() == 1 && w[0].contains("measured_speed"), "{w:?}");
        let coarse = ScenarioArgs {
            settings: vec![Setting::parse("time.h=0.05").unwrap()],
            ..ScenarioArgs::default()
        };
        let e = coarse
            .request(
                &ScaleArgs::default(),
                Some("fixed_wing"),
                &RecordArgs::default(),
            )
            .load()
            .unwrap_err();
        assert!(e.to_string().contains("plant.type"), "{e}");
    }
}
