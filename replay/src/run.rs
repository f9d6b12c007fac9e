//! The replay loop: one pass over a source, association of the mocap
//! streams, the replay step on each sample, and every frame (or skip) handed
//! to every sink in turn, in stamp order. Frames go out one at a time;
//! memory stays flat (a few bounded batches in flight).
//!
//! Two stages run at once: a reader thread decodes the source and
//! associates the streams into batches of samples; the calling thread
//! evaluates the reference and the velocity filter in order, runs the
//! replay step of a batch in parallel (rayon; the step is a pure function),
//! after the sequential load estimate when there is one (`--load auto`),
//! and pushes the results to the sinks in order. The step of a batch runs
//! in the pool while the calling thread hands the previous batch's frames
//! to the sinks (the last batch, and a live source's when it has nothing
//! more yet, is handed out as soon as it is stepped). The sinks never leave
//! the calling thread.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

use rayon::prelude::*;

use crate::SourceError;
use crate::associate::{Associated, AssociationConfig, Associator};
use crate::cadence::PoseTimes;
use crate::event::{Event, Source};
use crate::load::{FrameLoad, LoadEstimator, LoadSetting, frame_load};
use crate::reference::ReferenceSource;
use crate::sink::{CONTINUE, Flow, Needs};
use crate::skip::{Skip, SkipCounts, SkipReason};
use crate::stamps::StreamStamps;
use crate::step::{StepParams, Velocities, replay_step_parts};
use crate::velocity::VelocityEstimator;
use crate::{Frame, Sample, Sink, SinkError};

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
    /// The load on the cable: none, known, or found from the force balance.
    pub load: LoadSetting,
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
    /// Why the run ended before the end of the source; `None`: it did not.
    pub stop: Option<Stop>,
    /// A's and B's accepted poses: their span and cadence.
    pub poses: [PoseTimes; 2],
    /// A samples given up with no B after them once A ran the association
    /// horizon ahead of B.
    pub ahead_of_b: u64,
    /// Which stamps each stream was replayed on (a log source's).
    pub stamps: Vec<StreamStamps>,
    /// How the container delivered time order, and what still came out of
    /// order (a log source's).
    pub time_order: Option<record::order::TimeOrder>,
}

/// Why a run ended before its source did. Neither is an error: the frames
/// so far were handed out and every sink was finished.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The progress callback said stop (Ctrl-C): what was read is replayed.
    Interrupted,
    /// A sink said stop: nothing after that frame was handed out.
    Sink,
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

    /// Whether Ctrl-C (the progress callback) stopped the run.
    pub fn interrupted(&self) -> bool {
        self.stop == Some(Stop::Interrupted)
    }
}

/// Samples and skips per batch handed from the reader to the step. Small
/// enough that the batches in flight stay in the caches (a frame is 1.5 kB,
/// so two batches of stepped frames are 3 MB), large enough that the hand-
/// offs between the threads (a channel, the pool's wake-ups) stay few. On
/// the lab bench 512 was 4–6 % faster than 2,048, then, once the reader
/// had less to do, 1,024 and 2,048 both about 4 % faster than 512 (see
/// docs/PERFORMANCE.md).
pub const BATCH_ITEMS: usize = 1024;
/// The fewest items the step hands to the thread pool at once; a smaller
/// batch (a live source's) is stepped on the calling thread.
const PARALLEL_MIN: usize = 64;
/// Batches in flight between the two stages.
const BATCHES_IN_FLIGHT: usize = 3;

/// What the reader thread sends.
enum Msg {
    /// `more`: another batch follows at once (the source was not idle).
    Batch {
        items: Vec<Associated>,
        t0_ns: Option<i64>,
        more: bool,
        done: u64,
        total: Option<u64>,
    },
    End {
        /// The summary's counts and what the source and the associator saw.
        tally: Box<RunSummary>,
        stopped: bool,
    },
    Failed(SourceError),
}

