//! A campaign's results as one flat table, one row per run × agent (the fleet, agent 0,
//! first): the run's identity and status, its values (the axes' and its draws'), and one
//! column per metric. What `echelon campaign export` writes, as CSV here or as Parquet (in
//! `echelon-columnar`), for pandas, polars or DuckDB.

use crate::store::{Store, StoreError};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The values of one column.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    /// Unsigned integers (run, point, replicate, seed).
    U64(Vec<u64>),
    /// Integers (agent).
    I64(Vec<i64>),
    /// Numbers; `None` is missing (a metric that is null, a value a run does not set).
    F64(Vec<Option<f64>>),
    /// Text; `None` is missing.
    Str(Vec<Option<String>>),
}

impl ColumnData {
    /// Its number of rows.
    pub fn len(&self) -> usize {
        match self {
            ColumnData::U64(v) => v.len(),
            ColumnData::I64(v) => v.len(),
            ColumnData::F64(v) => v.len(),
            ColumnData::Str(v) => v.len(),
        }
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `i` as CSV text (empty when missing; text quoted when it needs to be).
    fn csv_cell(&self, i: usize) -> String {
        match self {
            ColumnData::U64(v) => v[i].to_string(),
            ColumnData::I64(v) => v[i].to_string(),
            ColumnData::F64(v) => v[i].map(|x| x.to_string()).unwrap_or_default(),
            ColumnData::Str(v) => v[i].as_deref().map(csv_quote).unwrap_or_default(),
        }
    }
}

/// `text` as a CSV field (RFC 4180: quoted when it holds a comma, a quote or a line break).
fn csv_quote(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// A named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Its name.
    pub name: String,
    /// Its values.
    pub data: ColumnData,
}

/// Columns of equal length.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// The columns, in order.
    pub columns: Vec<Column>,
}

impl Table {
    /// Its number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.data.len())
    }

    /// The table as CSV, a header line then one line per row.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        let names: Vec<String> = self.columns.iter().map(|c| csv_quote(&c.name)).collect();
        s.push_str(&names.join(","));
        s.push('\n');
        for i in 0..self.rows() {
            let cells: Vec<String> = self.columns.iter().map(|c| c.data.csv_cell(i)).collect();
            let _ = writeln!(s, "{}", cells.join(","));
        }
        s
    }
}

/// The prefix of the value columns (`value.trigger.yaw.gamma`), which keeps them apart from
/// the metric columns (`tracking.iae_y`).
pub const VALUE_PREFIX: &str = "value.";

/// One run's metrics: agent → metric → value.
type RunValues = BTreeMap<usize, BTreeMap<String, Option<f64>>>;

