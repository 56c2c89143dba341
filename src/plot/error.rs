//! Errors of the plotting module.

use std::path::PathBuf;

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The figure has no data to draw.
    #[error("figure '{figure}': nothing to draw ({what})")]
    Empty {
        /// Figure title.
        figure: String,
        /// What is missing.
        what: String,
    },
    /// A series holds NaN or an infinity where a number is needed.
    #[error("figure '{figure}': series '{series}' holds a value that is not a finite number")]
    NonFinite {
        /// Figure title.
        figure: String,
        /// Series, sample or path group name.
        series: String,
    },
    /// A heat-map grid whose value count does not match its shape.
    #[error("figure '{figure}': a grid of {columns} x {rows} cells needs {expected} values, got {got}")]
    GridShape {
        /// Figure title.
        figure: String,
        /// Cells along x.
        columns: usize,
        /// Cells along y.
        rows: usize,
        /// `columns * rows`.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// plotters failed while drawing.
    #[error("figure '{figure}': drawing failed: {message}")]
    Draw {
        /// Figure title.
        figure: String,
        /// plotters' message.
        message: String,
    },
    /// The SVG file could not be written.
    #[error("cannot write figure {path}: {source}")]
    Io {
        /// Target file.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
}

impl PlotError {
    /// A closure mapping any plotters error to [`PlotError::Draw`] for `figure`.
    pub(crate) fn draw<E: std::fmt::Display>(figure: &str) -> impl Fn(E) -> PlotError + '_ {
        move |e| PlotError::Draw { figure: figure.to_string(), message: e.to_string() }
    }

    /// [`PlotError::NonFinite`] for `series` of `figure`.
    pub(crate) fn non_finite(figure: &str, series: &str) -> PlotError {
        PlotError::NonFinite { figure: figure.to_string(), series: series.to_string() }
    }

    /// [`PlotError::Empty`] for `figure`.
    pub(crate) fn empty(figure: &str, what: &str) -> PlotError {
        PlotError::Empty { figure: figure.to_string(), what: what.to_string() }
    }
}
