//! The one way from a request to a scenario the engine runs:
//!
//! ```text
//! source (file, text or the embedded paper scenario)
//!   → parse, with located diagnostics, and load what the plant names (airframe files)
//!   → presets, in order                                   (crate::presets)
//!   → command-line scaling (--agents, --horizon, --plant …) (crate::scale)
//!   → dotted-key settings, in order, the most specific last (crate::settings, `--set`)
//!   → validate once                                       → ValidatedScenario
//! ```
//!
//! Every error says where it comes from: a field of the file with its line and column, a
//! setting, or the presets and options applied before validation.

use crate::presets::Preset;
use crate::scale::ScaleOverrides;
use crate::scenario::{Scenario, ScenarioError, ValidatedScenario, PAPER_SCENARIO_TOML};
use crate::settings::{self, Setting};
use crate::ConfigError;
use std::path::{Path, PathBuf};

/// Where a scenario's text comes from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ScenarioSource {
    /// The embedded paper scenario (§15).
    #[default]
    Paper,
    /// A scenario file; a relative airframe path in it is relative to its directory.
    File(PathBuf),
    /// Scenario text, named `origin` in messages, its relative paths against `base_dir` (the
    /// current directory when `None`).
    Text {
        /// The TOML text.
        text: String,
        /// Its name in messages.
        origin: String,
        /// Directory for relative airframe paths.
        base_dir: Option<PathBuf>,
    },
}

/// A scenario to load: its source and what to apply on top, in the pipeline's order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScenarioRequest {
    /// The text (default: the embedded paper scenario).
    pub source: ScenarioSource,
    /// Presets, applied in order.
    pub presets: Vec<Preset>,
    /// Command-line scaling, applied after the presets.
    pub overrides: ScaleOverrides,
    /// Dotted-key settings, applied in order, last.
    pub settings: Vec<Setting>,
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The scenario file could not be read.
    #[error("cannot read scenario {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The scenario, a setting or an option is invalid; the message says which and where.
    #[error("{0}")]
    Invalid(String),
}

/// A scenario read and changed by a request but not yet validated, with what is needed to
/// explain a validation error.
#[derive(Debug, Clone)]
pub struct Draft {
    /// The scenario.
    pub scenario: Scenario,
    /// The source text (for locating fields).
    text: String,
    /// The source's name in messages.
    origin: String,
    /// What was applied after parsing, for messages ("the presets robust", "--set …").
    applied: Vec<String>,
    /// Paths set by `--set`, with the setting.
    set_paths: Vec<Setting>,
}

impl ScenarioRequest {
    /// The embedded paper scenario with nothing applied.
    pub fn paper() -> Self {
        Self::default()
    }

    /// The scenario file at `path` with nothing applied.
    pub fn file(path: impl Into<PathBuf>) -> Self {
        Self {
            source: ScenarioSource::File(path.into()),
            ..Self::default()
        }
    }

    /// This request with `presets` added.
    pub fn with_presets(mut self, presets: impl IntoIterator<Item = Preset>) -> Self {
        self.presets.extend(presets);
        self
    }

    /// Reads, parses and applies presets, settings and scaling: a [`Draft`] to validate.
    pub fn draft(&self) -> Result<Draft, LoadError> {
        let (text, origin, base_dir) = match &self.source {
            ScenarioSource::Paper => (
                PAPER_SCENARIO_TOML.to_string(),
                "embedded paper scenario".to_string(),
                None,
            ),
            ScenarioSource::File(path) => {
                // A file that is not text is a bad scenario, not an I/O failure.
                let text = std::fs::read_to_string(path).map_err(|source| {
                    if source.kind() == std::io::ErrorKind::InvalidData {
                        LoadError::Invalid(format!(
                            "cannot read scenario {}: it is not UTF-8 text ({source})",
                            path.display()
                        ))
                    } else {
                        LoadError::Read {
                            path: path.clone(),
                            source,
                        }
                    }
                })?;
                let dir = path
                    .parent()
                    .map(|p| {
                        if p.as_os_str().is_empty() {
                            Path::new(".")
                        } else {
                            p
                        }
                    })
                    .map(Path::to_path_buf);
                (text, path.display().to_string(), dir)
            }
            ScenarioSource::Text {
                text,
                origin,
                base_dir,
            } => (text.clone(), origin.clone(), base_dir.clone()),
        };
        let parsed = match &base_dir {
            Some(dir) => Scenario::parse_toml_in(&text, dir),
            None => Scenario::parse_toml(&text),
        };
        let mut scenario = parsed
            .map_err(|e| LoadError::Invalid(format!("scenario {origin}: {}", e.explain(&text))))?;
        // A file that calls itself the paper scenario but is not says so in its name.
        if !matches!(self.source, ScenarioSource::Paper)
            && scenario.name == Scenario::paper().name
            && scenario.resolved() != Scenario::paper().resolved()
        {
            scenario.name.push_str("+edited");
        }
        let mut applied = Vec::new();
        for p in &self.presets {
            p.apply(&mut scenario);
        }
        if !self.presets.is_empty() {
            let names: Vec<&str> = self.presets.iter().map(|p| p.name()).collect();
            applied.push(format!("the presets {}", names.join(", ")));
        }
        if !self.overrides.is_empty() {
            let changed = self
                .overrides
                .apply(&mut scenario)
                .map_err(|e| LoadError::Invalid(format!("command-line overrides: {e}")))?;
            for c in changed {
                scenario.name = format!("{}+{c}", scenario.name);
            }
            applied.push("the command-line options".to_string());
        }
        if !self.settings.is_empty() {
            let before = scenario.clone();
            scenario = settings::apply(&scenario, &self.settings, base_dir.as_deref())
                .map_err(|e| LoadError::Invalid(format!("scenario {origin}: {e}")))?;
            // The name says what was set, unless a setting named the scenario itself.
            let names_it = self.settings.iter().any(|s| s.path.to_string() == "name");
            if !names_it && scenario != before {
                for s in &self.settings {
                    scenario.name = format!("{}+set:{}", scenario.name, s.text.replace(' ', ""));
                }
            }
            let texts: Vec<String> = self
                .settings
                .iter()
                .map(|s| format!("--set {}", s.text))
                .collect();
            applied.push(texts.join(" "));
        }
        Ok(Draft {
            scenario,
            text,
            origin,
            applied,
            set_paths: self.settings.clone(),
        })
    }

