//! Progress on stderr for every phase of a command that lasts more than about a second, never
//! touching the results.
//!
//! Where it goes ([`Display::for_stderr`]): on a terminal, a bar (a spinner when the phase has
//! no count) that appears only once the phase has lasted [`BAR_DELAY`] and is cleared when it
//! ends; anywhere else (a pipe, a log file, CI) a plain line every [`LINE_INTERVAL`] and one
//! when a phase that printed ends; nothing with `--quiet`. `ECHELON_PROGRESS=bar|lines|off`
//! chooses the kind and `ECHELON_PROGRESS_EVERY=SECONDS` the interval of the lines.
//!
//! indicatif draws the bar; it draws nothing when stderr is not a terminal, so the plain lines
//! are written here.

use echelon_sim::engine::{Frame, Observer};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// How long a phase runs before its bar appears (shorter phases draw nothing).
pub const BAR_DELAY: Duration = Duration::from_millis(500);

/// The default interval between plain progress lines.
pub const LINE_INTERVAL: Duration = Duration::from_secs(5);

/// Where progress is shown.
#[derive(Debug, Clone, PartialEq)]
pub enum Display {
    /// Not at all (`--quiet`, or `ECHELON_PROGRESS=off`).
    Hidden,
    /// A bar on stderr, a terminal.
    Bar,
    /// A plain line on stderr every `every`.
    Lines {
        /// The interval between lines.
        every: Duration,
    },
}

impl Display {
    /// What suits stderr: hidden when `quiet`, else as `ECHELON_PROGRESS` says, else a bar on a
    /// terminal and lines (every `ECHELON_PROGRESS_EVERY` seconds, default 5) otherwise.
    pub fn for_stderr(quiet: bool) -> Self {
        let kind = std::env::var("ECHELON_PROGRESS").ok();
        let every = std::env::var("ECHELON_PROGRESS_EVERY")
            .ok()
            .and_then(|s| s.trim().parse::<f64>().ok())
            .filter(|s| s.is_finite() && *s >= 0.0)
            .map(Duration::from_secs_f64)
            .unwrap_or(LINE_INTERVAL);
        Self::choose(
            quiet,
            kind.as_deref(),
            std::io::stderr().is_terminal(),
            every,
        )
    }

    /// [`Display::for_stderr`] from its inputs (an unknown `kind` counts as unset).
    fn choose(quiet: bool, kind: Option<&str>, terminal: bool, every: Duration) -> Self {
        match (quiet, kind) {
            (true, _) | (_, Some("off")) => Display::Hidden,
            (_, Some("bar")) => Display::Bar,
            (_, Some("lines")) => Display::Lines { every },
            _ if terminal => Display::Bar,
            _ => Display::Lines { every },
        }
    }
}

/// One phase of a command (setting up agents, flying, calibrating, writing a large file);
/// dropping it ends it: its bar is cleared, or, if it printed a line, how long it took is.
pub struct Phase {
    label: String,
    total: Option<u64>,
    started: Instant,
    kind: Kind,
}

enum Kind {
    Hidden,
    Bar(Option<ProgressBar>),
    Lines {
        every: Duration,
        next: Instant,
        printed: bool,
    },
}

impl Phase {
    /// A phase of `total` units (or an unknown number) reported through [`Phase::update`].
    pub fn begin(display: &Display, label: impl Into<String>, total: Option<u64>) -> Self {
        let started = Instant::now();
        let kind = match display {
            Display::Hidden => Kind::Hidden,
            Display::Bar => Kind::Bar(None),
            Display::Lines { every } => Kind::Lines {
                every: *every,
                next: started + *every,
                printed: false,
            },
        };
        Self {
            label: label.into(),
            total,
            started,
            kind,
        }
    }

    /// A phase with no count that the caller knows to be long (e.g. writing a 10⁶-agent
    /// summary): a spinner at once on a terminal, a line at once otherwise.
    pub fn long(display: &Display, label: impl Into<String>) -> Self {
        let mut phase = Self::begin(display, label, None);
        match &mut phase.kind {
            Kind::Hidden => {}
            Kind::Bar(bar) => *bar = Some(new_bar(&phase.label, phase.total)),
            Kind::Lines { printed, .. } => {
                line(&format!("{} …", phase.label));
                *printed = true;
            }
        }
        phase
    }

