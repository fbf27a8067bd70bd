//! The crash-safe results store: one SQLite file per campaign, in WAL mode, one transaction
//! per finished run.
//!
//! A run is either in the store whole (its row in `runs` and all its rows in `metrics`,
//! committed together) or not at all, so a campaign killed at any moment resumes by running
//! what is missing. WAL with `synchronous = NORMAL` keeps every committed run through a killed
//! process; a power cut may lose the last few, which the resumed campaign redoes.
//!
//! Tables: `meta` (the campaign's canonical spec, its hash, the code fingerprint, the format),
//! `points` (each design point's values), `runs` (identity, status, wall time, the run's own
//! values) and `metrics` (run, agent, metric, value; agent 0 is the fleet).

use crate::metrics::MetricRow;
use rusqlite::{params, Connection, OptionalExtension};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The store's format version.
pub const FORMAT: i64 = 1;

/// Why the store could not be used; the message names the file.
#[derive(Debug, thiserror::Error)]
#[error("campaign store {}: {message}", path.display())]
pub struct StoreError {
    /// The store's file.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// What identifies the campaign a store belongs to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoreMeta {
    /// The campaign spec and base scenario, canonical (comments and layout do not count).
    pub spec: String,
    /// A hash of `spec`.
    pub spec_hash: String,
    /// The fingerprint of the code that ran it (version and numerics).
    pub code: String,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunOutcome {
    /// Ran to its horizon.
    Completed,
    /// Stopped by the divergence checks (its metrics are what was recorded up to the stop).
    Diverged,
    /// Its scenario was refused by validation (no metrics).
    Invalid,
}

impl RunOutcome {
    /// The name stored.
    pub fn name(self) -> &'static str {
        match self {
            RunOutcome::Completed => "completed",
            RunOutcome::Diverged => "diverged",
            RunOutcome::Invalid => "invalid",
        }
    }

    fn from_name(name: &str) -> Option<Self> {
        [
            RunOutcome::Completed,
            RunOutcome::Diverged,
            RunOutcome::Invalid,
        ]
        .into_iter()
        .find(|o| o.name() == name)
    }
}

/// One finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Its index in the campaign (point × replicates + replicate).
    pub run: u64,
    /// Its design point.
    pub point: u64,
    /// Its replicate.
    pub replicate: u64,
    /// The seed of its draws.
    pub seed: u64,
    /// A hash of its resolved scenario (empty when invalid).
    pub scenario_hash: String,
    /// How it ended.
    pub outcome: RunOutcome,
    /// Why it was invalid or diverged.
    pub reason: Option<String>,
    /// The divergence report (JSON, as in summary.json), when it diverged.
    pub divergence: Option<String>,
    /// Wall time of the run [s] (not part of its result: it differs between machines).
    pub wall_s: f64,
    /// Its values: the point's and its own draws (JSON object, key → value).
    pub values: String,
}

/// The open store.
pub struct Store {
    conn: Connection,
    path: PathBuf,
}

