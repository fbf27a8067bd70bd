//! The exceptions: the library's errors as Python raises them, with the messages the command
//! line prints (after its `error: `).
//!
//! | library error | exception | the command line's exit status |
//! |---|---|---|
//! | `LoadError::Invalid`, a bad preset or `--set` | [`ScenarioError`] | 2 |
//! | `LoadError::Read` | `FileNotFoundError` or `OSError` | 1 |
//! | a bad campaign file, a store of another campaign | [`CampaignError`] | 2 |
//! | a store that cannot be read or written | `OSError` | 1 |

use echelon_scenario::diagnostics::reported_place;
use echelon_scenario::load::LoadError;
use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    echelon,
    ScenarioError,
    PyValueError,
    "An invalid scenario, preset or setting. `str(e)` and `e.message` are the message \
     `echelon run` prints (after `error: `); `e.path` is the dotted path of the field (or \
     None), `e.line` and `e.column` its place in the scenario's text (or None)."
);

create_exception!(
    echelon,
    CampaignError,
    PyValueError,
    "An invalid campaign file (the message names the field, its line and column), or a \
     campaign directory holding a store of another campaign or other code, or other files."
);

/// A [`ScenarioError`] with `message`, its `path`, `line` and `column` read from it.
pub fn scenario_error(py: Python<'_>, message: String) -> PyErr {
    let (path, location) = reported_place(&message);
    let err = ScenarioError::new_err(message.clone());
    let value = err.value(py);
    // Setting attributes on a fresh exception object cannot fail; if it did, the message
    // would still carry everything.
    let _ = value.setattr("message", message);
    let _ = value.setattr("path", path);
    let _ = value.setattr("line", location.map(|l| l.line));
    let _ = value.setattr("column", location.map(|l| l.column));
    err
}

/// The exception of a scenario that could not be loaded.
pub fn load_error(py: Python<'_>, e: LoadError) -> PyErr {
    match e {
        LoadError::Read { ref source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(e.to_string())
        }
        LoadError::Read { .. } => PyOSError::new_err(e.to_string()),
        LoadError::Invalid(message) => scenario_error(py, message),
    }
}

/// An `OSError` with `message`.
pub fn os_error(message: impl std::fmt::Display) -> PyErr {
    PyOSError::new_err(message.to_string())
}