/// Replay `source` into `sink` (one sink, or several as a tuple, a slice or
/// a `Vec`: see [`Sink`]). `progress(done, total)` is called after each
/// batch with the source's progress (messages, say); when it returns `Break`
/// (Ctrl-C) reading stops, and what was read is still replayed. When a sink
/// returns `Break`, nothing more is handed out. Either way every sink's
/// `finish` is called with the summary; an error from the source or a sink
/// stops the run without it.
pub fn run<S: Sink + ?Sized>(
    source: &mut (dyn Source + Send),
    cfg: &ReplayConfig,
    sinks: &mut S,
    progress: &mut dyn FnMut(u64, Option<u64>) -> ControlFlow<()>,
) -> Result<RunSummary, ReplayError> {
    let stop = AtomicBool::new(false);
    let (tx, rx) = sync_channel::<Msg>(BATCHES_IN_FLIGHT);
    // Emptied batches go back to the reader, so no batch is allocated twice.
    let (recycle_tx, recycle_rx) = sync_channel::<Vec<Associated>>(BATCHES_IN_FLIGHT + 2);
    // What the sinks read, asked once: the reader and the step both follow it.
    let needs = sinks.needs();
    std::thread::scope(|scope| {
        let stop = &stop;
        let reader = ReaderConfig {
            association: cfg.association,
            measure_noise: cfg.step.uncertainty.measures_noise(),
            // The load estimator reads both attitudes, as do the sinks that say so.
            attitude: needs.attitude || matches!(cfg.load, LoadSetting::Auto { .. }),
        };
        scope.spawn(move || read_and_associate(source, reader, stop, &tx, &recycle_rx));
        let result = consume(rx, &recycle_tx, cfg, needs, sinks, progress, stop);
        // Dropping the receiver (inside `consume`) unblocks the reader.
        stop.store(true, Ordering::Relaxed);
        result
    })
}

/// How the reader stage associates.
#[derive(Clone, Copy)]
struct ReaderConfig {
    association: AssociationConfig,
    /// Measure the mocap noise of both pose streams.
    measure_noise: bool,
    /// Slerp B's attitude to A's stamps ([`Needs::attitude`]).
    attitude: bool,
}

/// The reader stage: decode, associate, batch.
fn read_and_associate(source: &mut (dyn Source + Send), cfg: ReaderConfig, stop: &AtomicBool, tx: &SyncSender<Msg>, recycled: &Receiver<Vec<Associated>>) {
    let mut asc = Associator::new(cfg.association).interpolating_attitude(cfg.attitude);
    if cfg.measure_noise {
        asc = asc.with_noise_meters(crate::noise::DEFAULT_WINDOW);
    }
    // The associator releases straight into the batch it hands on.
    asc.take_ready(Vec::with_capacity(BATCH_ITEMS));
    let mut t0_ns = None;
    let mut events = 0u64;
    let mut stopped = false;
    let send = |asc: &mut Associator, t0_ns, more: bool, source: &dyn Source| {
        let (done, total) = source.progress();
        let fresh = recycled.try_recv().unwrap_or_else(|_| Vec::with_capacity(BATCH_ITEMS));
        let items = asc.take_ready(fresh);
        tx.send(Msg::Batch { items, t0_ns, more, done, total }).is_ok()
    };
    while let Some(event) = source.next_event() {
        let event = match event {
            Ok(e) => e,
            Err(e) => {
                let _ = tx.send(Msg::Failed(e));
                return;
            }
        };
        if t0_ns.is_none()
            && let Event::PoseA { stamp_ns, .. } = &event
        {
            t0_ns = Some(*stamp_ns);
        }
        events += 1;
        asc.push(event);
        // A live source that is waiting hands out at once what is ready.
        if asc.ready() >= BATCH_ITEMS || (asc.ready() > 0 && source.idle()) {
            if !send(&mut asc, t0_ns, !source.idle(), source) {
                return;
            }
            if stop.load(Ordering::Relaxed) {
                stopped = true;
                break;
            }
        }
    }
    asc.finish();
    if asc.ready() > 0 && !send(&mut asc, t0_ns, false, source) {
        return;
    }
    let tally = RunSummary {
        events,
        t0_ns,
        counts: *asc.counts(),
        side_out_of_order: asc.side_out_of_order(),
        poses: asc.pose_times(),
        ahead_of_b: asc.ahead_of_b(),
        stamps: source.stamps(),
        time_order: source.time_order(),
        ..RunSummary::default()
    };
    let _ = tx.send(Msg::End { tally: Box::new(tally), stopped });
}

