//! The campaign file: a base scenario, the axes it is varied along, the design that picks the
//! points, the random draws of each replicate and the metrics kept.
//!
//! ```toml
//! name = "trigger_tradeoff"
//! seed = 1              # of every random choice of the campaign
//! replicates = 20       # runs per design point, each with its own draws
//!
//! [base]                # the scenario every run starts from
//! scenario = "my.toml"  # relative to this file; default: the embedded paper scenario
//! presets = ["robust"]
//! set = ["time.horizon=60"]          # as `--set`
//!
//! [design]
//! kind = "grid"         # grid | random | latin_hypercube | sobol
//! samples = 64          # the sampled designs' point count
//!
//! [[axes]]
//! key = "trigger.yaw.gamma"
//! range = { from = 0.05, to = 2.0, scale = "log" }
//! count = 8             # a grid axis over a range: its number of levels
//!
//! [[axes]]
//! key = "controller"   # `echelon compare`'s entries, each derived from the base's controller
//! values = ["proposed", "time_triggered"]
//!
//! [[axes]]              # several keys moved together, as factors of their base values
//! key = ["fault.thrust.effectiveness", "fault.torque.effectiveness"]
//! name = "effectiveness"  # its name in tables and figures (default: the keys)
//! values = [1.0, 0.5]
//! multiply = true
//!
//! [[draws]]             # drawn anew for every run
//! key = "formation.followers[*].initial.x"   # [*]: every element, each its own draw
//! distribution = "uniform"                   # uniform | normal | log_uniform
//! low = -0.5
//! high = 0.5
//! relative = true       # added to the base value (default: replaces it)
//!
//! [metrics]
//! keys = ["bound.max_ratio_y", "tracking.iae_y"]   # per-follower summary keys (default: a set)
//! ```
//!
//! Axes with `values` are categorical: in a grid they are levels like any other; in a sampled
//! design they form an outer grid and the `range` axes are sampled inside each of its cells.

use crate::design::Range;
use echelon_scenario::diagnostics::{self, Diagnostic, NoSections};
use echelon_scenario::presets::Preset;
use echelon_scenario::settings::{KeyPath, Setting};
use echelon_scenario::ConfigError;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A campaign file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// Shown in reports.
    pub name: String,
    /// Seed of every random choice (sampled designs, draws). Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Runs per design point, ≥ 1. Default 1.
    #[serde(default = "one")]
    pub replicates: usize,
    /// The scenario every run starts from.
    #[serde(default)]
    pub base: BaseSpec,
    /// How the axes' points are chosen.
    #[serde(default)]
    pub design: DesignSpec,
    /// What is varied.
    #[serde(default)]
    pub axes: Vec<AxisSpec>,
    /// What is drawn at random for every run.
    #[serde(default)]
    pub draws: Vec<DrawSpec>,
    /// Common random numbers: replicate r of every design point gets the same draws, so that
    /// points are compared on the same perturbed starts (paired) rather than on independent
    /// ones. Default false: every run has its own draws.
    #[serde(default, skip_serializing_if = "is_false")]
    pub common_draws: bool,
    /// What is kept of each run.
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// What `echelon campaign report` plots.
    #[serde(default)]
    pub report: ReportSpec,
}

/// What `echelon campaign report` plots: in its trade-off figure the fleet's `x` against each
/// of the fleet's `y` (default: the mean trigger ratio against the steady-state error and the
/// IAE; every key one the campaign keeps, or a run-level metric); in its effects figure the
/// `y` metrics along the axis `along`, a column of panels per value of the axis `facet`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportSpec {
    /// The x axis's metric.
    #[serde(default)]
    pub x: Option<String>,
    /// The y axes' metrics (one panel each).
    #[serde(default)]
    pub y: Option<Vec<String>>,
    /// The effects figure's axis along x, by its label (an axis's `name`, else its key);
    /// default: the axis with the most values, numeric first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub along: Option<String>,
    /// The effects figure's axis whose values make the columns of panels; default the
    /// `controller` axis when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub facet: Option<String>,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn one() -> usize {
    1
}

/// The base scenario: a file (or the embedded paper scenario), presets and settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSpec {
    /// Scenario file, relative to the campaign file; default the embedded paper scenario.
    #[serde(default)]
    pub scenario: Option<PathBuf>,
    /// Presets applied in order.
    #[serde(default)]
    pub presets: Vec<Preset>,
    /// `KEY=VALUE` settings applied after the presets, as `--set`.
    #[serde(default)]
    pub set: Vec<String>,
}

/// The kind of design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignKind {
    /// Every combination of the axes' levels.
    #[default]
    Grid,
    /// Independent uniform samples of the range axes.
    Random,
    /// A Latin hypercube over the range axes: each axis's range in `samples` strata, one
    /// point in each.
    LatinHypercube,
    /// The first `samples` points of the Sobol' sequence over the range axes.
    Sobol,
}

