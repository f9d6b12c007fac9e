//! The typed flight reader: decodes the messages of a log (ours or a foreign
//! ROS 2 bag) and tags each with the [`Stream`] it carries under a
//! [`TopicMap`]. `/tf` child frames and NamedPoseArray bodies named in the
//! map become pose entries of A or B. Undecodable messages are skipped and
//! counted in the [`Damage`] report.

use std::collections::{HashMap, VecDeque};
use std::path::Path;
use std::sync::Arc;

use crate::cdr;
use crate::error::Result;
use crate::msg::*;
use crate::params::Params;
use crate::reader::{ChannelInfo, Damage, RawReader};
use crate::topics::{Stream, TopicMap, METADATA_NAME};

/// A decoded message of one of the crate's types.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    Pose(PoseStamped),
    Point(PointStamped),
    Transform(TransformStamped),
    Tf(TfMessage),
    CatenarySetpoint(CatenarySetpoint),
    QuadSetpoint(QuadSetpoint),
    CatenaryState(CatenaryState),
    QuadControl(QuadControl),
    NamedPoses(NamedPoseArray),
}

impl Message {
    /// Decode `data` (CDR) as the ROS type `type_name`; `None` for a type this
    /// crate does not know.
    pub fn decode(type_name: &str, data: &[u8]) -> Option<Result<Message>> {
        Self::decoder(type_name).map(|d| d(data))
    }

    /// The decoder for the ROS type `type_name`, if this crate knows it.
    pub fn decoder(type_name: &str) -> Option<Decoder> {
        Some(match type_name {
            "geometry_msgs/msg/PoseStamped" => |d| cdr::decode(d).map(Message::Pose),
            "geometry_msgs/msg/PointStamped" => |d| cdr::decode(d).map(Message::Point),
            "geometry_msgs/msg/TransformStamped" => |d| cdr::decode(d).map(Message::Transform),
            "tf2_msgs/msg/TFMessage" => |d| cdr::decode(d).map(Message::Tf),
            "catenary_msgs/msg/CatenarySetpoint" => |d| cdr::decode(d).map(Message::CatenarySetpoint),
            "catenary_msgs/msg/QuadSetpoint" => |d| cdr::decode(d).map(Message::QuadSetpoint),
            "catenary_msgs/msg/CatenaryState" => |d| cdr::decode(d).map(Message::CatenaryState),
            "catenary_msgs/msg/QuadControl" => |d| cdr::decode(d).map(Message::QuadControl),
            "motion_capture_tracking_interfaces/msg/NamedPoseArray" => |d| cdr::decode(d).map(Message::NamedPoses),
            _ => return None,
        })
    }

    /// The measurement stamp (header stamp), ns; the first transform's for `/tf`.
    pub fn stamp_ns(&self) -> Option<i64> {
        match self {
            Message::Pose(m) => Some(m.header.stamp_ns),
            Message::Point(m) => Some(m.header.stamp_ns),
            Message::Transform(m) => Some(m.header.stamp_ns),
            Message::Tf(m) => m.transforms.first().map(|t| t.header.stamp_ns),
            Message::CatenarySetpoint(m) => Some(m.header.stamp_ns),
            Message::QuadSetpoint(m) => Some(m.header.stamp_ns),
            Message::CatenaryState(m) => Some(m.header.stamp_ns),
            Message::QuadControl(m) => Some(m.header.stamp_ns),
            Message::NamedPoses(m) => Some(m.header.stamp_ns),
        }
    }
}

/// Decodes one CDR payload into a [`Message`].
pub type Decoder = fn(&[u8]) -> Result<Message>;

/// One decoded message with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The topic (for poses derived from `/tf` or NamedPoseArray, the topic
    /// then `#` and the body name).
    pub topic: Arc<str>,
    /// The stream the topic carries under the map, if any.
    pub stream: Option<Stream>,
    /// MCAP log time (record time), ns.
    pub log_time_ns: u64,
    pub message: Message,
}

/// A channel, its topic, the stream it carries and its decoder (`None`: skip).
type ChannelPlan = (Arc<ChannelInfo>, Arc<str>, Option<Stream>, Option<Decoder>);

/// Reads a log as typed entries; see the module doc.
pub struct FlightReader {
    raw: RawReader,
    map: TopicMap,
    all_topics: bool,
    pending: VecDeque<Entry>,
    /// Per channel (by identity): its topic, stream and decoder (none: skip).
    channels: Vec<ChannelPlan>,
    wrong_type_noted: HashMap<String, ()>,
    /// The topic each body's poses are taken from: the first that carries it
    /// (a bag with both `/tf` and NamedPoseArray would otherwise give each pose twice).
    body_topics: HashMap<String, Arc<str>>,
}