impl Store {
    fn err(path: &Path, e: impl std::fmt::Display) -> StoreError {
        StoreError {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }

    fn e(&self, e: impl std::fmt::Display) -> StoreError {
        Self::err(&self.path, e)
    }

    /// Creates a new store at `path` (which must not exist) for the campaign `meta`, with its
    /// design points (`(point, values JSON)`).
    pub fn create(
        path: &Path,
        meta: &StoreMeta,
        points: &[(u64, String)],
    ) -> Result<Self, StoreError> {
        if path.exists() {
            return Err(Self::err(path, "already exists"));
        }
        let conn = Connection::open(path).map_err(|e| Self::err(path, e))?;
        let mut store = Self {
            conn,
            path: path.to_path_buf(),
        };
        store.pragmas()?;
        let tx = store.conn.transaction().map_err(|e| Self::err(path, e))?;
        tx.execute_batch(
            "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
             CREATE TABLE points (point INTEGER PRIMARY KEY, \"values\" TEXT NOT NULL);
             CREATE TABLE runs (
                 run INTEGER PRIMARY KEY, point INTEGER NOT NULL, replicate INTEGER NOT NULL,
                 seed INTEGER NOT NULL, scenario_hash TEXT NOT NULL, status TEXT NOT NULL,
                 reason TEXT, divergence TEXT, wall_s REAL NOT NULL, \"values\" TEXT NOT NULL);
             CREATE TABLE metrics (
                 run INTEGER NOT NULL, agent INTEGER NOT NULL, metric TEXT NOT NULL, value REAL,
                 PRIMARY KEY (run, agent, metric)) WITHOUT ROWID;",
        )
        .map_err(|e| Self::err(path, e))?;
        for (k, v) in [
            ("format", FORMAT.to_string()),
            ("spec", meta.spec.clone()),
            ("spec_hash", meta.spec_hash.clone()),
            ("code", meta.code.clone()),
        ] {
            tx.execute(
                "INSERT INTO meta (key, value) VALUES (?1, ?2)",
                params![k, v],
            )
            .map_err(|e| Self::err(path, e))?;
        }
        for (point, values) in points {
            tx.execute(
                "INSERT INTO points (point, \"values\") VALUES (?1, ?2)",
                params![to_sql(*point), values],
            )
            .map_err(|e| Self::err(path, e))?;
        }
        tx.commit().map_err(|e| Self::err(path, e))?;
        Ok(store)
    }

    /// Opens an existing store.
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        if !path.is_file() {
            return Err(Self::err(path, "does not exist"));
        }
        let conn = Connection::open(path).map_err(|e| Self::err(path, e))?;
        let store = Self {
            conn,
            path: path.to_path_buf(),
        };
        store.pragmas()?;
        let format: Option<String> = store
            .conn
            .query_row("SELECT value FROM meta WHERE key = 'format'", [], |r| {
                r.get(0)
            })
            .optional()
            .map_err(|e| store.e(format!("is not a campaign store ({e})")))?;
        if format.as_deref() != Some(&FORMAT.to_string()) {
            return Err(store.e(format!(
                "has format {}, this echelon reads format {FORMAT}",
                format.unwrap_or_else(|| "none".into())
            )));
        }
        Ok(store)
    }

    fn pragmas(&self) -> Result<(), StoreError> {
        self.conn
            .execute_batch("PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL; PRAGMA busy_timeout = 10000;")
            .map_err(|e| self.e(e))
    }

    /// The campaign the store belongs to.
    pub fn meta(&self) -> Result<StoreMeta, StoreError> {
        let get = |key: &str| -> Result<String, StoreError> {
            self.conn
                .query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
                .map_err(|e| self.e(format!("meta {key}: {e}")))
        };
        Ok(StoreMeta {
            spec: get("spec")?,
            spec_hash: get("spec_hash")?,
            code: get("code")?,
        })
    }

    /// The runs already stored.
    pub fn finished(&self) -> Result<BTreeSet<u64>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT run FROM runs")
            .map_err(|e| self.e(e))?;
        let rows = stmt
            .query_map([], |r| r.get::<_, i64>(0))
            .map_err(|e| self.e(e))?;
        rows.map(|r| r.map(from_sql).map_err(|e| self.e(e)))
            .collect()
    }

    /// Stores a finished run with its metric rows, in one transaction.
    pub fn record(&mut self, run: &RunRecord, rows: &[MetricRow]) -> Result<(), StoreError> {
        let path = self.path.clone();
        let fail = |e: rusqlite::Error| Self::err(&path, e);
        let tx = self.conn.transaction().map_err(fail)?;
        tx.execute(
            "INSERT INTO runs (run, point, replicate, seed, scenario_hash, status, reason, divergence, wall_s, \"values\")
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
            params![
                to_sql(run.run),
                to_sql(run.point),
                to_sql(run.replicate),
                to_sql(run.seed),
                run.scenario_hash,
                run.outcome.name(),
                run.reason,
                run.divergence,
                run.wall_s,
                run.values
            ],
        )
        .map_err(fail)?;
        {
            let mut stmt = tx
                .prepare_cached(
                    "INSERT INTO metrics (run, agent, metric, value) VALUES (?1, ?2, ?3, ?4)",
                )
                .map_err(fail)?;
            for r in rows {
                stmt.execute(params![to_sql(run.run), r.agent as i64, r.metric, r.value])
                    .map_err(fail)?;
            }
        }
        tx.commit().map_err(fail)
    }

    /// Every design point: (point, values JSON), in order.
    pub fn points(&self) -> Result<Vec<(u64, String)>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT point, \"values\" FROM points ORDER BY point")
            .map_err(|e| self.e(e))?;
        let rows = stmt
            .query_map([], |r| Ok((from_sql(r.get(0)?), r.get(1)?)))
            .map_err(|e| self.e(e))?;
        rows.collect::<Result<_, _>>().map_err(|e| self.e(e))
    }

    /// Every stored run, in run order.
    pub fn runs(&self) -> Result<Vec<RunRecord>, StoreError> {
        self.select_runs("ORDER BY run", &[])
    }

    /// Run `run`'s record, if it is stored.
    pub fn run(&self, run: u64) -> Result<Option<RunRecord>, StoreError> {
        Ok(self.select_runs("WHERE run = ?1", &[&to_sql(run)])?.pop())
    }

    fn select_runs(
        &self,
        clause: &str,
        args: &[&dyn rusqlite::ToSql],
    ) -> Result<Vec<RunRecord>, StoreError> {
        let mut stmt = self
            .conn
            .prepare(&format!(
                "SELECT run, point, replicate, seed, scenario_hash, status, reason, divergence, wall_s, \"values\"
                 FROM runs {clause}"
            ))
            .map_err(|e| self.e(e))?;
        let rows = stmt
            .query_map(args, |r| {
                let status: String = r.get(5)?;
                Ok(RunRecord {
                    run: from_sql(r.get(0)?),
                    point: from_sql(r.get(1)?),
                    replicate: from_sql(r.get(2)?),
                    seed: from_sql(r.get(3)?),
                    scenario_hash: r.get(4)?,
                    outcome: RunOutcome::from_name(&status).unwrap_or(RunOutcome::Invalid),
                    reason: r.get(6)?,
                    divergence: r.get(7)?,
                    wall_s: r.get(8)?,
                    values: r.get(9)?,
                })
            })
            .map_err(|e| self.e(e))?;
        rows.collect::<Result<_, _>>().map_err(|e| self.e(e))
    }

    /// Run `run`'s metric rows, ordered by agent and metric (none if it is not stored).
    pub fn run_metrics(&self, run: u64) -> Result<Vec<MetricRow>, StoreError> {
        let mut stmt = self
            .conn
            .prepare(
                "SELECT agent, metric, value FROM metrics WHERE run = ?1 ORDER BY agent, metric",
            )
            .map_err(|e| self.e(e))?;
        let rows = stmt
            .query_map([to_sql(run)], |r| {
                Ok(MetricRow {
                    agent: r.get::<_, i64>(0)? as usize,
                    metric: r.get(1)?,
                    value: r.get(2)?,
                })
            })
            .map_err(|e| self.e(e))?;
        rows.collect::<Result<_, _>>().map_err(|e| self.e(e))
    }

    /// Every metric row, ordered by run, agent and metric.
    pub fn metrics(&self) -> Result<Vec<(u64, MetricRow)>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT run, agent, metric, value FROM metrics ORDER BY run, agent, metric")
            .map_err(|e| self.e(e))?;
        let rows = stmt
            .query_map([], |r| {
                Ok((
                    from_sql(r.get(0)?),
                    MetricRow {
                        agent: r.get::<_, i64>(1)? as usize,
                        metric: r.get(2)?,
                        value: r.get(3)?,
                    },
                ))
            })
            .map_err(|e| self.e(e))?;
        rows.collect::<Result<_, _>>().map_err(|e| self.e(e))
    }
}

