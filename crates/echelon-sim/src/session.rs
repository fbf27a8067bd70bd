//! One complete run with the standard observers attached: the CSV recorder and the online
//! metrics, plus any extra observers. The CLI, the comparison harness and the tests all run
//! scenarios through this, so there is one way to get a status, a summary and a time series.

use crate::engine::{Observer, Parallelism, RunStatus, Simulation};
use crate::metrics::{MetricsObserver, Summary};
use crate::record::CsvRecorder;
use crate::ConfigError;
use echelon_scenario::scenario::RecordParams;
use echelon_scenario::scenario::ValidatedScenario;
use std::io::Write;

/// What a recorded run produced.
pub struct RecordedRun<W: Write> {
    /// How the run ended.
    pub status: RunStatus,
    /// Every metric (summary.json).
    pub summary: Summary,
    /// The recorder, holding the writer; call `finish` to flush it and see any I/O error.
    pub recorder: CsvRecorder<W>,
}

/// Runs `scenario` with `parallelism`, recording the time series into `csv` (rows chosen by
/// `filter`), the metrics, and `extra` observers watching the same steps.
pub fn run_recorded<W: Write>(
    scenario: &ValidatedScenario,
    parallelism: Parallelism,
    csv: W,
    filter: RecordParams,
    extra: &mut [&mut dyn Observer],
) -> Result<RecordedRun<W>, ConfigError> {
    run_recorded_with(scenario, parallelism, csv, filter, extra, &mut |_, _| {})
}

/// [`run_recorded`], telling `setup(built, total)` how the set-up of the agents goes
/// ([`Simulation::new_with_progress`]); the frames tell the observers how the run goes.
pub fn run_recorded_with<W: Write>(
    scenario: &ValidatedScenario,
    parallelism: Parallelism,
    csv: W,
    filter: RecordParams,
    extra: &mut [&mut dyn Observer],
    setup: &mut dyn FnMut(usize, usize),
) -> Result<RecordedRun<W>, ConfigError> {
    let columns = crate::record::columns_for(scenario.network.is_some());
    let mut recorder = CsvRecorder::with_columns(csv, filter, columns);
    let (status, summary) = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut recorder];
        observers.extend(extra.iter_mut().map(|o| &mut **o as &mut dyn Observer));
        run_observed(scenario, parallelism, &mut observers, setup)?
    };
    Ok(RecordedRun {
        status,
        summary,
        recorder,
    })
}

/// The one run every other function here is: `scenario` built (telling `setup(built,
/// total)`), flown with the metrics and `observers` watching every step, and summarised.
pub fn run_observed(
    scenario: &ValidatedScenario,
    parallelism: Parallelism,
    observers: &mut [&mut dyn Observer],
    setup: &mut dyn FnMut(usize, usize),
) -> Result<(RunStatus, Summary), ConfigError> {
    let mut sim = Simulation::new_with_progress(scenario, setup)?.with_parallelism(parallelism);
    // The metrics are updated inside the step, each agent's as soon as its frame is written.
    let mut metrics = MetricsObserver::new(scenario);
    let status = sim.run_folded(observers, &mut metrics);
    // The agents are no longer needed: free them before the summary is built (at 10⁶
    // followers they hold about 5 GB, the summary about half a gigabyte more).
    let trigger_stats = sim.trigger_stats();
    let network_stats = sim.network_stats();
    drop(sim);
    let summary = metrics.summary_with_network(scenario, &status, &trigger_stats, &network_stats);
    Ok((status, summary))
}

/// [`run_recorded`] into memory with every row recorded: status, summary and CSV bytes.
pub fn run_in_memory(
    scenario: &ValidatedScenario,
    parallelism: Parallelism,
) -> Result<(RunStatus, Summary, Vec<u8>), ConfigError> {
    let all = RecordParams {
        every: 1,
        agents: Vec::new(),
        ..RecordParams::default()
    };
    let run = run_recorded(scenario, parallelism, Vec::new(), all, &mut [])?;
    #[allow(clippy::expect_used)] // a Vec<u8> writer never fails
    let csv = run
        .recorder
        .finish()
        .expect("writing to memory cannot fail");
    Ok((run.status, run.summary, csv))
}

/// A run with the metrics and nothing recorded (campaigns keep only the summary): status and
/// summary, with `extra` observers watching the same steps.
pub fn run_summary(
    scenario: &ValidatedScenario,
    parallelism: Parallelism,
    extra: &mut [&mut dyn Observer],
) -> Result<(RunStatus, Summary), ConfigError> {
    run_observed(scenario, parallelism, extra, &mut |_, _| {})
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_scenario::scenario::Scenario;

    /// A summary-only run gives the summary of a recorded run, for a completed and a
    /// diverged run alike.
    #[test]
    fn a_summary_only_run_summarises_as_a_recorded_one() {
        let mut s = Scenario::paper();
        s.time.horizon = 2.0;
        let mut diverging = s.clone();
        diverging.divergence.max_position_error = 1.0;
        for s in [s, diverging] {
            let v = s.validated().unwrap();
            let (status, summary, _) = run_in_memory(&v, Parallelism::Serial).unwrap();
            let (status2, summary2) = run_summary(&v, Parallelism::Serial, &mut []).unwrap();
            assert_eq!(status, status2);
            assert_eq!(summary, summary2);
        }
    }
}
