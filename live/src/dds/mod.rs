//! ROS 2's DDS as a [`Transport`] (RustDDS, no ROS installation): the
//! participant, pinned to the interfaces its [`Discovery`] settings allow
//! (its options: domain, range, static peers); the readers of raw CDR on a
//! thread of their own ([`reader`]); the wait for the topics, from the
//! discovery database; and the writers of `--publish` and `play`.
//!
//! - [`discovery`]: `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_STATIC_PEERS`;
//! - [`static_peers`]: `ROS_STATIC_PEERS` contacted (a relay of the participant's own announcements);
//! - [`raw`]: samples as the bytes they came as ([`raw::RawCdr`]);
//! - [`reader`]: the thread that takes the samples into the [`Inlet`].

pub mod discovery;
pub mod raw;
pub mod reader;
pub mod static_peers;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use record::msg::{self, RosMessage};
use rustdds::no_key::DataWriter;
use rustdds::{DomainParticipant, DomainParticipantBuilder, QosPolicies, QosPolicyBuilder, RTPSEntity, TopicKind, policy};

pub use self::discovery::{Discovery, DiscoveryError, Range};
use self::raw::{RawAdapter, RawCdr};
use self::reader::Listener;
use crate::inlet::{Inlet, LiveStream};
use crate::names::{dds_topic, dds_type, ros_type};
use crate::transport::{Subscription, Transport, TransportError, Writer};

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

/// A participant of the lab's graph: the DDS transport.
pub struct Dds {
    dp: DomainParticipant,
    domain: u16,
    /// `ROS_STATIC_PEERS`: the participant's announcements sent on to them.
    _relay: Option<static_peers::StaticPeerRelay>,
}

fn dds_err(domain: u16, what: impl std::fmt::Display) -> TransportError {
    TransportError(format!("ROS 2 domain {domain}: {what}"))
}

impl Dds {
    /// Join `discovery.domain`, pinned to the interfaces its range allows.
    pub fn join(discovery: &Discovery) -> Result<Dds, TransportError> {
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
        let relay = (!discovery.static_peers.is_empty()).then(|| static_peers::start(domain, prefix, &discovery.static_peers)).flatten();
        Ok(Dds { dp, domain, _relay: relay })
    }

    fn topic(&self, ros_topic: &str, ros_type_name: &str) -> Result<rustdds::Topic, TransportError> {
        let qos = QosPolicyBuilder::new().build();
        self.dp
            .create_topic(dds_topic(ros_topic), dds_type(ros_type_name), &qos, TopicKind::NoKey)
            .map_err(|e| dds_err(self.domain, format!("{ros_topic}: {e}")))
    }

    /// Whether a subscriber to `topic` has been discovered.
    pub fn has_subscriber(&self, topic: &str) -> bool {
        let name = dds_topic(topic);
        self.dp.discovered_readers().iter().any(|r| *r.subscription_topic_data.topic_name() == name)
    }

    /// The types `topic` is published as, by the writers discovered so far.
    fn published_types(&self, topic: &str) -> Vec<String> {
        let name = dds_topic(topic);
        self.dp
            .discovered_writers()
            .iter()
            .filter(|w| w.publication_topic_data.topic_name == name)
            .map(|w| w.publication_topic_data.type_name.clone())
            .collect()
    }

    /// A topic with no publisher names itself and the domain; one published with another type names both types.
    fn no_publisher(&self, topic: &str, wait: Duration) -> TransportError {
        let domain = self.domain;
        let expected = msg::PoseStamped::TYPE;
        if let Some(found) = self.published_types(topic).first() {
            return TransportError(format!("{topic}: published as {} on ROS 2 domain {domain}, expected {expected}", ros_type(found)));
        }
        TransportError(format!(
            "{topic}: no publisher on ROS 2 domain {domain} after {} s (DDS topic {}, geometry_msgs/msg/PoseStamped)",
            wait.as_secs_f64(),
            dds_topic(topic)
        ))
    }

