//! docs/outputs.md against the code: its `timeseries.csv` table lists exactly the columns the
//! recorder writes, in their order, and its `summary.json` table exactly the key paths of a
//! real summary (issue #12).
//!
//! How the doc is read (keep docs/outputs.md to this rule):
//! - a section runs from the line `## NAME` (the whole line, e.g. `## timeseries.csv`) to the
//!   next line starting with `## ` (its `###` subsections belong to it);
//! - its rows are the lines starting with "| `" (a table row whose first cell starts with a
//!   code span); the row's name is the text between the first two backticks of the line.
//!
//! What is checked:
//! - columns: the names of the rows under `## timeseries.csv` are, in order, the header of a
//!   real run's CSV, which is `echelon_sim::record::header()`, which is `t`, `agent` and the
//!   names of `echelon_sim::record::COLUMNS`: no column missing, no stale row, none twice;
//! - summary keys: the names of the rows under `## summary.json` are the key paths of real
//!   summaries, as a set and without duplicates. The paths come from two short runs of the
//!   paper scenario serialised with serde_json, one that completes and one made to diverge at
//!   once (so that `divergence`, null in the first, shows its keys), flattened to dotted
//!   paths: objects are entered, arrays written `[]` with the keys of all their elements
//!   merged (`agents[].events.heading.mean`), and every other value, null included, is a leaf.
//!   An `Option` field is serialised as null when absent, so its key is there in every run; an
//!   optional *object* shows its inner keys only when a run fills it, so a new one needs a run
//!   here that does (as the divergence has).

// Tests and benchmarks unwrap freely: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use echelon_scenario::scenario::Scenario;
use echelon_sim::engine::{Parallelism, RunStatus};
use echelon_sim::metrics::Summary;
use echelon_sim::record::{header, COLUMNS};
use echelon_sim::session::run_in_memory;
use serde_json::Value;
use std::collections::BTreeSet;

const DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/outputs.md");

/// The row names of section `## {section}` of the doc, in order (the rule at the top).
fn rows(doc: &str, section: &str) -> Vec<String> {
    let heading = format!("## {section}");
    let mut lines = doc.lines().skip_while(|l| l.trim() != heading);
    assert!(
        lines.next().is_some(),
        "docs/outputs.md has no section `{heading}`"
    );
    let names: Vec<String> = lines
        .take_while(|l| !l.starts_with("## "))
        .filter(|l| l.starts_with("| `"))
        .map(|l| match l[3..].split_once('`') {
            Some((name, _)) => name.to_string(),
            None => panic!("a row of `{heading}` without its closing backtick: {l}"),
        })
        .collect();
    assert!(
        !names.is_empty(),
        "section `{heading}` of docs/outputs.md has no rows starting with \"| `\""
    );
    names
}

/// The doc's rows of `section`, read from the file.
fn doc_rows(section: &str) -> Vec<String> {
    let doc = std::fs::read_to_string(DOC).expect("docs/outputs.md is readable");
    rows(&doc, section)
}

/// The names in `a` that are not in `b`.
fn missing<'a>(a: &'a BTreeSet<String>, b: &BTreeSet<String>) -> Vec<&'a str> {
    a.iter()
        .filter(|n| !b.contains(*n))
        .map(String::as_str)
        .collect()
}

/// The names that occur more than once in `names`.
fn duplicates(names: &[String]) -> Vec<&str> {
    let mut seen = BTreeSet::new();
    let mut twice = BTreeSet::new();
    for n in names {
        if !seen.insert(n.as_str()) {
            twice.insert(n.as_str());
        }
    }
    twice.into_iter().collect()
}

/// Adds the dotted key paths of `v` under `prefix` to `out` (the rule at the top).
fn key_paths(v: &Value, prefix: &str, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(map) => {
            for (key, value) in map {
                let path = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                key_paths(value, &path, out);
            }
        }
        Value::Array(items) if !items.is_empty() => {
            for item in items {
                key_paths(item, &format!("{prefix}[]"), out);
            }
        }
        _ => {
            out.insert(prefix.to_string());
        }
    }
}

/// The paper scenario over 1 s, changed by `edit`, run in memory: status, summary, CSV text.
fn short_run(edit: impl FnOnce(&mut Scenario)) -> (RunStatus, Summary, String) {
    let mut s = Scenario::paper();
    s.time.horizon = 1.0;
    edit(&mut s);
    let (status, summary, csv) = run_in_memory(&s.validated().unwrap(), Parallelism::Auto).unwrap();
    (status, summary, String::from_utf8(csv).unwrap())
}

