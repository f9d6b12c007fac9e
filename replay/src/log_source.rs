//! A flight log (ours, or a foreign ROS 2 bag through a topic map) as a
//! replay [`Source`]: record's streaming [`FlightReader`] with each entry
//! turned into an [`Event`] on the stamps `--stamps` chooses
//! ([`crate::stamps`]). A log without A's or B's pose stream is an error
//! that lists the topics the log holds; messages the container still
//! delivered out of time order are warned of at the end.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use catenary::Vec3;
use nalgebra::{Quaternion, UnitQuaternion};
use record::{FlightInput, FlightReader, Message, Params, RawReader, Stream, StreamEntry, TopicMap, msg};

use crate::Pose;
use crate::SourceError;
use crate::event::{Event, Source};
use crate::stamps::{Restamper, StampChoice, StreamStamps, Verdict};

/// The streams a replay reads.
const REPLAY_STREAMS: [Stream; 8] =
    [Stream::PoseA, Stream::PoseB, Stream::CatenarySetpoint, Stream::ControlA, Stream::ControlB, Stream::SimLowestPoint, Stream::SimPoseA, Stream::SimPoseB];

/// A log read as replay events.
pub struct LogSource {
    reader: FlightReader,
    path: PathBuf,
    map: TopicMap,
    read: u64,
    poses_a: u64,
    poses_b: u64,
    ended: bool,
    /// The reader has no more entries (held events may remain).
    exhausted: bool,
    stamps: Restamper,
    /// The first entry, read at open so that the metadata record before it
    /// (the flight parameters) has been seen.
    peeked: Option<StreamEntry>,
}

impl LogSource {
    /// Open `path` (an MCAP file or a rosbag2 folder) with `map`.
    pub fn open(path: &Path, map: TopicMap) -> Result<LogSource, SourceError> {
        Self::open_input(&FlightInput::Log(path.to_path_buf()), map)
    }

    /// Open one flight: a log or bag, or a pair of trajectory files.
    pub fn open_input(input: &FlightInput, map: TopicMap) -> Result<LogSource, SourceError> {
        let path = input.path();
        let reader = FlightReader::open_input(input, map.clone()).map_err(SourceError::wrap)?;
        // Streams the replay does not read stay undecoded, and poses keep no
        // frame id (the replay places them by their stream).
        let mut reader = reader.only_streams(&REPLAY_STREAMS).without_frame_ids();
        let peeked = reader.next_on_stream();
        let stamps = Restamper::new(path.display().to_string(), StampChoice::Auto, stamped_topics(&map));
        Ok(LogSource { reader, path: path.to_path_buf(), map, read: 0, poses_a: 0, poses_b: 0, ended: false, exhausted: false, stamps, peeked })
    }

    /// Replay on these stamps (default: [`StampChoice::Auto`]).
    pub fn with_stamps(mut self, choice: StampChoice) -> Self {
        self.stamps = Restamper::new(self.path.display().to_string(), choice, stamped_topics(&self.map));
        self
    }

    /// The flight parameters of the log's `catbench` metadata record (which
    /// catbench writes before any message).
    pub fn params(&self) -> Result<Params, SourceError> {
        self.reader.params().map_err(|e| SourceError::context(self.path.display().to_string(), e))
    }

    /// What the reader could not read, once the stream has ended.
    pub fn damage(&self) -> &record::Damage {
        self.reader.damage()
    }

    /// The slot of an entry on a stream whose stamps are chosen
    /// ([`crate::stamps::STAMPED`]), and its header stamp.
    fn stamped(entry: &StreamEntry) -> Option<(usize, i64)> {
        match (entry.stream?, &entry.message) {
            (Stream::PoseA, Message::Pose(p)) => Some((0, p.header.stamp_ns)),
            (Stream::PoseB, Message::Pose(p)) => Some((1, p.header.stamp_ns)),
            (Stream::CatenarySetpoint, Message::CatenarySetpoint(m)) => Some((2, m.header.stamp_ns)),
            _ => None,
        }
    }

    /// The event of an entry on a replay stream; A's and B's poses and the
    /// setpoints on their log times if `log`.
    fn event(entry: &StreamEntry, log: bool) -> Option<Event> {
        let stream = entry.stream?;
        let on = |header: i64| if log { entry.log_time_ns as i64 } else { header };
        Some(match (stream, &entry.message) {
            (Stream::PoseA, Message::Pose(p)) => Event::PoseA { stamp_ns: on(p.header.stamp_ns), pose: pose(&p.pose) },
            (Stream::PoseB, Message::Pose(p)) => Event::PoseB { stamp_ns: on(p.header.stamp_ns), pose: pose(&p.pose) },
            (Stream::CatenarySetpoint, Message::CatenarySetpoint(m)) => {
                Event::Setpoint { stamp_ns: on(m.header.stamp_ns), setpoint: Box::new(m.as_ref().into()) }
            }
            (Stream::ControlA, Message::QuadControl(m)) => Event::ControlA { stamp_ns: m.header.stamp_ns, control: Box::new(m.as_ref().into()) },
            (Stream::ControlB, Message::QuadControl(m)) => Event::ControlB { stamp_ns: m.header.stamp_ns, control: Box::new(m.as_ref().into()) },
            (Stream::SimLowestPoint, Message::Point(m)) => Event::TruthLowestPoint { stamp_ns: m.header.stamp_ns, point: m.point.into() },
            (Stream::SimPoseA, Message::Pose(p)) => Event::TruthPositionA { stamp_ns: p.header.stamp_ns, position: p.pose.position.into() },
            (Stream::SimPoseB, Message::Pose(p)) => Event::TruthPositionB { stamp_ns: p.header.stamp_ns, position: p.pose.position.into() },
            _ => return None,
        })
    }

