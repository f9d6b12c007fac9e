//! The typed flight reader: decodes the messages of a log (ours or a foreign
//! ROS 2 bag) and tags each with the [`Stream`] it carries under a
//! [`TopicMap`]. `/tf` child frames and NamedPoseArray bodies named in the
//! map become pose entries of A or B. Undecodable messages are skipped and
//! counted in the [`Damage`] report.

use std::collections::{HashMap, VecDeque};
use std::path::Path;
use std::sync::Arc;

use crate::bodies::BodyResolver;
use crate::cdr;
use crate::container::RawReader;
use crate::container::{ChannelInfo, Damage};
use crate::error::{RecordError, Result};
use crate::input::FlightInput;
use crate::msg::*;
use crate::params::Params;
use crate::ros1::{Ros1Decoder, ros2_type_name};
use crate::topics::{METADATA_NAME, Stream, TopicMap};

/// A decoded message of one of the crate's types. Payloads larger than a
/// pose are boxed, so that a message is a pose's size: every pose of a bag is
/// moved, as a message inside an [`Entry`], from the decoder to the caller,
/// and an entry of at most 128 bytes is moved inline rather than through a
/// `memcpy` call (which took a fifth of the replay's reader thread).
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    Pose(PoseStamped),
    Point(PointStamped),
    Transform(Box<TransformStamped>),
    Tf(TfMessage),
    CatenarySetpoint(Box<CatenarySetpoint>),
    QuadSetpoint(Box<QuadSetpoint>),
    CatenaryState(Box<CatenaryState>),
    QuadControl(Box<QuadControl>),
    NamedPoses(NamedPoseArray),
    /// `/catenary/marker`: decoded when asked for (`all_topics`), never a stream.
    Marker(Box<Marker>),
}

/// The most an [`Entry`] may take, bytes (see [`Message`]).
pub const ENTRY_MAX_BYTES: usize = 128;
const _: () = assert!(size_of::<Entry>() <= ENTRY_MAX_BYTES, "Entry grew past ENTRY_MAX_BYTES: box the new message variant's payload");

impl Message {
    /// Decode `data` (CDR) as the ROS type `type_name`; `None` for a type this
    /// crate does not know.
    pub fn decode(type_name: &str, data: &[u8]) -> Option<Result<Message>> {
        Self::decoder(type_name).map(|d| d(data))
    }

    /// [`Message::decoder`], with a pose's frame id left empty (see
    /// [`FlightReader::without_frame_ids`]).
    pub fn decoder_without_frame_ids(type_name: &str) -> Option<CdrDecoder> {
        match type_name {
            "geometry_msgs/msg/PoseStamped" => Some(|d| cdr::decode_pose_stamped_unframed(d).map(Message::Pose)),
            _ => Self::decoder(type_name),
        }
    }

