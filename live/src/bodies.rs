//! `--body-a/--body-b` live: A's and B's poses from `/tf` (and
//! `/tf_static`) child frames or `/poses` (NamedPoseArray) names, through
//! record's [`BodyResolver`], the one the replay of the log uses.
//!
//! - [`wait_for_bodies`]: before the log is opened, until each body has
//!   appeared in a sample (kept, bounded, for the log), or `--wait` is up:
//!   then one line naming the body, the topics and the graph;
//! - [`LiveBodies`]: each sample decoded (a malformed one is the caller's
//!   to count) and resolved into pose entries, in the order the log holds
//!   the messages.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crossbeam_channel::RecvTimeoutError;
use record::bodies::BodyResolver;
use record::{Entry, Message, TopicMap};

use crate::error::LiveError;
use crate::inlet::{Arrival, LiveStream, Outlet};
use crate::transport::{Transport, TransportError};

/// A body sample decoded as its topic's type.
pub fn decode_body(stream: LiveStream, payload: &[u8]) -> Result<Message, record::RecordError> {
    match Message::decode(stream.ros_type(), payload) {
        Some(m) => m,
        None => Err(record::RecordError::BadMessage { topic: stream.quad().into(), what: format!("not a body stream ({})", stream.ros_type()) }),
    }
}

/// Whether `message` carries the body `name`.
fn carries(message: &Message, name: &str) -> bool {
    match message {
        Message::Tf(tf) => tf.transforms.iter().any(|t| t.child_frame_id == name),
        Message::NamedPoses(a) => a.poses.iter().any(|p| p.name == name),
        _ => false,
    }
}

/// Why the wait for the bodies ended without them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Unseen {
    /// `--wait` was up (or the stop flag set) before this body was in a sample.
    Body { flag: &'static str, body: String },
    /// The transport's readers stopped.
    Stopped,
}

impl Unseen {
    /// The error, naming `transport`'s graph and how long it waited.
    pub fn into_error(self, transport: &dyn Transport, wait: Duration) -> LiveError {
        match self {
            Unseen::Body { flag, body } => LiveError::NoBody { flag, body, on: transport.name(), waited_s: wait.as_secs_f64() },
            Unseen::Stopped => TransportError(format!("{}: the {} readers stopped", transport.name(), transport.kind())).into(),
        }
    }
}

/// Wait until A's and B's bodies have each appeared in a sample; the samples
/// taken meanwhile (at most `keep`, the newest) are returned for the log.
pub fn wait_for_bodies(outlet: &Outlet, map: &TopicMap, wait: Duration, stop: &AtomicBool, keep: usize) -> Result<VecDeque<Arrival>, Unseen> {
    let bodies = [("--body-a", map.body_a.clone().unwrap_or_default()), ("--body-b", map.body_b.clone().unwrap_or_default())];
    let mut seen = [false, false];
    let mut taken = VecDeque::new();
    let deadline = Instant::now() + wait;
    while seen != [true, true] {
        let left = deadline.saturating_duration_since(Instant::now());
        if stop.load(Ordering::Relaxed) || left.is_zero() {
            let (flag, body) = &bodies[usize::from(seen[0])];
            return Err(Unseen::Body { flag, body: body.clone() });
        }
        let a = match outlet.recv_timeout(left.min(Duration::from_millis(50))) {
            Ok(a) => a,
            Err(RecvTimeoutError::Timeout) => continue,
            Err(RecvTimeoutError::Disconnected) => return Err(Unseen::Stopped),
        };
        if let Ok(m) = decode_body(a.stream, &a.payload) {
            for (i, (_, body)) in bodies.iter().enumerate() {
                seen[i] |= carries(&m, body);
            }
        }
        if taken.len() >= keep.max(1) {
            taken.pop_front();
        }
        taken.push_back(a);
    }
    Ok(taken)
}

/// The resolver of a live flight's bodies; see the module doc.
pub struct LiveBodies {
    resolver: BodyResolver,
    topics: [Arc<str>; 3],
    out: VecDeque<Entry>,
}

