//! Exit statuses and the one error type of the commands.
//!
//! | status | meaning |
//! |---|---|
//! | 0 | the command completed (and, with `--require-bounds`, the bounds held) |
//! | 1 | an I/O error: a file could not be read or written (the message names it) |
//! | 2 | the scenario or the command line is invalid (the message names the field), or `--out` holds files no echelon manifest lists |
//! | 3 | a run diverged; what was recorded up to the divergence is written |
//! | 4 | `--require-bounds` was given and a follower left its bound |

use echelon_scenario::load::LoadError;
use echelon_sim::metrics::Summary;

/// The command completed.
pub const EXIT_OK: u8 = 0;
/// An I/O error.
pub const EXIT_IO: u8 = 1;
/// The scenario or the command line is invalid.
pub const EXIT_BAD_INPUT: u8 = 2;
/// A run diverged.
pub const EXIT_DIVERGED: u8 = 3;
/// `--require-bounds` failed.
pub const EXIT_BOUNDS_VIOLATED: u8 = 4;
/// `campaign replay` flew a run that differs from the one its store holds.
pub const EXIT_NOT_REPRODUCED: u8 = 5;

/// Why a command stopped before finishing its work.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The scenario or the command line is invalid (exit 2).
    #[error("{0}")]
    Input(String),
    /// A file could not be read or written (exit 1); the message names the path.
    #[error("{0}")]
    Io(String),
}

impl CliError {
    /// The exit status of this error.
    pub fn status(&self) -> u8 {
        match self {
            CliError::Input(_) => EXIT_BAD_INPUT,
            CliError::Io(_) => EXIT_IO,
        }
    }
}

impl From<LoadError> for CliError {
    fn from(e: LoadError) -> Self {
        match e {
            LoadError::Read { .. } => CliError::Io(e.to_string()),
            LoadError::Invalid(message) => CliError::Input(message),
        }
    }
}

impl From<anyhow::Error> for CliError {
    /// Writing outputs failed (the context names the file).
    fn from(e: anyhow::Error) -> Self {
        CliError::Io(format!("{e:#}"))
    }
}

/// What a command's exit status is.
pub type CliResult = Result<u8, CliError>;

/// The exit status of a command that flew several named runs (`compare`, `fidelity`,
/// `reproduce`): [`EXIT_DIVERGED`] after naming, on stderr, every run that diverged with where
/// and why; `written` says what was kept. [`EXIT_OK`] when none did.
pub fn exit_for_runs<'a>(
    runs: impl IntoIterator<Item = (&'a str, &'a Summary)>,
    written: &str,
) -> u8 {
    let diverged: Vec<String> = runs
        .into_iter()
        .filter_map(|(name, s)| {
            s.divergence.as_ref().map(|d| {
                format!(
                    "{name} (t = {} s, agent {}, {}: {})",
                    d.t, d.agent, d.signal, d.reason
                )
            })
        })
        .collect();
    if diverged.is_empty() {
        return EXIT_OK;
    }
    eprintln!(
        "run diverged for: {} ({written} up to the divergence are written)",
        diverged.join("; ")
    );
    EXIT_DIVERGED
}
