//! What a campaign keeps of a run: chosen per-follower keys of its summary, and the fleet's
//! value of each (with the run-level outcomes), as rows of (agent, metric, value).
//!
//! A follower's metric is the value at its dotted key in `summary.json`'s `agents[]` entry
//! (docs/outputs.md); a null (a follower that never settled, a loop with fewer than two
//! events) is kept as a missing value. The fleet's value (agent 0) aggregates the followers'
//! as [`Aggregation::of`] says, and the run adds three fleet rows of its own.

use echelon_sim::metrics::Summary;
use serde_json::Value;
use std::collections::BTreeSet;

/// The agent id of the fleet's rows.
pub const FLEET: usize = 0;

/// Run-level metrics, stored as fleet rows: 1 when every follower held its bounds, 1 when the
/// run completed (0 when it diverged), and the mean trigger ratio over the followers.
pub const RUN_METRICS: [&str; 3] = ["bounds_held", "completed", "fleet_trigger_ratio_mean"];

/// One stored value: a follower's (or, for [`FLEET`], the fleet's) metric, `None` when null.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricRow {
    /// Follower vertex id, or [`FLEET`].
    pub agent: usize,
    /// Dotted summary key (or one of [`RUN_METRICS`]).
    pub metric: String,
    /// The value; `None` for null (never settled, no interval, not finite).
    pub value: Option<f64>,
}

/// How the followers' values of a metric make the fleet's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aggregation {
    /// The largest (worst ratio, peak, latest settle time); missing if any follower's is.
    Max,
    /// The total (events, effort, IAE, time outside).
    Sum,
    /// The mean over the followers with a value.
    Mean,
}

impl Aggregation {
    /// The aggregation of a per-follower key: maxima for ratios, peaks, tails, settle times and
    /// final errors; sums for counts, efforts, integrals and times outside; means otherwise
    /// (inter-event times, trigger ratios).
    pub fn of(key: &str) -> Self {
        let leaf = key.rsplit('.').next().unwrap_or(key);
        let head = key.split('.').next().unwrap_or(key);
        if key.starts_with("bound.max_ratio")
            || leaf.starts_with("peak")
            || leaf.starts_with("max")
            || head == "tail"
            || head == "settle"
            || head == "final"
            || key.ends_with("first_violation_t")
        {
            Aggregation::Max
        } else if leaf == "count"
            || head == "effort"
            || leaf.starts_with("iae")
            || leaf.starts_with("ise")
            || key.starts_with("bound.violation")
        {
            Aggregation::Sum
        } else {
            Aggregation::Mean
        }
    }

    /// The fleet's value from the followers' (`None` entries are missing values).
    pub fn apply(self, values: &[Option<f64>]) -> Option<f64> {
        let present: Vec<f64> = values.iter().flatten().copied().collect();
        match self {
            Aggregation::Max => {
                if present.len() < values.len() || present.is_empty() {
                    None
                } else {
                    present.into_iter().reduce(f64::max)
                }
            }
            Aggregation::Sum => (!present.is_empty()).then(|| present.iter().sum()),
            Aggregation::Mean => {
                (!present.is_empty()).then(|| present.iter().sum::<f64>() / present.len() as f64)
            }
        }
    }
}

/// The value at dotted `key` in `value` (objects only): a number, or `None` for null, a
/// non-number or a non-finite number; `Err` when the key is not there.
fn lookup(value: &Value, key: &str) -> Result<Option<f64>, ()> {
    let mut v = value;
    for part in key.split('.') {
        v = v.get(part).ok_or(())?;
    }
    Ok(match v {
        Value::Number(n) => n.as_f64().filter(|x| x.is_finite()),
        Value::Bool(b) => Some(f64::from(u8::from(*b))),
        _ => None,
    })
}

/// The keys of maxima over the tail window: missing for a follower whose run stopped before
/// the window began (its summary writes 0 with `tail.window` = 0).
pub const TAIL_KEYS: [&str; 3] = [
    "tail.max_abs_e_x",
    "tail.max_abs_e_y",
    "network.formation_error_tail",
];

