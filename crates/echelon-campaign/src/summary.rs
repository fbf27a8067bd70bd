//! The statistics of a campaign, per design point: each kept metric described over the
//! point's runs (for the fleet and, in small formations, every follower), and the rates of
//! runs that held their bounds and that completed, with Wilson intervals.

use crate::metrics::FLEET;
use crate::stats::{describe, wilson, Describe};
use crate::store::{RunOutcome, Store, StoreError};
use serde::Serialize;
use std::collections::BTreeMap;

/// Followers beyond which only the fleet's statistics are given (one set per follower of a
/// swarm would be thousands of rows per metric and point).
pub const FOLLOWER_STATS_UP_TO: usize = 12;

/// The normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// A metric over one point's runs, for one agent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricStats {
    /// The summary key.
    pub metric: String,
    /// The follower, or 0 for the fleet.
    pub agent: usize,
    /// Runs with a value.
    pub n: usize,
    /// Runs where it is missing (never settled, no interval, not finite).
    pub missing: usize,
    /// The description of the values (none when every run's is missing).
    pub stats: Option<Describe>,
}

/// A success rate with its 95 % Wilson interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rate {
    /// Runs that succeeded.
    pub successes: u64,
    /// Runs counted.
    pub n: u64,
    /// successes / n.
    pub rate: f64,
    /// Lower end of the 95 % Wilson interval.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

impl Rate {
    /// The rate of `successes` out of `n` (none when n = 0).
    pub fn of(successes: u64, n: u64) -> Option<Self> {
        let (low, high) = wilson(successes, n, Z95)?;
        Some(Self {
            successes,
            n,
            rate: successes as f64 / n as f64,
            low,
            high,
        })
    }
}

/// One design point's statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointStats {
    /// The point.
    pub point: u64,
    /// Its axis values (axis → value).
    pub values: serde_json::Map<String, serde_json::Value>,
    /// Runs stored.
    pub runs: u64,
    /// Of which diverged.
    pub diverged: u64,
    /// Of which were invalid.
    pub invalid: u64,
    /// Runs in which every follower held its bound (of the runs with metrics).
    pub bounds_held: Option<Rate>,
    /// Runs that completed (of all runs).
    pub completed: Option<Rate>,
    /// Each metric's statistics, fleet first.
    pub metrics: Vec<MetricStats>,
}

/// One point's stored values: (metric, agent) → each run's value (`None` = missing).
type PointValues = BTreeMap<(String, usize), Vec<Option<f64>>>;

/// The statistics of every point of the store.
pub fn points(store: &Store) -> Result<Vec<PointStats>, StoreError> {
    let runs = store.runs()?;
    let point_of: BTreeMap<u64, u64> = runs.iter().map(|r| (r.run, r.point)).collect();
    // point → (metric, agent) → values (None = missing), in run order.
    let mut values: BTreeMap<u64, PointValues> = BTreeMap::new();
    let mut followers = 0;
    for (run, row) in store.metrics()? {
        let Some(&point) = point_of.get(&run) else {
            continue;
        };
        followers = followers.max(row.agent);
        values
            .entry(point)
            .or_default()
            .entry((row.metric, row.agent))
            .or_default()
            .push(row.value);
    }
    let mut out = Vec::new();
    for (point, text) in store.points()? {
        let of_point: Vec<_> = runs.iter().filter(|r| r.point == point).collect();
        let count = |o: RunOutcome| of_point.iter().filter(|r| r.outcome == o).count() as u64;
        let (diverged, invalid) = (count(RunOutcome::Diverged), count(RunOutcome::Invalid));
        let n = of_point.len() as u64;
        let table = values.remove(&point).unwrap_or_default();
        let held = table.get(&("bounds_held".to_string(), FLEET)).map(|v| {
            let with = v.iter().flatten().count() as u64;
            let yes = v.iter().flatten().filter(|x| **x > 0.5).count() as u64;
            (yes, with)
        });
        let mut metrics: Vec<MetricStats> = table
            .into_iter()
            .filter(|((_, agent), _)| *agent == FLEET || followers <= FOLLOWER_STATS_UP_TO)
            .map(|((metric, agent), v)| {
                let present: Vec<f64> = v.iter().flatten().copied().collect();
                MetricStats {
                    metric,
                    agent,
                    n: present.len(),
                    missing: v.len() - present.len(),
                    stats: describe(&present),
                }
            })
            .collect();
        metrics.sort_by(|a, b| (a.agent, &a.metric).cmp(&(b.agent, &b.metric)));
        out.push(PointStats {
            point,
            values: match serde_json::from_str(&text) {
                Ok(serde_json::Value::Object(m)) => m,
                _ => serde_json::Map::new(),
            },
            runs: n,
            diverged,
            invalid,
            bounds_held: held.and_then(|(yes, with)| Rate::of(yes, with)),
            completed: Rate::of(n - diverged - invalid, n),
            metrics,
        });
    }
    Ok(out)
}

