//! The typed errors of the analysis crate. Each message names the file, the
//! statistic or the input at fault, in one line.

use std::path::PathBuf;

/// Why an analysis step failed.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// Nothing to compute statistics over: every frame was outside the window
    /// or non-finite, or none arrived. Never turned into NaN.
    #[error(
        "no samples for statistics ({seen} frames: {outside_window} outside the window, {non_finite} non-finite; {dropped} samples dropped, {flagged} flagged)"
    )]
    NoSamples { seen: u64, outside_window: u64, non_finite: u64, dropped: u64, flagged: u64 },
    /// A computed statistic is not finite (the errors overflow f64).
    #[error("statistic {name} is not finite ({value})")]
    NonFiniteStatistic { name: String, value: f64 },
    /// `--trust-threshold` is negative or not finite.
    #[error("trust threshold {metres} m: must be finite and ≥ 0")]
    BadTrustThreshold { metres: f64 },
    /// `--from`/`--to` do not make a window.
    #[error("bad window: {0}")]
    BadWindow(String),
    /// The output's extension names no format we write.
    #[error("{}: unknown table format (use .parquet or .csv)", path.display())]
    UnknownFormat { path: PathBuf },
    /// A file could not be read or written (the cause is the `source`).
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// polars failed to build, write or read a table (the cause is the `source`).
    #[error("{}", path.display())]
    Table {
        path: PathBuf,
        #[source]
        source: polars::error::PolarsError,
    },
    /// A frame or `finish` arrived after `finish`.
    #[error("{}: the table is already finished", path.display())]
    Finished { path: PathBuf },
    /// A stats JSON file could not be parsed.
    #[error("{}: not a catbench stats JSON", path.display())]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// plotters failed to draw a plot.
    #[error("plot {plot}: {message}")]
    Plot { plot: String, message: String },
}

impl From<AnalysisError> for replay::SinkError {
    fn from(e: AnalysisError) -> Self {
        replay::SinkError::wrap(e)
    }
}
