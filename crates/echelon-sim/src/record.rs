//! Time-series recording: one CSV row per step and agent, written as the run goes.

use crate::engine::{AgentFrame, Frame, Observer};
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

/// The CSV header line (without newline).
pub fn header() -> String {
    let mut h = String::from("t,agent");
    for (name, _) in COLUMNS {
        h.push(',');
        h.push_str(name);
    }
    h
}

/// Which rows to write.
#[derive(Debug, Clone, Default)]
pub struct RecordFilter {
    /// Write every k-th step (1 = all). The final step is always written.
    pub every: u64,
    /// Only these vertex ids (empty = all).
    pub agents: Vec<usize>,
}

/// Writes frames as CSV to any writer. An I/O error stops writing and is reported by `finish`.
pub struct CsvRecorder<W: Write> {
    out: W,
    filter: RecordFilter,
    error: Option<io::Error>,
    header_written: bool,
    rows: u64,
}

impl<W: Write> CsvRecorder<W> {
    /// A recorder writing to `out`.
    pub fn new(out: W, filter: RecordFilter) -> Self {
        Self {
            out,
            filter,
            error: None,
            header_written: false,
            rows: 0,
        }
    }

    /// Number of data rows written.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    fn write_frame(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        if !self.header_written {
            writeln!(self.out, "{}", header())?;
            self.header_written = true;
        }
        let every = self.filter.every.max(1);
        if !frame.step.is_multiple_of(every) && !frame.is_final {
            return Ok(());
        }
        for a in frame.agents {
            if !self.filter.agents.is_empty() && !self.filter.agents.contains(&a.id) {
                continue;
            }
            write!(self.out, "{},{}", frame.t, a.id)?;
            for (_, value) in COLUMNS {
                write!(self.out, ",{}", value(a))?;
            }
            writeln!(self.out)?;
            self.rows += 1;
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
}
