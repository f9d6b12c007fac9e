//! The network as a replay [`Source`]: samples from the [`Outlet`] are
//! decoded (a malformed one is counted and left out), written to the log as
//! they came (every pose, bit for bit, in arrival order, with `/tf`), and
//! handed to the replay as events. When the flight follows a trajectory,
//! the source also writes and hands on the reference's setpoint at each of
//! A's stamps (`/catenary/setpoint`), so the live run and a later replay of
//! its log read the same events in the same order and give the same frames.
//!
//! With `--setpoint-a/--setpoint-b` the lab planner's PoseStamped
//! setpoints are logged as they came as `/cf_a|b/setpoint` (header and
//! position, the orientation's yaw) and the desired catenary at each of A's
//! stamps is the one between the newest two ([`crate::planner`]), logged and
//! handed on as a trajectory's is.
//!
//! With `--body-a/--body-b` the samples are `/tf`, `/tf_static` and
//! `/poses` messages: each is logged as it came, on its own topic, and its
//! bodies' poses are resolved by [`LiveBodies`] (record's resolver, the
//! replay's), so a replay of the log with the same `--body-a/--body-b`
//! reads the same poses in the same order; A's setpoints follow the poses of
//! the message that gave them, as the log holds them.
//!
//! The source ends when the stop flag is set (Ctrl-C, SIGTERM), when the
//! duration is up, or when the network side is gone.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use catenary::Reference;
use crossbeam_channel::RecvTimeoutError;
use record::msg::{self, RosMessage};
use record::topics::{self, FRAME_A, FRAME_B};
use record::{Logged, Message, MocapGaps, Recorder, Stream};
use replay::{Event, Source, SourceError};

use crate::bodies::{LiveBodies, decode_body};
use crate::inlet::{self, Arrival, LiveStream, Outlet};
use crate::planner::{PlannerCounts, PlannerSetpoints};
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
    /// Per live stream ([`LiveStream::index`]): samples that were not
    /// their type's CDR (malformed, truncated).
    pub malformed: [u64; inlet::COUNT],
    /// Messages the recorder's queue dropped (the disk fell behind).
    pub log_dropped: u64,
    /// Setpoints of the reference written and handed on.
    pub setpoints: u64,
    /// The lab planner's setpoints (`--setpoint-a/--setpoint-b`).
    pub planner: PlannerCounts,
    /// Mocap dropouts per stream, as `catbench info` counts them.
    pub dropouts: [u64; 2],
    /// The first decoding error, for the summary.
    pub first_malformed: Option<String>,
}

/// What the desired catenary at each of A's stamps comes from.
enum Desired {
    /// Nothing: the flight has no setpoints.
    None,
    /// A trajectory of flight time (a scenario, a CSV file).
    Trajectory(Box<dyn Reference>),
    /// The lab planner's setpoints of A and B.
    Planner(PlannerSetpoints),
}

