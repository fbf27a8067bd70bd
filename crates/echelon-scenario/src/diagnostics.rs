//! Explaining bad scenario files to people: which field, where in the file (line and column),
//! what is allowed, and the nearest valid name for a misspelt key, variant or preset.
//!
//! Two kinds of problem reach this module:
//!
//! * **Parse errors** from serde/`toml` (syntax, unknown keys, wrong types, missing keys).
//!   `toml` gives a byte span; [`SourceMap`] turns it into the dotted path of the key or value
//!   it falls on. Inside the tagged sections (`\[controller\]` by `type`, `\[formation\]` by
//!   `source`, `leader.trajectory` by `type`) serde buffers the table before choosing the
//!   variant, so `toml` can only point at the whole section; there the section is
//!   deserialised again on its own (spans kept) to find the exact key.
//! * **Range errors** ([`ConfigError`]) found by `validate()` after parsing. They carry a
//!   dotted path (`formation.followers\[2\].offset\[0\]`), which [`SourceMap::find`] looks up in
//!   the file; a field not written in the file (a default) is reported as such, with the
//!   nearest enclosing table that is.
//!
//! Nothing here panics on any input: spans are clamped and cut at character boundaries.

use crate::scenario::{FormationSpec, Table1Mode, Table1Preset};
use crate::ConfigError;
use echelon_control::CascadeParams;
use echelon_model::formation::FollowerSpec;
use serde::de::{DeserializeOwned, IntoDeserializer};
use serde::Deserialize;
use std::fmt;
use std::ops::Range;
use toml_edit::{ImDocument, Item, Key, Value};

/// A position in a text file, both counted from 1; the column counts characters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// Line number (1-based).
    pub line: usize,
    /// Column number in characters (1-based).
    pub column: usize,
}

impl Location {
    /// The line and column of byte `offset` in `text` (clamped to the text).
    pub fn of(text: &str, offset: usize) -> Self {
        let offset = floor_char_boundary(text, offset);
        let before = &text[..offset];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        Self {
            line: before.matches('\n').count() + 1,
            column: before[line_start..].chars().count() + 1,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}, column {}", self.line, self.column)
    }
}

fn floor_char_boundary(text: &str, offset: usize) -> usize {
    let mut i = offset.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// A scenario problem explained: the field, where it is, what is wrong and a suggestion.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Dotted path of the offending field (`time.h`, `formation.followers\[1\].offset`), when known.
    pub field: Option<String>,
    /// Where the field (or, if `in_file` is false, its nearest enclosing table) is in the file.
    pub location: Option<Location>,
    /// Whether `field` itself is written in the file (false: a default value, or a missing key).
    pub in_file: bool,
    /// Dotted path of the enclosing entry `location` points at, when `in_file` is false.
    pub nearest: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
    /// The nearest valid name, for a misspelt key, variant or preset.
    pub suggestion: Option<String>,
    /// The offending source line with a caret under the span, ready to print.
    pub excerpt: Option<String>,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.field {
            Some(field) => write!(f, "invalid scenario field `{field}`")?,
            None => write!(f, "invalid TOML")?,
        }
        match (&self.location, self.in_file, &self.nearest) {
            (Some(loc), true, _) => write!(f, " at {loc}")?,
            (Some(loc), false, Some(near)) => {
                write!(f, " (not set in the file; `{near}` is at {loc})")?
            }
            (Some(loc), false, None) => write!(f, " at {loc}")?,
            (None, _, _) if self.field.is_some() => write!(f, " (not set in the file)")?,
            (None, _, _) => {}
        }
        write!(f, ": {}", self.message)?;
        if let Some(s) = &self.suggestion {
            write!(f, "; did you mean `{s}`?")?;
        }
        if let Some(excerpt) = &self.excerpt {
            write!(f, "\n{excerpt}")?;
        }
        Ok(())
    }
}

/// One key or value of a TOML document and where it is.
#[derive(Debug, Clone)]
struct Entry {
    path: String,
    key: Option<Range<usize>>,
    value: Option<Range<usize>>,
}