/// The store's results as one table: `run`, `point`, `replicate`, `seed`, `status`, `agent`,
/// then `value.KEY` for every key a run sets (numbers, or text), then every metric.
pub fn results(store: &Store) -> Result<Table, StoreError> {
    let runs = store.runs()?;
    let metrics = store.metrics()?;
    // Per run: agent → metric → value.
    let mut by_run: BTreeMap<u64, RunValues> = BTreeMap::new();
    let mut metric_names: Vec<String> = Vec::new();
    for (run, row) in metrics {
        if !metric_names.contains(&row.metric) {
            metric_names.push(row.metric.clone());
        }
        by_run
            .entry(run)
            .or_default()
            .entry(row.agent)
            .or_default()
            .insert(row.metric, row.value);
    }
    // The value keys, in first-seen order, and whether each is numeric everywhere.
    let values: Vec<serde_json::Map<String, Value>> = runs
        .iter()
        .map(|r| match serde_json::from_str(&r.values) {
            Ok(Value::Object(m)) => m,
            _ => serde_json::Map::new(),
        })
        .collect();
    let mut keys: Vec<(String, bool)> = Vec::new();
    for m in &values {
        for (k, v) in m {
            match keys.iter_mut().find(|(name, _)| name == k) {
                Some((_, numeric)) => *numeric &= v.is_number(),
                None => keys.push((k.clone(), v.is_number())),
            }
        }
    }
    let (mut run, mut point, mut replicate, mut seed) = (vec![], vec![], vec![], vec![]);
    let (mut status, mut agent) = (vec![], vec![]);
    let mut value_cols: Vec<ColumnData> = keys
        .iter()
        .map(|(_, numeric)| {
            if *numeric {
                ColumnData::F64(vec![])
            } else {
                ColumnData::Str(vec![])
            }
        })
        .collect();
    let mut metric_cols: Vec<Vec<Option<f64>>> = vec![Vec::new(); metric_names.len()];
    for (r, vals) in runs.iter().zip(&values) {
        let agents = by_run.get(&r.run);
        // An invalid run has no metrics: one row, the fleet's, with its status.
        let ids: Vec<usize> = match agents {
            Some(a) => a.keys().copied().collect(),
            None => vec![0],
        };
        for id in ids {
            run.push(r.run);
            point.push(r.point);
            replicate.push(r.replicate);
            seed.push(r.seed);
            status.push(Some(r.outcome.name().to_string()));
            agent.push(id as i64);
            for ((k, _), col) in keys.iter().zip(value_cols.iter_mut()) {
                let v = vals.get(k);
                match col {
                    ColumnData::F64(c) => c.push(v.and_then(Value::as_f64)),
                    ColumnData::Str(c) => c.push(v.map(|v| match v {
                        Value::String(s) => s.clone(),
                        other => other.to_string(),
                    })),
                    _ => {}
                }
            }
            let row = agents.and_then(|a| a.get(&id));
            for (name, col) in metric_names.iter().zip(metric_cols.iter_mut()) {
                col.push(row.and_then(|m| m.get(name).copied().flatten()));
            }
        }
    }
    let mut columns = vec![
        Column {
            name: "run".into(),
            data: ColumnData::U64(run),
        },
        Column {
            name: "point".into(),
            data: ColumnData::U64(point),
        },
        Column {
            name: "replicate".into(),
            data: ColumnData::U64(replicate),
        },
        Column {
            name: "seed".into(),
            data: ColumnData::U64(seed),
        },
        Column {
            name: "status".into(),
            data: ColumnData::Str(status),
        },
        Column {
            name: "agent".into(),
            data: ColumnData::I64(agent),
        },
    ];
    for ((k, _), data) in keys.into_iter().zip(value_cols) {
        columns.push(Column {
            name: format!("{VALUE_PREFIX}{k}"),
            data,
        });
    }
    for (name, data) in metric_names.into_iter().zip(metric_cols) {
        columns.push(Column {
            name,
            data: ColumnData::F64(data),
        });
    }
    Ok(Table { columns })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricRow;
    use crate::store::{RunOutcome, RunRecord};

    #[test]
    fn csv_fields_are_quoted_only_when_needed() {
        assert_eq!(csv_quote("plain"), "plain");
        assert_eq!(csv_quote("a,b"), "\"a,b\"");
        assert_eq!(csv_quote("say \"hi\""), "\"say \"\"hi\"\"\"");
    }

    /// One row per run and agent, the fleet's first; the values and metrics where the store
    /// has them; an invalid run is one row with its status.
    #[test]
    fn the_table_has_a_row_per_run_and_agent() {
        let (mut s, _dir) = crate::store::testing::store("table", &[]);
        let record = |run: u64, outcome, values: &str| RunRecord {
            run,
            point: run,
            replicate: 0,
            seed: u64::MAX,
            scenario_hash: String::new(),
            outcome,
            reason: None,
            divergence: None,
            wall_s: 0.0,
            values: values.into(),
        };
        let row = |agent, metric: &str, value| MetricRow {
            agent,
            metric: metric.into(),
            value,
        };
        s.record(
            &record(
                0,
                RunOutcome::Completed,
                r#"{"k":1.5,"controller":"proposed"}"#,
            ),
            &[
                row(1, "m", Some(2.0)),
                row(0, "m", Some(2.0)),
                row(1, "n", None),
            ],
        )
        .unwrap();
        s.record(
            &record(1, RunOutcome::Invalid, r#"{"k":3,"controller":"x,y"}"#),
            &[],
        )
        .unwrap();
        let t = results(&s).unwrap();
        assert_eq!(t.rows(), 3);
        let names: Vec<&str> = t.columns.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "run",
                "point",
                "replicate",
                "seed",
                "status",
                "agent",
                "value.controller",
                "value.k",
                "m",
                "n"
            ]
        );
        let csv = t.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[1],
            format!("0,0,0,{},completed,0,proposed,1.5,2,", u64::MAX)
        );
        assert_eq!(
            lines[2],
            format!("0,0,0,{},completed,1,proposed,1.5,2,", u64::MAX)
        );
        assert_eq!(
            lines[3],
            format!("1,1,0,{},invalid,0,\"x,y\",3,,", u64::MAX)
        );
    }
}
