//! The network as a replay [`Source`]: samples from the [`Outlet`] are
//! decoded (a malformed one is counted and left out), written to the log as
//! they came (every pose, bit for bit, in arrival order, with `/tf`), and
//! handed to the replay as events. When the flight follows a trajectory,
//! the source also writes and hands on the reference's setpoint at each of
//! A's stamps (`/catenary/setpoint`), so the live run and a later replay of
//! its log read the same events in the same order and give the same frames.
//!
//! The source ends when the stop flag is set (Ctrl-C, SIGTERM), when the
//! duration is up, or when the network side is gone.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use catenary::Reference;
use crossbeam_channel::RecvTimeoutError;
use record::msg::{self, RosMessage};
use record::topics::{self, FRAME_A, FRAME_B};
use record::{Logged, MocapGaps, Recorder};
use replay::{Event, Source, SourceError};

use crate::inlet::{Arrival, LiveStream, Outlet};
use crate::sample::decode_pose;

/// How often the source looks at the stop flag while the network is quiet.
const POLL: Duration = Duration::from_millis(20);

/// Why a live recording ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// `--duration` was up.
    Duration,
    /// The network side stopped.
    Disconnected,
}

impl std::fmt::Display for Ended {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Ended::Interrupted => "interrupted",
            Ended::Duration => "duration reached",
            Ended::Disconnected => "the network side stopped",
        })
    }
}

/// What the source counted, per stream (A, B).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SourceCounts {
    /// Poses decoded and logged.
    pub poses: [u64; 2],
    /// Samples that were not a PoseStamped's CDR (malformed, truncated).
    pub malformed: [u64; 2],
    /// Messages the recorder's queue dropped (the disk fell behind).
    pub log_dropped: u64,
    /// Setpoints of the reference written and handed on.
    pub setpoints: u64,
    /// Mocap dropouts per stream, as `catbench info` counts them.
    pub dropouts: [u64; 2],
    /// The first decoding error, for the summary.
    pub first_malformed: Option<String>,
}

/// The live source; see the module doc.
pub struct LiveSource {
    outlet: Outlet,
    recorder: Arc<Recorder>,
    reference: Option<Box<dyn Reference>>,
    t0_ns: Option<i64>,
    last_setpoint_ns: Option<i64>,
    queued: Option<Event>,
    stop: Arc<AtomicBool>,
    deadline: Option<Instant>,
    ended: Option<Ended>,
    /// Once ended: how many of the samples queued at the end are still to take.
    draining: Option<usize>,
    counts: SourceCounts,
    gaps: [MocapGaps; 2],
    /// When the newest event arrived (ns after `epoch`): what the latency of a frame counts from.
    last_arrival: Arc<AtomicU64>,
    epoch: Instant,
}

impl LiveSource {
    /// A source over `outlet` that logs to `recorder`, and ends when `stop` is set.
    pub fn new(outlet: Outlet, recorder: Arc<Recorder>, stop: Arc<AtomicBool>) -> LiveSource {
        LiveSource {
            outlet,
            recorder,
            reference: None,
            t0_ns: None,
            last_setpoint_ns: None,
            queued: None,
            stop,
            deadline: None,
            ended: None,
            draining: None,
            counts: SourceCounts::default(),
            gaps: [MocapGaps::default(), MocapGaps::default()],
            last_arrival: Arc::new(AtomicU64::new(0)),
            epoch: Instant::now(),
        }
    }

    /// Follow `reference` (seconds from A's first stamp): its setpoint at each of A's stamps.
    pub fn with_reference(mut self, reference: Option<Box<dyn Reference>>) -> Self {
        self.reference = reference;
        self
    }

    /// End after `duration`, from now.
    pub fn with_duration(mut self, duration: Option<Duration>) -> Self {
        self.deadline = duration.map(|d| Instant::now() + d);
        self
    }

    /// What the source counted so far.
    pub fn counts(&self) -> SourceCounts {
        let mut c = self.counts.clone();
        c.dropouts = [self.gaps[0].missing_frames(), self.gaps[1].missing_frames()];
        c
    }

    /// Why it ended, once it has.
    pub fn ended(&self) -> Option<Ended> {
        self.ended
    }

    /// The arrival of the newest event, as a clock the sinks can read:
    /// (the shared ns counter, its epoch).
    pub fn arrival_clock(&self) -> (Arc<AtomicU64>, Instant) {
        (self.last_arrival.clone(), self.epoch)
    }

    /// The network side's counters.
    pub fn inlet_counts(&self) -> &Arc<crate::inlet::InletCounts> {
        self.outlet.counts()
    }