/// How the design points are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Grid or a sampled design. Default grid.
    #[serde(default)]
    pub kind: DesignKind,
    /// Points of a sampled design (per cell of its categorical axes).
    #[serde(default)]
    pub samples: Option<usize>,
}

/// One scenario key, or several that take the same value (`["fault.thrust.effectiveness",
/// "fault.torque.effectiveness"]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Keys {
    /// One key.
    One(String),
    /// Several keys moved together.
    Many(Vec<String>),
}

impl AxisSpec {
    /// The axis's name in tables, figures and the stored values: `name`, else its keys.
    pub fn label(&self) -> String {
        self.name.clone().unwrap_or_else(|| self.key.label())
    }
}

impl Keys {
    /// The keys.
    pub fn list(&self) -> Vec<&str> {
        match self {
            Keys::One(k) => vec![k.as_str()],
            Keys::Many(ks) => ks.iter().map(String::as_str).collect(),
        }
    }

    /// The axis's name in tables and figures: its keys, comma-separated.
    pub fn label(&self) -> String {
        self.list().join(",")
    }
}

/// One axis: scenario keys and the values they take.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// The scenario key (as `--set` names it), or a list of keys that take the same value.
    pub key: Keys,
    /// The axis's name in tables and figures; default its keys, comma-separated.
    #[serde(default)]
    pub name: Option<String>,
    /// The axis's values are factors: each key takes the base scenario's value times the
    /// axis's (e.g. both channels' trigger thresholds scaled together). Default false.
    #[serde(default)]
    pub multiply: bool,
    /// Explicit values (any TOML values: numbers, strings, tables).
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
    /// A numeric range.
    #[serde(default)]
    pub range: Option<Range>,
    /// Levels of a range in a grid design.
    #[serde(default)]
    pub count: Option<usize>,
}

/// A random variable's distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform on [low, high).
    Uniform,
    /// Normal with `mean` and `std`.
    Normal,
    /// exp of a uniform draw on [ln low, ln high): uniform across orders of magnitude.
    LogUniform,
}

/// One random variable drawn for every run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrawSpec {
    /// The scenario key; `[*]` stands for every element of an array, each drawn on its own.
    pub key: String,
    /// The distribution.
    pub distribution: Distribution,
    /// Lower end (uniform, log-uniform).
    #[serde(default)]
    pub low: Option<f64>,
    /// Upper end (uniform, log-uniform).
    #[serde(default)]
    pub high: Option<f64>,
    /// Mean (normal).
    #[serde(default)]
    pub mean: Option<f64>,
    /// Standard deviation (normal).
    #[serde(default)]
    pub std: Option<f64>,
    /// Add the draw to the base scenario's value instead of replacing it. Default false.
    #[serde(default)]
    pub relative: bool,
}

/// What is kept of each run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// Per-follower keys of `summary.json` (`agents[]`), e.g. `tracking.iae_y`; default
    /// [`DEFAULT_METRICS`].
    #[serde(default)]
    pub keys: Option<Vec<String>>,
}

/// The per-follower summary keys kept by default: bounds, settling, events, effort and IAE.
pub const DEFAULT_METRICS: [&str; 20] = [
    "bound.max_ratio_x",
    "bound.max_ratio_y",
    "bound.violation_time",
    "settle.x",
    "settle.y",
    "settle.speed",
    "settle.heading",
    "events.heading.count",
    "events.heading.mean",
    "events.velocity.count",
    "events.velocity.mean",
    "trigger_ratio_mean",
    "effort.thrust",
    "effort.torque",
    "tracking.iae_x",
    "tracking.iae_y",
    "tracking.iae_x_after",
    "tracking.iae_y_after",
    "tail.max_abs_e_x",
    "tail.max_abs_e_y",
];