/// The step stage, on the calling thread: reference, velocity, parallel
/// replay step, sinks in order.
fn consume<S: Sink + ?Sized>(
    rx: Receiver<Msg>,
    recycle: &SyncSender<Vec<Associated>>,
    cfg: &ReplayConfig,
    needs: Needs,
    sinks: &mut S,
    progress: &mut dyn FnMut(u64, Option<u64>) -> ControlFlow<()>,
    stop: &AtomicBool,
) -> Result<RunSummary, ReplayError> {
    let mut state = StepState {
        cfg,
        needs,
        summary: RunSummary { t0_ns: cfg.t0_ns, ..Default::default() },
        velocity: VelocityEstimator::new(cfg.velocity_cutoff_hz),
        load: matches!(cfg.load, LoadSetting::Auto { .. }).then(|| LoadEstimator::new(cfg.step.cable, cfg.step.gains.quad_mass)),
        first_t: None,
        prepared: Vec::new(),
        pending: None,
        spare: Vec::new(),
    };
    let mut last_progress = (0, None);
    let mut first_batch = true;
    for msg in rx.iter() {
        match msg {
            Msg::Failed(e) => {
                // The frames stepped before the failure are still handed out.
                let _ = state.flush(sinks)?;
                return Err(e.into());
            }
            Msg::Batch { items, t0_ns, more, done, total } => {
                if state.summary.t0_ns.is_none() {
                    state.summary.t0_ns = t0_ns;
                }
                if std::mem::take(&mut first_batch)
                    && let Some(frames) = frames_expected(items.len(), done, total)
                {
                    tracing::debug!("about {frames} frames expected");
                    sinks.expect_frames(frames);
                }
                last_progress = (done, total);
                if state.summary.stop == Some(Stop::Sink) {
                    // A sink said stop: the rest is read to the end message and dropped.
                    let _ = recycle.try_send(items);
                    continue;
                }
                let (emptied, flow) = state.batch(items, more, sinks)?;
                let _ = recycle.try_send(emptied);
                if flow.is_break() {
                    state.summary.stop = Some(Stop::Sink);
                    stop.store(true, Ordering::Relaxed);
                } else if progress(done, total).is_break() {
                    stop.store(true, Ordering::Relaxed);
                }
            }
            Msg::End { tally, stopped } => {
                if state.flush(sinks)?.is_break() {
                    state.summary.stop = Some(Stop::Sink);
                }
                let RunSummary { events, t0_ns, counts, side_out_of_order, poses, ahead_of_b, stamps, time_order, .. } = *tally;
                let s = &mut state.summary;
                s.t0_ns = s.t0_ns.or(t0_ns);
                s.counts.merge(&counts);
                (s.side_out_of_order, s.events, s.poses, s.ahead_of_b) = (side_out_of_order, events, poses, ahead_of_b);
                (s.stamps, s.time_order) = (stamps, time_order);
                if stopped && state.summary.stop.is_none() {
                    state.summary.stop = Some(Stop::Interrupted);
                }
                let _ = progress(last_progress.0.max(events), last_progress.1);
                sinks.finish(&state.summary)?;
                return Ok(state.summary);
            }
        }
    }
    // The reader ended without its final message: it panicked.
    Err(SourceError::msg("the log reader stopped unexpectedly").into())
}

/// The frames a run will hand out, extrapolated from its first batch:
/// `items` samples and skips from `done` of the source's `total` (say,
/// messages). `None` when the source cannot tell.
fn frames_expected(items: usize, done: u64, total: Option<u64>) -> Option<u64> {
    let total = total.filter(|_| done > 0)?;
    u64::try_from(items as u128 * u128::from(total) / u128::from(done)).ok()
}

/// What the sequential preparation gives each sample of a batch: its flight
/// time (seconds), the filtered velocities (m/s) and the load.
#[derive(Debug, Clone, Copy, Default)]
struct Prepared {
    t: f64,
    velocity: Velocities,
    load: Option<FrameLoad>,
}

/// The step's result for one item of a batch, kept between batches. A
/// sample (a few hundred bytes) stays in its batch until the step moves it
/// into its frame, and the frame (over a kilobyte) is written in place:
/// every copy of every sample shows in the profile.
#[derive(Default)]
struct Slot {
    frame: Frame,
    /// `None`: the frame holds this item's result; else why it was skipped.
    skip: Option<Skip>,
}

/// A stepped batch whose frames have not been handed out yet: `slots[..len]`.
struct Stepped {
    slots: Vec<Slot>,
    len: usize,
}