/// The live source; see the module doc.
pub struct LiveSource {
    outlet: Outlet,
    recorder: Arc<Recorder>,
    desired: Desired,
    t0_ns: Option<i64>,
    last_setpoint_ns: Option<i64>,
    queued: VecDeque<Event>,
    /// A's stamps of the current sample, whose setpoints follow its poses.
    setpoint_stamps: Vec<i64>,
    bodies: Option<LiveBodies>,
    /// Samples taken before the recording began (the wait for the bodies), first.
    waiting: VecDeque<Arrival>,
    finished: bool,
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
            desired: Desired::None,
            t0_ns: None,
            last_setpoint_ns: None,
            queued: VecDeque::new(),
            setpoint_stamps: Vec::new(),
            bodies: None,
            waiting: VecDeque::new(),
            finished: false,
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
        self.desired = reference.map_or(Desired::None, Desired::Trajectory);
        self
    }

    /// Follow the lab planner's setpoints (`--setpoint-a/--setpoint-b`): the
    /// desired catenary between them at each of A's stamps (`crate::planner`).
    pub fn with_planner(mut self, planner: PlannerSetpoints) -> Self {
        self.desired = Desired::Planner(planner);
        self
    }

    /// Take A's and B's poses from the bodies of `/tf`, `/tf_static` and
    /// `/poses`; `waiting`: the samples taken before, handed out first.
    pub fn with_bodies(mut self, bodies: Option<LiveBodies>, waiting: VecDeque<Arrival>) -> Self {
        self.bodies = bodies;
        self.waiting = waiting;
        self
    }

    /// Count arrivals on `clock` (the shared ns counter, its epoch), one made before the source.
    pub fn with_arrival_clock(mut self, clock: (Arc<AtomicU64>, Instant)) -> Self {
        (self.last_arrival, self.epoch) = clock;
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
        if let Desired::Planner(p) = &self.desired {
            c.planner = p.counts;
        }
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
        if let Some(a) = self.waiting.pop_front() {
            return Some(a);
        }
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

    /// A PoseStamped sample: logged (with its `/tf`) and queued as an event.
    fn pose_arrival(&mut self, a: &Arrival) -> Result<(), SourceError> {
        let Some(p) = self.counted(a.stream, decode_pose(&a.payload)) else { return Ok(()) };
        let (topic, frame, stream) = match a.stream {
            LiveStream::PoseB => (topics::POSE_B, FRAME_B, Stream::PoseB),
            _ => (topics::POSE_A, FRAME_A, Stream::PoseA),
        };
        self.log(topic, &p, a.received_ns)?;
        let tf = msg::TfMessage { transforms: vec![msg::TransformStamped::from_pose(p.header.clone(), frame, &p.pose)] };
        self.log(topics::TF, &tf, a.received_ns)?;
        self.take_pose(stream, &p);
        self.queue_setpoints(a.received_ns)
    }

    /// A planner's setpoint: logged as a quadrotor setpoint (`/cf_a|b/setpoint`,
    /// its header and position as they came, the yaw of its orientation) and
    /// held for the desired catenary of A's next stamps.
    fn setpoint_arrival(&mut self, a: &Arrival) -> Result<(), SourceError> {
        let Some(p) = self.counted(a.stream, decode_pose(&a.payload)) else { return Ok(()) };
        let (i, topic) = if a.stream == LiveStream::SetpointB { (1, topics::SETPOINT_B) } else { (0, topics::SETPOINT_A) };
        self.log(topic, &msg::QuadSetpoint::from_pose(&p), a.received_ns)?;
        if let Desired::Planner(planner) = &mut self.desired {
            planner.take(i, &p);
        }
        Ok(())
    }

    /// A `/tf`, `/tf_static` or `/poses` sample: logged as it came on its
    /// topic, and its bodies' poses queued as events.
    fn body_arrival(&mut self, a: &Arrival) -> Result<(), SourceError> {
        let Some(m) = self.counted(a.stream, decode_body(a.stream, &a.payload)) else { return Ok(()) };
        let topic = a.stream.body_topic().unwrap_or(topics::TF);
        match &m {
            Message::Tf(tf) => self.log(topic, tf, a.received_ns)?,
            Message::NamedPoses(poses) => self.log(topic, poses, a.received_ns)?,
            _ => {}
        }
        let Some(mut bodies) = self.bodies.take() else { return Ok(()) };
        for e in bodies.push(a.stream, a.received_ns, &m) {
            self.take_entry(&e);
        }
        let error = bodies.take_error();
        self.bodies = Some(bodies);
        match error {
            Some(e) => Err(SourceError::context(topic.to_string(), e)),
            None => self.queue_setpoints(a.received_ns),
        }
    }

    /// The flight has ended: the bodies' last poses (with no setpoint, as
    /// in a replay, which resolves them after the log's last message).
    fn finish_bodies(&mut self) -> Result<(), SourceError> {
        let Some(mut bodies) = self.bodies.take().filter(|_| !self.finished) else { return Ok(()) };
        self.finished = true;
        for e in bodies.finish() {
            self.take_entry(&e);
        }
        self.setpoint_stamps.clear();
        match bodies.take_error() {
            Some(e) => Err(SourceError::context(topics::TF.to_string(), e)),
            None => Ok(()),
        }
    }

    fn take_entry(&mut self, e: &record::Entry) {
        if let (Some(stream @ (Stream::PoseA | Stream::PoseB)), Message::Pose(p)) = (e.stream, &e.message) {
            self.take_pose(stream, p);
        }
    }

    /// A sample of `stream` decoded, or `None` with the failure counted.
    fn counted<T>(&mut self, stream: LiveStream, decoded: Result<T, record::RecordError>) -> Option<T> {
        match decoded {
            Ok(v) => Some(v),
            Err(e) => {
                self.counts.malformed[stream.index()] += 1;
                tracing::debug!("{}: malformed sample: {e}", stream.quad());
                self.counts.first_malformed.get_or_insert_with(|| e.to_string());
                None
            }
        }
    }

    /// Count A's or B's pose and queue its event (A's stamp awaits its setpoint).
    fn take_pose(&mut self, stream: Stream, p: &msg::PoseStamped) {
        let i = usize::from(stream == Stream::PoseB);
        self.counts.poses[i] += 1;
        let stamp_ns = p.header.stamp_ns;
        self.gaps[i].observe(stamp_ns);
        let pose = replay::log_source::pose(&p.pose);
        if stream == Stream::PoseA {
            self.setpoint_stamps.push(stamp_ns);
            self.queued.push_back(Event::PoseA { stamp_ns, pose });
        } else {
            self.queued.push_back(Event::PoseB { stamp_ns, pose });
        }
    }

    /// The setpoints at A's stamps of the current sample, after its poses.
    fn queue_setpoints(&mut self, log_time: u64) -> Result<(), SourceError> {
        for stamp_ns in std::mem::take(&mut self.setpoint_stamps) {
            self.queue_setpoint(stamp_ns, log_time)?;
        }
        Ok(())
    }

    /// The desired catenary at A's stamp, logged and queued after A's pose
    /// (only for a stamp later than the last: a stamp that goes back gets none).
    fn queue_setpoint(&mut self, stamp_ns: i64, log_time: u64) -> Result<(), SourceError> {
        if matches!(self.desired, Desired::None) {
            return Ok(());
        }
        let t0 = *self.t0_ns.get_or_insert(stamp_ns);
        if self.last_setpoint_ns.is_some_and(|last| stamp_ns <= last) {
            return Ok(());
        }
        self.last_setpoint_ns = Some(stamp_ns);
        let t_s = (stamp_ns - t0) as f64 * 1e-9;
        let setpoint = match &mut self.desired {
            Desired::Trajectory(reference) => reference.setpoint(t_s),
            Desired::Planner(planner) => match planner.desired(t_s) {
                Some(setpoint) => setpoint,
                None => return Ok(()),
            },
            Desired::None => return Ok(()),
        };
        let m = msg::CatenarySetpoint::new(msg::Header::new(stamp_ns, topics::WORLD_FRAME), &setpoint);
        self.log(topics::CATENARY_SETPOINT, &m, log_time)?;
        self.counts.setpoints += 1;
        self.queued.push_back(Event::Setpoint { stamp_ns, setpoint: Box::new(setpoint) });
        Ok(())
    }
}

impl Source for LiveSource {
    fn next_event(&mut self) -> Option<Result<Event, SourceError>> {
        loop {
            if let Some(e) = self.queued.pop_front() {
                return Some(Ok(e));
            }
            let Some(arrival) = self.next_arrival() else {
                if let Err(e) = self.finish_bodies() {
                    return Some(Err(e));
                }
                return self.queued.pop_front().map(Ok);
            };
            let taken = match arrival.stream {
                LiveStream::SetpointA | LiveStream::SetpointB => self.setpoint_arrival(&arrival),
                s if s.body_topic().is_some() => self.body_arrival(&arrival),
                _ => self.pose_arrival(&arrival),
            };
            if let Err(e) = taken {
                return Some(Err(e));
            }
            if !self.queued.is_empty() {
                let since = arrival.at.saturating_duration_since(self.epoch).as_nanos() as u64;
                self.last_arrival.store(since, Ordering::Relaxed);
            }
        }
    }

    fn progress(&self) -> (u64, Option<u64>) {
        (self.counts.poses[0] + self.counts.poses[1], None)
    }

    fn idle(&self) -> bool {
        self.queued.is_empty() && self.waiting.is_empty() && self.outlet.is_empty()
    }
}