    /// The CDR decoder for the ROS 2 type `type_name`, if this crate knows it.
    pub fn decoder(type_name: &str) -> Option<CdrDecoder> {
        Some(match type_name {
            "geometry_msgs/msg/PoseStamped" => |d| cdr::decode_pose_stamped(d).map(Message::Pose),
            "geometry_msgs/msg/PointStamped" => |d| cdr::decode(d).map(Message::Point),
            "geometry_msgs/msg/TransformStamped" => |d| cdr::decode(d).map(|m| Message::Transform(Box::new(m))),
            "tf2_msgs/msg/TFMessage" => |d| cdr::decode(d).map(Message::Tf),
            "catenary_msgs/msg/CatenarySetpoint" => |d| cdr::decode(d).map(|m| Message::CatenarySetpoint(Box::new(m))),
            "catenary_msgs/msg/QuadSetpoint" => |d| cdr::decode(d).map(|m| Message::QuadSetpoint(Box::new(m))),
            "catenary_msgs/msg/CatenaryState" => |d| cdr::decode(d).map(|m| Message::CatenaryState(Box::new(m))),
            "catenary_msgs/msg/QuadControl" => |d| cdr::decode(d).map(|m| Message::QuadControl(Box::new(m))),
            "motion_capture_tracking_interfaces/msg/NamedPoseArray" => |d| cdr::decode(d).map(Message::NamedPoses),
            "visualization_msgs/msg/Marker" => |d| cdr::decode(d).map(|m| Message::Marker(Box::new(m))),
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
            Message::Marker(m) => Some(m.header.stamp_ns),
        }
    }
}

/// Decodes one CDR payload into a [`Message`].
pub type CdrDecoder = fn(&[u8]) -> Result<Message>;

/// Decodes the payloads of one channel into [`Message`]s, whatever its
/// encoding.
#[derive(Clone)]
pub enum Decoder {
    /// ROS 2 CDR, by type name.
    Cdr(CdrDecoder),
    /// ROS 1, laid out by the connection's own message definition.
    Ros1(Arc<Ros1Decoder>),
}

impl Decoder {
    /// The decoder for a channel's encoding and type; `None` for a type or
    /// encoding this crate does not read, an error for a definition that
    /// does not have the expected fields.
    pub fn for_channel(ch: &ChannelInfo) -> Option<Result<Decoder>> {
        Self::for_channel_with(ch, true)
    }

    /// [`Decoder::for_channel`]; without `frame_ids`, a pose's frame id is
    /// left empty.
    fn for_channel_with(ch: &ChannelInfo, frame_ids: bool) -> Option<Result<Decoder>> {
        let cdr = if frame_ids { Message::decoder } else { Message::decoder_without_frame_ids };
        match ch.message_encoding.as_str() {
            "cdr" => cdr(&ch.schema_name).map(|d| Ok(Decoder::Cdr(d))),
            "ros1" => {
                let keep = |d: Ros1Decoder| if frame_ids { d } else { d.without_frame_ids() };
                Ros1Decoder::for_channel(ch).map(|d| d.map(|d| Decoder::Ros1(Arc::new(keep(d))))).transpose()
            }
            _ => None,
        }
    }

    pub fn decode(&self, data: &[u8]) -> Result<Message> {
        match self {
            Decoder::Cdr(d) => d(data),
            Decoder::Ros1(d) => d.decode(data),
        }
    }
}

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
    /// The bodies' poses (`/tf`, NamedPoseArray), when bodies are named.
    bodies: Option<BodyResolver>,
    finished: bool,
    /// The streams to decode (`None`: all the map names).
    only: Option<Vec<Stream>>,
    /// Whether a CDR pose keeps its frame id.
    frame_ids: bool,
    /// Notes from planning a channel, for the damage report.
    notes: Vec<String>,
}

impl FlightReader {
    /// Open a log or bag with the default topics.
    pub fn open(path: impl AsRef<Path>) -> Result<FlightReader> {
        Self::with_map(path, TopicMap::default())
    }

    /// Open with a topic map (foreign bags).
    pub fn with_map(path: impl AsRef<Path>, map: TopicMap) -> Result<FlightReader> {
        Self::open_input(&FlightInput::Log(path.as_ref().to_path_buf()), map)
    }

    /// Open one flight (a log or bag, or a pair of trajectory files) with a
    /// topic map. A pair of trajectory files is A and B whatever the map
    /// says of topics (it has none but `/cf_a/pose` and `/cf_b/pose`).
    pub fn open_input(input: &FlightInput, map: TopicMap) -> Result<FlightReader> {
        let map = match input {
            FlightInput::Pair(..) => TopicMap::default(),
            FlightInput::Log(_) => map,
        };
        Ok(FlightReader {
            bodies: BodyResolver::new(&map),
            finished: false,
            only: None,
            frame_ids: true,
            notes: Vec::new(),
            raw: RawReader::open_input(input)?,
            map,
            all_topics: false,
            pending: VecDeque::new(),
            channels: Vec::new(),
            wrong_type_noted: HashMap::new(),
        })
    }