struct StepState<'a> {
    cfg: &'a ReplayConfig,
    /// What the sinks read: without the controller, no velocity filter either.
    needs: Needs,
    summary: RunSummary,
    velocity: VelocityEstimator,
    /// `--load auto`: the force balance (sequential, like the velocity).
    load: Option<LoadEstimator>,
    /// Flight time of the first sample, s (a known load's window counts from it).
    first_t: Option<f64>,
    /// The preparation of the batch being stepped, one per item (apart from
    /// the slots, so that the sequential stage touches no frame).
    prepared: Vec<Prepared>,
    /// The last batch, stepped: its frames go to the sinks while the next
    /// batch is stepped, so the thread pool is never idle while they do.
    pending: Option<Stepped>,
    /// Slots of batches handed out, reused (no allocation, no page faults
    /// per batch): at most two batches' worth exist.
    spare: Vec<Vec<Slot>>,
}

impl StepState<'_> {
    fn t_of(&self, stamp_ns: i64) -> f64 {
        (stamp_ns - self.summary.t0_ns.unwrap_or(stamp_ns)) as f64 * 1e-9
    }

    /// One batch: sequential preparation (reference, velocity filter), then
    /// the step in parallel while the previous batch's frames go to the
    /// sinks in order, until one says stop. When `more` (another batch
    /// follows at once: a file), this batch's frames wait for the next one;
    /// else (the last batch, or a live source that has nothing more yet)
    /// they are handed out now. Returns the emptied batch, and whether a sink
    /// said stop.
    fn batch<S: Sink + ?Sized>(&mut self, mut items: Vec<Associated>, more: bool, sinks: &mut S) -> Result<(Vec<Associated>, Flow), SinkError> {
        // Written over in place, never pushed: a preparation (its optional
        // load above all) built apart and moved into the vector is a copy.
        let mut prepared = std::mem::take(&mut self.prepared);
        if prepared.len() < items.len() {
            prepared.resize_with(items.len(), Prepared::default);
        }
        for (item, p) in items.iter().zip(prepared.iter_mut()) {
            self.prepare(item, p);
        }
        let mut slots = self.spare.pop().unwrap_or_default();
        if slots.len() < items.len() {
            slots.resize_with(items.len(), Slot::default);
        }
        let (step, reference, control) = (&self.cfg.step, &self.cfg.reference, self.needs.control);
        let step_one = |((item, slot), p): ((&mut Associated, &mut Slot), &Prepared)| slot.skip = step_item(item, slot, p, step, reference, control);
        let (n, pending) = (items.len(), self.pending.take());
        let mut flow = Ok(CONTINUE);
        if n < PARALLEL_MIN {
            // A live source's few samples: handing them to the pool and back would cost more than the step.
            flow = self.hand_out(pending, sinks);
            items.iter_mut().zip(slots.iter_mut()).zip(&prepared).for_each(step_one);
        } else {
            let work = (&mut items, &mut slots[..n], &prepared[..n]);
            rayon::in_place_scope(|scope| {
                scope.spawn(move |_| work.0.par_iter_mut().zip(work.1.par_iter_mut()).zip(work.2).with_min_len(PARALLEL_MIN).for_each(step_one));
                flow = self.hand_out(pending, sinks);
            });
        }
        items.clear();
        self.prepared = prepared;
        let stepped = Stepped { slots, len: n };
        match flow {
            Ok(ControlFlow::Continue(())) if more => self.pending = Some(stepped),
            Ok(ControlFlow::Continue(())) => flow = self.hand_out(Some(stepped), sinks),
            // A sink said stop or failed: this batch is never handed out.
            _ => self.spare.push(stepped.slots),
        }
        flow.map(|flow| (items, flow))
    }

    /// Hand out the pending batch, if any (at the end of the source).
    fn flush<S: Sink + ?Sized>(&mut self, sinks: &mut S) -> Result<Flow, SinkError> {
        let pending = self.pending.take();
        self.hand_out(pending, sinks)
    }

    /// Each frame (or skip) of a stepped batch to the sinks in order, until
    /// one says stop; its slots are kept for reuse.
    fn hand_out<S: Sink + ?Sized>(&mut self, stepped: Option<Stepped>, sinks: &mut S) -> Result<Flow, SinkError> {
        let Some(mut stepped) = stepped else { return Ok(CONTINUE) };
        let mut result = Ok(CONTINUE);
        for slot in &mut stepped.slots[..stepped.len] {
            result = match slot.skip {
                None => self.emit(&mut slot.frame, sinks),
                Some(skip) => self.skipped(skip, sinks),
            };
            if !matches!(result, Ok(ControlFlow::Continue(()))) {
                break;
            }
        }
        self.spare.push(stepped.slots);
        result
    }

    /// Hand a frame to the sinks, numbering it.
    fn emit<S: Sink + ?Sized>(&mut self, frame: &mut Frame, sinks: &mut S) -> Result<Flow, SinkError> {
        frame.sample.index = self.summary.frames;
        self.summary.frames += 1;
        self.summary.first_stamp_ns.get_or_insert(frame.sample.stamp_ns);
        self.summary.last_stamp_ns = Some(frame.sample.stamp_ns);
        sinks.push(frame)
    }

    /// What must run in order: the velocity filter (it sees every sample,
    /// as the online controller does; only if a sink reads the controller).
    /// The reference is evaluated in the parallel step, except at the first
    /// sample, where it gives the filters' starting velocities.
    fn prepare(&mut self, a: &Associated, out: &mut Prepared) {
        // The step reads nothing of a skip's preparation.
        let Associated::Sample(sample) = a else { return };
        let t = self.t_of(sample.stamp_ns);
        let cfg = self.cfg;
        let start = || match cfg.reference.desired(sample, t).ok().and_then(|d| catenary::map_setpoint(&cfg.step.cable, &d).ok()) {
            Some((a, b)) => Velocities { a: a.velocity, b: b.velocity },
            None => Velocities::default(),
        };
        out.velocity =
            if self.needs.control { self.velocity.update(t, &sample.pose_a.position, &sample.pose_b.position, start) } else { Velocities::default() };
        let since_first = t - *self.first_t.get_or_insert(t);
        out.t = t;
        // Without a load setting (one for the whole run) the slot's stays the
        // `None` of `Prepared::default`: assigned, a `None` is built apart and
        // copied in whole (136 bytes a sample).
        if !matches!(cfg.load, LoadSetting::None) {
            out.load = frame_load(&cfg.load, self.load.as_mut(), t, since_first, sample);
        }
    }

    /// Report a skip to the sinks. Skips made here (reference, step) are
    /// counted here; the associator counts its own.
    fn skipped<S: Sink + ?Sized>(&mut self, skip: Skip, sinks: &mut S) -> Result<Flow, SinkError> {
        if !skip.reason.is_association_reason() {
            self.summary.counts.add(skip.reason);
        }
        if skip.reason.drops_sample() && self.summary.dropout_times_s.len() < RunSummary::MAX_DROPOUT_TIMES {
            let t = self.t_of(skip.stamp_ns);
            self.summary.dropout_times_s.push(t);
        }
        sinks.skipped(&skip)
    }
}

