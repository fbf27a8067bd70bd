//! Reading a scenario's text: serde with the registry's laws and plants, then what the plant
//! names outside the file (airframe files) loaded, and a parse error explained with its field,
//! line and column ([`parse_error`]). The scenario's buffered sections (`[controller]` and
//! `[plant]` by `type`, `[formation]` by `source`, `leader.trajectory` by `type`) are probed on
//! their own to locate an error inside them ([`crate::diagnostics::Sections`]).

use crate::diagnostics::{self, to_value, Diagnostic, Probe, Sections, SourceMap};
use crate::scenario::{
    FormationSpec, Scenario, ScenarioError, Table1Mode, Table1Preset, ValidatedScenario,
    PAPER_SCENARIO_TOML,
};
use echelon_control::CascadeParams;
use echelon_model::formation::FollowerSpec;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use std::ops::Range;
use std::path::Path;
use toml_edit::{Item, Value};

/// The tagged sections of a scenario: (dotted path, tag key).
const TAGGED: &[(&str, &str)] = &[
    ("controller", "type"),
    ("formation", "source"),
    ("leader.trajectory", "type"),
    ("plant", "type"),
];

/// `formation` with `source = "table1"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Table1Probe {
    #[serde(default)]
    preset: Table1Preset,
    #[serde(default)]
    mode: Table1Mode,
}

/// `formation` with `source = "explicit"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct ExplicitProbe {
    followers: Vec<FollowerSpec>,
}

/// `leader.trajectory` with `type = "paper"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PaperProbe {}

/// `leader.trajectory` with `type = "straight"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct StraightProbe {
    x0: f64,
    y0: f64,
    heading: f64,
    speed: f64,
}

/// A list of registered names (laws or plants) and serde's message for one not in it.
trait NameList {
    fn contains(name: &str) -> bool;
    fn unknown(name: &str) -> String;
}

struct LawNames;
impl NameList for LawNames {
    fn contains(name: &str) -> bool {
        crate::registry::law(name).is_some()
    }
    fn unknown(name: &str) -> String {
        crate::controller::unknown_law(name)
    }
}

struct PlantNames;
impl NameList for PlantNames {
    fn contains(name: &str) -> bool {
        crate::registry::plant(name).is_some()
    }
    fn unknown(name: &str) -> String {
        crate::plant::unknown_variant(name)
    }
}

/// A `type` value that must name a registered law or plant: deserialising it on its own
/// locates an unknown name at its value, with the message the section's reader gives.
struct RegisteredName<N>(std::marker::PhantomData<N>);

impl<'de, N: NameList> Deserialize<'de> for RegisteredName<N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        if N::contains(&name) {
            Ok(Self(std::marker::PhantomData))
        } else {
            Err(serde::de::Error::custom(N::unknown(&name)))
        }
    }
}

/// Deserialises the tag of `section` on its own (its value's span kept).
fn probe_tag<T: DeserializeOwned>(item: &Item, section: &str, tag: &str) -> Option<Probe> {
    let value = item.get(tag)?;
    let span = value.span();
    Probe::of::<T>(to_value(value)?, format!("{section}.{tag}"), span)
}