/// Every key and value of a TOML text with its dotted path and byte span.
pub struct SourceMap<'a> {
    text: &'a str,
    doc: ImDocument<&'a str>,
    entries: Vec<Entry>,
}

impl<'a> SourceMap<'a> {
    /// Parses `text`; `None` if it is not valid TOML.
    pub fn new(text: &'a str) -> Option<Self> {
        let doc = ImDocument::parse(text).ok()?;
        let mut entries = Vec::new();
        walk_table(
            &mut entries,
            "",
            doc.as_table()
                .iter()
                .filter_map(|(k, _)| doc.as_table().get_key_value(k)),
        );
        Some(Self { text, doc, entries })
    }

    /// The span of `path` if it is written in the file (`Ok`), or else the dotted path and span
    /// of its deepest ancestor that is (`Err`, `None` when not even the section is there).
    #[allow(clippy::type_complexity)]
    pub fn find(&self, path: &str) -> Result<Range<usize>, Option<(String, Range<usize>)>> {
        if let Some(span) = self.span_of(path) {
            return Ok(span);
        }
        let mut prefix = path;
        while let Some(cut) = prefix.rfind(['.', '[']) {
            prefix = &prefix[..cut];
            if let Some(span) = self.span_of(prefix) {
                return Err(Some((prefix.to_string(), span)));
            }
        }
        Err(None)
    }

    fn span_of(&self, path: &str) -> Option<Range<usize>> {
        self.entries
            .iter()
            .find(|e| e.path == path)
            .and_then(|e| e.value.clone().or_else(|| e.key.clone()))
    }

    /// The dotted path of the innermost key or value containing byte `offset`.
    pub fn path_at(&self, offset: usize) -> Option<&str> {
        let contains = |r: &Range<usize>| {
            r.start <= offset && (offset < r.end || r.is_empty() && offset == r.start)
        };
        self.entries
            .iter()
            .flat_map(|e| {
                [e.key.as_ref(), e.value.as_ref()]
                    .into_iter()
                    .flatten()
                    .map(move |r| (e, r))
            })
            .filter(|(_, r)| contains(r))
            // Innermost: shortest span; on a tie, the deeper (later) entry.
            .min_by_key(|(e, r)| (r.len(), usize::MAX - e.path.len()))
            .map(|(e, _)| e.path.as_str())
    }

    /// The item at a dotted path without indices (e.g. `leader.trajectory`).
    fn item(&self, path: &str) -> Option<&Item> {
        let mut item = self.doc.as_item();
        for key in path.split('.') {
            item = item.get(key)?;
        }
        Some(item)
    }

    /// Line, column and a caret excerpt for byte range `span`.
    fn excerpt(&self, span: &Range<usize>) -> (Location, String) {
        let start = floor_char_boundary(self.text, span.start);
        let loc = Location::of(self.text, start);
        let line_start = self.text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = self.text[start..]
            .find('\n')
            .map_or(self.text.len(), |i| start + i);
        let line = self.text[line_start..line_end].trim_end_matches('\r');
        let end = floor_char_boundary(self.text, span.end.clamp(start, line_end));
        let width = self.text[start..end].chars().count().max(1);
        let gutter = " ".repeat(loc.line.to_string().len());
        let pad = " ".repeat(loc.column - 1);
        let carets = "^".repeat(width);
        let excerpt = format!(
            "{gutter} |\n{} | {line}\n{gutter} | {pad}{carets}",
            loc.line
        );
        (loc, excerpt)
    }
}

fn key_str(key: &Key) -> String {
    let k = key.get();
    let bare = !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        k.to_string()
    } else {
        format!("{k:?}")
    }
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn walk_table<'k>(
    entries: &mut Vec<Entry>,
    prefix: &str,
    pairs: impl Iterator<Item = (&'k Key, &'k Item)>,
) {
    for (key, item) in pairs {
        walk_item(entries, join(prefix, &key_str(key)), key.span(), item);
    }
}