impl MetricsSpec {
    /// The keys kept.
    pub fn keys(&self) -> Vec<String> {
        match &self.keys {
            Some(k) => k.clone(),
            None => DEFAULT_METRICS.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// Why a campaign file was refused: the field, where it is and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("campaign {origin}: {message}")]
pub struct SpecError {
    /// The file (or "campaign text").
    pub origin: String,
    /// The located message.
    pub message: String,
}

impl CampaignSpec {
    /// Parses and checks a campaign file's text; `origin` names it in messages. An error gives
    /// the field's path, its line and column, and the reason.
    pub fn parse(text: &str, origin: &str) -> Result<Self, SpecError> {
        let spec: CampaignSpec = toml::from_str(text).map_err(|e| SpecError {
            origin: origin.to_string(),
            message: diagnostics::parse_error(text, &e, &NoSections).describe("campaign"),
        })?;
        spec.check().map_err(|e| SpecError {
            origin: origin.to_string(),
            message: located(text, &e).describe("campaign"),
        })?;
        Ok(spec)
    }

    /// The checks of the file on its own (the keys are checked against the base scenario when
    /// the campaign is planned).
    pub fn check(&self) -> Result<(), ConfigError> {
        if self.replicates == 0 {
            return Err(ConfigError::new("replicates", "must be at least 1"));
        }
        for (i, s) in self.base.set.iter().enumerate() {
            Setting::parse(s).map_err(|e| ConfigError::new(format!("base.set[{i}]"), e))?;
        }
        let sampled = self.design.kind != DesignKind::Grid;
        match (sampled, self.design.samples) {
            (true, None) => {
                return Err(ConfigError::new(
                    "design.samples",
                    "a sampled design needs its number of points",
                ))
            }
            (true, Some(0)) => return Err(ConfigError::new("design.samples", "must be at least 1")),
            (false, Some(_)) => {
                return Err(ConfigError::new(
                    "design.samples",
                    "only a sampled design (random, latin_hypercube, sobol) has samples; a grid's size is the product of its axes' levels",
                ))
            }
            _ => {}
        }
        let mut seen: Vec<&str> = Vec::new();
        for (i, a) in self.axes.iter().enumerate() {
            let at = |f: &str| format!("axes[{i}].{f}");
            if a.key.list().is_empty() {
                return Err(ConfigError::new(at("key"), "needs at least one key"));
            }
            for key in a.key.list() {
                KeyPath::parse(key).map_err(|e| ConfigError::new(at("key"), e))?;
                if seen.contains(&key) {
                    return Err(ConfigError::new(
                        at("key"),
                        format!("`{key}` is already on an axis"),
                    ));
                }
                seen.push(key);
            }
            match (&a.values, &a.range) {
                (Some(_), Some(_)) => {
                    return Err(ConfigError::new(
                        at("range"),
                        "an axis has values or a range, not both",
                    ))
                }
                (None, None) => {
                    return Err(ConfigError::new(
                        at("key"),
                        "an axis needs `values` or a `range`",
                    ))
                }
                (Some(v), None) => {
                    if v.is_empty() {
                        return Err(ConfigError::new(at("values"), "needs at least one value"));
                    }
                    if a.multiply {
                        if let Some(j) = v.iter().position(|x| {
                            x.as_float().or(x.as_integer().map(|n| n as f64)).is_none()
                        }) {
                            return Err(ConfigError::new(
                                format!("axes[{i}].values[{j}]"),
                                "a `multiply` axis's values are numbers (factors)",
                            ));
                        }
                    }
                    if a.count.is_some() {
                        return Err(ConfigError::new(at("count"), "only a range has a count"));
                    }
                }
                (None, Some(r)) => {
                    r.validate()
                        .map_err(|e| ConfigError::new(at("range"), e.to_string()))?;
                    match (sampled, a.count) {
                        (false, None) => {
                            return Err(ConfigError::new(
                                at("count"),
                                "a range in a grid needs its number of levels",
                            ))
                        }
                        (false, Some(0)) => {
                            return Err(ConfigError::new(at("count"), "must be at least 1"))
                        }
                        (true, Some(_)) => {
                            return Err(ConfigError::new(
                                at("count"),
                                "a sampled design chooses the points of its ranges; `count` is for grids",
                            ))
                        }
                        _ => {}
                    }
                }
            }
        }
        for (i, d) in self.draws.iter().enumerate() {
            let at = |f: &str| format!("draws[{i}].{f}");
            KeyPath::parse(&d.key.replace("[*]", "[0]"))
                .map_err(|e| ConfigError::new(at("key"), e))?;
            if seen.contains(&d.key.as_str()) {
                return Err(ConfigError::new(at("key"), "is also an axis"));
            }
            let need = |name: &str, v: Option<f64>| {
                v.filter(|x| x.is_finite()).ok_or_else(|| {
                    ConfigError::new(
                        at(name),
                        format!("{:?} needs a finite `{name}`", d.distribution),
                    )
                })
            };
            let unused = |name: &str, v: Option<f64>| match v {
                Some(_) => Err(ConfigError::new(
                    at(name),
                    format!("is not a parameter of {:?}", d.distribution),
                )),
                None => Ok(()),
            };
            match d.distribution {
                Distribution::Uniform | Distribution::LogUniform => {
                    let (lo, hi) = (need("low", d.low)?, need("high", d.high)?);
                    if lo >= hi {
                        return Err(ConfigError::new(at("high"), "must be above `low`"));
                    }
                    if d.distribution == Distribution::LogUniform && lo <= 0.0 {
                        return Err(ConfigError::new(
                            at("low"),
                            "must be positive for log_uniform",
                        ));
                    }
                    unused("mean", d.mean)?;
                    unused("std", d.std)?;
                }
                Distribution::Normal => {
                    need("mean", d.mean)?;
                    if need("std", d.std)? < 0.0 {
                        return Err(ConfigError::new(at("std"), "must be at least 0"));
                    }
                    unused("low", d.low)?;
                    unused("high", d.high)?;
                }
            }
        }
        let kept = self.metrics.keys();
        let plotted = self
            .report
            .x
            .iter()
            .map(|k| ("report.x".to_string(), k))
            .chain(
                self.report
                    .y
                    .iter()
                    .flatten()
                    .enumerate()
                    .map(|(i, k)| (format!("report.y[{i}]"), k)),
            );
        for (field, k) in plotted {
            if !kept.contains(k) && !crate::metrics::RUN_METRICS.contains(&k.as_str()) {
                return Err(ConfigError::new(
                    field,
                    format!("`{k}` is not a kept metric: add it to metrics.keys"),
                ));
            }
        }
        let labels: Vec<String> = self.axes.iter().map(AxisSpec::label).collect();
        for (field, axis) in [
            ("report.along", &self.report.along),
            ("report.facet", &self.report.facet),
        ] {
            if let Some(a) = axis {
                if !labels.contains(a) {
                    return Err(ConfigError::new(
                        field,
                        format!(
                            "`{a}` is not an axis of the campaign (its axes: {})",
                            if labels.is_empty() {
                                "none".to_string()
                            } else {
                                labels.join(", ")
                            }
                        ),
                    ));
                }
            }
        }
        if self.report.along.is_some() && self.report.along == self.report.facet {
            return Err(ConfigError::new(
                "report.facet",
                "must be another axis than report.along",
            ));
        }
        for (i, k) in self.metrics.keys().iter().enumerate() {
            if k.is_empty() || k.split('.').any(str::is_empty) {
                return Err(ConfigError::new(
                    format!("metrics.keys[{i}]"),
                    format!("`{k}` is not a dotted summary key"),
                ));
            }
        }
        Ok(())
    }
}

/// A check's error located in the campaign text.
pub fn located(text: &str, e: &ConfigError) -> Diagnostic {
    diagnostics::config_error(Some(text), e)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
name = "t"
seed = 3
replicates = 2
[base]
presets = ["robust"]
set = ["time.horizon=5"]
[design]
kind = "grid"
[[axes]]
key = "trigger.yaw.gamma"
range = { from = 0.05, to = 2.0, scale = "log" }
count = 4
[[axes]]
key = "controller.type"
values = ["proposed", "time_triggered"]
[[draws]]
key = "formation.followers[*].initial.x"
distribution = "uniform"
low = -0.5
high = 0.5
relative = true
"#;

    #[test]
    fn a_good_file_parses() {
        let s = CampaignSpec::parse(GOOD, "t.toml").unwrap();
        assert_eq!(s.replicates, 2);
        assert_eq!(s.axes.len(), 2);
        assert_eq!(s.metrics.keys().len(), DEFAULT_METRICS.len());
    }

    /// Every refusal names the field, its line and column.
    #[test]
    fn errors_name_the_field_and_its_place() {
        // (file, field, text on the field's line)
        let cases = [
            (
                GOOD.replace("count = 4", "count = 0"),
                "axes[0].count",
                "count = 0",
            ),
            (
                GOOD.replace("replicates = 2", "replicates = 0"),
                "replicates",
                "replicates = 0",
            ),
            (
                GOOD.replace("high = 0.5", "high = -0.6"),
                "draws[0].high",
                "high = -0.6",
            ),
            (
                GOOD.replace("kind = \"grid\"", "kind = \"gird\""),
                "design.kind",
                "gird",
            ),
            (
                GOOD.replace("key = \"controller.type\"", "key = \"controller..type\""),
                "axes[1].key",
                "controller..type",
            ),
            (
                GOOD.replace("scale = \"log\"", "scale = \"log\", extra = 1"),
                "axes[0].range",
                "extra",
            ),
            (
                GOOD.replace("set = [\"time.horizon=5\"]", "set = [\"time.horizon\"]"),
                "base.set[0]",
                "set = [",
            ),
        ];
        for (text, field, on_line) in cases {
            let line = 1 + text
                .lines()
                .position(|l| l.contains(on_line))
                .expect("the case's text is in the file");
            let e = CampaignSpec::parse(&text, "t.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("`{field}")), "{field}: {e}");
            assert!(
                e.contains(&format!("line {line},")),
                "{field}, line {line}: {e}"
            );
        }
        let e = CampaignSpec::parse(&GOOD.replace("kind = \"grid\"", "kind = \"sobol\""), "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("design.samples"), "{e}");
    }
}