    /// `done` units are done; `detail` (called only when something is drawn) says more.
    pub fn update(&mut self, done: u64, detail: impl FnOnce() -> String) {
        let now = Instant::now();
        let elapsed = now - self.started;
        match &mut self.kind {
            Kind::Hidden => {}
            Kind::Bar(bar) => {
                if bar.is_none() && elapsed >= BAR_DELAY {
                    *bar = Some(new_bar(&self.label, self.total));
                }
                if let Some(b) = bar {
                    b.set_position(done);
                    b.set_message(detail());
                }
            }
            Kind::Lines {
                every,
                next,
                printed,
            } => {
                if now < *next {
                    return;
                }
                *next = now + *every;
                *printed = true;
                line(&progress_line(
                    &self.label,
                    done,
                    self.total,
                    elapsed,
                    &detail(),
                ));
            }
        }
    }
}

/// A bar of `total` units (a spinner when unknown) labelled `label`, drawn on stderr.
fn new_bar(label: &str, total: Option<u64>) -> ProgressBar {
    let bar = match total {
        Some(n) => {
            let style = ProgressStyle::with_template(
                "{spinner} {prefix} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} (ETA {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar());
            ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::stderr()).with_style(style)
        }
        None => {
            let style =
                ProgressStyle::with_template("{spinner} {prefix} [{elapsed_precise}] {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner());
            let bar =
                ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr()).with_style(style);
            bar.enable_steady_tick(Duration::from_millis(200));
            bar
        }
    };
    bar.set_prefix(label.to_string());
    bar
}

impl Drop for Phase {
    fn drop(&mut self) {
        match &self.kind {
            Kind::Hidden | Kind::Bar(None) => {}
            Kind::Bar(Some(bar)) => bar.finish_and_clear(),
            Kind::Lines { printed, .. } => {
                if *printed {
                    line(&format!(
                        "{}: done in {:.1} s",
                        self.label,
                        self.started.elapsed().as_secs_f64()
                    ));
                }
            }
        }
    }
}

/// A plain progress line: `LABEL: 45 % (4500 of 10000) after 3.2 s, DETAIL, about 4 s left`.
fn progress_line(
    label: &str,
    done: u64,
    total: Option<u64>,
    elapsed: Duration,
    detail: &str,
) -> String {
    let secs = elapsed.as_secs_f64();
    let mut s = format!("{label}: ");
    match total {
        Some(n) if n > 0 => {
            let fraction = done as f64 / n as f64;
            s.push_str(&format!(
                "{:.0} % ({done} of {n}) after {secs:.1} s",
                100.0 * fraction
            ));
            if fraction > 0.0 && fraction < 1.0 {
                let left = secs * (1.0 - fraction) / fraction;
                s.push_str(&format!(", about {left:.0} s left"));
            }
        }
        _ => s.push_str(&format!("{done} after {secs:.1} s")),
    }
    if !detail.is_empty() {
        s.push_str(&format!(" · {detail}"));
    }
    s
}