fn walk_item(entries: &mut Vec<Entry>, path: String, key: Option<Range<usize>>, item: &Item) {
    entries.push(Entry {
        path: path.clone(),
        key,
        value: item.span(),
    });
    match item {
        Item::Table(t) => walk_table(
            entries,
            &path,
            t.iter().filter_map(|(k, _)| t.get_key_value(k)),
        ),
        Item::ArrayOfTables(a) => {
            for (i, t) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                entries.push(Entry {
                    path: p.clone(),
                    key: None,
                    value: t.span(),
                });
                walk_table(
                    entries,
                    &p,
                    t.iter().filter_map(|(k, _)| t.get_key_value(k)),
                );
            }
        }
        Item::Value(v) => walk_value_children(entries, &path, v),
        Item::None => {}
    }
}

fn walk_value_children(entries: &mut Vec<Entry>, path: &str, value: &Value) {
    match value {
        Value::InlineTable(t) => walk_table(
            entries,
            path,
            t.iter().filter_map(|(k, _)| t.get_key_value(k)),
        ),
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                entries.push(Entry {
                    path: p.clone(),
                    key: None,
                    value: v.span(),
                });
                walk_value_children(entries, &p, v);
            }
        }
        _ => {}
    }
}

/// The entry of `candidates` nearest to `name`, if it is near enough to be a likely misspelling
/// (or a common synonym, e.g. `step` or `dt` for `h`).
pub fn suggest<'c>(name: &str, candidates: &[&'c str]) -> Option<&'c str> {
    let norm = |s: &str| s.to_ascii_lowercase().replace(['-', ' '], "_");
    let wanted = norm(name);
    if wanted.is_empty() {
        return None;
    }
    // Same name but for case or separators.
    if let Some(c) = candidates.iter().find(|c| norm(c) == wanted) {
        return Some(c);
    }
    // Words people use for these parameters: (synonym, canonical name).
    const SYNONYMS: &[(&str, &str)] = &[
        ("step", "h"),
        ("dt", "h"),
        ("timestep", "h"),
        ("time_step", "h"),
        ("step_size", "h"),
        ("t_end", "horizon"),
        ("tend", "horizon"),
        ("t_final", "horizon"),
        ("duration", "horizon"),
        ("end", "horizon"),
        ("gamma_bar", "robust_gain"),
        ("xi", "robust_xi"),
        ("sigma", "width"),
        ("n_nodes", "nodes"),
        ("num_nodes", "nodes"),
        ("l", "effectiveness"),
        ("loss", "effectiveness"),
        ("t_f", "onset"),
        ("start", "onset"),
        ("neighbor", "neighbour"),
        ("omega", "omega_n"),
        ("efficiency", "effectiveness"),
    ];
    // A unique candidate the name abbreviates (`switching` for `switching_gain`).
    if wanted.len() >= 3 {
        let mut prefixed = candidates.iter().filter(|c| norm(c).starts_with(&wanted));
        if let (Some(c), None) = (prefixed.next(), prefixed.next()) {
            return Some(c);
        }
    }
    let limit = |len: usize| (len / 3).max(1);
    let mut best: Option<(usize, &'c str)> = None;
    let mut consider = |d: usize, c: &'c str| {
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    };
    for &c in candidates {
        let d = strsim::damerau_levenshtein(&wanted, &norm(c));
        if d <= limit(wanted.chars().count().max(c.len())) {
            consider(d, c);
        }
        for &(syn, canon) in SYNONYMS {
            if canon == c {
                let d = strsim::damerau_levenshtein(&wanted, syn);
                if d <= limit(syn.len()).min(1) {
                    consider(d, c);
                }
            }
        }
    }
    best.map(|(_, c)| c)
}

/// The backticked names in a serde message: the offending one and the expected ones, for
/// "unknown field `x`, expected `a` or `b`" and "unknown variant `x`, expected one of `a`, `b`".
fn unknown_name(message: &str) -> Option<(String, Vec<String>)> {
    let rest = message
        .strip_prefix("unknown field ")
        .or_else(|| message.strip_prefix("unknown variant "))?;
    let mut names = rest.split('`').skip(1).step_by(2).map(str::to_string);
    let bad = names.next()?;
    Some((bad, names.collect()))
}

