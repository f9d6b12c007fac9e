//! The DDS side (RustDDS): the participant, pinned to the interfaces the
//! discovery settings allow; the pose readers on their own thread, which
//! only take samples and hand them to the [`Inlet`]; the wait for the pose
//! topics; and the writers of `--publish` and `play`.
//!
//! Samples travel as raw CDR ([`RawCdr`]): the reader keeps the bytes as
//! they came (decoding, and counting what does not decode, is the
//! source's), and the writers send bytes record's encoder made, the very
//! bytes the log holds.

use std::convert::Infallible;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use record::msg::{self, Header, RosMessage};
use record::topics::{self, WORLD_FRAME};
use replay::mcap_sink::CURVE_POINTS;
use replay::{CONTINUE, Flow, Frame, RunSummary, Sink, SinkError};
use rustdds::no_key::{DataReader, DataWriter, Decode, DefaultDecoder, DeserializerAdapter, SerializerAdapter};
use rustdds::{
    DomainParticipant, DomainParticipantBuilder, GUID, QosPolicies, QosPolicyBuilder, RTPSEntity, RepresentationIdentifier, TopicKind, mio1, policy,
};

use crate::discovery::{Discovery, Range};
use crate::inlet::{Arrival, Inlet, LiveStream};
use crate::latency::Latency;
use crate::names::{dds_topic, dds_type, ros_type};
use crate::recording::LiveError;

/// A sample's CDR payload, the 4-byte encapsulation header included.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawCdr(pub Vec<u8>);

/// Reads and writes [`RawCdr`]: no decoding on the network thread.
pub struct RawAdapter;

/// The decoder of [`RawAdapter`]: the header put back in front of the bytes.
#[derive(Clone, Copy)]
pub struct RawDecoder;

/// Every representation is taken, so that what cannot be read is counted, not dropped unseen.
const ENCODINGS: [RepresentationIdentifier; 8] = [
    RepresentationIdentifier::CDR_LE,
    RepresentationIdentifier::CDR_BE,
    RepresentationIdentifier::PL_CDR_LE,
    RepresentationIdentifier::PL_CDR_BE,
    RepresentationIdentifier::CDR2_LE,
    RepresentationIdentifier::CDR2_BE,
    RepresentationIdentifier::D_CDR_LE,
    RepresentationIdentifier::D_CDR_BE,
];

impl DeserializerAdapter<RawCdr> for RawAdapter {
    type Error = Infallible;
    type Decoded = RawCdr;
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &ENCODINGS
    }
    fn transform_decoded(decoded: RawCdr) -> RawCdr {
        decoded
    }
}

impl DefaultDecoder<RawCdr> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

impl<'de> Decode<'de, RawCdr> for RawDecoder {
    type Error = Infallible;
    fn decode_bytes(self, input: &'de [u8], encoding: RepresentationIdentifier) -> Result<RawCdr, Infallible> {
        let mut bytes = Vec::with_capacity(input.len() + 4);
        bytes.extend_from_slice(&encoding.to_bytes());
        bytes.extend_from_slice(&[0, 0]);
        bytes.extend_from_slice(input);
        Ok(RawCdr(bytes))
    }
}

impl SerializerAdapter<RawCdr> for RawAdapter {
    type Error = Infallible;
    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }
    fn to_bytes(value: &RawCdr) -> Result<rustdds::bytes::Bytes, Infallible> {
        Ok(rustdds::bytes::Bytes::copy_from_slice(value.0.get(4..).unwrap_or_default()))
    }
}

/// The pose readers' QoS: best-effort matches best-effort and reliable
/// publishers alike (a reliable reader would refuse best-effort mocap drivers).
fn reader_qos() -> QosPolicies {
    QosPolicyBuilder::new().best_effort().history(policy::History::KeepLast { depth: 1000 }).durability(policy::Durability::Volatile).build()
}

/// The writers' QoS: reliable matches reliable and best-effort
/// subscribers; a full send window drops instead of blocking (`max_blocking`).
/// `durability`: `Volatile` for the live estimate; `TransientLocal` for
/// `play`, so that a transient-local subscriber whose match comes a moment
/// after the first samples (discovery is not symmetric) still gets them
/// from the writer's last 100 (volatile subscribers match either way).
fn writer_qos(max_blocking: Duration, durability: policy::Durability) -> QosPolicies {
    QosPolicyBuilder::new().reliable(rustdds::Duration::from_std(max_blocking)).history(policy::History::KeepLast { depth: 100 }).durability(durability).build()
}

