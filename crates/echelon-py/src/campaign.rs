//! Campaigns from Python: the campaign file, its identities and its store are those of
//! `echelon campaign run` (`echelon_campaign`'s plan, runner and store), whoever flies the runs.
//!
//! - [`Campaign`] is the driver's side: it plans the campaign, checks and opens its directory's
//!   store, flies the pending runs itself ([`Campaign::run_local`], the command line's runner),
//!   or hands out the campaign in a form any machine can plan ([`Campaign::portable`]) and
//!   stores the runs flown elsewhere ([`Campaign::record`]), one transaction per run.
//! - [`CampaignPlan`] is a worker's side: the same campaign planned from that portable form
//!   (refused unless its meta, the campaign's and the code's fingerprint, equals the driver's),
//!   flying runs by index ([`CampaignPlan::fly`], `echelon_campaign::runner::fly`).
//! - [`export`] writes a store's results table (`echelon campaign export`'s, as Parquet or CSV).

use crate::errors::{os_error, CampaignError};
use crate::input::{is_text, TEXT_ORIGIN};
use crate::interrupt::detached;
use echelon_campaign::metrics::MetricRow;
use echelon_campaign::plan::{CampaignFile, Plan};
use echelon_campaign::runner::{self, CampaignError as RunError, Options, STORE_FILE};
use echelon_campaign::spec::SpecError;
use echelon_campaign::store::{RunOutcome, RunRecord, Store, StoreMeta};
use echelon_campaign::table;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

/// A campaign file's text with what is needed to plan it anywhere.
#[derive(Debug, Clone)]
struct Source {
    /// The campaign file's text.
    text: String,
    /// Its name in messages (the path as given, or `<string>`).
    origin: String,
    /// The directory its relative paths are taken against.
    dir: Option<PathBuf>,
}

/// The campaign file of a `spec` argument: a path (`str` or `os.PathLike`), or TOML text.
fn source(spec: &Bound<'_, PyAny>) -> PyResult<Source> {
    if let Ok(s) = spec.cast::<PyString>() {
        let s = s.to_cow()?;
        let s: &str = &s;
        if is_text(s) {
            return Ok(Source {
                text: s.to_string(),
                origin: TEXT_ORIGIN.to_string(),
                dir: None,
            });
        }
    }
    let path: PathBuf = spec.extract()?;
    // As `Plan::load` reads, names and places it.
    let file = CampaignFile::read(&path).map_err(os_error)?;
    Ok(Source {
        text: file.text,
        origin: file.origin,
        dir: file.dir,
    })
}

/// A campaign planned, its directory checked and its store open: the driver of a campaign.
#[pyclass(module = "echelon._echelon", frozen)]
pub struct Campaign {
    plan: Plan,
    source: Source,
    /// The base scenario file's text, for workers that lack the file.
    base_text: Option<String>,
    meta: StoreMeta,
    dir: PathBuf,
    store: Mutex<Store>,
}

