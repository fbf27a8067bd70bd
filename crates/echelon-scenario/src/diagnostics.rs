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
//! This module knows no scenario: the scenario's own sections are described to it by
//! [`Sections`] (`crate::parse`). Nothing here panics on any input: spans are clamped and cut
//! at character boundaries.

use crate::ConfigError;
use serde::de::{DeserializeOwned, IntoDeserializer};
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
        self.write_as(f, "scenario")
    }
}

impl Diagnostic {
    /// The message for a field of a `noun` file (`campaign`): "invalid campaign field `…`".
    pub fn describe(&self, noun: &str) -> String {
        struct As<'a>(&'a Diagnostic, &'a str);
        impl fmt::Display for As<'_> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                self.0.write_as(f, self.1)
            }
        }
        As(self, noun).to_string()
    }

    fn write_as(&self, f: &mut fmt::Formatter<'_>, noun: &str) -> fmt::Result {
        match &self.field {
            Some(field) => write!(f, "invalid {noun} field `{field}`")?,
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
    pub fn item(&self, path: &str) -> Option<&Item> {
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

/// The names an "unknown field/variant …, expected …" message lists.
pub fn expected_names(message: &str) -> Vec<String> {
    unknown_name(message).map(|(_, v)| v).unwrap_or_default()
}

/// The nearest valid name for the misspelt key or variant an "unknown field/variant" message
/// names, if any.
pub fn suggestion_for(message: &str) -> Option<String> {
    let (bad, expected) = unknown_name(message)?;
    let expected: Vec<&str> = expected.iter().map(String::as_str).collect();
    suggest(&bad, &expected).map(str::to_string)
}

/// The sections of a document whose tables serde buffers before reading them (tagged enums,
/// type-erased plug-ins), where `toml` can only point at the whole section: a parse error
/// inside one is located by deserialising the section on its own ([`Probe`]).
pub trait Sections {
    /// The sections: (dotted path, tag key).
    fn tagged(&self) -> &[(&'static str, &'static str)];
    /// Deserialises `section` on its own as what its tag names; the error, if any.
    fn probe(&self, map: &SourceMap<'_>, section: &str, tag: &str) -> Option<Probe>;
    /// The names the tag of `section` accepts.
    fn tag_values(&self, section: &str, tag: &str) -> Vec<String>;
}

/// A document without such sections (an airframe file).
pub struct NoSections;

impl Sections for NoSections {
    fn tagged(&self) -> &[(&'static str, &'static str)] {
        &[]
    }
    fn probe(&self, _: &SourceMap<'_>, _: &str, _: &str) -> Option<Probe> {
        None
    }
    fn tag_values(&self, _: &str, _: &str) -> Vec<String> {
        Vec::new()
    }
}

/// An error found by deserialising one part of the document on its own.
pub struct Probe {
    /// Path of the part that was deserialised.
    pub base: String,
    /// Span of the part, for errors that have none of their own.
    pub base_span: Option<Range<usize>>,
    /// The error.
    pub error: toml_edit::de::Error,
}

impl Probe {
    /// Deserialises `value` (a part of the document at `base`, spanning `base_span`) as `T`;
    /// the probe of its error, if any.
    pub fn of<T: DeserializeOwned>(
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
}

/// The item as a value (tables become inline tables; spans of their entries are kept).
pub fn to_value(item: &Item) -> Option<Value> {
    match item.clone() {
        Item::Value(v) => Some(v),
        Item::Table(t) => Some(Value::InlineTable(t.into_inline_table())),
        Item::ArrayOfTables(a) => Some(Value::Array(a.into_array())),
        Item::None => None,
    }
}

/// The dotted keys toml_edit records while unwinding (shown as "in `a.b`" without a source).
fn probe_keys(error: &toml_edit::de::Error) -> Option<String> {
    let shown = error.to_string();
    let line = shown.lines().rev().find(|l| l.starts_with("in `"))?;
    Some(line.strip_prefix("in `")?.strip_suffix('`')?.to_string())
}

/// Explains a parse error of `text` (`error` is what `toml::from_str` returned for it), with
/// the buffered `sections` of its document format probed on their own.
pub fn parse_error(text: &str, error: &toml::de::Error, sections: &dyn Sections) -> Diagnostic {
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
        for &(section, tag) in sections.tagged() {
            let inside = at == section
                || at.starts_with(&format!("{section}."))
                || at.starts_with(&format!("{section}["));
            if !inside {
                continue;
            }
            if let Some(p) = sections.probe(&map, section, tag) {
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
        for &(section, tag) in sections.tagged() {
            if f == section && missing == tag {
                let values = sections.tag_values(section, tag);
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

/// The field and the place a scenario message names, read back from the text that
/// [`Diagnostic`] (`invalid scenario field `F` at line L, column C: …`, `invalid TOML at …`)
/// and [`ConfigError`] write, wherever the message embeds it (after `scenario FILE: `):
/// `(field, location)`. The location is the field's, or that of the nearest entry written in
/// the file when the field is not (`(not set in the file; `N` is at …)`); `None` when the
/// message gives none (a field set by `--set`, a value left at its default). For programs
/// that hand the message on with its parts (the Python package's `ScenarioError`).
pub fn reported_place(message: &str) -> (Option<String>, Option<Location>) {
    const FIELD: &str = "invalid scenario field `";
    const TOML: &str = "invalid TOML";
    let field_at = message.find(FIELD);
    let toml_at = message.find(TOML);
    let (field, rest) = match (field_at, toml_at) {
        (Some(f), t) if t.is_none_or(|t| f < t) => {
            let after = &message[f + FIELD.len()..];
            match after.find('`') {
                Some(end) => (Some(after[..end].to_string()), &after[end + 1..]),
                None => return (None, None),
            }
        }
        (_, Some(t)) => (None, &message[t + TOML.len()..]),
        _ => return (None, None),
    };
    let location = if let Some(at) = rest.strip_prefix(" at ") {
        read_location(at)
    } else if let Some(near) = rest.strip_prefix(" (not set in the file; `") {
        near.find("` is at ")
            .and_then(|i| read_location(&near[i + "` is at ".len()..]))
    } else {
        None
    };
    (field, location)
}

/// The [`Location`] at the start of `text` as its `Display` writes it.
fn read_location(text: &str) -> Option<Location> {
    let number = |s: &str| -> Option<(usize, usize)> {
        let digits = s.bytes().take_while(u8::is_ascii_digit).count();
        s[..digits].parse().ok().map(|n| (n, digits))
    };
    let rest = text.strip_prefix("line ")?;
    let (line, used) = number(rest)?;
    let rest = rest[used..].strip_prefix(", column ")?;
    let (column, _) = number(rest)?;
    Some(Location { line, column })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every form a [`Diagnostic`] writes reads back to its field and place, behind the prefix
    /// the loader puts before it; a located reason does not count as the field's place.
    #[test]
    fn a_written_diagnostic_reads_back_to_its_field_and_place() {
        let loc = Location {
            line: 4,
            column: 12,
        };
        let base = Diagnostic {
            field: Some("formation.followers[2].offset".into()),
            location: Some(loc),
            in_file: true,
            nearest: None,
            message: "airframe `x` at line 12, column 8: must be > 0".into(),
            suggestion: Some("offset".into()),
            excerpt: Some("  4 | offset = 1\n    |          ^".into()),
        };
        let not_in_file = Diagnostic {
            in_file: false,
            nearest: Some("formation".into()),
            ..base.clone()
        };
        let default = Diagnostic {
            location: None,
            in_file: false,
            ..base.clone()
        };
        let toml = Diagnostic {
            field: None,
            ..base.clone()
        };
        for (d, field, place) in [
            (&base, base.field.clone(), Some(loc)),
            (&not_in_file, base.field.clone(), Some(loc)),
            (&default, base.field.clone(), None),
            (&toml, None, Some(loc)),
        ] {
            let message = format!("scenario /tmp/x.toml (after the presets robust): {d}");
            assert_eq!(reported_place(&message), (field, place), "{message}");
        }
        let set =
            "scenario paper: invalid scenario field `time.h` (set by --set time.h=-1): must be > 0";
        assert_eq!(reported_place(set), (Some("time.h".into()), None));
        let e = ConfigError::new("preset", "unknown preset `robst`");
        assert_eq!(
            reported_place(&e.to_string()),
            (Some("preset".into()), None)
        );
        assert_eq!(
            reported_place("cannot read scenario x: not UTF-8"),
            (None, None)
        );
    }
}