/// A participant of the lab's graph.
pub struct Participant {
    dp: DomainParticipant,
    domain: u16,
    /// `ROS_STATIC_PEERS`: the participant's announcements sent on to them.
    _relay: Option<crate::static_peers::StaticPeerRelay>,
}

fn dds_err(domain: u16, what: impl std::fmt::Display) -> LiveError {
    LiveError::Dds { domain, what: what.to_string() }
}

impl Participant {
    /// Join `discovery.domain`, pinned to the interfaces its range allows.
    pub fn join(discovery: &Discovery) -> Result<Participant, LiveError> {
        let domain = discovery.domain;
        let mut builder = DomainParticipantBuilder::new(domain);
        if let Some(networks) = discovery.only_networks() {
            builder = builder.with_only_networks(networks);
        }
        if discovery.range == Range::Off {
            tracing::info!("ROS_AUTOMATIC_DISCOVERY_RANGE=OFF: no multicast beyond the interfaces towards the static peers");
        }
        let dp = builder.build().map_err(|e| dds_err(domain, format!("cannot join: {e}")))?;
        tracing::info!("joined ROS 2 domain {domain} as a DDS participant ({})", discovery.describe());
        let mut prefix = [0u8; 12];
        prefix.copy_from_slice(dp.guid().prefix.as_ref());
        let relay = (!discovery.static_peers.is_empty()).then(|| crate::static_peers::start(domain, prefix, &discovery.static_peers)).flatten();
        Ok(Participant { dp, domain, _relay: relay })
    }

    fn topic(&self, ros_topic: &str, ros_type_name: &str) -> Result<rustdds::Topic, LiveError> {
        let qos = QosPolicyBuilder::new().build();
        self.dp
            .create_topic(dds_topic(ros_topic), dds_type(ros_type_name), &qos, TopicKind::NoKey)
            .map_err(|e| dds_err(self.domain, format!("{ros_topic}: {e}")))
    }

    /// Subscribe to each (stream, ROS 2 topic) of `streams`, the stream's
    /// type; their samples go to `inlet` from a thread of their own.
    pub fn listen(&self, streams: &[(LiveStream, &str)], inlet: Inlet) -> Result<Listener, LiveError> {
        let subscriber = self.dp.create_subscriber(&QosPolicyBuilder::new().build()).map_err(|e| dds_err(self.domain, e))?;
        let mut readers = Vec::new();
        for &(stream, topic) in streams {
            let t = self.topic(topic, stream.ros_type())?;
            let reader =
                subscriber.create_datareader_no_key::<RawCdr, RawAdapter>(&t, Some(reader_qos())).map_err(|e| dds_err(self.domain, format!("{topic}: {e}")))?;
            readers.push((stream, reader));
        }
        let stop = Arc::new(AtomicBool::new(false));
        let thread_stop = stop.clone();
        let thread = std::thread::Builder::new()
            .name("catbench-dds".into())
            .spawn(move || take_samples(readers, &inlet, &thread_stop))
            .map_err(|e| dds_err(self.domain, format!("cannot start the reader thread: {e}")))?;
        Ok(Listener { stop, thread: Some(thread) })
    }

    /// Until each topic has a publisher of PoseStamped, `wait` is up, or `stop`
    /// is set. A topic with none names itself and the domain; one published
    /// with another type names both types.
    pub fn wait_for_publishers(&self, topics: &[String], wait: Duration, stop: &AtomicBool) -> Result<(), LiveError> {
        let expected = dds_type(msg::PoseStamped::TYPE);
        let deadline = Instant::now() + wait;
        loop {
            let writers = self.dp.discovered_writers();
            let types_of = |topic: &str| -> Vec<String> {
                let name = dds_topic(topic);
                writers.iter().filter(|w| w.publication_topic_data.topic_name == name).map(|w| w.publication_topic_data.type_name.clone()).collect()
            };
            let missing = topics.iter().find(|t| !types_of(t).contains(&expected));
            let Some(topic) = missing else { return Ok(()) };
            if stop.load(Ordering::Relaxed) || Instant::now() >= deadline {
                let domain = self.domain;
                if let Some(found) = types_of(topic).first() {
                    return Err(LiveError::WrongType { topic: topic.clone(), domain, found: ros_type(found), expected: msg::PoseStamped::TYPE.into() });
                }
                return Err(LiveError::NoTopic { topic: topic.clone(), domain, waited_s: wait.as_secs_f64(), dds_topic: dds_topic(topic) });
            }
            std::thread::sleep(Duration::from_millis(20)); // the discovery database's poll interval
        }
    }

