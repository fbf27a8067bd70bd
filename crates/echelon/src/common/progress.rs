//! A progress bar for long runs, as an observer: drawn on stderr only when stderr is a
//! terminal, cleared when the run ends, and never touching the results.

use echelon_sim::engine::{Frame, Observer};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Runs shorter than this many agent-steps (about a tenth of a second) get no bar.
pub const MIN_AGENT_STEPS: u64 = 1_000_000;

/// Observer drawing a progress bar with the simulated time and the agent-steps per second.
pub struct ProgressObserver {
    bar: ProgressBar,
    agents: u64,
    horizon: f64,
    /// Update the bar every this many steps (about 500 updates per run).
    stride: u64,
}

impl ProgressObserver {
    /// A bar for a run of `steps` steps of `agents` agents over `horizon` seconds, or `None`
    /// when stderr is not a terminal or the run is short.
    pub fn for_run(steps: u64, agents: usize, horizon: f64) -> Option<Self> {
        if !std::io::stderr().is_terminal() {
            return None;
        }
        Self::with_target(steps, agents, horizon, ProgressDrawTarget::stderr())
    }

    /// A bar drawn to `target` (for tests: a hidden target), or `None` for a short run.
    pub fn with_target(
        steps: u64,
        agents: usize,
        horizon: f64,
        target: ProgressDrawTarget,
    ) -> Option<Self> {
        let agents = agents as u64;
        if steps.saturating_mul(agents) < MIN_AGENT_STEPS {
            return None;
        }
        let style = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} (ETA {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        let bar = ProgressBar::with_draw_target(Some(steps), target).with_style(style);
        Some(Self {
            bar,
            agents,
            horizon,
            stride: (steps / 500).max(1),
        })
    }
}

impl Observer for ProgressObserver {
    fn observe(&mut self, frame: &Frame<'_>) {
        if frame.is_final {
            self.bar.finish_and_clear();
            return;
        }
        if !frame.step.is_multiple_of(self.stride) {
            return;
        }
        self.bar.set_position(frame.step);
        let secs = self.bar.elapsed().as_secs_f64();
        let rate = if secs > 0.0 {
            (frame.step * self.agents) as f64 / secs / 1e6
        } else {
            0.0
        };
        self.bar.set_message(format!(
            "t = {:.1}/{} s, {} agents, {rate:.1} M agent-steps/s",
            frame.t, self.horizon, self.agents
        ));
    }
}

impl Drop for ProgressObserver {
    fn drop(&mut self) {
        // A run that diverged ends without a final frame: clear the bar anyway.
        if !self.bar.is_finished() {
            self.bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_model::reference::ReferenceState;
    use echelon_scenario::scenario::Scenario;
    use echelon_sim::engine::{AgentFrame, Simulation};

    #[test]
    fn short_runs_get_no_bar_and_long_ones_follow_the_steps() {
        assert!(ProgressObserver::with_target(100, 3, 1.0, ProgressDrawTarget::hidden()).is_none());
        // 200 steps × 5000 agents passes the threshold; the bar follows the frames' steps.
        let mut bar =
            ProgressObserver::with_target(200, 5000, 2.0, ProgressDrawTarget::hidden()).unwrap();
        let agents = [AgentFrame::default()];
        let frame = |step: u64| Frame {
            step,
            t: step as f64 * 0.01,
            h: 0.01,
            is_final: step == 200,
            reference: ReferenceState::default(),
            agents: &agents,
        };
        for step in 0..120 {
            bar.observe(&frame(step));
        }
        assert_eq!(bar.bar.position(), 119);
        assert!(!bar.bar.is_finished());
        bar.observe(&frame(200));
        assert!(bar.bar.is_finished());
    }

    #[test]
    fn a_run_drives_the_bar_to_its_end() {
        let mut s = Scenario::paper();
        s.time.horizon = 2.0;
        let mut bar =
            ProgressObserver::with_target(200, 5000, 2.0, ProgressDrawTarget::hidden()).unwrap();
        Simulation::new(&s.clone().validated().unwrap())
            .unwrap()
            .run(&mut [&mut bar]);
        assert!(bar.bar.is_finished());
    }
}
