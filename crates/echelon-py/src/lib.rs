//! `echelon._echelon`, the extension module of the Python package `echelon`: a thin layer over
//! the Rust library, so a run from Python is the run `echelon run` makes, bit for bit.
//!
//! - [`run`]: a scenario (the embedded paper scenario, a file, TOML text or a dict) through
//!   the scenario pipeline (`echelon_scenario::load::ScenarioRequest`, presets and `--set`
//!   settings as the command line applies them), flown by `echelon_sim::session::run_observed`
//!   with the metrics and a recorder of the time series' columns (the rows and columns of
//!   `timeseries.csv`, as NumPy arrays); the summary comes back as `summary.json`'s text.
//! - [`validate`], [`presets`], [`default_scenario`]: `echelon run`'s checking, `echelon
//!   presets` and `echelon default-scenario`.
//! - [`campaign`]: campaigns, run here or elsewhere (Ray workers) into the same store.
//!
//! Every long call runs with the GIL released and stops on Ctrl-C ([`interrupt`]); invalid
//! input raises `ScenarioError` or `CampaignError` with the command line's message
//! ([`errors`]). The Python-facing signatures, docstrings and stubs are in `python/echelon`.

use echelon_scenario::presets::Preset;
use echelon_scenario::scenario::PAPER_SCENARIO_TOML;
use echelon_sim::engine::{Observer, Parallelism, RunStatus};
use echelon_sim::session::run_observed;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

pub mod campaign;
pub mod errors;
pub mod input;
pub mod interrupt;
pub mod series;

use errors::{load_error, scenario_error};
use interrupt::{detached, unless_stopped, StopWhenAsked};

/// Flies a scenario as `echelon run` does and returns a dict: `status` (`completed` or
/// `diverged`), `summary_json` (summary.json's text, without its final newline), `scenario`
/// (the resolved scenario.toml) and `columns` (the time series, a dict of NumPy arrays).
#[pyfunction]
#[pyo3(signature = (scenario=None, presets=None, set=None, record_every=None, record_agents=None, threads=None))]
fn run<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    presets: Option<&Bound<'py, PyAny>>,
    set: Option<&Bound<'py, PyAny>>,
    record_every: Option<u64>,
    record_agents: Option<Vec<usize>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let request = input::request(py, scenario, presets, set, record_every, record_agents)?;
    let pool = match threads {
        None => None,
        Some(0) => return Err(PyValueError::new_err("threads must be at least 1")),
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("cannot start {n} threads: {e}")))?,
        ),
    };
    /// Why a run gave no result.
    enum Failed {
        Load(echelon_scenario::load::LoadError),
        Build(echelon_scenario::ConfigError),
        Stopped,
    }
    let flown = detached(py, |stop| {
        let scenario = request.load().map_err(Failed::Load)?;
        let mut columns =
            series::ColumnRecorder::new(scenario.record.clone(), scenario.network.is_some());
        let fly = || {
            let mut stopper = StopWhenAsked(stop);
            let check = StopWhenAsked(stop);
            let mut observers: [&mut dyn Observer; 2] = [&mut columns, &mut stopper];
            // A large swarm's set-up takes seconds: Ctrl-C stops it too.
            run_observed(&scenario, Parallelism::Auto, &mut observers, &mut |_, _| {
                check.check()
            })
        };
        let result = match &pool {
            Some(pool) => unless_stopped(|| pool.install(fly)),
            None => unless_stopped(fly),
        };
        let (status, summary) = result.ok_or(Failed::Stopped)?.map_err(Failed::Build)?;
        Ok((status, summary, scenario.to_toml(), columns))
    })?;
    let (status, summary, scenario_toml, columns) = match flown {
        Ok(done) => done,
        Err(Failed::Load(e)) => return Err(load_error(py, e)),
        Err(Failed::Build(e)) => return Err(scenario_error(py, e.to_string())),
        // Only a signal sets the stop flag, and `detached` raises its exception first.
        Err(Failed::Stopped) => {
            return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
                "the run was stopped",
            ))
        }
    };
    let summary_json = serde_json::to_string_pretty(&summary)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot write the summary: {e}")))?;
    let out = PyDict::new(py);
    out.set_item(
        "status",
        match status {
            RunStatus::Completed => "completed",
            RunStatus::Diverged(_) => "diverged",
        },
    )?;
    out.set_item("summary_json", summary_json)?;
    out.set_item("scenario", scenario_toml)?;
    out.set_item("columns", columns.into_dict(py)?)?;
    Ok(out)
}

/// Loads and validates a scenario as `echelon run` does, without flying it; returns the
/// resolved scenario.toml. Invalid input raises ScenarioError.
#[pyfunction]
#[pyo3(signature = (scenario=None, presets=None, set=None, record_every=None, record_agents=None))]
fn validate<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    presets: Option<&Bound<'py, PyAny>>,
    set: Option<&Bound<'py, PyAny>>,
    record_every: Option<u64>,
    record_agents: Option<Vec<usize>>,
) -> PyResult<String> {
    let request = input::request(py, scenario, presets, set, record_every, record_agents)?;
    py.detach(|| request.load().map(|s| s.to_toml()))
        .map_err(|e| load_error(py, e))
}

/// The named presets with what each does, in `echelon presets`' order.
#[pyfunction]
fn presets() -> Vec<(&'static str, &'static str)> {
    Preset::ALL
        .iter()
        .map(|p| (p.name(), p.description()))
        .collect()
}

/// The embedded paper scenario's TOML, as `echelon default-scenario` prints it.
#[pyfunction]
fn default_scenario() -> &'static str {
    PAPER_SCENARIO_TOML
}

/// The time series' column names, in order (`t`, `agent`, then timeseries.csv's others) of a
/// run without or, `network`, with a `[network]` section (which adds its columns at the end).
#[pyfunction]
#[pyo3(signature = (network=false))]
fn columns(network: bool) -> Vec<&'static str> {
    ["t", "agent"]
        .into_iter()
        .chain(
            echelon_sim::record::columns_for(network)
                .into_iter()
                .map(|(n, _)| n),
        )
        .collect()
}

/// The module `echelon._echelon`.
#[pymodule]
fn _echelon(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(default_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(columns, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::export, m)?)?;
    m.add_class::<campaign::Campaign>()?;
    m.add_class::<campaign::CampaignPlan>()?;
    let py = m.py();
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("CampaignError", py.get_type::<errors::CampaignError>())?;
    Ok(())
}