    /// The writers of `--publish`; latency counts from `arrival` (the shared ns counter, its epoch).
    pub fn publisher(&self, arrival: (Arc<AtomicU64>, Instant)) -> Result<PublishSink, LiveError> {
        let live = || writer_qos(Duration::ZERO, policy::Durability::Volatile);
        let lowest_point = self.raw_writer(topics::LOWEST_POINT, msg::PointStamped::TYPE, live())?;
        let state = self.raw_writer(topics::CATENARY_STATE, msg::CatenaryState::TYPE, live())?;
        let marker = self.raw_writer(topics::CATENARY_MARKER, msg::Marker::TYPE, live())?;
        Ok(PublishSink { lowest_point, state, marker, arrival, latency: Latency::default(), published: 0, dropped: 0, buf: Vec::with_capacity(1024) })
    }

    /// Whether a subscriber to `topic` has been discovered.
    pub fn has_subscriber(&self, topic: &str) -> bool {
        let name = dds_topic(topic);
        self.dp.discovered_readers().iter().any(|r| *r.subscription_topic_data.topic_name() == name)
    }

    /// A writer of PoseStamped on `topic` (`play`).
    pub fn pose_writer(&self, topic: &str) -> Result<RawWriter, LiveError> {
        self.raw_writer(topic, msg::PoseStamped::TYPE, writer_qos(Duration::from_millis(100), policy::Durability::TransientLocal))
    }

    fn raw_writer(&self, topic: &str, ros_type_name: &str, qos: QosPolicies) -> Result<RawWriter, LiveError> {
        let t = self.topic(topic, ros_type_name)?;
        let publisher = self.dp.create_publisher(&QosPolicyBuilder::new().build()).map_err(|e| dds_err(self.domain, e))?;
        let writer = publisher.create_datawriter_no_key::<RawCdr, RawAdapter>(&t, Some(qos)).map_err(|e| dds_err(self.domain, format!("{topic}: {e}")))?;
        Ok(RawWriter { writer, topic: topic.to_string(), domain: self.domain })
    }
}

/// The reader thread; stops (and joins) when dropped.
pub struct Listener {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Drop for Listener {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The reader thread's loop: wait for data, take every sample, hand it on
/// (never blocking), and count the gaps in each writer's sequence numbers.
fn take_samples(mut readers: Vec<(LiveStream, DataReader<RawCdr, RawAdapter>)>, inlet: &Inlet, stop: &AtomicBool) {
    let poll = mio1::Poll::new();
    let mut poll = match poll {
        Ok(p) => Some(p),
        Err(e) => {
            tracing::warn!("DDS readers: no event poll ({e}): polling every millisecond");
            None
        }
    };
    if let Some(p) = poll.as_mut() {
        for (i, (_, reader)) in readers.iter_mut().enumerate() {
            if let Err(e) = p.registry().register(reader, mio1::Token(i), mio1::Interest::READABLE) {
                tracing::warn!("DDS readers: cannot register a reader with the poll ({e})");
            }
        }
    }
    let mut events = mio1::Events::with_capacity(16);
    let mut last_seq: Vec<(GUID, i64)> = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        match poll.as_mut() {
            Some(p) => {
                let _ = p.poll(&mut events, Some(Duration::from_millis(50)));
            }
            None => std::thread::sleep(Duration::from_millis(1)),
        }
        for (stream, reader) in readers.iter_mut() {
            while let Ok(Some(sample)) = reader.take_next_sample() {
                let at = Instant::now();
                let identity = sample.sample_info().sample_identity();
                let lost = sequence_gap(&mut last_seq, identity.writer_guid, i64::from(identity.sequence_number));
                if lost > 0 {
                    inlet.lost(*stream, lost);
                }
                inlet.push(Arrival { stream: *stream, payload: sample.into_value().0, received_ns: record::now_ns(), at });
            }
        }
    }
}

/// The samples skipped between this writer's last sequence number and `seq`.
fn sequence_gap(last: &mut Vec<(GUID, i64)>, writer: GUID, seq: i64) -> u64 {
    match last.iter_mut().find(|(g, _)| *g == writer) {
        Some((_, prev)) => {
            let gap = if seq > *prev + 1 { (seq - *prev - 1) as u64 } else { 0 };
            *prev = (*prev).max(seq);
            gap
        }
        None => {
            last.push((writer, seq));
            0
        }
    }
}

/// A writer of pre-encoded CDR on one topic.
pub struct RawWriter {
    writer: DataWriter<RawCdr, RawAdapter>,
    topic: String,
    domain: u16,
}

impl RawWriter {
    /// Send `cdr` (encapsulation header included).
    pub fn write(&self, cdr: &[u8]) -> Result<(), LiveError> {
        self.writer.write(RawCdr(cdr.to_vec()), None).map_err(|e| dds_err(self.domain, format!("{}: {e}", self.topic)))
    }

