//! Time-series recording: one CSV row per step and agent, written as the run goes.
//!
//! Memory does not grow with the horizon: a recorded step is formatted into reusable buffers
//! and handed to the writer. In a parallel run, large steps are formatted in chunks on the
//! run's step workers (`Frame::spread`) and written in agent order, so the bytes are the same
//! for any thread count.

use crate::decimal;
use crate::engine::{AgentFrame, Frame, Observer, Watched, MAX_PARTS};
use echelon_scenario::scenario::RecordParams;
use std::io::{self, Write};

/// A recorded signal: its column name and how to read it from a frame.
pub type Column = (&'static str, fn(&AgentFrame) -> f64);

/// The per-agent columns after `t` and `agent`, in order: one list for names and values.
pub const COLUMNS: &[Column] = &[
    ("x", |a| a.state.x),
    ("y", |a| a.state.y),
    ("psi", |a| a.state.psi),
    ("u", |a| a.state.u),
    ("r", |a| a.state.r),
    ("x_d", |a| a.target.x),
    ("y_d", |a| a.target.y),
    ("course_d", |a| a.target.course),
    ("speed_d", |a| a.target.speed),
    ("e_x", |a| a.control.guidance.e_x),
    ("e_y", |a| a.control.guidance.e_y),
    ("b_x", |a| a.control.guidance.b_x),
    ("b_y", |a| a.control.guidance.b_y),
    ("psi_d", |a| a.control.psi_d),
    ("u_d", |a| a.control.guidance.u_d),
    ("e_psi", |a| a.control.heading_error),
    ("r_d", |a| a.control.yaw_rate_demand),
    ("e_r", |a| a.control.yaw.error),
    ("e_u", |a| a.control.speed.error),
    ("tau_d", |a| a.control.yaw.command),
    ("tau_held", |a| a.yaw.held),
    ("tau_applied", |a| a.applied.torque),
    ("thrust_d", |a| a.control.speed.command),
    ("thrust_held", |a| a.thrust.held),
    ("thrust_applied", |a| a.applied.thrust),
    ("d_hat_psi", |a| a.control.heading_estimate),
    ("d_hat_r", |a| a.control.yaw.disturbance_estimate),
    ("d_hat_u", |a| a.control.speed.disturbance_estimate),
    ("nn_r", |a| a.control.yaw.network_output),
    ("nn_u", |a| a.control.speed.network_output),
    ("lumped_torque", |a| a.lumped.torque),
    ("lumped_thrust", |a| a.lumped.thrust),
    ("yaw_event", |a| f64::from(u8::from(a.yaw.fired))),
    ("thrust_event", |a| f64::from(u8::from(a.thrust.fired))),
];

/// The columns a run with a `[network]` adds after [`COLUMNS`]: the age of information of
/// the message each agent's desired point rests on \[s\], and its distance to the true
/// desired point \[m\].
pub const NETWORK_COLUMNS: &[Column] = &[
    ("age", |a| a.network_age),
    ("formation_error", |a| a.formation_error),
];

/// The columns of a run's time series: [`COLUMNS`], and [`NETWORK_COLUMNS`] with a network
/// (so a run without one writes exactly the columns it always did).
pub fn columns_for(network: bool) -> Vec<Column> {
    let mut c = COLUMNS.to_vec();
    if network {
        c.extend_from_slice(NETWORK_COLUMNS);
    }
    c
}

/// The CSV header line (without newline) of [`COLUMNS`].
pub fn header() -> String {
    header_of(COLUMNS)
}

/// The CSV header line (without newline) of `columns`.
pub fn header_of(columns: &[Column]) -> String {
    let mut h = String::from("t,agent");
    for (name, _) in columns {
        h.push(',');
        h.push_str(name);
    }
    h
}

/// Rows formatted per parallel task.
const ROWS_PER_CHUNK: usize = 256;

/// Appends one CSV row (with its newline) to `buf`.
fn format_row(buf: &mut String, columns: &[Column], t: f64, a: &AgentFrame) {
    // The text of `format!("{}")`, written faster (crate::decimal).
    decimal::push_f64(buf, t);
    buf.push(',');
    buf.push_str(itoa::Buffer::new().format(a.id));
    for (_, value) in columns {
        buf.push(',');
        decimal::push_f64(buf, value(a));
    }
    buf.push('\n');
}

/// Which rows of which frames a `[record]` section keeps: every `every`-th step and the final
/// one, of the agents it lists (all when empty). Shared by every time-series format.
#[derive(Debug, Clone)]
pub struct RowSelector {
    filter: RecordParams,
    /// Frame positions of the agents kept (from the first frame; recomputed if the number
    /// of agents changes).
    selected: Vec<usize>,
    selected_for: Option<usize>,
}

impl RowSelector {
    /// The selector of `filter`.
    pub fn new(filter: RecordParams) -> Self {
        Self {
            filter,
            selected: Vec::new(),
            selected_for: None,
        }
    }

    /// The agents whose rows it keeps ([`Observer::watch`]): every step of them, since a
    /// bad command can make any step the final one.
    pub fn watch(&self) -> Watched {
        if self.filter.agents.is_empty() {
            Watched::All
        } else {
            Watched::Ids(self.filter.agents.clone())
        }
    }

    /// The frame positions of the agents kept of `frame`, or `None` when the step is not.
    pub fn rows(&mut self, frame: &Frame<'_>) -> Option<&[usize]> {
        let every = self.filter.every.max(1);
        if !frame.step.is_multiple_of(every) && !frame.is_final {
            return None;
        }
        if self.selected_for != Some(frame.agents.len()) {
            let mut wanted = self.filter.agents.clone();
            wanted.sort_unstable();
            self.selected = frame
                .agents
                .iter()
                .enumerate()
                .filter(|(_, a)| wanted.is_empty() || wanted.binary_search(&a.id).is_ok())
                .map(|(i, _)| i)
                .collect();
            self.selected_for = Some(frame.agents.len());
        }
        Some(&self.selected)
    }
}

/// Writes frames as CSV to any writer. An I/O error stops writing and is reported by `finish`.
pub struct CsvRecorder<W: Write> {
    out: W,
    columns: Vec<Column>,
    selector: RowSelector,
    error: Option<io::Error>,
    header_written: bool,
    rows: u64,
    /// Text of one recorded step, reused: one buffer per chunk of rows.
    buffers: Vec<String>,
}

impl<W: Write> CsvRecorder<W> {
    /// A recorder writing [`COLUMNS`] to `out`.
    pub fn new(out: W, filter: RecordParams) -> Self {
        Self::with_columns(out, filter, COLUMNS.to_vec())
    }

    /// A recorder writing `columns` to `out` ([`columns_for`]).
    pub fn with_columns(out: W, filter: RecordParams, columns: Vec<Column>) -> Self {
        Self {
            out,
            columns,
            selector: RowSelector::new(filter),
            error: None,
            header_written: false,
            rows: 0,
            buffers: Vec::new(),
        }
    }

    /// Number of data rows written.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Formats the rows `selected` of `frame` into `buffers` (one per chunk).
    fn format(
        buffers: &mut Vec<String>,
        columns: &[Column],
        selected: &[usize],
        frame: &Frame<'_>,
    ) {
        // At most MAX_PARTS chunks, so that the run's workers can take them all.
        let per_chunk = ROWS_PER_CHUNK.max(selected.len().div_ceil(MAX_PARTS));
        let chunks = selected.len().div_ceil(per_chunk).max(1);
        buffers.resize_with(chunks, String::new);
        let (t, agents) = (frame.t, frame.agents);
        let fill = |buf: &mut String, rows: &[usize]| {
            buf.clear();
            for &i in rows {
                format_row(buf, columns, t, &agents[i]);
            }
        };
        if selected.is_empty() {
            buffers[0].clear();
        }
        let parts = buffers.iter_mut().zip(selected.chunks(per_chunk));
        if chunks > 1 && frame.spread.threads() > 1 {
            frame.spread.parts(parts, |_, (buf, rows)| fill(buf, rows));
            return;
        }
        for (buf, rows) in parts {
            fill(buf, rows);
        }
    }

    fn write_frame(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        if !self.header_written {
            writeln!(self.out, "{}", header_of(&self.columns))?;
            self.header_written = true;
        }
        let Some(selected) = self.selector.rows(frame) else {
            return Ok(());
        };
        Self::format(&mut self.buffers, &self.columns, selected, frame);
        self.rows += selected.len() as u64;
        for buf in &self.buffers {
            self.out.write_all(buf.as_bytes())?;
        }
        Ok(())
    }

    /// Flushes and returns the writer, or the first I/O error met.
    pub fn finish(mut self) -> io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()?;
        Ok(self.out)
    }
}