    fn raw_writer(&self, topic: &str, ros_type_name: &str, qos: QosPolicies) -> Result<Box<dyn Writer>, TransportError> {
        let t = self.topic(topic, ros_type_name)?;
        let publisher = self.dp.create_publisher(&QosPolicyBuilder::new().build()).map_err(|e| dds_err(self.domain, e))?;
        let writer = publisher.create_datawriter_no_key::<RawCdr, RawAdapter>(&t, Some(qos)).map_err(|e| dds_err(self.domain, format!("{topic}: {e}")))?;
        Ok(Box::new(DdsWriter { writer, topic: topic.to_string(), domain: self.domain }))
    }
}

impl Transport for Dds {
    fn name(&self) -> String {
        format!("ROS 2 domain {}", self.domain)
    }

    fn kind(&self) -> &'static str {
        "DDS"
    }

    fn subscribe(&self, streams: &[(LiveStream, &str)], inlet: Inlet) -> Result<Subscription, TransportError> {
        let subscriber = self.dp.create_subscriber(&QosPolicyBuilder::new().build()).map_err(|e| dds_err(self.domain, e))?;
        let mut readers = Vec::new();
        for &(stream, topic) in streams {
            let t = self.topic(topic, stream.ros_type())?;
            let reader =
                subscriber.create_datareader_no_key::<RawCdr, RawAdapter>(&t, Some(reader_qos())).map_err(|e| dds_err(self.domain, format!("{topic}: {e}")))?;
            readers.push((stream, reader));
        }
        let listener = Listener::start(readers, inlet).map_err(|e| dds_err(self.domain, format!("cannot start the reader thread: {e}")))?;
        Ok(Subscription::new(listener))
    }

    fn wait_for_publishers(&self, topics: &[String], wait: Duration, stop: &AtomicBool) -> Result<(), TransportError> {
        let expected = dds_type(msg::PoseStamped::TYPE);
        let deadline = Instant::now() + wait;
        loop {
            let Some(topic) = topics.iter().find(|t| !self.published_types(t).contains(&expected)) else { return Ok(()) };
            if stop.load(Ordering::Relaxed) || Instant::now() >= deadline {
                return Err(self.no_publisher(topic, wait));
            }
            std::thread::sleep(Duration::from_millis(20)); // the discovery database's poll interval
        }
    }

    fn estimate_writer(&self, topic: &str, ros_type: &str) -> Result<Box<dyn Writer>, TransportError> {
        self.raw_writer(topic, ros_type, writer_qos(Duration::ZERO, policy::Durability::Volatile))
    }

    fn pose_writer(&self, topic: &str) -> Result<Box<dyn Writer>, TransportError> {
        self.raw_writer(topic, msg::PoseStamped::TYPE, writer_qos(Duration::from_millis(100), policy::Durability::TransientLocal))
    }

    fn wait_for_subscribers(&self, topics: &[&str], wait: Duration, stop: &AtomicBool) -> bool {
        let deadline = Instant::now() + wait;
        let all = || topics.iter().all(|t| self.has_subscriber(t));
        while !all() && Instant::now() < deadline && !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(10)); // poll interval of the discovery database
        }
        all()
    }
}

/// A writer of pre-encoded CDR on one topic.
struct DdsWriter {
    writer: DataWriter<RawCdr, RawAdapter>,
    topic: String,
    domain: u16,
}

impl Writer for DdsWriter {
    fn write(&self, cdr: &[u8]) -> Result<(), TransportError> {
        self.writer.write(RawCdr(cdr.to_vec()), None).map_err(|e| dds_err(self.domain, format!("{}: {e}", self.topic)))
    }

    fn flush(&self, max_wait: Duration) {
        if let Err(e) = self.writer.wait_for_acknowledgments(max_wait) {
            tracing::debug!("{}: acknowledgments: {e:?}", self.topic);
        }
    }
}