#[test]
fn the_column_table_lists_every_csv_column_in_order() {
    let (status, _, csv) = short_run(|_| {});
    assert_eq!(status, RunStatus::Completed);
    // The header a run writes is `header()`, which is `t`, `agent` and COLUMNS.
    let written: Vec<String> = csv
        .lines()
        .next()
        .expect("the CSV has a header")
        .split(',')
        .map(String::from)
        .collect();
    assert_eq!(written.join(","), header());
    let from_columns: Vec<&str> = ["t", "agent"]
        .into_iter()
        .chain(COLUMNS.iter().map(|(name, _)| *name))
        .collect();
    assert_eq!(written, from_columns);

    let documented = doc_rows("timeseries.csv");
    let (code, doc): (BTreeSet<String>, BTreeSet<String>) = (
        written.iter().cloned().collect(),
        documented.iter().cloned().collect(),
    );
    assert!(
        duplicates(&documented).is_empty(),
        "docs/outputs.md documents these columns twice: {:?}",
        duplicates(&documented)
    );
    assert!(
        missing(&code, &doc).is_empty(),
        "columns of timeseries.csv missing from docs/outputs.md: {:?}",
        missing(&code, &doc)
    );
    assert!(
        missing(&doc, &code).is_empty(),
        "docs/outputs.md documents columns timeseries.csv does not have: {:?}",
        missing(&doc, &code)
    );
    assert_eq!(
        documented, written,
        "docs/outputs.md lists the columns of timeseries.csv in another order"
    );
}

#[test]
fn the_summary_table_lists_every_key_of_summary_json() {
    let (completed, full, _) = short_run(|_| {});
    assert_eq!(completed, RunStatus::Completed);
    assert!(full.divergence.is_none());
    // The followers start away from their slots (Table 1): a 1 mm limit stops the run at once.
    let (diverged, stopped, _) = short_run(|s| s.divergence.max_position_error = 1e-3);
    assert!(
        matches!(diverged, RunStatus::Diverged(_)),
        "expected a divergence, got {diverged:?}"
    );
    assert!(stopped.divergence.is_some());
    // A run with a network fills each follower's `network` object.
    let (_, networked, _) = short_run(|s| {
        s.network = Some(echelon_model::network::NetworkParams::default());
    });
    assert!(networked.agents.iter().all(|a| a.network.is_some()));
    let mut code = BTreeSet::new();
    for summary in [&full, &stopped, &networked] {
        assert!(!summary.agents.is_empty(), "a run without followers");
        key_paths(&serde_json::to_value(summary).unwrap(), "", &mut code);
    }
    // The flattening saw both forms of the divergence and entered the followers.
    for path in ["divergence", "divergence.signal", "agents[].final.t"] {
        assert!(code.contains(path), "{path} is not a key path: {code:?}");
    }

    let documented = doc_rows("summary.json");
    let doc: BTreeSet<String> = documented.iter().cloned().collect();
    assert!(
        duplicates(&documented).is_empty(),
        "docs/outputs.md documents these summary keys twice: {:?}",
        duplicates(&documented)
    );
    assert!(
        missing(&code, &doc).is_empty(),
        "keys of summary.json missing from docs/outputs.md: {:?}",
        missing(&code, &doc)
    );
    assert!(
        missing(&doc, &code).is_empty(),
        "docs/outputs.md documents keys summary.json does not have: {:?}",
        missing(&doc, &code)
    );
}

/// With a `[network]`, the time series adds the columns of the doc's "with a network"
/// section, in order, after the others.
#[test]
fn the_network_columns_are_documented() {
    let (_, _, csv) = short_run(|s| {
        s.network = Some(echelon_model::network::NetworkParams::default());
    });
    let header: Vec<String> = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    let base = 2 + COLUMNS.len();
    assert_eq!(header[..base].join(","), header_of_plain());
    let extra: Vec<String> = echelon_sim::record::NETWORK_COLUMNS
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    assert_eq!(header[base..], extra[..]);
    assert_eq!(doc_rows("timeseries.csv with a network"), extra);
}

fn header_of_plain() -> String {
    header()
}
