//! Reproduction report of Echelon: an in-memory observer for the time series, the paper's
//! figures as PNG and SVG (with an embedded font, so no system font is needed), Table 2 beside
//! the paper's, the claim-by-claim report in Markdown and self-contained HTML, the overlays of
//! `echelon compare` and the point-mass / fixed-wing fidelity tables and figures.
//!
//! Heavy dependencies (plotters) live here, in a leaf crate, never in the control or sim crates.
#![warn(missing_docs)]

pub mod base64;
pub mod claims;
pub mod collect;
pub mod comparison;
pub mod fidelity;
pub mod figures;
pub mod plot;
pub mod report;
pub mod table2;

use thiserror::Error;

/// Why a figure or report could not be produced.
#[derive(Debug, Error)]
pub enum ReportError {
    /// The plotting library failed while drawing.
    #[error("drawing figure `{figure}` failed: {reason}")]
    Draw {
        /// File stem of the figure.
        figure: String,
        /// The library's message.
        reason: String,
    },
    /// PNG encoding failed.
    #[error("encoding figure `{figure}` as PNG failed: {reason}")]
    Png {
        /// File stem of the figure.
        figure: String,
        /// The encoder's message.
        reason: String,
    },
    /// Writing a file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}