impl LiveBodies {
    /// The resolver for the bodies `map` names (`None` when it names none).
    pub fn new(map: &TopicMap) -> Option<LiveBodies> {
        let topics = LiveStream::BODIES.map(|s| Arc::<str>::from(s.body_topic().unwrap_or_default()));
        Some(LiveBodies { resolver: BodyResolver::new(map)?, topics, out: VecDeque::new() })
    }

    /// Take one decoded body message of `stream`; the poses it resolves are returned.
    pub fn push(&mut self, stream: LiveStream, log_time_ns: u64, message: &Message) -> impl Iterator<Item = Entry> + '_ {
        let i = LiveStream::BODIES.iter().position(|s| *s == stream).unwrap_or(0);
        self.resolver.push(&self.topics[i], log_time_ns, message, &mut self.out);
        self.out.drain(..)
    }

    /// The flight has ended: the poses still pending in the tree.
    pub fn finish(&mut self) -> impl Iterator<Item = Entry> + '_ {
        self.resolver.finish(&mut self.out);
        self.out.drain(..)
    }

    /// A and B with no common `/tf` frame, once.
    pub fn take_error(&mut self) -> Option<record::RecordError> {
        self.resolver.take_error()
    }
}

#[cfg(test)]
mod tests {
    use record::msg::{Header, Pose, TfMessage, TransformStamped};

    use super::*;
    use crate::inlet;

    fn tf_arrival(children: &[&str]) -> Arrival {
        let transforms = children.iter().map(|c| TransformStamped::from_pose(Header::new(1_000, "world"), *c, &Pose::default())).collect();
        let payload = record::cdr::encode(&TfMessage { transforms }).unwrap();
        Arrival { stream: LiveStream::Tf, payload, received_ns: 1, at: Instant::now() }
    }

    fn map() -> TopicMap {
        TopicMap::default().with_bodies(Some("cf1".into()), Some("cf2".into()))
    }

    #[test]
    fn the_wait_ends_when_both_bodies_are_in_a_sample_and_keeps_the_samples() {
        let (inlet, outlet) = inlet::queue(8);
        inlet.push(tf_arrival(&["cf3"]));
        inlet.push(tf_arrival(&["cf1"]));
        inlet.push(tf_arrival(&["cf2", "cf3"]));
        inlet.push(tf_arrival(&["cf1", "cf2"]));
        let kept = wait_for_bodies(&outlet, &map(), Duration::from_secs(60), &AtomicBool::new(false), 2).unwrap();
        assert_eq!(kept.len(), 2, "the newest samples up to the bound");
        assert_eq!(outlet.len(), 1, "the wait took no sample after both bodies were seen");
    }

    #[test]
    fn a_body_never_seen_is_named_with_the_topics_and_the_graph() {
        let (inlet, outlet) = inlet::queue(8);
        inlet.push(tf_arrival(&["cf1"]));
        let stop = AtomicBool::new(false);
        let unseen = wait_for_bodies(&outlet, &map(), Duration::ZERO, &stop, 8).unwrap_err();
        assert_eq!(unseen, Unseen::Body { flag: "--body-a", body: "cf1".into() });
        let e = LiveError::NoBody { flag: "--body-a", body: "cf1".into(), on: "ROS 2 domain 7".into(), waited_s: 0.5 }.to_string();
        assert!(e.starts_with("--body-a cf1: ") && e.contains("/tf") && e.contains("/poses") && e.contains("domain 7 after 0.5 s"), "{e}");
        assert!(!e.contains('\n'), "one line: {e}");
    }

    #[test]
    fn the_wait_ends_when_the_readers_stop() {
        let (inlet, outlet) = inlet::queue(8);
        inlet.push(tf_arrival(&["cf1"]));
        drop(inlet);
        assert_eq!(wait_for_bodies(&outlet, &map(), Duration::from_secs(60), &AtomicBool::new(false), 8).unwrap_err(), Unseen::Stopped);
    }

    #[test]
    fn a_sample_that_is_not_its_topics_type_is_an_error() {
        assert!(decode_body(LiveStream::NamedPoses, &[0, 1, 0, 0, 9]).is_err());
        assert!(decode_body(LiveStream::PoseA, &[0, 1, 0, 0]).is_err());
    }
}