/// How the campaign metrics are read from a summary; part of the code fingerprint, so a store
/// whose rows were read otherwise is not resumed. 2: tail maxima of runs that stopped before
/// the tail window are missing, not 0.
pub const METRICS_REVISION: u32 = 2;

/// Every numeric (or null, or boolean) leaf key of a follower's summary: the keys a campaign
/// may keep.
pub fn available_keys(summary: &Summary) -> BTreeSet<String> {
    fn walk(v: &Value, prefix: &str, out: &mut BTreeSet<String>) {
        match v {
            Value::Object(m) => {
                for (k, v) in m {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(v, &p, out);
                }
            }
            Value::Number(_) | Value::Null | Value::Bool(_) => {
                out.insert(prefix.to_string());
            }
            _ => {}
        }
    }
    let mut out = BTreeSet::new();
    if let Some(a) = summary.agents.first() {
        if let Ok(v) = serde_json::to_value(a) {
            walk(&v, "", &mut out);
        }
    }
    out.remove("id");
    out
}

/// The rows kept of `summary` for `keys`: each follower's, then the fleet's of each key and
/// the [`RUN_METRICS`]. A key missing from the summary is kept as missing values.
pub fn rows(summary: &Summary, keys: &[String]) -> Vec<MetricRow> {
    let agents: Vec<Value> = summary
        .agents
        .iter()
        .map(|a| serde_json::to_value(a).unwrap_or(Value::Null))
        .collect();
    let mut out = Vec::with_capacity((summary.agents.len() + 1) * keys.len() + RUN_METRICS.len());
    let mut fleet = Vec::with_capacity(keys.len());
    for key in keys {
        let over_tail = TAIL_KEYS.contains(&key.as_str());
        let values: Vec<Option<f64>> = agents
            .iter()
            .zip(&summary.agents)
            .map(|(a, of)| {
                // A run that stopped before the tail window began has no tail maxima.
                if over_tail && of.tail.window <= 0.0 {
                    return None;
                }
                lookup(a, key).ok().flatten()
            })
            .collect();
        fleet.push(MetricRow {
            agent: FLEET,
            metric: key.clone(),
            value: Aggregation::of(key).apply(&values),
        });
        for (a, value) in summary.agents.iter().zip(values) {
            out.push(MetricRow {
                agent: a.id,
                metric: key.clone(),
                value,
            });
        }
    }
    out.extend(fleet);
    let run = [
        ("bounds_held", f64::from(u8::from(summary.bounds_held))),
        (
            "completed",
            f64::from(u8::from(summary.divergence.is_none())),
        ),
        ("fleet_trigger_ratio_mean", summary.fleet_trigger_ratio_mean),
    ];
    for (metric, value) in run {
        out.push(MetricRow {
            agent: FLEET,
            metric: metric.to_string(),
            value: value.is_finite().then_some(value),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_scenario::scenario::Scenario;
    use echelon_sim::engine::Parallelism;
    use echelon_sim::session::run_summary;

    fn summary(horizon: f64) -> Summary {
        let mut s = Scenario::paper();
        s.time.horizon = horizon;
        run_summary(&s.validated().unwrap(), Parallelism::Serial, &mut [])
            .unwrap()
            .1
    }

    #[test]
    fn aggregations_follow_the_meaning_of_the_key() {
        use Aggregation::*;
        for (key, a) in [
            ("bound.max_ratio_y", Max),
            ("settle.x", Max),
            ("tail.max_abs_e_y", Max),
            ("effort.peak_thrust", Max),
            ("events.heading.count", Sum),
            ("tracking.iae_x_after", Sum),
            ("bound.violation_time", Sum),
            ("effort.thrust", Sum),
            ("events.velocity.mean", Mean),
            ("trigger_ratio_mean", Mean),
        ] {
            assert_eq!(Aggregation::of(key), a, "{key}");
        }
        let v = [Some(1.0), None, Some(3.0)];
        assert_eq!(Max.apply(&v), None, "a follower that never settled");
        assert_eq!(Max.apply(&[Some(1.0), Some(3.0)]), Some(3.0));
        assert_eq!(Sum.apply(&v), Some(4.0));
        assert_eq!(Mean.apply(&v), Some(2.0));
        assert_eq!(Mean.apply(&[None]), None);
    }

    /// The rows hold the summary's own numbers, and the fleet's are their aggregates.
    #[test]
    fn rows_carry_the_summary_and_its_aggregates() {
        let s = summary(20.0);
        let keys: Vec<String> = [
            "tracking.iae_y",
            "bound.max_ratio_x",
            "settle.y",
            "events.heading.mean",
        ]
        .map(String::from)
        .to_vec();
        let rows = rows(&s, &keys);
        assert_eq!(
            rows.len(),
            (s.agents.len() + 1) * keys.len() + RUN_METRICS.len()
        );
        let get = |agent: usize, metric: &str| {
            rows.iter()
                .find(|r| r.agent == agent && r.metric == metric)
                .unwrap()
                .value
        };
        for a in &s.agents {
            assert_eq!(get(a.id, "tracking.iae_y"), Some(a.tracking.iae_y));
            assert_eq!(get(a.id, "bound.max_ratio_x"), Some(a.bound.max_ratio_x));
            assert_eq!(get(a.id, "settle.y"), a.settle.y);
        }
        let iae: f64 = s.agents.iter().map(|a| a.tracking.iae_y).sum();
        assert_eq!(get(FLEET, "tracking.iae_y"), Some(iae));
        let worst = s
            .agents
            .iter()
            .map(|a| a.bound.max_ratio_x)
            .fold(0.0, f64::max);
        assert_eq!(get(FLEET, "bound.max_ratio_x"), Some(worst));
        assert_eq!(
            get(FLEET, "bounds_held"),
            Some(f64::from(u8::from(s.bounds_held)))
        );
        assert_eq!(get(FLEET, "completed"), Some(1.0));
        assert_eq!(
            get(FLEET, "fleet_trigger_ratio_mean"),
            Some(s.fleet_trigger_ratio_mean)
        );
    }

    /// A run that stops before its tail window has no tail maxima (missing, not 0); one that
    /// reaches the window has its summary's.
    #[test]
    fn tail_maxima_are_missing_before_the_tail_window() {
        let keys: Vec<String> = ["tail.max_abs_e_y", "tracking.iae_y"]
            .map(String::from)
            .to_vec();
        let mut s = Scenario::paper();
        s.divergence.max_position_error = 40.0; // UAV1 starts 41 m from its desired point
        let (tail_window, s_horizon) = (s.metrics.tail_window, s.time.horizon);
        let stopped = run_summary(&s.validated().unwrap(), Parallelism::Serial, &mut [])
            .unwrap()
            .1;
        let d = stopped.divergence.as_ref().expect("diverges at once");
        assert!(d.t < s_horizon - tail_window, "{} s", d.t);
        let early = rows(&stopped, &keys);
        for r in early.iter().filter(|r| r.metric == "tail.max_abs_e_y") {
            assert_eq!(r.value, None, "agent {}", r.agent);
        }
        assert!(early
            .iter()
            .any(|r| r.metric == "tracking.iae_y" && r.value.is_some()));
        let full = summary(20.0);
        let late = rows(&full, &keys);
        for a in &full.agents {
            let v = late
                .iter()
                .find(|r| r.agent == a.id && r.metric == "tail.max_abs_e_y")
                .unwrap()
                .value;
            assert_eq!(v, Some(a.tail.max_abs_e_y));
        }
    }

    #[test]
    fn the_available_keys_are_the_summarys_numeric_leaves() {
        let keys = available_keys(&summary(0.5));
        for k in [
            "tracking.iae_y",
            "settle.x",
            "events.velocity.mean",
            "final.e_y",
        ] {
            assert!(keys.contains(k), "{k}");
        }
        assert!(!keys.contains("id") && !keys.contains("tracking"));
    }
}