    /// Until every subscriber has acknowledged what was written, at most `max_wait`.
    pub fn wait_for_acknowledgments(&self, max_wait: Duration) {
        if let Err(e) = self.writer.wait_for_acknowledgments(max_wait) {
            tracing::debug!("{}: acknowledgments: {e:?}", self.topic);
        }
    }
}

/// `--publish`: each frame's lowest point, state and marker into ROS 2, stamped
/// with the mocap stamp. A full send window drops the estimate and counts
/// it; the recording goes on.
pub struct PublishSink {
    lowest_point: RawWriter,
    state: RawWriter,
    marker: RawWriter,
    arrival: (Arc<AtomicU64>, Instant),
    latency: Latency,
    published: u64,
    dropped: u64,
    buf: Vec<u8>,
}

impl PublishSink {
    fn send<T: RosMessage>(&mut self, which: usize, m: &T) -> Result<bool, SinkError> {
        self.buf.clear();
        record::cdr::encode_into(m, &mut self.buf).map_err(SinkError::wrap)?;
        let w = match which {
            0 => &self.lowest_point,
            1 => &self.state,
            _ => &self.marker,
        };
        match w.write(&self.buf) {
            Ok(()) => Ok(true),
            Err(e) => {
                self.dropped += 1;
                tracing::debug!("publish: {e}");
                Ok(false)
            }
        }
    }

    /// The latency histogram so far.
    pub fn finish_latency(&self) -> Latency {
        self.latency.clone()
    }

    /// Lowest points published.
    pub fn published(&self) -> u64 {
        self.published
    }

    /// Messages dropped by a full send window.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

impl Sink for PublishSink {
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        let h = Header::new(f.sample.stamp_ns, WORLD_FRAME);
        let point = msg::PointStamped::new(h.clone(), f.estimate.lowest_point);
        if self.send(0, &point)? {
            self.published += 1;
        }
        let (arrived, epoch) = (&self.arrival.0, self.arrival.1);
        let now = epoch.elapsed().as_nanos() as u64;
        self.latency.add(now.saturating_sub(arrived.load(Ordering::Relaxed)) / 1000);
        self.send(1, &msg::CatenaryState::new(h, &f.estimate, CURVE_POINTS))?;
        self.send(2, &replay::cable::cable_marker(f, CURVE_POINTS))?;
        Ok(CONTINUE)
    }

    fn finish(&mut self, _summary: &RunSummary) -> Result<(), SinkError> {
        // What was written reaches the subscribers before the participant leaves.
        self.lowest_point.wait_for_acknowledgments(Duration::from_secs(2));
        self.state.wait_for_acknowledgments(Duration::from_secs(2));
        self.marker.wait_for_acknowledgments(Duration::from_secs(2));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_in_a_writers_sequence_numbers_are_counted_per_writer() {
        let (a, b) = (GUID::new_participant_guid(), GUID::new_participant_guid());
        let mut last = Vec::new();
        let gaps: Vec<u64> = [(a, 1), (a, 2), (a, 5), (b, 7), (a, 4), (a, 6), (b, 9)].into_iter().map(|(w, s)| sequence_gap(&mut last, w, s)).collect();
        assert_eq!(gaps, [0, 0, 2, 0, 0, 0, 1]);
    }

    #[test]
    fn raw_cdr_keeps_the_bytes_and_puts_the_header_back() {
        let RawCdr(bytes) = RawDecoder.decode_bytes(&[9, 8, 7], RepresentationIdentifier::CDR_LE).unwrap();
        assert_eq!(bytes, [0, 1, 0, 0, 9, 8, 7]);
        assert_eq!(&RawAdapter::to_bytes(&RawCdr(bytes)).unwrap()[..], [9, 8, 7]);
        assert!(RawAdapter::to_bytes(&RawCdr(vec![0, 1])).unwrap().is_empty());
    }
}
