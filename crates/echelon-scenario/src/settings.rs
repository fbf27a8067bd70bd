//! Dotted-key settings: `--set controller.heading.k1=5` changes any key of a scenario by its
//! path, as campaigns change the keys along their axes.
//!
//! A setting is applied to the scenario's TOML form (the table `scenario.toml` would hold,
//! generated formations kept as generators) and the result is read back through the ordinary
//! parser, so a bad key or value gets the same checks and messages as in a file. Paths are
//! dot-separated keys with `[k]` for an element of an array (`formation.followers[2].offset`);
//! the value is a TOML value (`5`, `0.1`, `true`, `"robust"`, `[1.0, 2.0]`, `{ type = "paper" }`),
//! and a bare word that is not one is taken as a string (`--set controller.guidance.mode=robust`).

use crate::scenario::Scenario;
use serde::Deserialize;
use std::fmt;
use std::path::Path;

/// One segment of a key path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathSegment {
    /// A key of a table.
    Key(String),
    /// An element of an array.
    Index(usize),
}

/// A dotted key path such as `formation.followers[2].offset`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyPath(pub Vec<PathSegment>);

impl KeyPath {
    /// Parses `a.b[3].c`; keys are made of letters, digits, `_` and `-`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut segments = Vec::new();
        for part in text.split('.') {
            let (key, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            let valid = |k: &str| {
                !k.is_empty()
                    && k.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            };
            if !valid(key) {
                return Err(format!(
                    "`{text}` is not a key path (expected keys such as `controller.heading.k1` or `formation.followers[0].offset`)"
                ));
            }
            segments.push(PathSegment::Key(key.to_string()));
            while let Some(inner) = rest.strip_prefix('[') {
                let Some(end) = inner.find(']') else {
                    return Err(format!("`{text}`: unclosed `[`"));
                };
                let index = inner[..end]
                    .parse::<usize>()
                    .map_err(|_| format!("`{text}`: `[{}]` is not an index", &inner[..end]))?;
                segments.push(PathSegment::Index(index));
                rest = &inner[end + 1..];
            }
            if !rest.is_empty() {
                return Err(format!("`{text}` is not a key path"));
            }
        }
        Ok(Self(segments))
    }

    /// The value at this path in `table`, if there is one.
    pub fn get<'t>(&self, table: &'t toml::Table) -> Option<&'t toml::Value> {
        let (PathSegment::Key(first), rest) = self.0.split_first()? else {
            return None;
        };
        let mut value = table.get(first)?;
        for segment in rest {
            value = match (segment, value) {
                (PathSegment::Key(k), toml::Value::Table(t)) => t.get(k)?,
                (PathSegment::Index(i), toml::Value::Array(a)) => a.get(*i)?,
                _ => return None,
            };
        }
        Some(value)
    }

    /// Whether `field` (a dotted path as errors name it) is this path or lies inside it.
    pub fn covers(&self, field: &str) -> bool {
        let me = self.to_string();
        field == me
            || field
                .strip_prefix(&me)
                .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                PathSegment::Key(k) if i == 0 => write!(f, "{k}")?,
                PathSegment::Key(k) => write!(f, ".{k}")?,
                PathSegment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// One `KEY=VALUE` setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The key's path.
    pub path: KeyPath,
    /// The value.
    pub value: toml::Value,
    /// The setting as given (for messages).
    pub text: String,
}

impl Setting {
    /// Parses `KEY=VALUE`: the value is a TOML value, or a string when it is not one.
    pub fn parse(text: &str) -> Result<Self, String> {
        let Some((key, value)) = text.split_once('=') else {
            return Err(format!("`{text}` is not KEY=VALUE"));
        };
        let path = KeyPath::parse(key.trim())?;
        let value = value.trim();
        if value.is_empty() {
            return Err(format!("`{text}` has no value"));
        }
        Ok(Self {
            path,
            value: parse_value(value),
            text: text.to_string(),
        })
    }

    /// The setting `path` = `value`.
    pub fn new(path: KeyPath, value: toml::Value) -> Self {
        let text = format!("{path}={value}");
        Self { path, value, text }
    }