impl<W: Write> Observer for CsvRecorder<W> {
    fn observe(&mut self, frame: &Frame<'_>) {
        if self.error.is_none() {
            if let Err(e) = self.write_frame(frame) {
                self.error = Some(e);
            }
        }
    }

    fn watch(&self) -> Watched {
        self.selector.watch()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_model::reference::ReferenceState;

    /// `n` agents with distinct, awkward values (long decimals, negatives, integers).
    fn agents(n: usize) -> Vec<AgentFrame> {
        (0..n)
            .map(|i| {
                let mut a = AgentFrame {
                    id: i + 1,
                    ..AgentFrame::default()
                };
                let v = i as f64;
                a.state.x = v * 0.1 + 1.0 / 3.0;
                a.state.y = -v * 1e-7;
                a.state.u = v;
                a.control.guidance.e_x = (v * 0.37).sin();
                a.yaw.fired = i % 3 == 0;
                a
            })
            .collect()
    }

    fn record(frames: &[AgentFrame], filter: RecordParams, steps: u64) -> (String, u64) {
        record_on(frames, filter, steps, crate::engine::Spread::SERIAL)
    }

    fn record_on(
        frames: &[AgentFrame],
        filter: RecordParams,
        steps: u64,
        spread: crate::engine::Spread<'_>,
    ) -> (String, u64) {
        let mut rec = CsvRecorder::new(Vec::new(), filter);
        for step in 0..=steps {
            rec.observe(&Frame {
                step,
                t: step as f64 * 0.01,
                h: 0.01,
                is_final: step == steps,
                reference: ReferenceState::default(),
                agents: frames,
                spread,
            });
        }
        let rows = rec.rows();
        (String::from_utf8(rec.finish().unwrap()).unwrap(), rows)
    }

    #[test]
    fn rows_are_the_same_bytes_whatever_the_threads() {
        // 1000 agents: four chunks of rows, formatted on different threads when there are some.
        let frames = agents(1000);
        let all = RecordParams {
            every: 1,
            agents: vec![],
            ..RecordParams::default()
        };
        let one = record(&frames, all.clone(), 2);
        let three = crate::engine::Spread::with_threads(3, |spread| {
            record_on(&frames, all.clone(), 2, spread)
        });
        assert!(one == three);
        // 100 000 rows a step: more chunks of 256 than a spread takes, so fewer, longer ones.
        let many = agents(100_000);
        let serial = record(&many, all.clone(), 0);
        let spread = crate::engine::Spread::with_threads(2, |spread| {
            record_on(&many, all.clone(), 0, spread)
        });
        assert_eq!(serial.1, 100_000);
        assert!(serial == spread);
        // Header plus 3 steps × 1000 agents, in agent order within each step.
        let lines: Vec<&str> = one.0.lines().collect();
        assert_eq!(lines.len(), 1 + 3000);
        assert_eq!(one.1, 3000);
        assert_eq!(lines[0], header());
        for (k, line) in lines[1..].iter().enumerate() {
            let id: usize = line.split(',').nth(1).unwrap().parse().unwrap();
            assert_eq!(id, k % 1000 + 1);
            assert_eq!(line.split(',').count(), 2 + COLUMNS.len());
        }
        // Shortest round-trip floats: the values read back exactly.
        let x: f64 = lines[2].split(',').nth(2).unwrap().parse().unwrap();
        assert_eq!(x, frames[1].state.x);
    }

    #[test]
    fn subsets_and_strides_select_rows_and_keep_the_final_step() {
        let frames = agents(50);
        let filter = RecordParams {
            every: 4,
            // Unknown ids and duplicates are harmless; order follows the frame.
            agents: vec![9, 1, 5, 77, 5],
            ..RecordParams::default()
        };
        let (text, rows) = record(&frames, filter, 10);
        let got: Vec<(String, usize)> = text
            .lines()
            .skip(1)
            .map(|l| {
                let mut f = l.split(',');
                (
                    f.next().unwrap().to_string(),
                    f.next().unwrap().parse().unwrap(),
                )
            })
            .collect();
        // Steps 0, 4, 8 and the final step 10; agents 1, 5, 9.
        let mut expected = Vec::new();
        for t in ["0", "0.04", "0.08", "0.1"] {
            for id in [1, 5, 9] {
                expected.push((t.to_string(), id));
            }
        }
        assert_eq!(got, expected);
        assert_eq!(rows, 12);
    }
}