    /// Decode only these streams; the others are skipped undecoded.
    pub fn only_streams(mut self, streams: &[Stream]) -> Self {
        self.only = Some(streams.to_vec());
        self
    }

    /// Leave the frame id of every `PoseStamped` empty: a ROS 2 one is still
    /// checked, so the same payloads decode or fail; a ROS 1 one in the
    /// standard layout is any bytes. For a consumer that places poses by
    /// their topic, as the replay does: it saves an allocation per pose.
    pub fn without_frame_ids(mut self) -> Self {
        self.frame_ids = false;
        self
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

    /// A `/tf` body's poses could not be expressed in the common frame (see
    /// [`crate::tf`]): how many, once the iterator has ended.
    pub fn tf_unresolved(&self) -> u64 {
        self.bodies.as_ref().map_or(0, BodyResolver::tf_unresolved)
    }

    /// The frame `/tf` bodies are expressed in, once known.
    pub fn tf_frame(&self) -> Option<&str> {
        self.bodies.as_ref().and_then(BodyResolver::tf_frame)
    }

    /// An error that ended the stream early (A and B with no common `/tf`
    /// frame); take it once the iterator has returned `None`.
    pub fn take_error(&mut self) -> Option<RecordError> {
        self.bodies.as_mut().and_then(BodyResolver::take_error)
    }

    /// The stream has ended: flush the tree's last poses.
    fn finish_tf(&mut self) {
        if let Some(bodies) = self.bodies.as_mut() {
            bodies.finish(&mut self.pending);
        }
    }
}

impl Iterator for FlightReader {
    type Item = Entry;

    fn next(&mut self) -> Option<Entry> {
        self.next_with(&mut |_, _| {})
    }
}

impl FlightReader {
    /// The next entry, showing `observe` every raw message read on the way
    /// (its channel and log time), decoded or not: `info` counts topics so.
    pub fn next_with(&mut self, observe: &mut dyn FnMut(&ChannelInfo, u64)) -> Option<Entry> {
        Some(match self.next_found(observe)? {
            Found::Made(entry) => entry,
            Found::Decoded { plan, log_time_ns, message } => {
                let (_, topic, stream, _) = &self.channels[plan];
                Entry { topic: Arc::clone(topic), stream: *stream, log_time_ns, message }
            }
        })
    }

    /// The next entry without its topic: for a consumer that reads streams
    /// only, as the replay does. The same entries as [`Iterator::next`], and
    /// no reference count touched for a message on the way (two atomic
    /// operations a message, on the replay's reader thread).
    pub fn next_on_stream(&mut self) -> Option<StreamEntry> {
        Some(match self.next_found(&mut |_, _| {})? {
            Found::Made(e) => StreamEntry { stream: e.stream, log_time_ns: e.log_time_ns, message: e.message },
            Found::Decoded { plan, log_time_ns, message } => StreamEntry { stream: self.channels[plan].2, log_time_ns, message },
        })
    }