/// SQLite integers are signed: a u64 is stored by its bits (seeds may exceed i64::MAX).
fn to_sql(v: u64) -> i64 {
    i64::from_ne_bytes(v.to_ne_bytes())
}

/// The inverse of [`to_sql`].
fn from_sql(v: i64) -> u64 {
    u64::from_ne_bytes(v.to_ne_bytes())
}

/// Stores for the crate's tests.
#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    /// A fresh path for a store named `name`, in a directory of this process that is removed
    /// when the guard is dropped (kept when the test fails, to look at). Dereferences to the
    /// store's path.
    pub(crate) fn scratch(name: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("echelon-store-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch {
            file: dir.join("campaign.sqlite"),
            dir,
        }
    }

    /// See [`scratch`].
    pub(crate) struct Scratch {
        dir: PathBuf,
        file: PathBuf,
    }

    impl std::ops::Deref for Scratch {
        type Target = Path;
        fn deref(&self) -> &Path {
            &self.file
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            if !std::thread::panicking() {
                let _ = std::fs::remove_dir_all(&self.dir);
            }
        }
    }

    /// A placeholder identity.
    pub(crate) fn meta() -> StoreMeta {
        StoreMeta {
            spec: "{}".into(),
            spec_hash: "h".into(),
            code: "c".into(),
        }
    }

    /// A new store named `name` with these design points, and its directory (keep it while
    /// the store is used).
    pub(crate) fn store(name: &str, points: &[(u64, String)]) -> (Store, Scratch) {
        let path = scratch(name);
        (Store::create(&path, &meta(), points).unwrap(), path)
    }
}

