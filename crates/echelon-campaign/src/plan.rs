//! A campaign planned against its base scenario: the design points, the variables drawn in
//! every run, the metrics kept, and each run's scenario.
//!
//! Planning checks everything a run could trip over before any runs: the base scenario is
//! loaded and validated once, every axis value is applied to it alone (so a bad key or value
//! is an error at its axis, with line and column, not a thousand invalid runs), every draw key
//! names a number of the base scenario, and every metric key is a key of a follower's summary.

use crate::design::{self, Scale};
use crate::draws::{self, fnv1a, Variable};
use crate::metrics;
use crate::spec::{located, CampaignSpec, DesignKind, SpecError};
use crate::store::StoreMeta;
use echelon_model::random::SplitMix64;
use echelon_scenario::comparison::controller_variant;
use echelon_scenario::diagnostics::suggest;
use echelon_scenario::load::{ScenarioRequest, ScenarioSource};
use echelon_scenario::scenario::{Scenario, ValidatedScenario};
use echelon_scenario::settings::{self, KeyPath, Setting};
use echelon_scenario::ConfigError;
use echelon_sim::engine::Parallelism;
use echelon_sim::session::run_summary;
use std::path::{Path, PathBuf};

/// The axis key that names controllers by their `echelon compare` entry (`proposed`,
/// `time_triggered`, `fixed_time_smc`, the ablations): each derived from the base scenario's
/// as `compare` derives it, keeping its cascade block and robust terms.
pub const CONTROLLER_AXIS: &str = "controller";

/// Most runs a campaign may have.
pub const MAX_RUNS: u64 = 10_000_000;

/// One design point: a value for every axis, in the axes' order.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Its index.
    pub index: u64,
    /// One value per axis.
    pub values: Vec<toml::Value>,
}

/// The identity of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunId {
    /// Its index: point × replicates + replicate.
    pub run: u64,
    /// Its design point.
    pub point: u64,
    /// Its replicate.
    pub replicate: u64,
}

/// A campaign ready to run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The campaign file.
    pub spec: CampaignSpec,
    /// The base scenario, resolved (followers and gains written out) and valid.
    pub base: Scenario,
    /// Its TOML form, which the settings of each run are written into.
    base_table: toml::Table,
    /// The base's TOML form with each controller of a `controller` axis (by entry name).
    controller_tables: Vec<(String, toml::Table)>,
    /// Directory for relative paths (the base scenario file's).
    base_dir: Option<PathBuf>,
    /// Each axis's key paths.
    axes: Vec<Vec<KeyPath>>,
    /// The design points.
    pub points: Vec<Point>,
    /// The variables drawn in every run.
    pub variables: Vec<Variable>,
    /// The per-follower summary keys kept.
    pub metric_keys: Vec<String>,
}

/// A campaign file read from disk: its text, its name in messages and the directory its
/// relative paths are taken against (what [`Plan::from_text`] needs).
#[derive(Debug, Clone)]
pub struct CampaignFile {
    /// The file's text.
    pub text: String,
    /// The path as given, for messages.
    pub origin: String,
    /// The file's directory (`.` for a bare file name).
    pub dir: Option<PathBuf>,
}

impl CampaignFile {
    /// Reads the campaign file at `path` (an error "cannot read: …" naming it).
    pub fn read(path: &Path) -> Result<Self, SpecError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SpecError {
            origin: origin.clone(),
            message: format!("cannot read: {e}"),
        })?;
        let dir = path.parent().map(|p| {
            if p.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                p.to_path_buf()
            }
        });
        Ok(Self { text, origin, dir })
    }
}

impl Plan {
    /// Reads and plans the campaign file at `path`.
    pub fn load(path: &Path) -> Result<Self, SpecError> {
        let file = CampaignFile::read(path)?;
        Self::from_text(&file.text, &file.origin, file.dir.as_deref())
    }

    /// Plans campaign `text` (named `origin`; relative paths against `dir`).
    pub fn from_text(text: &str, origin: &str, dir: Option<&Path>) -> Result<Self, SpecError> {
        Self::from_text_with_base(text, origin, dir, None)
    }