    /// The error for a log without one of the pose streams.
    fn missing(&self, stream: Stream) -> SourceError {
        let topic = topic_of(&self.map, stream);
        let flag = if stream == Stream::PoseA { "--pose-a" } else { "--pose-b" };
        let present = match topics_present(&self.path) {
            Ok(t) if t.is_empty() => "none".to_string(),
            Ok(t) => t.iter().map(|(topic, ty)| format!("{topic} ({ty})")).collect::<Vec<_>>().join(", "),
            Err(e) => format!("unknown ({e})"),
        };
        SourceError::msg(format!("{}: no poses on topic {topic} (choose one with {flag}); topics present: {present}", self.path.display()))
    }
}

/// The topic (or body) a stream is read from.
fn topic_of(map: &TopicMap, stream: Stream) -> String {
    let body = match stream {
        Stream::PoseA => map.body_a.clone(),
        Stream::PoseB => map.body_b.clone(),
        _ => None,
    };
    body.or_else(|| map.topic_of(stream).map(str::to_string)).unwrap_or_else(|| stream.topic().to_string())
}

/// The topics of the streams whose stamps are chosen ([`crate::stamps::STAMPED`]).
fn stamped_topics(map: &TopicMap) -> [String; 3] {
    [Stream::PoseA, Stream::PoseB, Stream::CatenarySetpoint].map(|s| topic_of(map, s))
}

/// Every topic of a log with its message type, by a raw pass (the error path).
pub fn topics_present(path: &Path) -> Result<BTreeMap<String, String>, record::RecordError> {
    let mut raw = RawReader::open(path)?;
    let mut topics = BTreeMap::new();
    while let Some(m) = raw.next_raw() {
        if !topics.contains_key(&m.channel.topic) {
            topics.insert(m.channel.topic.clone(), m.channel.schema_name.clone());
        }
    }
    Ok(topics)
}

/// A wire pose as a replay pose. A zero or non-finite quaternion becomes a
/// NaN attitude, so that the sample is dropped and counted, not guessed.
pub fn pose(p: &msg::Pose) -> Pose {
    let q = Quaternion::new(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
    let n = q.norm();
    let orientation = if n.is_finite() && n > 0.0 {
        // `from_quaternion`'s very division, without taking the norm again.
        UnitQuaternion::new_unchecked(Quaternion::from(q.coords.unscale(n)))
    } else {
        UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN))
    };
    Pose { position: Vec3::from(p.position), orientation }
}

impl LogSource {
    /// The end of the stream: an error that ended it, damage and disorder
    /// warned of, a missing pose stream.
    fn ending(&mut self) -> Option<Result<Event, SourceError>> {
        if let Some(e) = self.reader.take_error() {
            return Some(Err(SourceError::context(self.path.display().to_string(), e)));
        }
        let damage = self.reader.damage();
        if !damage.is_clean() {
            tracing::warn!("{}: {}", self.path.display(), damage.summary());
        }
        let order = self.reader.raw().time_order();
        if order.late_messages > 0 {
            tracing::warn!("{}: {}", self.path.display(), order.summary());
        }
        if self.poses_a == 0 {
            return Some(Err(self.missing(Stream::PoseA)));
        }
        if self.poses_b == 0 {
            return Some(Err(self.missing(Stream::PoseB)));
        }
        None
    }
}

impl Source for LogSource {
    fn next_event(&mut self) -> Option<Result<Event, SourceError>> {
        if self.ended {
            return None;
        }
        loop {
            if let Some(e) = self.stamps.pop() {
                return Some(Ok(e));
            }
            let entry = if self.exhausted { None } else { self.peeked.take().or_else(|| self.reader.next_on_stream()) };
            let Some(entry) = entry else {
                if !self.exhausted {
                    // Held events go once their streams are decided.
                    self.exhausted = true;
                    self.stamps.end();
                    continue;
                }
                self.ended = true;
                return self.ending();
            };
            self.read += 1;
            let log_ns = entry.log_time_ns as i64;
            let verdict = match Self::stamped(&entry) {
                Some((slot, header)) => self.stamps.admit(slot, header, log_ns),
                None => self.stamps.unstamped(),
            };
            // An entry on no replay stream (or of another type) is no event.
            let Some(event) = Self::event(&entry, verdict == Verdict::Log) else { continue };
            match event {
                Event::PoseA { .. } => self.poses_a += 1,
                Event::PoseB { .. } => self.poses_b += 1,
                _ => {}
            }
            if verdict == Verdict::Hold {
                self.stamps.hold(event, log_ns);
                continue;
            }
            return Some(Ok(event));
        }
    }

    fn progress(&self) -> (u64, Option<u64>) {
        (self.read, self.reader.damage().expected_messages)
    }

    fn stamps(&self) -> Vec<StreamStamps> {
        self.stamps.report()
    }

    fn time_order(&self) -> Option<record::order::TimeOrder> {
        Some(self.reader.raw().time_order())
    }
}