#[cfg(test)]
mod tests {
    use super::testing::{meta, scratch};
    use super::*;

    fn record(run: u64) -> RunRecord {
        RunRecord {
            run,
            point: run / 2,
            replicate: run % 2,
            seed: u64::MAX - run,
            scenario_hash: format!("s{run}"),
            outcome: if run == 3 {
                RunOutcome::Diverged
            } else {
                RunOutcome::Completed
            },
            reason: (run == 3).then(|| "too far".to_string()),
            divergence: None,
            wall_s: 0.5,
            values: "{\"a\":1}".into(),
        }
    }

    /// What is recorded reads back exactly (u64 seeds above i64::MAX, missing values, the
    /// outcome), survives reopening, and a second record of the same run is refused whole.
    #[test]
    fn runs_and_metrics_round_trip_and_persist() {
        let path = scratch("roundtrip");
        let points = vec![(0, "{\"k\":1}".to_string()), (1, "{\"k\":2}".to_string())];
        let mut s = Store::create(&path, &meta(), &points).unwrap();
        let rows = |run: u64| {
            vec![
                MetricRow {
                    agent: 1,
                    metric: "m".into(),
                    value: Some(run as f64 + 0.1),
                },
                MetricRow {
                    agent: 0,
                    metric: "m".into(),
                    value: None,
                },
            ]
        };
        for run in 0..4 {
            s.record(&record(run), &rows(run)).unwrap();
        }
        assert!(
            s.record(&record(1), &rows(9)).is_err(),
            "a run stored twice"
        );
        drop(s);
        let s = Store::open(&path).unwrap();
        assert_eq!(s.meta().unwrap(), meta());
        assert_eq!(s.points().unwrap(), points);
        assert_eq!(s.finished().unwrap(), (0..4).collect());
        assert_eq!(s.runs().unwrap(), (0..4).map(record).collect::<Vec<_>>());
        let m = s.metrics().unwrap();
        assert_eq!(m.len(), 8, "the refused record left rows");
        assert_eq!(
            m[0],
            (
                0,
                MetricRow {
                    agent: 0,
                    metric: "m".into(),
                    value: None
                }
            )
        );
        assert_eq!(m[7].1.value, Some(3.1));
        assert!(
            Store::create(&path, &meta(), &[]).is_err(),
            "an existing store was replaced"
        );
    }

    #[test]
    fn a_file_that_is_not_a_store_is_refused_by_name() {
        let path = scratch("notastore");
        std::fs::write(&*path, b"hello").unwrap();
        let e = Store::open(&path).err().unwrap().to_string();
        assert!(e.contains(&path.display().to_string()), "{e}");
    }
}