/// serde's type names in words people use.
fn humanise(message: &str) -> String {
    message
        .replace("expected f64", "expected a number")
        .replace("expected usize", "expected a whole number >= 0")
        .replace("expected u64", "expected a whole number >= 0")
}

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
    probe::<T>(to_value(value)?, format!("{section}.{tag}"), span)
}

/// An error found by deserialising one part of the document on its own.
struct Probe {
    /// Path of the part that was deserialised.
    base: String,
    /// Span of the part, for errors that have none of their own.
    base_span: Option<Range<usize>>,
    /// The error.
    error: toml_edit::de::Error,
}

/// The item as a value (tables become inline tables; spans of their entries are kept).
fn to_value(item: &Item) -> Option<Value> {
    match item.clone() {
        Item::Value(v) => Some(v),
        Item::Table(t) => Some(Value::InlineTable(t.into_inline_table())),
        Item::ArrayOfTables(a) => Some(Value::Array(a.into_array())),
        Item::None => None,
    }
}

fn probe<T: DeserializeOwned>(
    value: Value,
    base: String,
    base_span: Option<Range<usize>>,
) -> Option<Probe> {
    T::deserialize(value.into_deserializer())
        .err()
        .map(|error| Probe {
            base,
            base_span,
            error,
        })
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
            probe::<CascadeParams>(Value::InlineTable(cascade), base.clone(), span.clone()).or_else(
                || {
                    entry.probe(Value::InlineTable(own)).map(|error| Probe {
                        base,
                        base_span: span,
                        error,
                    })
                },
            )
        }
        ("formation", "table1") => probe::<Table1Probe>(value, base, span),
        ("plant", kind) => match crate::registry::plant(kind) {
            Some(entry) => entry.probe(value).map(|error| Probe {
                base,
                base_span: span,
                error,
            }),
            None => probe_tag::<RegisteredName<PlantNames>>(item, "plant", tag),
        },
        ("formation", "generated") => {
            probe::<echelon_model::formation::GeneratedFormation>(value, base, span)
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
                        probe::<FollowerSpec>(v, format!("formation.followers[{k}]"), span)
                    });
                    if found.is_some() {
                        return found;
                    }
                }
            }
            probe::<ExplicitProbe>(value, base, span)
        }
        ("leader.trajectory", "paper") => probe::<PaperProbe>(value, base, span),
        ("leader.trajectory", "straight") => probe::<StraightProbe>(value, base, span),
        _ => None,
    }
}

/// The dotted keys toml_edit records while unwinding (shown as "in `a.b`" without a source).
fn probe_keys(error: &toml_edit::de::Error) -> Option<String> {
    let shown = error.to_string();
    let line = shown.lines().rev().find(|l| l.starts_with("in `"))?;
    Some(line.strip_prefix("in `")?.strip_suffix('`')?.to_string())
}

/// The nearest valid name for the misspelt key or variant an "unknown field/variant" message
/// names, if any.
pub fn suggestion_for(message: &str) -> Option<String> {
    let (bad, expected) = unknown_name(message)?;
    let expected: Vec<&str> = expected.iter().map(String::as_str).collect();
    suggest(&bad, &expected).map(str::to_string)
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
    unknown_name(&message).map(|(_, v)| v).unwrap_or_default()
}