impl Campaign {
    fn store(&self) -> std::sync::MutexGuard<'_, Store> {
        // A panic while storing leaves nothing half-done in SQLite (one transaction per run).
        self.store.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The campaign error of a failed plan: unreadable files are I/O errors, the rest the file's.
fn plan_error(e: SpecError) -> PyErr {
    if e.message.starts_with("cannot read") {
        os_error(e)
    } else {
        CampaignError::new_err(e.to_string())
    }
}

#[pymethods]
impl Campaign {
    /// Plans the campaign `spec` (a path or TOML text) and opens its store in `out` (default
    /// `out/campaigns/NAME`), as `echelon campaign run` does: a directory holding other files
    /// and no store is refused unless `force`; a store of another campaign or other code
    /// unless `force_new`, which discards it.
    #[new]
    #[pyo3(signature = (spec, out=None, force_new=false, force=false))]
    fn new(
        spec: &Bound<'_, PyAny>,
        out: Option<PathBuf>,
        force_new: bool,
        force: bool,
    ) -> PyResult<Self> {
        let source = source(spec)?;
        let plan = Plan::from_text(&source.text, &source.origin, source.dir.as_deref())
            .map_err(plan_error)?;
        let base_text =
            match plan.base_file(source.dir.as_deref()) {
                Some(file) => Some(std::fs::read_to_string(&file).map_err(|e| {
                    os_error(format!("cannot read scenario {}: {e}", file.display()))
                })?),
                None => None,
            };
        let dir = out.unwrap_or_else(|| Path::new("out/campaigns").join(&plan.spec.name));
        if !force && !dir.join(STORE_FILE).exists() {
            let foreign = runner::foreign_file(&dir)
                .map_err(|e| os_error(format!("cannot read {}: {e}", dir.display())))?;
            if let Some(name) = foreign {
                return Err(CampaignError::new_err(format!(
                    "{} holds files of something else ({name}, …) and no campaign store; choose \
                     an empty or new out, or pass force=True to write beside them",
                    dir.display()
                )));
            }
        }
        let meta = plan.meta();
        let store = runner::open_store(&plan, &dir, &meta, force_new).map_err(|e| match e {
            RunError::Changed(m) => CampaignError::new_err(m),
            other => os_error(other),
        })?;
        Ok(Self {
            plan,
            source,
            base_text,
            meta,
            dir,
            store: Mutex::new(store),
        })
    }

    /// The campaign's name.
    #[getter]
    fn name(&self) -> String {
        self.plan.spec.name.clone()
    }

    /// The campaign's directory (its store, campaign.sqlite, and campaign.toml).
    #[getter]
    fn dir(&self) -> PathBuf {
        self.dir.clone()
    }

    /// Runs of the campaign.
    #[getter]
    fn total(&self) -> u64 {
        self.plan.run_count()
    }

    /// The runs not in the store yet, in order.
    fn pending(&self) -> PyResult<Vec<u64>> {
        let done = self.store().finished().map_err(os_error)?;
        Ok((0..self.plan.run_count())
            .filter(|r| !done.contains(r))
            .collect())
    }

    /// Flies every pending run on `jobs` threads of this process (default: every core) and
    /// stores them: `echelon campaign run`'s runner. Ctrl-C lets the runs in flight finish
    /// and be stored, then raises KeyboardInterrupt. Returns the session's counts.
    #[pyo3(signature = (jobs=None))]
    fn run_local<'py>(&self, py: Python<'py>, jobs: Option<usize>) -> PyResult<Bound<'py, PyDict>> {
        let jobs = jobs.unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        });
        if jobs == 0 {
            return Err(PyValueError::new_err("jobs must be at least 1"));
        }
        let outcome = detached(py, |stop| {
            runner::run(
                &self.plan,
                &self.dir,
                Options {
                    jobs,
                    force_new: false,
                    stop,
                    progress: &mut |_| {},
                },
            )
        })?
        .map_err(|e| match e {
            RunError::Changed(m) => CampaignError::new_err(m),
            other => os_error(other),
        })?;
        let p = outcome.progress;
        let d = PyDict::new(py);
        d.set_item("total", p.total)?;
        d.set_item("stored", p.stored)?;
        d.set_item("resumed_from", outcome.resumed_from)?;
        d.set_item("diverged", p.diverged)?;
        d.set_item("invalid", p.invalid)?;
        d.set_item("interrupted", outcome.interrupted)?;
        Ok(d)
    }

    /// What a worker needs to plan the same campaign without its files: the campaign file's
    /// text, its name and directory, the base scenario's text, and the meta it must plan to.
    fn portable<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("text", &self.source.text)?;
        d.set_item("origin", &self.source.origin)?;
        d.set_item("dir", self.source.dir.as_deref())?;
        d.set_item("base_text", self.base_text.as_deref())?;
        d.set_item("spec_hash", &self.meta.spec_hash)?;
        d.set_item("code", &self.meta.code)?;
        Ok(d)
    }

    /// Stores one run flown by [`CampaignPlan::fly`] (a dict as it returns), in one
    /// transaction; returns its status (`completed`, `diverged`, `invalid`).
    fn record(&self, run: &Bound<'_, PyDict>) -> PyResult<&'static str> {
        let (record, rows) = from_dict(run)?;
        if record.run >= self.plan.run_count() {
            return Err(PyValueError::new_err(format!(
                "run {} is not a run of the campaign ({} runs)",
                record.run,
                self.plan.run_count()
            )));
        }
        self.store().record(&record, &rows).map_err(os_error)?;
        Ok(record.outcome.name())
    }

    /// Writes the copy of the campaign file, campaign.toml, into the campaign's directory (as
    /// the command line does when a session ends), atomically.
    fn finish(&self) -> PyResult<()> {
        let copy = self.dir.join("campaign.toml");
        write_atomic(&copy, self.source.text.as_bytes())
            .map_err(|e| os_error(format!("cannot write {}: {e}", copy.display())))
    }
}