    /// Writes the value into `table`, creating the tables on the way; an index must name an
    /// existing element.
    pub fn write(&self, table: &mut toml::Table) -> Result<(), String> {
        let mut root = toml::Value::Table(std::mem::take(table));
        let written = write_at(&mut root, &self.path.0, 0, &self.value);
        if let toml::Value::Table(t) = root {
            *table = t;
        }
        written
    }
}

/// Writes `value` at `segments[at..]` below `here` (which `segments[..at]` named).
fn write_at(
    here: &mut toml::Value,
    segments: &[PathSegment],
    at: usize,
    value: &toml::Value,
) -> Result<(), String> {
    let Some(segment) = segments.get(at) else {
        *here = value.clone();
        return Ok(());
    };
    let parent = || KeyPath(segments[..at].to_vec());
    match (here, segment) {
        (toml::Value::Table(t), PathSegment::Key(k)) => {
            // A missing table or array on the way is created (an array only to be indexed,
            // which then fails: indices name existing elements).
            let next = t
                .entry(k.clone())
                .or_insert_with(|| match segments.get(at + 1) {
                    Some(PathSegment::Index(_)) => toml::Value::Array(Vec::new()),
                    _ => toml::Value::Table(toml::Table::new()),
                });
            write_at(next, segments, at + 1, value)
        }
        (toml::Value::Array(a), PathSegment::Index(n)) => {
            let len = a.len();
            match a.get_mut(*n) {
                Some(element) => write_at(element, segments, at + 1, value),
                None => Err(format!(
                    "`{}` has {len} elements; there is no element [{n}]",
                    parent()
                )),
            }
        }
        (other, PathSegment::Key(k)) => Err(format!(
            "`{}` is a {}, not a table with key `{k}`",
            parent(),
            other.type_str()
        )),
        (other, PathSegment::Index(_)) => Err(format!(
            "`{}` is a {}, not an array",
            parent(),
            other.type_str()
        )),
    }
}

impl std::str::FromStr for Setting {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::parse(s)
    }
}

/// A TOML value, or the text as a string when it is not one.
fn parse_value(text: &str) -> toml::Value {
    #[derive(Deserialize)]
    struct Holder {
        v: toml::Value,
    }
    match toml::from_str::<Holder>(&format!("v = {text}")) {
        Ok(h) => h.v,
        Err(_) => toml::Value::String(text.to_string()),
    }
}

/// Why settings could not be applied.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingError {
    /// The setting as given.
    pub setting: String,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for SettingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "--set {}: {}", self.setting, self.reason)
    }
}

impl std::error::Error for SettingError {}

/// `scenario` with `settings` applied in order, read back through the parser (relative
/// airframe paths against `base_dir`). Not validated.
///
/// Setting `controller.type` or `plant.type` to another law or plant starts that section from
/// the new one's defaults (the controller keeps its cascade block: guidance, filters,
/// envelope), as writing the new `type` into a file would mean.
pub fn apply(
    scenario: &Scenario,
    settings: &[Setting],
    base_dir: Option<&Path>,
) -> Result<Scenario, SettingError> {
    let Some(first) = settings.first() else {
        return Ok(scenario.clone());
    };
    let table = toml::Table::try_from(scenario).map_err(|e| SettingError {
        setting: first.text.clone(),
        reason: format!("the scenario has no TOML form: {e}"),
    })?;
    apply_to_table(&table, settings, base_dir)
}

/// [`apply`] to a scenario's TOML form (`toml::Table::try_from(&scenario)`), which a caller
/// applying many sets of settings to one scenario (a campaign) converts once.
pub fn apply_to_table(
    base: &toml::Table,
    settings: &[Setting],
    base_dir: Option<&Path>,
) -> Result<Scenario, SettingError> {
    let fail = |s: &Setting, reason: String| SettingError {
        setting: s.text.clone(),
        reason,
    };
    let read = |table: &toml::Table| Scenario::deserialize(toml::Value::Table(table.clone()));
    // Every setting written, then the result read once: the same scenario as reading back
    // after each (they all write into the one table), at a fraction of the cost.
    let mut table = base.clone();
    let mut written = true;
    for s in settings {
        switch_section(&mut table, s);
        if s.write(&mut table).is_err() {
            written = false;
            break;
        }
    }
    if written {
        if let Ok(mut result) = read(&table) {
            let last = settings.last();
            result.plant.resolve(base_dir).map_err(|e| SettingError {
                setting: last.map(|s| s.text.clone()).unwrap_or_default(),
                reason: e.within("plant").to_string(),
            })?;
            return Ok(result);
        }
    }
    // Something is wrong: again one setting at a time, so the error names the one.
    let mut table = base.clone();
    let mut result = read(&table).map_err(|e| SettingError {
        setting: String::new(),
        reason: format!("the scenario does not read back: {e}"),
    })?;
    for s in settings {
        switch_section(&mut table, s);
        s.write(&mut table).map_err(|r| fail(s, r))?;
        result = read(&table).map_err(|e| fail(s, explain(&e, &s.path)))?;
        result
            .plant
            .resolve(base_dir)
            .map_err(|e| fail(s, e.within("plant").to_string()))?;
    }
    Ok(result)
}