/// Explains a parse error of `text` (`error` is what `toml::from_str` returned for it).
pub fn parse_error(text: &str, error: &toml::de::Error) -> Diagnostic {
    let mut message = error.message().trim().to_string();
    let span = error.span();
    let Some(map) = SourceMap::new(text) else {
        // Not TOML at all: no fields to name, only the position.
        let mut d = Diagnostic {
            field: None,
            location: None,
            in_file: false,
            nearest: None,
            message: message
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect::<Vec<_>>()
                .join("; "),
            suggestion: None,
            excerpt: None,
        };
        if let Some(span) = span {
            let (loc, excerpt) = excerpt_of(text, &span);
            d.location = Some(loc);
            d.excerpt = Some(excerpt);
        }
        return d;
    };
    let mut field = span
        .as_ref()
        .and_then(|s| map.path_at(s.start))
        .map(str::to_string);
    let mut span = span;
    // Inside a tagged section serde lost the position: deserialise the section on its own.
    if let Some(at) = field.clone() {
        for &(section, tag) in TAGGED {
            let inside = at == section
                || at.starts_with(&format!("{section}."))
                || at.starts_with(&format!("{section}["));
            if !inside {
                continue;
            }
            if let Some(p) = probe_section(&map, section, tag) {
                if p.error.message().trim() == message {
                    let own = p.error.span();
                    let located = own
                        .as_ref()
                        .and_then(|s| map.path_at(s.start))
                        .filter(|path| {
                            path.starts_with(p.base.as_str()) && path.len() > p.base.len()
                        });
                    field = Some(match (located, probe_keys(&p.error)) {
                        (Some(path), _) => path.to_string(),
                        (None, Some(keys)) => join(&p.base, &keys),
                        (None, None) => p.base.clone(),
                    });
                    span = own.or(p.base_span);
                }
            }
            break;
        }
    }
    let mut suggestion = None;
    if let Some((bad, expected)) = unknown_name(&message) {
        let expected: Vec<&str> = expected.iter().map(String::as_str).collect();
        suggestion = suggest(&bad, &expected).map(str::to_string);
    }
    let mut in_file = true;
    let mut nearest = None;
    if let (Some(f), Some(missing)) = (
        field.clone(),
        message
            .strip_prefix("missing field `")
            .and_then(|m| m.strip_suffix('`'))
            .map(str::to_string),
    ) {
        // The error points at the table; name the key that should be in it.
        let full = join(&f, &missing);
        for &(section, tag) in TAGGED {
            if f == section && missing == tag {
                let values = tag_values(section, tag);
                if let Some(first) = values.first() {
                    message = format!(
                        "missing field `{tag}`: say which one with e.g. `{tag} = \"{first}\"` (one of {})",
                        values.iter().map(|v| format!("`{v}`")).collect::<Vec<_>>().join(", ")
                    );
                }
            }
        }
        nearest = Some(f);
        field = Some(full);
        in_file = false;
    }
    let (location, excerpt) = match span.as_ref() {
        Some(s) => {
            let (l, e) = map.excerpt(s);
            (Some(l), Some(e))
        }
        None => (None, None),
    };
    Diagnostic {
        field,
        location,
        in_file,
        nearest,
        message: humanise(&message),
        suggestion,
        excerpt,
    }
}

fn excerpt_of(text: &str, span: &Range<usize>) -> (Location, String) {
    // A map of an empty document only provides the text for the excerpt.
    #[allow(clippy::expect_used)] // a constant, parsed by every test that explains an error
    let doc = ImDocument::parse("").expect("the empty document is TOML");
    SourceMap {
        text,
        doc,
        entries: Vec::new(),
    }
    .excerpt(span)
}

/// Explains a range error found by `validate()`, locating its field in `text` when given.
pub fn config_error(text: Option<&str>, error: &ConfigError) -> Diagnostic {
    let mut d = Diagnostic {
        field: Some(error.field.clone()),
        location: None,
        in_file: false,
        nearest: None,
        message: error.reason.clone(),
        suggestion: None,
        excerpt: None,
    };
    if let Some(map) = text.and_then(SourceMap::new) {
        let (span, nearest) = match map.find(&error.field) {
            Ok(span) => (Some(span), None),
            Err(Some((path, span))) => (Some(span), Some(path)),
            Err(None) => (None, None),
        };
        d.in_file = span.is_some() && nearest.is_none();
        d.nearest = nearest;
        if let Some(span) = span {
            let (loc, excerpt) = map.excerpt(&span);
            d.location = Some(loc);
            d.excerpt = Some(excerpt);
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Scenario, ScenarioError};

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