/// Writes one line to stderr, ignoring a closed stderr.
fn line(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// From this many followers on, computing and writing a run's summary takes about a second
/// or more (measured: 10⁶ followers, 2.3 s to compute and 6.5 s to write), so it is shown.
pub const LONG_SUMMARY_FROM: usize = 100_000;

/// The flying phase of a run as an observer: steps done, simulated time and agent-steps/s;
/// after the final frame, for a large fleet, the summary being computed (until it is dropped).
pub struct ProgressObserver {
    display: Display,
    /// Begun at the first frame (so the set-up before it is not counted as flying).
    phase: Option<Phase>,
    steps: u64,
    agents: u64,
    horizon: f64,
    /// Look at the clock every this many steps (about 2000 times per run).
    stride: u64,
}

impl ProgressObserver {
    /// The progress of a run of `steps` steps of `agents` agents over `horizon` seconds.
    pub fn for_run(display: &Display, steps: u64, agents: usize, horizon: f64) -> Self {
        Self {
            display: display.clone(),
            phase: None,
            steps,
            agents: agents as u64,
            horizon,
            stride: (steps / 2000).max(1),
        }
    }
}

impl Observer for ProgressObserver {
    fn observe(&mut self, frame: &Frame<'_>) {
        if frame.is_final {
            // The flying phase ends here; what follows is the summary.
            self.phase = (self.agents >= LONG_SUMMARY_FROM as u64).then(|| {
                Phase::long(
                    &self.display,
                    format!("summarising {} followers", self.agents),
                )
            });
            return;
        }
        if !frame.step.is_multiple_of(self.stride) {
            return;
        }
        let (display, steps) = (&self.display, self.steps);
        let phase = self
            .phase
            .get_or_insert_with(|| Phase::begin(display, "flying", Some(steps)));
        let (agents, horizon) = (self.agents, self.horizon);
        let secs = phase.started.elapsed().as_secs_f64();
        phase.update(frame.step, || {
            let rate = if secs > 0.0 {
                (frame.step * agents) as f64 / secs / 1e6
            } else {
                0.0
            };
            format!(
                "t = {:.1}/{horizon} s, {agents} agents, {rate:.1} M agent-steps/s",
                frame.t
            )
        });
    }

    /// It reads only the step's time.
    fn watch(&self) -> echelon_sim::engine::Watched {
        echelon_sim::engine::Watched::Ids(Vec::new())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_display_follows_quiet_then_the_variable_then_the_terminal() {
        let every = Duration::from_secs(5);
        let lines = Display::Lines { every };
        assert_eq!(
            Display::choose(true, Some("bar"), true, every),
            Display::Hidden
        );
        assert_eq!(
            Display::choose(false, Some("off"), true, every),
            Display::Hidden
        );
        assert_eq!(Display::choose(false, Some("lines"), true, every), lines);
        assert_eq!(
            Display::choose(false, Some("bar"), false, every),
            Display::Bar
        );
        assert_eq!(Display::choose(false, None, true, every), Display::Bar);
        assert_eq!(Display::choose(false, None, false, every), lines);
        assert_eq!(Display::choose(false, Some("fancy"), false, every), lines);
    }

    #[test]
    fn a_progress_line_gives_the_share_done_and_the_time_left() {
        let l = progress_line(
            "flying",
            2500,
            Some(10_000),
            Duration::from_secs(2),
            "t = 25 s",
        );
        assert_eq!(
            l,
            "flying: 25 % (2500 of 10000) after 2.0 s, about 6 s left · t = 25 s"
        );
        let l = progress_line("calibrating", 7, None, Duration::from_millis(1500), "");
        assert_eq!(l, "calibrating: 7 after 1.5 s");
        // Done: no time left is promised.
        let l = progress_line("set-up", 10, Some(10), Duration::from_secs(1), "");
        assert_eq!(l, "set-up: 100 % (10 of 10) after 1.0 s");
    }

    #[test]
    fn a_bar_appears_only_after_its_delay() {
        let mut p = Phase::begin(&Display::Bar, "flying", Some(100));
        p.update(1, String::new);
        assert!(matches!(p.kind, Kind::Bar(None)), "a bar drawn at once");
        p.started -= BAR_DELAY;
        p.update(2, String::new);
        match &p.kind {
            Kind::Bar(Some(b)) => assert_eq!(b.position(), 2),
            _ => panic!("no bar after the delay"),
        }
    }

    #[test]
    fn lines_wait_for_their_interval() {
        let every = Duration::from_secs(3600);
        let mut p = Phase::begin(&Display::Lines { every }, "flying", Some(100));
        let mut asked = 0;
        p.update(1, || {
            asked += 1;
            String::new()
        });
        assert_eq!(asked, 0, "a line before its interval");
        if let Kind::Lines { next, .. } = &mut p.kind {
            *next = Instant::now();
        }
        p.update(2, || {
            asked += 1;
            String::new()
        });
        assert_eq!(asked, 1, "no line once the interval passed");
        assert!(matches!(p.kind, Kind::Lines { printed: true, .. }));
    }
}
