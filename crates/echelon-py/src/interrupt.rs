//! Work done without the GIL, stoppable by Ctrl-C.
//!
//! Python handles a signal only on its main thread, and only when something asks it to: a
//! long Rust call that held the GIL would both freeze every other Python thread and ignore
//! Ctrl-C until it returned. So the work runs on a thread of its own with the GIL released,
//! and the calling thread waits for it, asking Python every [`SIGNAL_POLL`] whether a signal
//! arrived; when one did (its exception is a `KeyboardInterrupt` for Ctrl-C), the work is
//! told to stop through an [`AtomicBool`], and the exception is raised once it has.

use echelon_sim::engine::{Frame, Observer};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::any::Any;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// How often the waiting thread asks Python whether a signal arrived.
pub const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs `work` on a thread of its own with the GIL released, while the calling thread checks
/// for signals. `work` is handed the stop flag, set when a signal's handler raised; that
/// exception is returned after `work` has returned (whatever it returned). A panic in `work`
/// (a bug) is a `RuntimeError`, not an abort of the interpreter.
pub fn detached<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let (joined, signal) = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, finished) = mpsc::channel::<()>();
            let stop = &stop;
            let worker = scope.spawn(move || {
                let result = work(stop);
                drop(done);
                result
            });
            let mut signal = None;
            // The sender is dropped when the work returns or unwinds: then the wait ends.
            while let Err(mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(SIGNAL_POLL) {
                if signal.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        stop.store(true, Ordering::SeqCst);
                        signal = Some(e);
                    }
                }
            }
            (worker.join(), signal)
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    joined.map_err(|payload| {
        PyRuntimeError::new_err(format!(
            "internal error in echelon (please report it): {}",
            panic_message(payload.as_ref())
        ))
    })
}

/// The text of a panic's payload.
fn panic_message(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".to_string())
}

/// The payload a stopped run unwinds with (not a panic: no hook runs, nothing is printed).
struct Stopped;

/// An observer that ends the run it watches, between two steps, once `stop` is set.
///
/// The engine has no stop request: a run ends at its horizon or at a divergence. This
/// observer unwinds out of the step loop (with [`panic::resume_unwind`], which runs no panic
/// hook), dropping the simulation on the way; [`unless_stopped`] catches exactly that.
pub struct StopWhenAsked<'a>(pub &'a AtomicBool);

impl StopWhenAsked<'_> {
    /// Unwinds to [`unless_stopped`] if the flag is set.
    pub fn check(&self) {
        if self.0.load(Ordering::Relaxed) {
            panic::resume_unwind(Box::new(Stopped));
        }
    }
}

impl Observer for StopWhenAsked<'_> {
    fn observe(&mut self, _frame: &Frame<'_>) {
        self.check();
    }

    /// It reads no agent's frame.
    fn watch(&self) -> echelon_sim::engine::Watched {
        echelon_sim::engine::Watched::Ids(Vec::new())
    }
}

/// `f()`, or `None` when a [`StopWhenAsked`] inside it ended it; any other unwind goes on.
pub fn unless_stopped<T>(f: impl FnOnce() -> T) -> Option<T> {
    match panic::catch_unwind(AssertUnwindSafe(f)) {
        Ok(value) => Some(value),
        Err(payload) if payload.is::<Stopped>() => None,
        Err(payload) => panic::resume_unwind(payload),
    }
}