    /// [`Plan::from_text`], with the text of the base scenario file given as `base_text`
    /// instead of read from [`Plan::base_file`], so that a machine without the file (a worker
    /// of a cluster) plans the same campaign. Its messages name the file as reading it would.
    pub fn from_text_with_base(
        text: &str,
        origin: &str,
        dir: Option<&Path>,
        base_text: Option<&str>,
    ) -> Result<Self, SpecError> {
        let spec = CampaignSpec::parse(text, origin)?;
        let fail = |e: ConfigError| SpecError {
            origin: origin.to_string(),
            message: located(text, &e).describe("campaign"),
        };
        // The base scenario, through the scenario pipeline (validated once).
        let mut request = ScenarioRequest {
            presets: spec.base.presets.clone(),
            ..ScenarioRequest::paper()
        };
        if let Some(file) = base_file(&spec, dir) {
            request.source = match base_text {
                Some(text) => ScenarioSource::Text {
                    text: text.to_string(),
                    origin: file.display().to_string(),
                    // As reading the file would: its directory, `.` for a bare name.
                    base_dir: file.parent().map(|p| {
                        if p.as_os_str().is_empty() {
                            PathBuf::from(".")
                        } else {
                            p.to_path_buf()
                        }
                    }),
                },
                None => ScenarioSource::File(file),
            };
        }
        for s in &spec.base.set {
            request
                .settings
                .push(Setting::parse(s).map_err(|e| fail(ConfigError::new("base.set", e)))?);
        }
        let base_dir = match &request.source {
            ScenarioSource::File(f) => f.parent().map(Path::to_path_buf),
            ScenarioSource::Text { base_dir, .. } => base_dir.clone(),
            ScenarioSource::Paper => dir.map(Path::to_path_buf),
        };
        let base = request
            .load()
            .map_err(|e| fail(ConfigError::new("base", e.to_string())))?
            .into_inner()
            .resolved();
        let base_table = toml::Table::try_from(&base)
            .map_err(|e| fail(ConfigError::new("base", format!("has no TOML form: {e}"))))?;
        let mut plan = Self {
            variables: draws::variables(&spec.draws, &base_table).map_err(fail)?,
            metric_keys: spec.metrics.keys(),
            axes: Vec::new(),
            points: Vec::new(),
            controller_tables: Vec::new(),
            base,
            base_table,
            base_dir,
            spec,
        };
        plan.axes = plan
            .spec
            .axes
            .iter()
            .enumerate()
            .map(|(i, a)| {
                a.key
                    .list()
                    .into_iter()
                    .filter(|k| *k != CONTROLLER_AXIS)
                    .map(|k| {
                        KeyPath::parse(k).map_err(|e| ConfigError::new(format!("axes[{i}].key"), e))
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<_, _>>()
            .map_err(fail)?;
        for (i, a) in plan.spec.axes.iter().enumerate() {
            if a.multiply {
                for (k, path) in plan.axes[i].iter().enumerate() {
                    if plan.base_number(path).is_none() {
                        return Err(fail(ConfigError::new(
                            format!("axes[{i}].key"),
                            format!("`{}` is not a number of the base scenario, so it cannot be multiplied", a.key.list()[k]),
                        )));
                    }
                }
            }
        }
        plan.controller_tables = plan.controllers().map_err(fail)?;
        plan.points = plan.expand().map_err(fail)?;
        let runs = (plan.points.len() as u64).saturating_mul(plan.spec.replicates as u64);
        if runs > MAX_RUNS {
            return Err(fail(ConfigError::new(
                "replicates",
                format!("the campaign has {runs} runs, more than {MAX_RUNS}"),
            )));
        }
        plan.check_axes().map_err(fail)?;
        plan.check_metrics().map_err(fail)?;
        Ok(plan)
    }

    /// The base scenario file the campaign names (relative to the campaign file's `dir`), or
    /// `None` for the embedded paper scenario.
    pub fn base_file(&self, dir: Option<&Path>) -> Option<PathBuf> {
        base_file(&self.spec, dir)
    }

    /// The index of the `controller` axis, if there is one.
    fn controller_axis(&self) -> Option<usize> {
        self.spec
            .axes
            .iter()
            .position(|a| a.key.list() == [CONTROLLER_AXIS])
    }

    /// The base scenario with each controller of the `controller` axis, as `echelon compare`
    /// derives them (the base's cascade block and robust terms kept), in TOML form.
    fn controllers(&self) -> Result<Vec<(String, toml::Table)>, ConfigError> {
        let Some(i) = self.controller_axis() else {
            if let Some(i) = self
                .spec
                .axes
                .iter()
                .position(|a| a.key.list().contains(&CONTROLLER_AXIS))
            {
                return Err(ConfigError::new(
                    format!("axes[{i}].key"),
                    "the `controller` axis stands alone",
                ));
            }
            return Ok(Vec::new());
        };
        let a = &self.spec.axes[i];
        if a.multiply || a.range.is_some() {
            return Err(ConfigError::new(
                format!("axes[{i}].key"),
                "the `controller` axis lists entry names in `values`",
            ));
        }
        let mut out = Vec::new();
        for (j, v) in a.values.iter().flatten().enumerate() {
            let field = format!("axes[{i}].values[{j}]");
            let Some(name) = v.as_str() else {
                return Err(ConfigError::new(
                    &field,
                    "a controller is named by a string (as `echelon compare --controllers`)",
                ));
            };
            let controller = controller_variant(&self.base.controller, name)
                .map_err(|e| ConfigError::new(&field, e.reason))?;
            let scenario = Scenario {
                controller,
                ..self.base.clone()
            }
            .resolved();
            let table = toml::Table::try_from(&scenario)
                .map_err(|e| ConfigError::new(&field, format!("has no TOML form: {e}")))?;
            out.push((name.to_string(), table));
        }
        Ok(out)
    }

    /// The TOML form a point's settings are written into: the base's, with the point's
    /// controller when there is a `controller` axis.
    fn table_for(&self, values: &[toml::Value]) -> &toml::Table {
        self.controller_axis()
            .and_then(|i| values.get(i))
            .and_then(|v| v.as_str())
            .and_then(|name| self.controller_tables.iter().find(|(n, _)| n == name))
            .map_or(&self.base_table, |(_, t)| t)
    }

    /// The base scenario's number at `path`, if it holds one there.
    fn base_number(&self, path: &KeyPath) -> Option<f64> {
        match path.get(&self.base_table) {
            Some(toml::Value::Float(x)) => Some(*x),
            Some(toml::Value::Integer(n)) => Some(*n as f64),
            _ => None,
        }
    }

    /// The value of axis `i` for a range coordinate: an integer where the base scenario holds
    /// one (and the axis is not a factor).
    fn number(&self, i: usize, x: f64) -> toml::Value {
        let integer = !self.spec.axes[i].multiply
            && self.axes[i]
                .iter()
                .all(|p| matches!(p.get(&self.base_table), Some(toml::Value::Integer(_))));
        if integer {
            toml::Value::Integer(x.round() as i64)
        } else {
            toml::Value::Float(x)
        }
    }

    /// The settings that give axis `i` the value `v`: every key of the axis, set to `v` or,
    /// for a factor axis, to its base value times `v`.
    fn axis_settings(&self, i: usize, v: &toml::Value) -> Vec<Setting> {
        let factor = v.as_float().or(v.as_integer().map(|n| n as f64));
        self.axes[i]
            .iter()
            .map(|path| {
                let value = match (self.spec.axes[i].multiply, factor, self.base_number(path)) {
                    (true, Some(f), Some(base)) => match path.get(&self.base_table) {
                        Some(toml::Value::Integer(_)) => {
                            toml::Value::Integer((base * f).round() as i64)
                        }
                        _ => toml::Value::Float(base * f),
                    },
                    _ => v.clone(),
                };
                Setting::new(path.clone(), value)
            })
            .collect()
    }

    /// The design points.
    fn expand(&self) -> Result<Vec<Point>, ConfigError> {
        let axes = &self.spec.axes;
        let design_err = |e: design::DesignError| ConfigError::new("design", e.to_string());
        // Each axis's levels: its values, or (grid) its range's `count` levels.
        let mut levels: Vec<Vec<toml::Value>> = Vec::with_capacity(axes.len());
        let sampled = self.spec.design.kind != DesignKind::Grid;
        let mut ranges = Vec::new();
        for (i, a) in axes.iter().enumerate() {
            match (&a.values, &a.range) {
                (Some(v), _) => levels.push(v.clone()),
                (None, Some(r)) if !sampled => {
                    let xs = design::range_values(r, a.count.unwrap_or(1))
                        .map_err(|e| ConfigError::new(format!("axes[{i}].range"), e.to_string()))?;
                    levels.push(xs.into_iter().map(|x| self.number(i, x)).collect());
                }
                (None, Some(r)) => {
                    ranges.push((i, *r));
                    levels.push(Vec::new());
                }
                (None, None) => {
                    return Err(ConfigError::new(format!("axes[{i}].key"), "no values"))
                }
            }
        }
        // The grid of the axes that have levels (all of a grid design's).
        let gridded: Vec<usize> = (0..axes.len()).filter(|&i| !levels[i].is_empty()).collect();
        let cells = design::grid(&gridded.iter().map(|&i| levels[i].len()).collect::<Vec<_>>())
            .map_err(design_err)?;
        // The sampled coordinates of the range axes (one empty sample for a grid).
        let samples: Vec<Vec<f64>> = if ranges.is_empty() {
            vec![Vec::new()]
        } else {
            let n = self.spec.design.samples.unwrap_or(1);
            let dims = ranges.len();
            let seed = self.spec.seed;
            match self.spec.design.kind {
                DesignKind::Random => design::random_unit(n, dims, seed).map_err(design_err)?,
                DesignKind::LatinHypercube => {
                    design::latin_hypercube(n, dims, seed).map_err(design_err)?
                }
                DesignKind::Sobol => design::sobol(n, dims).map_err(design_err)?,
                DesignKind::Grid => vec![Vec::new()],
            }
        };
        let mut points = Vec::with_capacity(cells.len() * samples.len());
        for cell in &cells {
            for sample in &samples {
                let mut values = vec![toml::Value::Boolean(false); axes.len()];
                for (&axis, &level) in gridded.iter().zip(cell) {
                    values[axis] = levels[axis][level].clone();
                }
                for (&(axis, range), &u) in ranges.iter().zip(sample) {
                    values[axis] = self.number(axis, design::map_unit(&range, u));
                }
                points.push(Point {
                    index: points.len() as u64,
                    values,
                });
            }
        }
        Ok(points)
    }

    /// Every axis value, applied alone to the base scenario, gives a valid scenario.
    fn check_axes(&self) -> Result<(), ConfigError> {
        for (i, a) in self.spec.axes.iter().enumerate() {
            let mut seen: Vec<&toml::Value> = Vec::new();
            for (j, p) in self.points.iter().enumerate() {
                let v = &p.values[i];
                if seen.contains(&v) {
                    continue;
                }
                seen.push(v);
                let field = match &a.values {
                    Some(values) => format!(
                        "axes[{i}].values[{}]",
                        values.iter().position(|x| x == v).unwrap_or(j)
                    ),
                    None => format!("axes[{i}].range"),
                };
                let set = self.axis_settings(i, v);
                let table = if Some(i) == self.controller_axis() {
                    self.table_for(&p.values)
                } else {
                    &self.base_table
                };
                let scenario = settings::apply_to_table(table, &set, self.base_dir.as_deref())
                    .map_err(|e| ConfigError::new(&field, e.reason))?;
                scenario.validated().map_err(|e| {
                    ConfigError::new(
                        &field,
                        format!(
                            "{} = {v} makes the scenario invalid: `{}` {}",
                            a.label(),
                            e.field,
                            e.reason
                        ),
                    )
                })?;
                // A range's values differ from point to point: checking its ends suffices.
                if a.values.is_none() && seen.len() >= 2 {
                    break;
                }
            }
        }
        Ok(())
    }

    /// Every metric key is a key of a follower's summary (a one-step run of the base says
    /// which there are).
    fn check_metrics(&self) -> Result<(), ConfigError> {
        let mut probe = self.base.clone();
        probe.time.horizon = probe.time.h;
        let summary = probe
            .validated()
            .ok()
            .and_then(|v| run_summary(&v, Parallelism::Serial, &mut []).ok())
            .map(|(_, s)| s);
        let Some(summary) = summary else {
            return Ok(());
        };
        let known = metrics::available_keys(&summary);
        let names: Vec<&str> = known.iter().map(String::as_str).collect();
        for (i, k) in self.metric_keys.iter().enumerate() {
            if !known.contains(k) {
                let hint = suggest(k, &names)
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                return Err(ConfigError::new(
                    format!("metrics.keys[{i}]"),
                    format!(
                        "`{k}` is not a key of a follower's summary{hint}; see docs/outputs.md"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// How many runs the campaign has.
    pub fn run_count(&self) -> u64 {
        self.points.len() as u64 * self.spec.replicates as u64
    }

    /// The identity of run `run`.
    pub fn run_id(&self, run: u64) -> RunId {
        let r = self.spec.replicates.max(1) as u64;
        RunId {
            run,
            point: run / r,
            replicate: run % r,
        }
    }

    /// The seed of run `run`'s draws.
    pub fn seed(&self, run: u64) -> u64 {
        SplitMix64::stream(self.spec.seed, run, 0).next_u64()
    }

    /// The values of a design point as a JSON object (axis key → value).
    pub fn point_values(&self, point: &Point) -> serde_json::Value {
        let mut m = serde_json::Map::new();
        for (a, v) in self.spec.axes.iter().zip(&point.values) {
            m.insert(
                a.label(),
                serde_json::to_value(v).unwrap_or(serde_json::Value::Null),
            );
        }
        serde_json::Value::Object(m)
    }

    /// Run `id`'s settings: its point's values, then its draws.
    pub fn settings(&self, id: RunId) -> Vec<Setting> {
        let mut out = Vec::with_capacity(self.axes.len() + self.variables.len());
        if let Some(p) = self.points.get(id.point as usize) {
            for (i, v) in p.values.iter().enumerate() {
                out.extend(self.axis_settings(i, v));
            }
        }
        // Common random numbers key the draws by replicate, shared by every point.
        let stream = if self.spec.common_draws {
            id.replicate
        } else {
            id.run
        };
        for v in &self.variables {
            out.push(Setting::new(v.path.clone(), v.draw(self.spec.seed, stream)));
        }
        out
    }

    /// Run `id`'s scenario (validated), or why it is invalid; and its values as JSON.
    pub fn scenario(&self, id: RunId) -> (Result<ValidatedScenario, String>, serde_json::Value) {
        let settings = self.settings(id);
        let mut values = serde_json::Map::new();
        for s in &settings {
            values.insert(
                s.path.to_string(),
                serde_json::to_value(&s.value).unwrap_or(serde_json::Value::Null),
            );
        }
        let point = self.points.get(id.point as usize);
        let table = point.map_or(&self.base_table, |p| self.table_for(&p.values));
        if let Some((i, p)) = self.controller_axis().zip(point) {
            values.insert(
                CONTROLLER_AXIS.to_string(),
                serde_json::to_value(&p.values[i]).unwrap_or(serde_json::Value::Null),
            );
        }
        let scenario = settings::apply_to_table(table, &settings, self.base_dir.as_deref())
            .map_err(|e| e.to_string())
            .and_then(|mut s| {
                s.name = format!("{}#{}", self.spec.name, id.run);
                s.validated()
                    .map_err(|e| format!("`{}` {}", e.field, e.reason))
            });
        (scenario, serde_json::Value::Object(values))
    }

    /// What identifies the campaign in its store: the canonical spec and base scenario, their
    /// hash, and the code fingerprint.
    pub fn meta(&self) -> StoreMeta {
        let canonical = serde_json::json!({
            "campaign": self.spec,
            "base": self.base.to_toml(),
        });
        let spec = serde_json::to_string(&canonical).unwrap_or_default();
        StoreMeta {
            spec_hash: format!("{:016x}", fnv1a(&spec)),
            spec,
            code: code_fingerprint(),
        }
    }

    /// Axis `i`'s range scale, if it is a range (for the report's figures).
    pub fn axis_is_log(&self, i: usize) -> bool {
        self.spec
            .axes
            .get(i)
            .and_then(|a| a.range)
            .is_some_and(|r| r.scale == Scale::Log)
    }
}

/// The base scenario file of `spec`, a relative path taken against `dir` (the campaign file's).
fn base_file(spec: &CampaignSpec, dir: Option<&Path>) -> Option<PathBuf> {
    spec.base.scenario.as_ref().map(|file| match dir {
        Some(d) if file.is_relative() => d.join(file),
        _ => file.clone(),
    })
}

/// The code that runs a campaign: echelon's version, how metrics are read
/// ([`crate::metrics::METRICS_REVISION`]) and a hash of the summary of a short run of the paper
/// scenario, which moves whenever the numerics do.
pub fn code_fingerprint() -> String {
    let mut s = Scenario::paper();
    s.time.horizon = 1.0;
    let numerics = s
        .validated()
        .ok()
        .and_then(|v| run_summary(&v, Parallelism::Serial, &mut []).ok())
        .and_then(|(_, summary)| serde_json::to_string(&summary.agents).ok())
        .unwrap_or_default();
    format!(
        "echelon {} metrics {} numerics {:016x}",
        env!("CARGO_PKG_VERSION"),
        crate::metrics::METRICS_REVISION,
        fnv1a(&numerics)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRID: &str = r#"
name = "g"
seed = 9
replicates = 3
[base]
set = ["time.horizon=1"]
[[axes]]
key = "trigger.yaw.gamma"
range = { from = 0.1, to = 0.4 }
count = 4
[[axes]]
key = "controller"
values = ["proposed", "time_triggered"]
[[draws]]
key = "formation.followers[*].initial.psi"
distribution = "normal"
mean = 0.0
std = 0.03
relative = true
"#;

    #[test]
    fn a_grid_has_every_combination_and_runs_scenarios_that_carry_them() {
        let p = Plan::from_text(GRID, "g.toml", None).unwrap();
        assert_eq!(p.points.len(), 8);
        assert_eq!(p.run_count(), 24);
        let combos: std::collections::BTreeSet<String> =
            p.points.iter().map(|q| format!("{:?}", q.values)).collect();
        assert_eq!(combos.len(), 8);
        let id = p.run_id(17);
        assert_eq!((id.point, id.replicate), (5, 2));
        let (s, values) = p.scenario(id);
        let s = s.unwrap();
        let point = &p.points[5];
        assert_eq!(s.trigger.yaw.gamma, point.values[0].as_float().unwrap());
        assert_eq!(s.controller.label(), point.values[1].as_str().unwrap());
        let base = p.base.followers();
        for (k, (f, b)) in s.followers().iter().zip(&base).enumerate() {
            let drawn = values[format!("formation.followers[{k}].initial.psi")]
                .as_f64()
                .unwrap();
            assert_eq!(f.initial.psi, drawn);
            assert!((drawn - b.initial.psi).abs() < 0.2 && drawn != b.initial.psi);
        }
        // The same run twice is the same scenario; another replicate draws anew.
        assert_eq!(p.scenario(id).1, values);
        assert_ne!(p.scenario(p.run_id(16)).1, values);
    }

    /// With common random numbers, replicate r of every point draws what replicate r of the
    /// first point draws (and replicates differ from one another); without, every run draws
    /// its own.
    #[test]
    fn common_draws_share_each_replicates_draws_across_points() {
        let draws_of = |p: &Plan, run: u64| {
            let (_, values) = p.scenario(p.run_id(run));
            values["formation.followers[0].initial.psi"]
                .as_f64()
                .unwrap()
        };
        let common = GRID.replace("replicates = 3", "replicates = 3\ncommon_draws = true");
        let p = Plan::from_text(&common, "g.toml", None).unwrap();
        let own = Plan::from_text(GRID, "g.toml", None).unwrap();
        for point in 0..8u64 {
            for replicate in 0..3u64 {
                let run = point * 3 + replicate;
                assert_eq!(draws_of(&p, run), draws_of(&p, replicate), "run {run}");
                if point > 0 {
                    assert_ne!(draws_of(&own, run), draws_of(&own, replicate), "run {run}");
                }
            }
        }
        assert_ne!(draws_of(&p, 0), draws_of(&p, 1));
        // The option is part of the spec (a store made without it does not resume with it).
        assert_ne!(p.meta().spec_hash, own.meta().spec_hash);
    }

    /// A sampled design samples its range axes inside every cell of its categorical ones: a
    /// Latin hypercube of 8 points over two ranges, crossed with two controllers, puts one point
    /// in each eighth of each range, per controller.
    #[test]
    fn a_sampled_design_crosses_its_categorical_axes() {
        let text = r#"
name = "s"
seed = 4
[base]
set = ["time.horizon=1"]
[design]
kind = "latin_hypercube"
samples = 8
[[axes]]
key = "controller"
values = ["proposed", "time_triggered"]
[[axes]]
key = "trigger.yaw.gamma"
range = { from = 0.1, to = 0.5 }
[[axes]]
key = "disturbance.amplitude_scale"
range = { from = 0.05, to = 0.4, scale = "log" }
"#;
        let e = Plan::from_text(text, "s.toml", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("axes[2]"), "a key the scenario lacks: {e}");
        let text = text.replace("disturbance.amplitude_scale", "trigger.thrust.phi");
        let p = Plan::from_text(&text, "s.toml", None).unwrap();
        assert_eq!(p.points.len(), 16);
        for (c, controller) in ["proposed", "time_triggered"].iter().enumerate() {
            let cell = &p.points[c * 8..(c + 1) * 8];
            assert!(cell
                .iter()
                .all(|q| q.values[0].as_str() == Some(*controller)));
            let mut strata: Vec<usize> = cell
                .iter()
                .map(|q| ((q.values[1].as_float().unwrap() - 0.1) / 0.4 * 8.0) as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..8).collect::<Vec<_>>());
            for q in cell {
                let phi = q.values[2].as_float().unwrap();
                assert!((0.05..=0.4).contains(&phi), "{phi}");
            }
        }
    }

    #[test]
    fn bad_axes_are_refused_at_their_value() {
        for (text, field) in [
            (
                GRID.replace("\"time_triggered\"", "\"time_trigered\""),
                "axes[1].values[1]",
            ),
            (GRID.replace("from = 0.1", "from = -0.1"), "axes[0].range"),
            (
                GRID.replace("key = \"trigger.yaw.gamma\"", "key = \"trigger.yaw.gama\""),
                "axes[0].range",
            ),
            (GRID.replace("initial.psi", "initial.phi"), "draws[0].key"),
            (
                GRID.to_string() + "[metrics]\nkeys = [\"tracking.iae\"]\n",
                "metrics.keys[0]",
            ),
        ] {
            let e = Plan::from_text(&text, "g.toml", None)
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("`{field}`")), "{field}: {e}");
            assert!(e.contains("line "), "{field}: {e}");
        }
    }

    /// A campaign planned with its base scenario's text given (as a cluster's worker plans
    /// it, without the file) is the campaign planned from the file: the same meta and the same
    /// runs.
    #[test]
    fn a_base_given_as_text_plans_as_the_file() {
        let dir = std::env::temp_dir().join(format!("echelon-plan-base-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let base = echelon_scenario::scenario::PAPER_SCENARIO_TOML
            .replace("horizon = 100.0", "horizon = 2.0");
        std::fs::write(dir.join("base.toml"), &base).unwrap();
        let text = GRID.replace("[base]\n", "[base]\nscenario = \"base.toml\"\n");
        let from_file = Plan::from_text(&text, "g.toml", Some(&dir)).unwrap();
        assert_eq!(from_file.base_file(Some(&dir)), Some(dir.join("base.toml")));
        std::fs::remove_dir_all(&dir).unwrap();
        let from_text =
            Plan::from_text_with_base(&text, "g.toml", Some(&dir), Some(&base)).unwrap();
        assert_eq!(from_file.meta(), from_text.meta());
        for run in [0, 7, 23] {
            let (a, va) = from_file.scenario(from_file.run_id(run));
            let (b, vb) = from_text.scenario(from_text.run_id(run));
            assert_eq!(a.unwrap().to_toml(), b.unwrap().to_toml());
            assert_eq!(va, vb);
        }
        // Without the file and without its text, the campaign cannot be planned.
        assert!(Plan::from_text(&text, "g.toml", Some(&dir)).is_err());
    }

    #[test]
    fn the_meta_moves_with_the_spec_not_its_layout() {
        let a = Plan::from_text(GRID, "g.toml", None).unwrap().meta();
        let b = Plan::from_text(
            &GRID.replace("seed = 9", "# a comment\nseed    = 9"),
            "g.toml",
            None,
        )
        .unwrap()
        .meta();
        assert_eq!(a, b);
        let c = Plan::from_text(&GRID.replace("std = 0.03", "std = 0.04"), "g.toml", None)
            .unwrap()
            .meta();
        assert_ne!(a.spec_hash, c.spec_hash);
    }
}