impl FlightReader {
    /// Open a log or bag with the default topics.
    pub fn open(path: impl AsRef<Path>) -> Result<FlightReader> {
        Self::with_map(path, TopicMap::default())
    }

    /// Open with a topic map (foreign bags).
    pub fn with_map(path: impl AsRef<Path>, map: TopicMap) -> Result<FlightReader> {
        Ok(FlightReader {
            raw: RawReader::open(path)?,
            map,
            all_topics: false,
            pending: VecDeque::new(),
            channels: Vec::new(),
            wrong_type_noted: HashMap::new(),
            body_topics: HashMap::new(),
        })
    }

    /// Also decode messages on topics the map does not name (every message of
    /// a known type). Off by default: unmapped topics are skipped undecoded.
    pub fn all_topics(mut self, yes: bool) -> Self {
        self.all_topics = yes;
        self
    }

    /// The flight parameters from the `catbench` metadata record (known from
    /// the moment the reader is opened), or defaults if the log has none.
    pub fn params(&self) -> Result<Params> {
        match self.raw.metadata().iter().find(|(n, _)| n == METADATA_NAME) {
            Some((_, m)) => Params::from_metadata(m),
            None => Ok(Params::default()),
        }
    }

    /// What was lost so far; complete once the iterator has ended.
    pub fn damage(&self) -> &Damage {
        self.raw.damage()
    }

    pub fn raw(&self) -> &RawReader {
        &self.raw
    }

    fn push_bodies(&mut self, topic: &Arc<str>, log_time_ns: u64, message: &Message) {
        let body_topics = &mut self.body_topics;
        let mut push = |name: &str, pose: PoseStamped| {
            if let Some(stream) = self.map.stream_of_body(name) {
                let source = body_topics.entry(name.to_string()).or_insert_with(|| topic.clone());
                if !Arc::ptr_eq(source, topic) && **source != **topic {
                    return;
                }
                let topic: Arc<str> = format!("{topic}#{name}").into();
                self.pending.push_back(Entry { topic, stream: Some(stream), log_time_ns, message: Message::Pose(pose) });
            }
        };
        match message {
            Message::Tf(tf) => {
                for t in &tf.transforms {
                    push(&t.child_frame_id, t.pose());
                }
            }
            Message::Transform(t) => push(&t.child_frame_id, t.pose()),
            Message::NamedPoses(a) => {
                for p in &a.poses {
                    push(&p.name, PoseStamped { header: a.header.clone(), pose: p.pose });
                }
            }
            _ => {}
        }
    }
}

impl Iterator for FlightReader {
    type Item = Entry;

    fn next(&mut self) -> Option<Entry> {
        loop {
            if let Some(e) = self.pending.pop_front() {
                return Some(e);
            }
            let bodies = self.map.body_a.is_some() || self.map.body_b.is_some();
            let raw = self.raw.next_raw()?;
            let ch = raw.channel;
            let mut note = None;
            let (topic, stream, wanted) = match self.channels.iter().find(|c| Arc::ptr_eq(&c.0, ch)) {
                Some((_, t, s, w)) => (t.clone(), *s, *w),
                None => {
                    let stream = self.map.stream_of(&ch.topic);
                    let body_type = matches!(
                        ch.schema_name.as_str(),
                        "tf2_msgs/msg/TFMessage" | "geometry_msgs/msg/TransformStamped" | "motion_capture_tracking_interfaces/msg/NamedPoseArray"
                    );
                    let wanted = (stream.is_some() || self.all_topics || (bodies && body_type)) && ch.message_encoding == "cdr";
                    let mut wanted = if wanted { Message::decoder(&ch.schema_name) } else { None };
                    if let Some(s) = stream.filter(|s| s.message_type() != ch.schema_name) {
                        wanted = None;
                        if self.wrong_type_noted.insert(ch.topic.clone(), ()).is_none() {
                            note = Some(format!("topic {}: type {}, expected {}; ignored", ch.topic, ch.schema_name, s.message_type()));
                        }
                    }
                    let topic: Arc<str> = ch.topic.as_str().into();
                    self.channels.push((Arc::clone(ch), topic.clone(), stream, wanted));
                    (topic, stream, wanted)
                }
            };
            let Some(decode) = wanted else {
                if let Some(text) = note {
                    self.raw.damage_mut().note(text);
                }
                continue;
            };
            let log_time_ns = raw.log_time;
            match Some(decode(raw.data)) {
                None => continue,
                Some(Err(e)) => {
                    let d = self.raw.damage_mut();
                    d.undecodable += 1;
                    d.note(format!("topic {topic}: {e}"));
                }
                Some(Ok(message)) => {
                    if bodies {
                        self.push_bodies(&topic, log_time_ns, &message);
                    }
                    if stream.is_some() || self.all_topics {
                        return Some(Entry { topic, stream, log_time_ns, message });
                    }
                }
            }
        }
    }
}