/// A metric of one design point against the first point, replicate by replicate: what common
/// random numbers (`common_draws = true`) make meaningful, since replicate r of every point
/// then flew the same perturbed start.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedStats {
    /// The point compared.
    pub point: u64,
    /// The summary key.
    pub metric: String,
    /// The follower, or 0 for the fleet.
    pub agent: usize,
    /// Replicates where both points have a value.
    pub pairs: usize,
    /// Of which the two values are equal.
    pub identical: usize,
    /// The description of the differences (this point − the first), none without pairs.
    pub difference: Option<Describe>,
}

/// Every point after the first against the first, per kept metric and agent ([`PairedStats`]),
/// in (point, agent, metric) order. Replicates pair by index; a replicate missing from either
/// point, or whose metric is missing in either, is left out.
pub fn paired(store: &Store) -> Result<Vec<PairedStats>, StoreError> {
    let runs = store.runs()?;
    let of_run: BTreeMap<u64, (u64, u64)> = runs
        .iter()
        .map(|r| (r.run, (r.point, r.replicate)))
        .collect();
    // (metric, agent) → point → replicate → value.
    type Table = BTreeMap<(String, usize), BTreeMap<u64, BTreeMap<u64, f64>>>;
    let mut table: Table = BTreeMap::new();
    let mut followers = 0;
    for (run, row) in store.metrics()? {
        let (Some(&(point, replicate)), Some(value)) = (of_run.get(&run), row.value) else {
            continue;
        };
        followers = followers.max(row.agent);
        table
            .entry((row.metric, row.agent))
            .or_default()
            .entry(point)
            .or_default()
            .insert(replicate, value);
    }
    let Some(first) = store.points()?.first().map(|(p, _)| *p) else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for ((metric, agent), by_point) in &table {
        if *agent != FLEET && followers > FOLLOWER_STATS_UP_TO {
            continue;
        }
        let Some(reference) = by_point.get(&first) else {
            continue;
        };
        for (&point, values) in by_point.range(first + 1..) {
            let differences: Vec<f64> = values
                .iter()
                .filter_map(|(r, v)| reference.get(r).map(|base| v - base))
                .collect();
            out.push(PairedStats {
                point,
                metric: metric.clone(),
                agent: *agent,
                pairs: differences.len(),
                identical: differences.iter().filter(|d| **d == 0.0).count(),
                difference: describe(&differences),
            });
        }
    }
    out.sort_by(|a, b| (a.point, a.agent, &a.metric).cmp(&(b.point, b.agent, &b.metric)));
    Ok(out)
}

impl PointStats {
    /// The statistics of `metric` for `agent` at this point.
    pub fn get(&self, metric: &str, agent: usize) -> Option<&MetricStats> {
        self.metrics
            .iter()
            .find(|m| m.metric == metric && m.agent == agent)
    }