    /// [`ScenarioRequest::draft`], validated once.
    pub fn load(&self) -> Result<ValidatedScenario, LoadError> {
        self.draft()?.validate()
    }
}

impl Draft {
    /// Validates the scenario; an error names the field, locates it in the source when the
    /// source holds it, and otherwise says what set it.
    pub fn validate(self) -> Result<ValidatedScenario, LoadError> {
        let Draft {
            scenario,
            text,
            origin,
            applied,
            set_paths,
        } = self;
        scenario
            .validated()
            .map_err(|e| LoadError::Invalid(explain(&e, &text, &origin, &applied, &set_paths)))
    }

    /// Changes the scenario before it is validated (e.g. a configuration's own switches).
    pub fn map(mut self, change: impl FnOnce(&mut Scenario)) -> Self {
        change(&mut self.scenario);
        self
    }
}

/// A validation error for people.
fn explain(
    e: &ConfigError,
    text: &str,
    origin: &str,
    applied: &[String],
    settings: &[Setting],
) -> String {
    if let Some(s) = settings.iter().rev().find(|s| s.path.covers(&e.field)) {
        return format!(
            "scenario {origin}: invalid scenario field `{}` (set by --set {}): {}",
            e.field, s.text, e.reason
        );
    }
    let after = if applied.is_empty() {
        String::new()
    } else {
        format!(" (after {})", applied.join(" and "))
    };
    format!(
        "scenario {origin}{after}: {}",
        ScenarioError::from(e.clone()).explain(text)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded scenario loads as `Scenario::paper()` (the count of validations per
    /// command is checked in `crates/echelon/tests/validations.rs`, alone in its process).
    #[test]
    fn the_paper_request_loads_the_paper_scenario() {
        let s = ScenarioRequest::paper().load().unwrap();
        assert_eq!(*s, Scenario::paper());
    }

    /// Presets, scaling and settings apply in that order; a validation error of a key set by
    /// `--set` names the setting, one of a key in the file its line.
    #[test]
    fn stages_apply_in_order_and_errors_name_their_source() {
        let request = ScenarioRequest {
            presets: vec![Preset::Robust],
            settings: vec![
                Setting::parse("controller.guidance.mode=paper").unwrap(),
                Setting::parse("time.horizon=3").unwrap(),
            ],
            overrides: ScaleOverrides {
                horizon: Some(2.0),
                plant: Some("fixed_wing".into()),
                ..ScaleOverrides::default()
            },
            ..ScenarioRequest::paper()
        };
        let s = request.load().unwrap();
        // The settings came after the preset and the options.
        assert_eq!(
            s.controller.guidance().mode,
            echelon_control::guidance::GuidanceMode::Paper
        );
        assert_eq!(s.time.horizon, 3.0);
        assert_eq!(s.plant.name(), "fixed_wing");
        // The name says what was applied: the preset, the options, the settings.
        assert_eq!(
            s.name,
            "paper+robust+horizon=2+plant=fixed_wing+set:controller.guidance.mode=paper+set:time.horizon=3"
        );
        // Nothing applied, nothing named; an edited copy of the paper scenario says so.
        assert_eq!(ScenarioRequest::paper().load().unwrap().name, "paper");
        let edited = |text: String| {
            ScenarioRequest {
                source: ScenarioSource::Text {
                    text,
                    origin: "copy.toml".into(),
                    base_dir: None,
                },
                ..ScenarioRequest::default()
            }
            .load()
            .unwrap()
            .name
            .clone()
        };
        assert_eq!(edited(PAPER_SCENARIO_TOML.to_string()), "paper");
        assert_eq!(
            edited(PAPER_SCENARIO_TOML.replace("horizon = 100.0", "horizon = 50.0")),
            "paper+edited"
        );
        let bad = ScenarioRequest {
            settings: vec![Setting::parse("controller.guidance.k_y=-1").unwrap()],
            ..ScenarioRequest::paper()
        };
        let e = bad.load().unwrap_err().to_string();
        assert!(
            e.contains("`controller.guidance.k_y` (set by --set controller.guidance.k_y=-1)"),
            "{e}"
        );
        let text = "[time]\nh = -0.01\n".to_string();
        let e = ScenarioRequest {
            source: ScenarioSource::Text {
                text,
                origin: "t.toml".into(),
                base_dir: None,
            },
            ..ScenarioRequest::default()
        }
        .load()
        .unwrap_err()
        .to_string();
        assert!(e.contains("`time.h` at line 2"), "{e}");
    }

    /// A missing file is a read error, not an invalid scenario.
    #[test]
    fn a_missing_file_is_a_read_error() {
        let e = ScenarioRequest::file("/nonexistent/x.toml")
            .load()
            .unwrap_err();
        assert!(matches!(e, LoadError::Read { .. }), "{e}");
        assert!(e
            .to_string()
            .starts_with("cannot read scenario /nonexistent/x.toml"));
    }
}