    fn next_found(&mut self, observe: &mut dyn FnMut(&ChannelInfo, u64)) -> Option<Found> {
        loop {
            if let Some(e) = self.pending.pop_front() {
                return Some(Found::Made(e));
            }
            if self.bodies.as_ref().is_some_and(BodyResolver::failed) {
                return None;
            }
            let Some(raw) = self.raw.next_raw() else {
                if self.finished {
                    return None;
                }
                self.finished = true;
                self.finish_tf();
                continue;
            };
            observe(raw.channel, raw.log_time);
            let i = match self.channels.iter().position(|c| Arc::ptr_eq(&c.0, raw.channel)) {
                Some(i) => i,
                None => {
                    let ch = Arc::clone(raw.channel);
                    let Self { channels, map, only, all_topics, frame_ids, wrong_type_noted, notes, .. } = self;
                    let planning = Planning { map, only: only.as_deref(), all_topics: *all_topics, frame_ids: *frame_ids };
                    plan(ch, channels, &planning, wrong_type_noted, notes)
                }
            };
            let (_, _, stream, decoder) = &self.channels[i];
            let decoded = decoder.as_ref().map(|d| d.decode(raw.data));
            let (stream, log_time_ns) = (*stream, raw.log_time);
            for text in self.notes.drain(..) {
                self.raw.damage_mut().note(text);
            }
            let Some(decoded) = decoded else { continue };
            let topic = &self.channels[i].1;
            match decoded {
                Err(e) => {
                    let d = self.raw.damage_mut();
                    d.undecodable += 1;
                    d.note(format!("topic {topic}: {e}"));
                }
                Ok(message) => {
                    if let Some(bodies) = self.bodies.as_mut() {
                        bodies.push(topic, log_time_ns, &message, &mut self.pending);
                    }
                    if stream.is_some() || self.all_topics {
                        return Some(Found::Decoded { plan: i, log_time_ns, message });
                    }
                }
            }
        }
    }
}

/// What the reader found next: an entry made on the way (a body's pose
/// from `/tf` or NamedPoseArray), or a message decoded on the channel of
/// plan `plan` (an index into the plans).
enum Found {
    Made(Entry),
    Decoded { plan: usize, log_time_ns: u64, message: Message },
}

/// An [`Entry`] without its topic ([`FlightReader::next_on_stream`]).
#[derive(Debug, Clone, PartialEq)]
pub struct StreamEntry {
    pub stream: Option<Stream>,
    /// MCAP log time (record time), ns.
    pub log_time_ns: u64,
    pub message: Message,
}

/// What decides a channel's plan.
struct Planning<'a> {
    map: &'a TopicMap,
    only: Option<&'a [Stream]>,
    all_topics: bool,
    frame_ids: bool,
}

/// Decide once per channel: its topic, the stream it carries and its
/// decoder (`None`: skip undecoded). Returns its index in `channels`; what
/// is worth a note goes to `notes`.
fn plan(ch: Arc<ChannelInfo>, channels: &mut Vec<ChannelPlan>, p: &Planning, wrong_type_noted: &mut HashMap<String, ()>, notes: &mut Vec<String>) -> usize {
    let type_name = type_name(&ch);
    let stream = p.map.stream_of(&ch.topic).filter(|s| p.only.is_none_or(|only| only.contains(s)));
    let bodies = p.map.body_a.is_some() || p.map.body_b.is_some();
    let body_type =
        matches!(type_name.as_ref(), "tf2_msgs/msg/TFMessage" | "geometry_msgs/msg/TransformStamped" | "motion_capture_tracking_interfaces/msg/NamedPoseArray");
    let mut decoder = None;
    if stream.is_some() || p.all_topics || (bodies && body_type) {
        match Decoder::for_channel_with(&ch, p.frame_ids) {
            Some(Ok(d)) => decoder = Some(d),
            Some(Err(e)) => notes.push(format!("topic {}: {e}", ch.topic)),
            None => {}
        }
    }
    if let Some(s) = stream.filter(|s| s.message_type() != type_name) {
        decoder = None;
        if wrong_type_noted.insert(ch.topic.clone(), ()).is_none() {
            notes.push(format!("topic {}: type {}, expected {}; ignored", ch.topic, ch.schema_name, s.message_type()));
        }
    }
    let topic: Arc<str> = ch.topic.as_str().into();
    channels.push((ch, topic, stream, decoder));
    channels.len() - 1
}

/// A channel's message type with ROS 2 naming (`pkg/msg/Type`).
fn type_name(ch: &ChannelInfo) -> std::borrow::Cow<'_, str> {
    match ch.message_encoding.as_str() {
        "ros1" => std::borrow::Cow::Owned(ros2_type_name(&ch.schema_name)),
        _ => std::borrow::Cow::Borrowed(ch.schema_name.as_str()),
    }
}
