//! Running a planned campaign into its store: the runs not yet stored, in parallel over runs
//! (each stepped serially), one transaction per finished run, so a campaign stopped at any
//! moment resumes where it was.
//!
//! Workers run scenarios; one writer (the calling thread) stores them as they finish. A stop
//! request (Ctrl-C) lets the runs in flight finish and be stored, and starts no new one.

use crate::metrics;
use crate::plan::{Plan, RunId};
use crate::store::{RunOutcome, RunRecord, Store, StoreError, StoreMeta};
use echelon_sim::engine::Parallelism;
use echelon_sim::session::run_summary;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Instant;

/// The store's file name in a campaign directory.
pub const STORE_FILE: &str = "campaign.sqlite";

/// The name of a file in `dir` that is not one of a campaign's own (its store, the copy of its
/// file, its report, its replayed runs), if there is one; `None` also when `dir` does not
/// exist. A campaign is not started in a directory that holds something else (unless forced),
/// whoever starts it.
pub fn foreign_file(dir: &Path) -> std::io::Result<Option<String>> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    for entry in entries {
        let name = entry?.file_name().to_string_lossy().into_owned();
        let ours = name.starts_with(STORE_FILE)
            || name == "campaign.toml"
            || name == "report"
            || name == "runs";
        if !ours {
            return Ok(Some(name));
        }
    }
    Ok(None)
}

/// Why a campaign could not run.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The store could not be read or written.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The directory holds a store of another campaign, or of other code.
    #[error("{0}")]
    Changed(String),
    /// The thread pool could not be built.
    #[error("cannot start {jobs} worker threads: {message}")]
    Threads {
        /// Threads asked for.
        jobs: usize,
        /// Why not.
        message: String,
    },
}

/// How far a campaign is, for progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Progress {
    /// Runs of the campaign.
    pub total: u64,
    /// Runs in the store (earlier sessions' included).
    pub stored: u64,
    /// Of those stored in this session, how many diverged.
    pub diverged: u64,
    /// Of those stored in this session, how many were invalid.
    pub invalid: u64,
}

/// What a campaign session did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outcome {
    /// The final progress.
    pub progress: Progress,
    /// Runs that were already stored when the session began.
    pub resumed_from: u64,
    /// Whether a stop request ended the session before every run was stored.
    pub interrupted: bool,
}

/// How a campaign session runs.
pub struct Options<'a> {
    /// Worker threads (runs in parallel).
    pub jobs: usize,
    /// Replace a store of another campaign or code instead of refusing it.
    pub force_new: bool,
    /// Set to stop: the runs in flight finish, no new one starts.
    pub stop: &'a AtomicBool,
    /// Told after every stored run.
    pub progress: &'a mut dyn FnMut(Progress),
}