/// `bytes` into `path` through `path.partial`, renamed when complete.
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let partial = PathBuf::from(format!("{}.partial", path.display()));
    std::fs::write(&partial, bytes)?;
    std::fs::rename(&partial, path)
}

/// A campaign planned on a worker from a driver's [`Campaign::portable`].
#[pyclass(module = "echelon._echelon", frozen)]
pub struct CampaignPlan {
    plan: Plan,
}

#[pymethods]
impl CampaignPlan {
    /// Plans the campaign of `portable`; a plan whose meta (the campaign, its base scenario,
    /// the code's version and numerics) differs from the driver's is a CampaignError: this
    /// machine would fly other runs than the driver stores.
    #[new]
    fn new(portable: &Bound<'_, PyDict>) -> PyResult<Self> {
        let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            portable
                .get_item(key)?
                .ok_or_else(|| PyKeyError::new_err(key.to_string()))
        };
        let text: String = get("text")?.extract()?;
        let origin: String = get("origin")?.extract()?;
        let dir: Option<PathBuf> = get("dir")?.extract()?;
        let base_text: Option<String> = get("base_text")?.extract()?;
        let spec_hash: String = get("spec_hash")?.extract()?;
        let code: String = get("code")?.extract()?;
        let plan = Plan::from_text_with_base(&text, &origin, dir.as_deref(), base_text.as_deref())
            .map_err(plan_error)?;
        let meta = plan.meta();
        if meta.spec_hash != spec_hash || meta.code != code {
            return Err(CampaignError::new_err(format!(
                "campaign {origin} plans differently here than on its driver (driver: {code}, \
                 campaign {spec_hash}; here: {}, campaign {}): install the same echelon on \
                 every node",
                meta.code, meta.spec_hash
            )));
        }
        Ok(Self { plan })
    }

    /// Runs of the campaign.
    #[getter]
    fn total(&self) -> u64 {
        self.plan.run_count()
    }

    /// Flies the runs `runs` (indices) one after the other, with the GIL released; returns a
    /// dict per run for [`Campaign::record`]. Ctrl-C (or a cancelled task) stops between runs.
    fn fly<'py>(&self, py: Python<'py>, runs: Vec<u64>) -> PyResult<Bound<'py, PyList>> {
        let total = self.plan.run_count();
        if let Some(bad) = runs.iter().find(|&&r| r >= total) {
            return Err(PyValueError::new_err(format!(
                "run {bad} is not a run of the campaign ({total} runs)"
            )));
        }
        let flown = detached(py, |stop| {
            let mut out = Vec::with_capacity(runs.len());
            for &run in &runs {
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    break;
                }
                out.push(runner::fly(&self.plan, self.plan.run_id(run)));
            }
            out
        })?;
        let list = PyList::empty(py);
        for (record, rows) in &flown {
            list.append(to_dict(py, record, rows)?)?;
        }
        Ok(list)
    }
}