/// Deserialises the tagged section `section` as the variant its tag names.
fn probe_section(map: &SourceMap<'_>, section: &str, tag: &str) -> Option<Probe> {
    let item = map.item(section)?;
    let span = item.span();
    let variant = item.get(tag)?.as_str()?.to_string();
    let mut value = to_value(item)?;
    if let Value::InlineTable(t) = &mut value {
        t.remove(tag);
    }
    let base = section.to_string();
    match (section, variant.as_str()) {
        ("controller", law) => {
            // The shared cascade block first, then the law's own keys (as
            // `ControllerSpec::from_table` reads them).
            let Some(entry) = crate::registry::law(law) else {
                return probe_tag::<RegisteredName<LawNames>>(item, "controller", tag);
            };
            let Value::InlineTable(mut own) = value else {
                return None;
            };
            let mut cascade = toml_edit::InlineTable::new();
            for key in CascadeParams::KEYS {
                if let Some((k, v)) = own.remove_entry(key) {
                    cascade.insert_formatted(&k, v);
                }
            }
            Probe::of::<CascadeParams>(Value::InlineTable(cascade), base.clone(), span.clone())
                .or_else(|| {
                    entry.probe(Value::InlineTable(own)).map(|error| Probe {
                        base,
                        base_span: span,
                        error,
                    })
                })
        }
        ("formation", "table1") => Probe::of::<Table1Probe>(value, base, span),
        ("plant", kind) => match crate::registry::plant(kind) {
            Some(entry) => entry.probe(value).map(|error| Probe {
                base,
                base_span: span,
                error,
            }),
            None => probe_tag::<RegisteredName<PlantNames>>(item, "plant", tag),
        },
        ("formation", "generated") => {
            Probe::of::<echelon_model::formation::GeneratedFormation>(value, base, span)
        }
        ("formation", "explicit") => {
            // Each follower on its own first, so the error carries its index.
            if let Some(followers) = item.get("followers") {
                let elements: Vec<(Option<Range<usize>>, Option<Value>)> = match followers {
                    Item::ArrayOfTables(a) => a
                        .iter()
                        .map(|t| {
                            (
                                t.span(),
                                Some(Value::InlineTable(t.clone().into_inline_table())),
                            )
                        })
                        .collect(),
                    Item::Value(Value::Array(a)) => {
                        a.iter().map(|v| (v.span(), Some(v.clone()))).collect()
                    }
                    _ => Vec::new(),
                };
                for (k, (span, v)) in elements.into_iter().enumerate() {
                    let found = v.and_then(|v| {
                        Probe::of::<FollowerSpec>(v, format!("formation.followers[{k}]"), span)
                    });
                    if found.is_some() {
                        return found;
                    }
                }
            }
            Probe::of::<ExplicitProbe>(value, base, span)
        }
        ("leader.trajectory", "paper") => Probe::of::<PaperProbe>(value, base, span),
        ("leader.trajectory", "straight") => Probe::of::<StraightProbe>(value, base, span),
        _ => None,
    }
}

/// The names a tagged section's tag accepts, read from serde's own error for an unknown one.
fn tag_values(section: &str, tag: &str) -> Vec<String> {
    let text = format!("{tag} = \"?\"");
    let message = match section {
        "controller" => {
            return crate::registry::law_names()
                .iter()
                .map(|n| n.to_string())
                .collect()
        }
        "plant" => {
            return crate::registry::plant_names()
                .iter()
                .map(|n| n.to_string())
                .collect()
        }
        "formation" => toml::from_str::<FormationSpec>(&text).err(),
        "leader.trajectory" => toml::from_str::<echelon_model::reference::Trajectory>(&text).err(),
        _ => None,
    }
    .map(|e| e.message().to_string())
    .unwrap_or_default();
    crate::diagnostics::expected_names(&message)
}

/// The buffered sections of a scenario file.
struct ScenarioSections;

impl Sections for ScenarioSections {
    fn tagged(&self) -> &[(&'static str, &'static str)] {
        TAGGED
    }
    fn probe(&self, map: &SourceMap<'_>, section: &str, tag: &str) -> Option<Probe> {
        probe_section(map, section, tag)
    }
    fn tag_values(&self, section: &str, tag: &str) -> Vec<String> {
        tag_values(section, tag)
    }
}

/// Explains a parse error of the scenario text `text` (`error` is what `toml::from_str`
/// returned for it).
pub fn parse_error(text: &str, error: &toml::de::Error) -> Diagnostic {
    diagnostics::parse_error(text, error, &ScenarioSections)
}

impl Scenario {
    /// The embedded paper scenario (parsed, not validated: it is valid, which a test checks;
    /// [`ValidatedScenario::paper`] for the engine).
    pub fn paper() -> Self {
        #[allow(clippy::expect_used)] // the embedded text is a constant, parsed by a test
        Self::parse_toml(PAPER_SCENARIO_TOML).expect("the embedded paper scenario parses")
    }

    /// Parses and validates a scenario.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let scenario = Self::parse_toml(text)?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Parses a scenario without the range checks (for applying presets before `validate`).
    /// A relative `\[plant\] airframe` path is resolved against the current directory; for
    /// the text of a scenario file use [`Scenario::parse_toml_in`].
    pub fn parse_toml(text: &str) -> Result<Self, ScenarioError> {
        Self::parse_with_base(text, None)
    }

    /// [`Scenario::parse_toml`] for the text of a scenario file in directory `dir`: a relative
    /// `\[plant\] airframe` path is resolved against `dir` (see [`crate::airframe`]).
    pub fn parse_toml_in(text: &str, dir: &Path) -> Result<Self, ScenarioError> {
        Self::parse_with_base(text, Some(dir))
    }

