//! One flight replayed into its statistics, as `catbench replay --json`
//! gives them: the library call that the CLI makes too, so that a script,
//! a notebook or the CLI resolve and score a flight the same way.
//!
//! [`open`] (the replay's own, [`replay::config::open`]) lays the caller's
//! overrides over the configuration file (`config`, else `./catbench.toml`
//! if present) and the log's metadata; [`replay_report`] runs the flight through the
//! statistics (and the load's sink when the flight has a load) beside any
//! sinks of the caller's, and builds the [`RunInfo`] and the [`StatsReport`].

use std::ops::ControlFlow;

pub use replay::config::{OpenError, open};
use replay::flight::FlightError;
use replay::{Flight, RunSummary, Sink};

use crate::{AnalysisError, LoadSink, RunInfo, StatsReport, StatsSink};

/// Why a flight gave no statistics.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Flight(#[from] FlightError),
    /// The statistics of the log named.
    #[error("{log}: {source}")]
    Stats { log: String, source: AnalysisError },
}

/// What one replay gave: the report, and the sinks' state for the caller's
/// further outputs (the HTML report reads `stats` and `info`).
pub struct Replayed {
    pub report: StatsReport,
    pub stats: StatsSink,
    pub info: RunInfo,
    pub summary: RunSummary,
}

/// Replay `flight` into `stats` (and a load sink when the flight has a
/// load) beside the caller's `extra` sinks, and score it.
pub fn replay_report<S: Sink + ?Sized>(
    flight: &mut Flight,
    mut stats: StatsSink,
    extra: &mut S,
    progress: &mut dyn FnMut(u64, Option<u64>) -> ControlFlow<()>,
) -> Result<Replayed, ReplayError> {
    let mut load = flight.config.load.is_some().then(LoadSink::default);
    let summary = flight.run(&mut (&mut stats, &mut load, extra), progress)?;
    flight.check_auto_load(load.as_ref().map_or(0, |l| l.estimates()))?;
    let log = flight.log().display().to_string();
    let info = RunInfo::of_replay(&log, flight.meta.scenario.as_deref(), &flight.config, &summary);
    let report = stats.report(&info).map_err(|source| ReplayError::Stats { log, source })?.with_source(&summary);
    let report = StatsReport { load: load.as_ref().and_then(|l| l.report()), ..report };
    Ok(Replayed { report, stats, info, summary })
}