/// Before `setting` writes a new `type` into `controller` or `plant`, keeps only what the new
/// law or plant shares with the old one (the controller's cascade block).
fn switch_section(table: &mut toml::Table, setting: &Setting) {
    let [PathSegment::Key(section), PathSegment::Key(key)] = setting.path.0.as_slice() else {
        return;
    };
    if key != "type" || !(section == "controller" || section == "plant") {
        return;
    }
    let Some(toml::Value::Table(current)) = table.get_mut(section.as_str()) else {
        return;
    };
    let same = current.get("type") == Some(&setting.value)
        || (current.get("type").is_none()
            && section == "plant"
            && setting.value.as_str() == Some(crate::registry::default_plant().name));
    if same {
        return;
    }
    let keep: &[&str] = if section == "controller" {
        &echelon_control::CascadeParams::KEYS
    } else {
        &[]
    };
    current.retain(|k, _| keep.contains(&k));
}

/// A readable message for a setting the parser refused: serde's words, with a "did you mean"
/// for a misspelt key.
fn explain(error: &toml::de::Error, path: &KeyPath) -> String {
    let message = error.message().trim().to_string();
    let hint = crate::diagnostics::suggestion_for(&message)
        .map(|s| format!("; did you mean `{s}`?"))
        .unwrap_or_default();
    format!("`{path}`: {message}{hint}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_control::guidance::GuidanceMode;
    use echelon_control::ProposedParams;

    /// Paths parse into keys and indices and print back as written.
    #[test]
    fn a_path_reads_what_a_setting_writes() {
        let mut table = toml::Table::try_from(Scenario::paper().resolved()).unwrap();
        for text in [
            "formation.followers[2].offset[0]=7.5",
            "controller.heading.k1=3.0",
            "name=\"x\"",
        ] {
            let s = Setting::parse(text).unwrap();
            assert_ne!(s.path.get(&table), Some(&s.value), "{text} already set");
            s.write(&mut table).unwrap();
            assert_eq!(s.path.get(&table), Some(&s.value), "{text}");
        }
        for missing in ["formation.followers[9].offset", "time.nope", "time.h[0]"] {
            assert_eq!(
                KeyPath::parse(missing).unwrap().get(&table),
                None,
                "{missing}"
            );
        }
    }

    #[test]
    fn key_paths_parse_and_print() {
        let p = KeyPath::parse("formation.followers[2].offset[0]").unwrap();
        assert_eq!(
            p.0,
            [
                PathSegment::Key("formation".into()),
                PathSegment::Key("followers".into()),
                PathSegment::Index(2),
                PathSegment::Key("offset".into()),
                PathSegment::Index(0)
            ]
        );
        assert_eq!(p.to_string(), "formation.followers[2].offset[0]");
        assert!(p.covers("formation.followers[2].offset[0]"));
        assert!(KeyPath::parse("controller")
            .unwrap()
            .covers("controller.heading.k1"));
        assert!(!KeyPath::parse("controller.heading")
            .unwrap()
            .covers("controller.headings"));
        for bad in ["", "a..b", "a[", "a[x]", "a]b", "a b"] {
            assert!(KeyPath::parse(bad).is_err(), "{bad:?}");
        }
    }

    /// Values are TOML, or strings when they are not.
    #[test]
    fn values_are_toml_or_strings() {
        let s = Setting::parse("controller.heading.k1=5").unwrap();
        assert_eq!(s.value, toml::Value::Integer(5));
        let s = Setting::parse("time.h = 0.005").unwrap();
        assert_eq!(s.value, toml::Value::Float(0.005));
        let s = Setting::parse("controller.guidance.mode=robust").unwrap();
        assert_eq!(s.value, toml::Value::String("robust".into()));
        let s = Setting::parse("x=[1, 2]").unwrap();
        assert!(matches!(s.value, toml::Value::Array(ref a) if a.len() == 2));
        assert!(Setting::parse("novalue").is_err());
        assert!(Setting::parse("k=").is_err());
    }

    /// A setting changes exactly its key; the rest of the scenario is unchanged.
    #[test]
    fn a_setting_changes_its_key_only() {
        let base = Scenario::paper();
        let set = |texts: &[&str]| {
            let settings: Vec<Setting> = texts.iter().map(|t| Setting::parse(t).unwrap()).collect();
            apply(&base, &settings, None)
        };
        let s = set(&["controller.heading.k1=5", "controller.guidance.mode=robust"]).unwrap();
        let p = s.controller.params::<ProposedParams>().unwrap();
        assert_eq!(p.heading.k1, 5.0);
        assert_eq!(s.controller.guidance().mode, GuidanceMode::Robust);
        let mut expected = base.clone();
        expected.controller.cascade.guidance.mode = GuidanceMode::Robust;
        expected
            .controller
            .params_mut::<ProposedParams>()
            .unwrap()
            .heading
            .k1 = 5.0;
        assert_eq!(s, expected);
        // No settings: the scenario itself.
        assert_eq!(apply(&base, &[], None).unwrap(), base);
        // A law switch takes the new law's defaults and keeps the cascade block.
        let smc = set(&[
            "controller.guidance.k_y=3",
            "controller.type=fixed_time_smc",
        ])
        .unwrap();
        assert_eq!(smc.controller.name(), "fixed_time_smc");
        assert_eq!(smc.controller.guidance().k_y, 3.0);
        assert_eq!(
            smc.controller
                .params::<echelon_control::baseline::FixedTimeSmcParams>(),
            Some(&Default::default())
        );
        // A plant switch likewise, and back.
        let fw = set(&["plant.type=fixed_wing", "plant.altitude=50"]).unwrap();
        assert_eq!(fw.plant.name(), "fixed_wing");
        let back = apply(
            &fw,
            &[Setting::parse("plant.type=point_mass").unwrap()],
            None,
        )
        .unwrap();
        assert!(back.plant.is_point_mass());
    }

    /// Misspelt keys and wrong values are refused naming the setting, with a suggestion.
    #[test]
    fn bad_settings_name_the_setting() {
        let base = Scenario::paper();
        let e = apply(
            &base,
            &[Setting::parse("controller.heading.k11=5").unwrap()],
            None,
        )
        .unwrap_err();
        assert_eq!(e.setting, "controller.heading.k11=5");
        assert!(e.reason.contains("unknown field `k11`"), "{e}");
        assert!(e.reason.contains("did you mean `k1`?"), "{e}");
        let e = apply(&base, &[Setting::parse("time.h=fast").unwrap()], None).unwrap_err();
        assert!(e.reason.contains("invalid type"), "{e}");
        let e = apply(&base, &[Setting::parse("time.h.x=1").unwrap()], None).unwrap_err();
        assert!(e.reason.contains("not a table"), "{e}");
        // Indices name existing elements of an array, here the explicit followers.
        let mut explicit = base.clone();
        explicit.formation = crate::scenario::FormationSpec::Explicit {
            followers: base.followers(),
        };
        let s = apply(
            &explicit,
            &[Setting::parse("formation.followers[1].initial.u=3").unwrap()],
            None,
        )
        .unwrap();
        assert_eq!(s.followers()[1].initial.u, 3.0);
        assert_eq!(s.followers()[0], explicit.followers()[0]);
        let e = apply(
            &explicit,
            &[Setting::parse("formation.followers[9].initial.u=3").unwrap()],
            None,
        )
        .unwrap_err();
        assert!(
            e.reason.contains("has 3 elements; there is no element [9]"),
            "{e}"
        );
        let e = apply(&base, &[Setting::parse("time[0]=1").unwrap()], None).unwrap_err();
        assert!(e.reason.contains("not an array"), "{e}");
    }
}
