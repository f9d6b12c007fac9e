//! The closed loop's steps as the binary runs them: the recording's replay
//! into [`RecordingSinks`] (the caller drives the replay, with its progress
//! and interruption), the seeds, and both arms flown into [`SeedRun`]s.

use std::sync::Arc;

use analysis::{AnalysisError, RunInfo, StatsReport, StatsSink, Window};
use datasets::Reference;
use replay::{Flight, ReplayConfig, ReplayError, RunSummary};

use crate::html::{Track, TrackSink};
use crate::{FlightPlan, FlightProbe, Recording, SeedRun, fly_seeds};

/// The sinks on the recording's replay: its statistics, the probe, and its
/// track when a report is asked for.
pub struct RecordingSinks {
    pub stats: StatsSink,
    pub probe: FlightProbe,
    pub track: Option<TrackSink>,
}

/// What the recording's replay gave the closed loop.
pub struct Recorded {
    /// The flight's statistics as recorded.
    pub stats: StatsReport,
    pub recording: Recording,
    pub track: Option<Track>,
}

impl RecordingSinks {
    /// `keep_reference`: the flights fly the log's own setpoints (no
    /// `--reference`); `with_track`: keep the track for the HTML report.
    pub fn new(stats: StatsSink, keep_reference: bool, with_track: bool) -> RecordingSinks {
        RecordingSinks { stats, probe: FlightProbe::new(keep_reference), track: with_track.then(TrackSink::default) }
    }

    /// The sinks to hand the replay (a tuple of sinks is a sink).
    pub fn sinks(&mut self) -> (&mut StatsSink, &mut FlightProbe, &mut Option<TrackSink>) {
        (&mut self.stats, &mut self.probe, &mut self.track)
    }

    /// After the replay of `flight` (titled `log`, which tracked
    /// `trajectory` when not its own setpoints) that `summary` reports.
    pub fn finish(self, flight: &Flight, log: &str, trajectory: Option<Arc<dyn Reference>>, summary: &RunSummary) -> Result<Recorded, AnalysisError> {
        let info = RunInfo::of_replay(log, flight.meta.scenario.as_deref(), &flight.config, summary);
        let stats = self.stats.report(&info)?;
        let recording = self.probe.recording(&flight.meta, &flight.config, trajectory, summary);
        Ok(Recorded { stats, recording, track: self.track.map(|t| t.track()) })
    }
}

/// The seeds each arm flies: `n` of them, the baseline's own (the log's) first.
pub fn seeds(baseline: &FlightPlan, n: u64) -> Vec<u64> {
    (0..n).map(|k| baseline.config.seed.wrapping_add(k)).collect()
}

/// Fly one arm over `seeds` (in parallel) into the statistics, replayed
/// with `base`'s configuration (the recording's, see
/// [`flight_config`](crate::flight_config)); the first seed's track too when
/// `track`. `progress` gets the simulated milliseconds as they are flown.
pub fn fly_arm(plan: &FlightPlan, base: &ReplayConfig, seeds: &[u64], track: bool, progress: &(dyn Fn(u64) + Sync)) -> Result<Vec<SeedRun>, ReplayError> {
    let make = |k: usize| {
        let mut stats = StatsSink::new(Window::all());
        stats.reserve((plan.duration_s * plan.config.mocap_hz) as usize + 1);
        (stats, (track && k == 0).then(TrackSink::default))
    };
    let flights = fly_seeds(plan, base, seeds, make, progress)?;
    Ok(flights.into_iter().zip(seeds).map(|((outcome, (stats, t)), &seed)| SeedRun::new(seed, outcome, &stats, t.map(|t| t.track()))).collect())
}

/// Both arms ([`fly_arm`]), flown at once: (baseline, candidate).
pub fn fly_arms(
    baseline: &FlightPlan,
    candidate: &FlightPlan,
    base: &ReplayConfig,
    seeds: &[u64],
    track: bool,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Vec<SeedRun>, Vec<SeedRun>), ReplayError> {
    let (b, c) = rayon::join(|| fly_arm(baseline, base, seeds, track, progress), || fly_arm(candidate, base, seeds, track, progress));
    Ok((b?, c?))
}