/// The store of the campaign in `dir`, opened (checked against `meta`: a store of another
/// campaign or code is refused unless `force_new`, which discards it) or created with the
/// plan's points. Another executor (one that sends runs elsewhere) stores through this too.
pub fn open_store(
    plan: &Plan,
    dir: &Path,
    meta: &StoreMeta,
    force_new: bool,
) -> Result<Store, CampaignError> {
    let path = dir.join(STORE_FILE);
    if path.exists() {
        let store = Store::open(&path)?;
        let old = store.meta()?;
        let differs = if old.spec_hash != meta.spec_hash {
            Some("the campaign file or its base scenario changed")
        } else if old.code != meta.code {
            Some("it was run by other code")
        } else {
            None
        };
        match differs {
            None => return Ok(store),
            Some(why) if !force_new => {
                return Err(CampaignError::Changed(format!(
                    "{} holds a campaign store that does not match: {why} (stored: {}; now: {}). \
                     Resume with the campaign and code that made it, choose another --out, or \
                     pass --force-new to discard it and start again",
                    dir.display(),
                    old.code,
                    meta.code
                )))
            }
            Some(_) => {
                drop(store);
                for suffix in ["", "-wal", "-shm"] {
                    let p = PathBuf::from(format!("{}{suffix}", path.display()));
                    match std::fs::remove_file(&p) {
                        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                            return Err(StoreError {
                                path: p,
                                message: format!("cannot remove: {e}"),
                            }
                            .into())
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| StoreError {
        path: dir.to_path_buf(),
        message: format!("cannot create the directory: {e}"),
    })?;
    let points: Vec<(u64, String)> = plan
        .points
        .iter()
        .map(|p| (p.index, plan.point_values(p).to_string()))
        .collect();
    Ok(Store::create(&path, meta, &points)?)
}

/// One run, done: its record and metric rows, ready for [`Store::record`]. A pure function of
/// the plan and the run's identity (and the code), wherever it runs.
pub fn fly(plan: &Plan, id: RunId) -> (RunRecord, Vec<metrics::MetricRow>) {
    let started = Instant::now();
    let (scenario, values) = plan.scenario(id);
    let mut record = RunRecord {
        run: id.run,
        point: id.point,
        replicate: id.replicate,
        seed: plan.seed(id.run),
        scenario_hash: String::new(),
        outcome: RunOutcome::Invalid,
        reason: None,
        divergence: None,
        wall_s: 0.0,
        values: values.to_string(),
    };
    let rows = match scenario {
        Err(reason) => {
            record.reason = Some(reason);
            Vec::new()
        }
        Ok(s) => {
            record.scenario_hash = format!("{:016x}", crate::draws::fnv1a(&s.to_toml()));
            match run_summary(&s, Parallelism::Serial, &mut []) {
                Err(e) => {
                    record.reason = Some(format!("`{}` {}", e.field, e.reason));
                    Vec::new()
                }
                Ok((_, summary)) => {
                    match &summary.divergence {
                        None => record.outcome = RunOutcome::Completed,
                        Some(d) => {
                            record.outcome = RunOutcome::Diverged;
                            record.reason = Some(d.reason.clone());
                            record.divergence = serde_json::to_string(d).ok();
                        }
                    }
                    metrics::rows(&summary, &plan.metric_keys)
                }
            }
        }
    };
    record.wall_s = started.elapsed().as_secs_f64();
    (record, rows)
}

/// Runs every run of `plan` that `dir`'s store lacks (creating the store if there is none).
pub fn run(plan: &Plan, dir: &Path, options: Options<'_>) -> Result<Outcome, CampaignError> {
    let meta = plan.meta();
    let mut store = open_store(plan, dir, &meta, options.force_new)?;
    let done = store.finished()?;
    let total = plan.run_count();
    let pending: Vec<u64> = (0..total).filter(|r| !done.contains(r)).collect();
    let mut progress = Progress {
        total,
        stored: done.len() as u64,
        ..Progress::default()
    };
    let resumed_from = progress.stored;
    (options.progress)(progress);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.max(1))
        .build()
        .map_err(|e| CampaignError::Threads {
            jobs: options.jobs,
            message: e.to_string(),
        })?;
    let stop = options.stop;
    let (tx, rx) = mpsc::sync_channel::<(RunRecord, Vec<metrics::MetricRow>)>(64);
    let mut failure: Option<StoreError> = None;
    std::thread::scope(|scope| {
        scope.spawn(move || {
            pool.install(|| {
                pending.par_iter().for_each_with(tx, |tx, &run| {
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    let result = fly(plan, plan.run_id(run));
                    // The writer is gone only when storing failed; then stop.
                    if tx.send(result).is_err() {
                        stop.store(true, Ordering::Relaxed);
                    }
                });
            });
        });
        for (record, rows) in rx {
            if failure.is_some() {
                continue;
            }
            match store.record(&record, &rows) {
                Ok(()) => {
                    progress.stored += 1;
                    match record.outcome {
                        RunOutcome::Diverged => progress.diverged += 1,
                        RunOutcome::Invalid => progress.invalid += 1,
                        RunOutcome::Completed => {}
                    }
                    (options.progress)(progress);
                }
                Err(e) => {
                    stop.store(true, Ordering::Relaxed);
                    failure = Some(e);
                }
            }
        }
    });
    if let Some(e) = failure {
        return Err(e.into());
    }
    Ok(Outcome {
        progress,
        resumed_from,
        interrupted: progress.stored < total,
    })
}
