//! What a live flight needs of the network, and nothing of how it is
//! carried: a [`Transport`] subscribes the pose, body and setpoint streams
//! into an [`Inlet`], waits for their publishers, and makes the writers of
//! the estimate (`--publish`) and of `play`'s poses. Every sample and every
//! written message is a ROS 2 message as CDR (the 4-byte encapsulation
//! header included), named by its ROS 2 topic (`/cf1/pose`) and type
//! ([`LiveStream::ros_type`]): the bytes the log holds.
//!
//! [`crate::dds::Dds`] is ROS 2's DDS (RustDDS); the tests fly through an
//! in-process one (`live/tests/it/in_process.rs`), with no sockets. A new
//! transport is one module implementing this trait, its options its own.

use std::any::Any;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use crate::inlet::{Inlet, LiveStream};

/// A transport's failure, in one line that names where (its
/// [`Transport::name`]) and what (a topic, a type), as the user reads it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct TransportError(pub String);

/// The network side of a live flight; see the module doc.
pub trait Transport {
    /// Where the flight's graph is, for the reports and the errors: `ROS 2 domain 7`.
    fn name(&self) -> String;

    /// What carries it, for the errors that name its parts: `DDS`.
    fn kind(&self) -> &'static str;

    /// Subscribe to each (stream, ROS 2 topic) of `streams`, of the
    /// stream's type. Every sample goes to `inlet` as it comes, never
    /// waiting ([`Inlet::push`]; [`Inlet::lost`] for those known lost on
    /// the way), until the returned [`Subscription`] is dropped.
    fn subscribe(&self, streams: &[(LiveStream, &str)], inlet: Inlet) -> Result<Subscription, TransportError>;

    /// Until each of `topics` has a publisher of `geometry_msgs/msg/PoseStamped`,
    /// `wait` is up or `stop` is set; then the error names the first topic
    /// without one (or the type it is published as instead).
    fn wait_for_publishers(&self, topics: &[String], wait: Duration, stop: &AtomicBool) -> Result<(), TransportError>;

    /// A writer of the live estimate on `topic`, of the ROS 2 type
    /// `ros_type`. It never waits: a message it cannot send now is an
    /// error, which the caller counts and goes on.
    fn estimate_writer(&self, topic: &str, ros_type: &str) -> Result<Box<dyn Writer>, TransportError>;

    /// A writer of `geometry_msgs/msg/PoseStamped` on `topic` (`play`): it
    /// may wait a little when the subscribers fall behind, and what it
    /// wrote reaches a subscriber that comes a moment late.
    fn pose_writer(&self, topic: &str) -> Result<Box<dyn Writer>, TransportError>;

    /// Until each of `topics` has a subscriber, `wait` is up or `stop` is
    /// set; whether every one has.
    fn wait_for_subscribers(&self, topics: &[&str], wait: Duration, stop: &AtomicBool) -> bool;
}

/// One topic's writer of pre-encoded CDR.
pub trait Writer {
    /// Send `cdr` (encapsulation header included).
    fn write(&self, cdr: &[u8]) -> Result<(), TransportError>;

    /// Until what was written has reached every subscriber, at most `max_wait`.
    fn flush(&self, max_wait: Duration);
}

/// What keeps a subscription's samples coming (a reader thread, a socket):
/// dropping it stops them.
pub struct Subscription {
    _guard: Box<dyn Any>,
}

impl Subscription {
    /// A subscription that lasts as long as `guard`.
    pub fn new(guard: impl Any) -> Subscription {
        Subscription { _guard: Box::new(guard) }
    }
}