    /// The point's values as one line: `key = value, key = value`.
    pub fn label(&self) -> String {
        if self.values.is_empty() {
            return "all runs".into();
        }
        self.values
            .iter()
            .map(|(k, v)| match v {
                serde_json::Value::String(s) => format!("{k} = {s}"),
                other => format!("{k} = {other}"),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricRow;
    use crate::store::RunRecord;

    /// The statistics are those of the stored values: counts per outcome, a rate with its
    /// Wilson interval, and each metric described over the point's runs only.
    #[test]
    fn points_describe_their_own_runs() {
        let points = [(0, r#"{"k":1}"#.to_string()), (1, r#"{"k":2}"#.to_string())];
        let (mut s, _dir) = crate::store::testing::store("summary", &points);
        let outcomes = [
            RunOutcome::Completed,
            RunOutcome::Completed,
            RunOutcome::Diverged,
            RunOutcome::Completed,
        ];
        for run in 0..8u64 {
            let outcome = if run < 4 {
                outcomes[run as usize]
            } else {
                RunOutcome::Completed
            };
            let record = RunRecord {
                run,
                point: run / 4,
                replicate: run % 4,
                seed: run,
                scenario_hash: String::new(),
                outcome,
                reason: None,
                divergence: None,
                wall_s: 0.0,
                values: "{}".into(),
            };
            let held = if run % 4 == 0 { 1.0 } else { 0.0 };
            let rows = [
                MetricRow {
                    agent: 0,
                    metric: "bounds_held".into(),
                    value: Some(held),
                },
                MetricRow {
                    agent: 0,
                    metric: "m".into(),
                    value: Some(run as f64),
                },
                MetricRow {
                    agent: 1,
                    metric: "settle.y".into(),
                    value: (run != 1).then_some(2.0),
                },
            ];
            s.record(&record, &rows).unwrap();
        }
        let p = points_of(&s);
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].runs, p[0].diverged, p[0].invalid), (4, 1, 0));
        let held = p[0].bounds_held.unwrap();
        assert_eq!((held.successes, held.n), (1, 4));
        let (lo, hi) = wilson(1, 4, Z95).unwrap();
        assert_eq!((held.low, held.high), (lo, hi));
        assert_eq!(p[0].completed.unwrap().successes, 3);
        let m = p[1].get("m", 0).unwrap().stats.unwrap();
        assert_eq!((m.n, m.mean, m.min, m.max), (4, 5.5, 4.0, 7.0));
        let settle = p[0].get("settle.y", 1).unwrap();
        assert_eq!((settle.n, settle.missing), (3, 1));
        assert_eq!(p[1].label(), "k = 2");
    }

    /// Paired differences are taken replicate by replicate against the first point: with
    /// values v(point 1, r) = v(point 0, r) + r for r = 0..4, the differences are 0, 1, 2, 3
    /// (one identical pair), whatever the order the runs were stored in; a missing value drops
    /// its pair.
    #[test]
    fn paired_differences_match_replicates_against_the_first_point() {
        let points = [(0, r#"{"k":1}"#.to_string()), (1, r#"{"k":2}"#.to_string())];
        let (mut s, _dir) = crate::store::testing::store("paired", &points);
        for run in [5u64, 0, 7, 2, 1, 4, 6, 3] {
            let (point, replicate) = (run / 4, run % 4);
            let record = RunRecord {
                run,
                point,
                replicate,
                seed: run,
                scenario_hash: String::new(),
                outcome: RunOutcome::Completed,
                reason: None,
                divergence: None,
                wall_s: 0.0,
                values: "{}".into(),
            };
            let base = 10.0 * replicate as f64 * replicate as f64;
            let rows = [
                MetricRow {
                    agent: 0,
                    metric: "m".into(),
                    value: Some(base + (point * replicate) as f64),
                },
                MetricRow {
                    agent: 0,
                    metric: "gap".into(),
                    value: (run != 6).then_some(1.0),
                },
            ];
            s.record(&record, &rows).unwrap();
        }
        let p = paired(&s).unwrap();
        let m = p.iter().find(|x| x.metric == "m").unwrap();
        assert_eq!((m.point, m.pairs, m.identical), (1, 4, 1));
        let d = m.difference.unwrap();
        assert_eq!((d.mean, d.min, d.max), (1.5, 0.0, 3.0));
        let gap = p.iter().find(|x| x.metric == "gap").unwrap();
        assert_eq!((gap.pairs, gap.identical), (3, 3));
        assert!(
            p.iter().all(|x| x.point == 1),
            "the first point is the reference"
        );
    }

    fn points_of(s: &Store) -> Vec<PointStats> {
        points(s).unwrap()
    }
}