    /// [`Scenario::from_toml`] for the text of a scenario file in directory `dir` (see
    /// [`Scenario::parse_toml_in`]).
    pub fn from_toml_in(text: &str, dir: &Path) -> Result<Self, ScenarioError> {
        let scenario = Self::parse_toml_in(text, dir)?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Parses `text` and loads what its plant names (relative to `dir`, or the current
    /// directory).
    fn parse_with_base(text: &str, dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let mut scenario: Self = toml::from_str(text)
            .map_err(|e| ScenarioError::Parse(parse_error(text, &e).to_string()))?;
        scenario.plant.resolve(dir).map_err(|e| {
            ScenarioError::Parse(
                diagnostics::config_error(Some(text), &e.within("plant")).to_string(),
            )
        })?;
        Ok(scenario)
    }
}

impl ValidatedScenario {
    /// The embedded paper scenario, validated (it is valid, which a test checks).
    pub fn paper() -> Self {
        #[allow(clippy::expect_used)] // the embedded text is a constant, validated by a test
        Scenario::paper()
            .validated()
            .expect("the embedded paper scenario is valid")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostics::{config_error, suggest, Location};
    use crate::scenario::ScenarioError;
    use crate::ConfigError;

    fn parse(text: &str) -> Diagnostic {
        let e = toml::from_str::<Scenario>(text).expect_err("the text is invalid");
        parse_error(text, &e)
    }

    fn at(d: &Diagnostic) -> (usize, usize) {
        let l = d.location.expect("located");
        (l.line, l.column)
    }

    #[test]
    fn locations_count_lines_and_characters() {
        let text = "a = 1\nψ = 2\n";
        assert_eq!(Location::of(text, 0), Location { line: 1, column: 1 });
        assert_eq!(Location::of(text, 6), Location { line: 2, column: 1 });
        // Byte 8 is after the two-byte ψ and the space: column 3.
        assert_eq!(Location::of(text, 9), Location { line: 2, column: 3 });
        // Inside a character and past the end are clamped, not a panic.
        assert_eq!(Location::of(text, 7), Location { line: 2, column: 1 });
        assert_eq!(Location::of(text, 1000).line, 3);
    }

    #[test]
    fn suggestions_find_misspellings_and_synonyms_only() {
        assert_eq!(
            suggest("controler", &["controller", "trigger"]),
            Some("controller")
        );
        assert_eq!(suggest("stepp", &["h", "horizon"]), Some("h"));
        assert_eq!(suggest("dt", &["h", "horizon"]), Some("h"));
        assert_eq!(suggest("T_END", &["h", "horizon"]), Some("horizon"));
        assert_eq!(
            suggest("neighbor", &["initial", "offset", "neighbour", "fault"]),
            Some("neighbour")
        );
        assert_eq!(suggest("Omega-N", &["zeta", "omega_n"]), Some("omega_n"));
        assert_eq!(suggest("diamnd", &["default", "diamond"]), Some("diamond"));
        // Nothing close: no guess.
        assert_eq!(suggest("banana", &["h", "horizon"]), None);
        assert_eq!(suggest("", &["h"]), None);
        assert_eq!(suggest("x", &[]), None);
    }

    #[test]
    fn unknown_keys_get_path_line_and_suggestion() {
        let d = parse("[time]\nstepp = 0.01\n");
        assert_eq!(d.field.as_deref(), Some("time.stepp"));
        assert_eq!(at(&d), (2, 1));
        assert_eq!(d.suggestion.as_deref(), Some("h"));
        let shown = d.to_string();
        assert!(
            shown.contains("`time.stepp` at line 2, column 1"),
            "{shown}"
        );
        assert!(shown.contains("did you mean `h`?"), "{shown}");
        assert!(shown.contains("2 | stepp = 0.01"), "{shown}");

        let d = parse("name = \"x\"\n[controler]\ntype = \"proposed\"\n");
        assert_eq!(d.field.as_deref(), Some("controler"));
        assert_eq!(at(&d), (2, 2));
        assert_eq!(d.suggestion.as_deref(), Some("controller"));
    }

    #[test]
    fn errors_inside_tagged_sections_name_the_exact_key() {
        let d = parse("[controller]\ntype = \"proposed\"\n[controller.guidance]\nk_yy = 2.0\n");
        assert_eq!(d.field.as_deref(), Some("controller.guidance.k_yy"));
        assert_eq!(at(&d), (4, 1));
        assert_eq!(d.suggestion.as_deref(), Some("k_y"));

        let d =
            parse("[controller]\ntype = \"fixed_time_smc\"\n[controller.speed]\nk1 = \"big\"\n");
        assert_eq!(d.field.as_deref(), Some("controller.speed.k1"));
        assert_eq!(at(&d), (4, 6));
        assert!(d.message.contains("expected a number"), "{}", d.message);

        let d = parse("[formation]\nsource = \"table1\"\npreset = \"diamnd\"\n");
        assert_eq!(d.field.as_deref(), Some("formation.preset"));
        assert_eq!(at(&d), (3, 10));
        assert_eq!(d.suggestion.as_deref(), Some("diamond"));

        let text = "[formation]\nsource = \"explicit\"\n\
            [[formation.followers]]\noffset = [1.0, 2.0]\ninitial = { x = 0.0, y = 0.0, psi = 0.0, u = 1.0, r = 0.0 }\n\
            [[formation.followers]]\noffset = [1.0]\ninitial = { x = 0.0, y = 0.0, psi = 0.0, u = 1.0, r = 0.0 }\n";
        let d = parse(text);
        assert_eq!(d.field.as_deref(), Some("formation.followers[1].offset"));
        assert_eq!(at(&d), (7, 10));

        let d = parse("[formation]\nsource = \"generated\"\ncount = 8\nspacnig = 5.0\n");
        assert_eq!(d.field.as_deref(), Some("formation.spacnig"));
        assert_eq!(at(&d), (4, 1));
        assert_eq!(d.suggestion.as_deref(), Some("spacing"));

        let d = parse("[leader]\ntrajectory = { type = \"straight\", x0 = 0.0, y0 = 0.0, heading = 0.0, sped = 1.0 }\n");
        assert_eq!(d.field.as_deref(), Some("leader.trajectory.sped"));
        assert_eq!(d.suggestion.as_deref(), Some("speed"));
        assert_eq!(at(&d).0, 2);
    }

    #[test]
    fn missing_keys_name_the_key_and_its_table() {
        let d = parse("[trigger.yaw]\ngamma = 0.1\n");
        assert_eq!(d.field.as_deref(), Some("trigger.yaw.phi"));
        assert!(!d.in_file);
        assert_eq!(d.location.map(|l| l.line), Some(1));
        let d = parse("[controller.network]\nnodes = 3\n");
        assert_eq!(d.field.as_deref(), Some("controller.type"));
        assert!(
            d.message.contains("`proposed`") && d.message.contains("`fixed_time_smc`"),
            "{}",
            d.message
        );
        let d = parse(
            "[formation]\nsource = \"explicit\"\n[[formation.followers]]\noffset = [1.0, 2.0]\n",
        );
        assert_eq!(d.field.as_deref(), Some("formation.followers[0].initial"));
        assert_eq!(d.location.map(|l| l.line), Some(3));
    }

    #[test]
    fn syntax_errors_have_a_position_but_no_field() {
        let d = parse("[time\nh = 0.01\n");
        assert_eq!(d.field, None);
        assert_eq!(at(&d).0, 1);
        assert!(d.to_string().starts_with("invalid TOML at line 1"), "{d}");
    }

    #[test]
    fn range_errors_are_located_in_the_file() {
        let text =
            "[time]\nh = 0.01\n\n[disturbance]\nd_u = [{ amplitude = 0.3 }, { amplitude = nan }]\n";
        let Err(ScenarioError::Invalid(e)) = Scenario::from_toml(text) else {
            panic!("a range error")
        };
        let d = config_error(Some(text), &e);
        assert_eq!(d.field.as_deref(), Some("disturbance.d_u[1].amplitude"));
        assert!(d.in_file);
        assert_eq!(at(&d), (5, 43));
        // A default (not in the file) is said to be one, with the nearest table that is.
        let e = ConfigError::new("controller.yaw_rate.robust_gain", "too small");
        let d = config_error(Some("[controller]\ntype = \"proposed\"\n"), &e);
        assert!(!d.in_file);
        assert_eq!(d.nearest.as_deref(), Some("controller"));
        assert!(
            d.to_string()
                .contains("(not set in the file; `controller` is at line 1, column 1)"),
            "{d}"
        );
        let d = config_error(Some(""), &e);
        assert!(d.to_string().contains("(not set in the file)"), "{d}");
    }
}