/// The parallel part for one item: the reference at its time and the step
/// (with the controller if `control`), written into the slot's frame.
/// `Some`: the item gives no frame, and why.
fn step_item(item: &mut Associated, slot: &mut Slot, p: &Prepared, step: &StepParams, reference: &ReferenceSource, control: bool) -> Option<Skip> {
    let sample = match item {
        Associated::Sample(sample) => sample,
        Associated::Skip(skip) => return Some(*skip),
    };
    let frame = &mut slot.frame;
    move_sample(sample, &mut frame.sample);
    // A copy of the optional load only when there is one to write or clear.
    if p.load.is_some() || frame.load.is_some() {
        frame.load = p.load;
    }
    let stamp_ns = frame.sample.stamp_ns;
    reference
        .desired(&frame.sample, p.t)
        .and_then(|desired| replay_step_parts(frame, p.t, step, desired, control.then_some(&p.velocity)))
        .err()
        .map(|reason| Skip { stamp_ns, reason })
}

/// Move a sample from its batch into its frame: the boxed parts are taken
/// (the batch keeps `None`), the rest is plain data and copied once, field
/// by field (a whole `Sample` built apart went through a `memcpy` call).
fn move_sample(from: &mut Sample, to: &mut Sample) {
    // Every field named, so that a new one cannot be left behind.
    let Sample { stamp_ns, index, pose_a, pose_b, logged_setpoint, logged_control: _, truth: _, measured_noise } = *from;
    (to.stamp_ns, to.index, to.pose_a, to.pose_b) = (stamp_ns, index, pose_a, pose_b);
    (to.logged_setpoint, to.measured_noise) = (logged_setpoint, measured_noise);
    to.logged_control = from.logged_control.take();
    to.truth = from.truth.take();
}