/// A flown run as a dict of plain values (exact: integers and f64 as Python has them).
fn to_dict<'py>(
    py: Python<'py>,
    record: &RunRecord,
    rows: &[MetricRow],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("run", record.run)?;
    d.set_item("point", record.point)?;
    d.set_item("replicate", record.replicate)?;
    d.set_item("seed", record.seed)?;
    d.set_item("scenario_hash", &record.scenario_hash)?;
    d.set_item("status", record.outcome.name())?;
    d.set_item("reason", record.reason.as_deref())?;
    d.set_item("divergence", record.divergence.as_deref())?;
    d.set_item("wall_s", record.wall_s)?;
    d.set_item("values", &record.values)?;
    let metrics: Vec<(usize, &str, Option<f64>)> = rows
        .iter()
        .map(|r| (r.agent, r.metric.as_str(), r.value))
        .collect();
    d.set_item("metrics", metrics)?;
    Ok(d)
}

/// The inverse of [`to_dict`].
fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<(RunRecord, Vec<MetricRow>)> {
    let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(key)?
            .ok_or_else(|| PyKeyError::new_err(key.to_string()))
    };
    let status: String = get("status")?.extract()?;
    let outcome = [
        RunOutcome::Completed,
        RunOutcome::Diverged,
        RunOutcome::Invalid,
    ]
    .into_iter()
    .find(|o| o.name() == status)
    .ok_or_else(|| PyValueError::new_err(format!("`{status}` is not a run's status")))?;
    let record = RunRecord {
        run: get("run")?.extract()?,
        point: get("point")?.extract()?,
        replicate: get("replicate")?.extract()?,
        seed: get("seed")?.extract()?,
        scenario_hash: get("scenario_hash")?.extract()?,
        outcome,
        reason: get("reason")?.extract()?,
        divergence: get("divergence")?.extract()?,
        wall_s: get("wall_s")?.extract()?,
        values: get("values")?.extract()?,
    };
    let rows: Vec<(usize, String, Option<f64>)> = get("metrics")?.extract()?;
    let rows = rows
        .into_iter()
        .map(|(agent, metric, value)| MetricRow {
            agent,
            metric,
            value,
        })
        .collect();
    Ok((record, rows))
}

/// Writes the results of the campaign in `dir` as one table (a row per run and agent, the
/// fleet first: `echelon campaign export`'s) into `path` (default `DIR/results.parquet`),
/// as Parquet or, for `format="csv"` or a `.csv` path, CSV. Returns the path written.
#[pyfunction]
#[pyo3(signature = (dir, path=None, format=None))]
pub fn export(
    py: Python<'_>,
    dir: PathBuf,
    path: Option<PathBuf>,
    format: Option<String>,
) -> PyResult<PathBuf> {
    let csv = match format.as_deref() {
        Some("csv") => true,
        Some("parquet") => false,
        Some(other) => {
            return Err(PyValueError::new_err(format!(
                "format `{other}`: parquet or csv"
            )))
        }
        None => path
            .as_ref()
            .is_some_and(|p| p.extension().is_some_and(|e| e == "csv")),
    };
    let path = path.unwrap_or_else(|| {
        dir.join(if csv {
            "results.csv"
        } else {
            "results.parquet"
        })
    });
    let store_path = dir.join(STORE_FILE);
    py.detach(|| {
        if !store_path.is_file() {
            return Err(format!(
                "{} holds no campaign store ({STORE_FILE}); run the campaign first",
                dir.display()
            ));
        }
        let store = Store::open(&store_path).map_err(|e| e.to_string())?;
        let results = table::results(&store).map_err(|e| e.to_string())?;
        let cannot = |e: std::io::Error| format!("cannot write {}: {e}", path.display());
        if csv {
            write_atomic(&path, results.to_csv().as_bytes()).map_err(cannot)
        } else {
            let partial = PathBuf::from(format!("{}.partial", path.display()));
            let file = std::fs::File::create(&partial).map_err(cannot)?;
            let file = echelon_columnar::write_table(&results, file).map_err(cannot)?;
            file.sync_all().map_err(cannot)?;
            std::fs::rename(&partial, &path).map_err(cannot)
        }
    })
    .map_err(os_error)?;
    Ok(path)
}