    /// The next arrival, or `None` once the recording is to end. At the
    /// end, the samples already queued are still taken (those received
    /// before the stop), and nothing after them.
    fn next_arrival(&mut self) -> Option<Arrival> {
        loop {
            if let Some(left) = self.draining.as_mut() {
                if *left == 0 {
                    return None;
                }
                *left -= 1;
                return self.outlet.try_recv();
            }
            if self.stop.load(Ordering::Relaxed) {
                self.ended = Some(Ended::Interrupted);
                self.draining = Some(self.outlet.len());
                continue;
            }
            if self.deadline.is_some_and(|d| Instant::now() >= d) {
                self.ended = Some(Ended::Duration);
                self.draining = Some(self.outlet.len());
                continue;
            }
            let wait = self.deadline.map_or(POLL, |d| d.saturating_duration_since(Instant::now()).min(POLL));
            match self.outlet.recv_timeout(wait) {
                Ok(a) => return Some(a),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    self.ended = Some(Ended::Disconnected);
                    return None;
                }
            }
        }
    }

    fn log<T: RosMessage>(&mut self, topic: &str, m: &T, log_time: u64) -> Result<(), SourceError> {
        match self.recorder.log(topic, m, log_time) {
            Ok(Logged::Queued) => Ok(()),
            Ok(Logged::Dropped) => {
                self.counts.log_dropped += 1;
                Ok(())
            }
            Err(e) => Err(SourceError::context(self.recorder.path().display().to_string(), e)),
        }
    }

    /// Log one decoded pose (and its `/tf`), and turn it into an event.
    fn pose_event(&mut self, a: &Arrival, p: msg::PoseStamped) -> Result<Event, SourceError> {
        let (topic, frame) = match a.stream {
            LiveStream::PoseA => (topics::POSE_A, FRAME_A),
            LiveStream::PoseB => (topics::POSE_B, FRAME_B),
        };
        self.log(topic, &p, a.received_ns)?;
        let tf = msg::TfMessage { transforms: vec![msg::TransformStamped::from_pose(p.header.clone(), frame, &p.pose)] };
        self.log(topics::TF, &tf, a.received_ns)?;
        let i = a.stream.index();
        self.counts.poses[i] += 1;
        let stamp_ns = p.header.stamp_ns;
        self.gaps[i].observe(stamp_ns);
        let pose = replay::log_source::pose(&p.pose);
        Ok(match a.stream {
            LiveStream::PoseA => {
                self.queue_setpoint(stamp_ns, a.received_ns)?;
                Event::PoseA { stamp_ns, pose }
            }
            LiveStream::PoseB => Event::PoseB { stamp_ns, pose },
        })
    }

    /// The reference's setpoint at A's stamp, logged and queued after A's pose
    /// (only for a stamp later than the last: a stamp that goes back gets none).
    fn queue_setpoint(&mut self, stamp_ns: i64, log_time: u64) -> Result<(), SourceError> {
        let Some(reference) = &self.reference else { return Ok(()) };
        let t0 = *self.t0_ns.get_or_insert(stamp_ns);
        if self.last_setpoint_ns.is_some_and(|last| stamp_ns <= last) {
            return Ok(());
        }
        self.last_setpoint_ns = Some(stamp_ns);
        let setpoint = reference.setpoint((stamp_ns - t0) as f64 * 1e-9);
        let m = msg::CatenarySetpoint::new(msg::Header::new(stamp_ns, topics::WORLD_FRAME), &setpoint);
        self.log(topics::CATENARY_SETPOINT, &m, log_time)?;
        self.counts.setpoints += 1;
        self.queued = Some(Event::Setpoint { stamp_ns, setpoint });
        Ok(())
    }
}

impl Source for LiveSource {
    fn next_event(&mut self) -> Option<Result<Event, SourceError>> {
        if let Some(e) = self.queued.take() {
            return Some(Ok(e));
        }
        loop {
            let arrival = self.next_arrival()?;
            match decode_pose(&arrival.payload) {
                Ok(p) => {
                    let event = self.pose_event(&arrival, p);
                    let since = arrival.at.saturating_duration_since(self.epoch).as_nanos() as u64;
                    self.last_arrival.store(since, Ordering::Relaxed);
                    return Some(event);
                }
                Err(e) => {
                    let i = arrival.stream.index();
                    self.counts.malformed[i] += 1;
                    tracing::debug!("{} pose: malformed sample: {e}", arrival.stream.quad());
                    self.counts.first_malformed.get_or_insert_with(|| e.to_string());
                }
            }
        }
    }

    fn progress(&self) -> (u64, Option<u64>) {
        (self.counts.poses[0] + self.counts.poses[1], None)
    }

    fn idle(&self) -> bool {
        self.queued.is_none() && self.outlet.is_empty()
    }
}
