//! The replay loop: one pass over a source, association of the mocap
//! streams, the replay step on each sample, and every frame (or skip) handed
//! to every sink in turn. Frames go out one at a time; memory stays flat.

use std::ops::ControlFlow;

use crate::associate::{Associated, AssociationConfig, Associator};
use crate::event::{Event, Source, SourceError};
use crate::reference::ReferenceSource;
use crate::skip::{Skip, SkipCounts, SkipReason};
use crate::step::{replay_step, StepParams, Velocities};
use crate::velocity::VelocityEstimator;
use crate::{Sink, SinkError};

/// Everything a replay needs besides the source and the sinks.
#[derive(Debug)]
pub struct ReplayConfig {
    pub step: StepParams,
    pub association: AssociationConfig,
    pub reference: ReferenceSource,
    /// Reference time origin, ns; `None`: the stamp of A's first pose.
    pub t0_ns: Option<i64>,
    /// Cut-off of the controller's velocity low-pass, Hz.
    pub velocity_cutoff_hz: f64,
}

/// Why a replay stopped.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Source(#[from] SourceError),
    #[error(transparent)]
    Sink(#[from] SinkError),
}

/// What a replay did, for the reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunSummary {
    /// Events read from the source.
    pub events: u64,
    /// Frames handed to the sinks.
    pub frames: u64,
    /// Skips per reason (sample drops, B problems, taut spans).
    pub counts: SkipCounts,
    /// Setpoint, control or truth messages dropped for breaking time order.
    pub side_out_of_order: u64,
    /// The reference time origin used, ns.
    pub t0_ns: Option<i64>,
    /// Stamps of the first and last frame, ns.
    pub first_stamp_ns: Option<i64>,
    pub last_stamp_ns: Option<i64>,
    /// Flight times (s) of the samples of A that were lost, first
    /// [`RunSummary::MAX_DROPOUT_TIMES`] of them.
    pub dropout_times_s: Vec<f64>,
    /// The progress callback stopped the run before the end of the source.
    pub interrupted: bool,
}

impl RunSummary {
    /// How many dropout times are kept for the report.
    pub const MAX_DROPOUT_TIMES: usize = 100_000;

    /// Samples of A lost before they became frames, span-at-cable-length
    /// samples excepted (they are flagged; see [`RunSummary::flagged`]).
    pub fn dropped(&self) -> u64 {
        self.counts.dropped_samples() - self.flagged()
    }

    /// Samples flagged because the span reached the cable length.
    pub fn flagged(&self) -> u64 {
        self.counts.get(SkipReason::SpanAtCableLength)
    }
}

/// How often (in events) the progress callback is called.
const PROGRESS_EVERY: u64 = 16_384;

/// Replay `source` into `sinks`. `progress(done, total)` is called now and
/// then with the source's progress (messages, say); when it returns
/// `Break` (Ctrl-C) reading stops, and what was read is still replayed and
/// finished. Each sink's `finish` is called at the end; an error from the
/// source or a sink stops the run without it.
pub fn run(
    source: &mut dyn Source,
    cfg: &ReplayConfig,
    sinks: &mut [&mut dyn Sink],
    progress: &mut dyn FnMut(u64, Option<u64>) -> ControlFlow<()>,
) -> Result<RunSummary, ReplayError> {
    let mut asc = Associator::new(cfg.association);
    let mut state = StepState { cfg, summary: RunSummary { t0_ns: cfg.t0_ns, ..Default::default() }, velocity: VelocityEstimator::new(cfg.velocity_cutoff_hz) };
    while let Some(event) = source.next_event() {
        let event = event?;
        if state.summary.t0_ns.is_none()
            && let Event::PoseA { stamp_ns, .. } = &event
        {
            state.summary.t0_ns = Some(*stamp_ns);
        }
        state.summary.events += 1;
        asc.push(event);
        while let Some(out) = asc.pop() {
            state.handle(out, sinks)?;
        }
        if state.summary.events % PROGRESS_EVERY == 0 {
            let (done, total) = source.progress();
            if progress(done, total).is_break() {
                state.summary.interrupted = true;
                break;
            }
        }
    }
    asc.finish();
    while let Some(out) = asc.pop() {
        state.handle(out, sinks)?;
    }
    let (done, total) = source.progress();
    let _ = progress(done, total);
    for sink in sinks.iter_mut() {
        sink.finish()?;
    }
    state.summary.counts.merge(asc.counts());
    state.summary.side_out_of_order = asc.side_out_of_order();
    Ok(state.summary)
}

struct StepState<'a> {
    cfg: &'a ReplayConfig,
    summary: RunSummary,
    velocity: VelocityEstimator,
}

impl StepState<'_> {
    fn t_of(&self, stamp_ns: i64) -> f64 {
        (stamp_ns - self.summary.t0_ns.unwrap_or(stamp_ns)) as f64 * 1e-9
    }

    fn handle(&mut self, out: Associated, sinks: &mut [&mut dyn Sink]) -> Result<(), SinkError> {
        match out {
            Associated::Skip(skip) => self.skipped(skip, false, sinks),
            Associated::Sample(mut sample) => {
                let t = self.t_of(sample.stamp_ns);
                let desired = match self.cfg.reference.desired(&sample, t) {
                    Ok(d) => d,
                    Err(reason) => return self.skipped(Skip { stamp_ns: sample.stamp_ns, reason }, true, sinks),
                };
                let cable = self.cfg.step.cable;
                let start = || match catenary::map_setpoint(&cable, &desired) {
                    Ok((a, b)) => Velocities { a: a.velocity, b: b.velocity },
                    Err(_) => Velocities::default(),
                };
                let vel = self.velocity.update(t, &sample.pose_a.position, &sample.pose_b.position, start);
                sample.index = self.summary.frames;
                let stamp_ns = sample.stamp_ns;
                match replay_step(sample, t, &self.cfg.step, desired, &vel) {
                    Ok(frame) => {
                        self.summary.frames += 1;
                        self.summary.first_stamp_ns.get_or_insert(stamp_ns);
                        self.summary.last_stamp_ns = Some(stamp_ns);
                        sinks.iter_mut().try_for_each(|s| s.push(&frame))
                    }
                    Err(reason) => self.skipped(Skip { stamp_ns, reason }, true, sinks),
                }
            }
        }
    }

    /// Report a skip to the sinks; `count` when the associator has not counted it.
    fn skipped(&mut self, skip: Skip, count: bool, sinks: &mut [&mut dyn Sink]) -> Result<(), SinkError> {
        if count {
            self.summary.counts.add(skip.reason);
        }
        if skip.reason.drops_sample() && self.summary.dropout_times_s.len() < RunSummary::MAX_DROPOUT_TIMES {
            let t = self.t_of(skip.stamp_ns);
            self.summary.dropout_times_s.push(t);
        }
        sinks.iter_mut().try_for_each(|s| s.skipped(&skip))
    }
}
