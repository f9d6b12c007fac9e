//! The hand-over from the DDS side to the recording: a bounded queue that
//! never blocks the side that receives from the network. When the queue is
//! full the newest sample is dropped and counted, so memory stays bounded
//! however fast a publisher floods, and the network side never waits on
//! the estimator, the scene or the disk.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TrySendError};

/// Samples the queue holds before it drops: 20 s of two 200 Hz streams.
pub const DEFAULT_CAPACITY: usize = 8192;

/// How many kinds of [`LiveStream`] there are (the length of per-stream counters).
pub const COUNT: usize = 7;

/// The live streams a recording subscribes to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LiveStream {
    /// A's mocap poses (`--pose-a`).
    PoseA,
    /// B's mocap poses (`--pose-b`).
    PoseB,
    /// `/tf` (`--body-a/--body-b`: child frames).
    Tf,
    /// `/tf_static`.
    TfStatic,
    /// `/poses`, Crazyswarm2's NamedPoseArray (`--body-a/--body-b`: names).
    NamedPoses,
    /// The lab planner's PoseStamped setpoints of A (`--setpoint-a`).
    SetpointA,
    /// The lab planner's PoseStamped setpoints of B (`--setpoint-b`).
    SetpointB,
}

impl LiveStream {
    pub const ALL: [LiveStream; 2] = [LiveStream::PoseA, LiveStream::PoseB];
    /// The streams that carry named bodies.
    pub const BODIES: [LiveStream; 3] = [LiveStream::Tf, LiveStream::TfStatic, LiveStream::NamedPoses];
    /// The planner's setpoints of A and B.
    pub const SETPOINTS: [LiveStream; 2] = [LiveStream::SetpointA, LiveStream::SetpointB];
    /// Every stream, in [`LiveStream::index`] order.
    pub const EVERY: [LiveStream; COUNT] =
        [LiveStream::PoseA, LiveStream::PoseB, LiveStream::Tf, LiveStream::TfStatic, LiveStream::NamedPoses, LiveStream::SetpointA, LiveStream::SetpointB];

    /// Index into per-stream counters.
    pub fn index(self) -> usize {
        match self {
            LiveStream::PoseA => 0,
            LiveStream::PoseB => 1,
            LiveStream::Tf => 2,
            LiveStream::TfStatic => 3,
            LiveStream::NamedPoses => 4,
            LiveStream::SetpointA => 5,
            LiveStream::SetpointB => 6,
        }
    }

    /// `A` or `B` for a pose stream, the topic for a body stream, for the summary.
    pub fn quad(self) -> &'static str {
        match self {
            LiveStream::PoseA => "A",
            LiveStream::PoseB => "B",
            LiveStream::SetpointA => "A setpoint",
            LiveStream::SetpointB => "B setpoint",
            s => s.body_topic().unwrap_or_default(),
        }
    }

    /// A body stream's ROS 2 topic (`/tf`, `/tf_static`, `/poses`).
    pub fn body_topic(self) -> Option<&'static str> {
        match self {
            LiveStream::Tf => Some("/tf"),
            LiveStream::TfStatic => Some("/tf_static"),
            LiveStream::NamedPoses => Some("/poses"),
            _ => None,
        }
    }

    /// The ROS 2 type of the stream's messages.
    pub fn ros_type(self) -> &'static str {
        match self {
            LiveStream::Tf | LiveStream::TfStatic => "tf2_msgs/msg/TFMessage",
            LiveStream::NamedPoses => "motion_capture_tracking_interfaces/msg/NamedPoseArray",
            _ => "geometry_msgs/msg/PoseStamped",
        }
    }
}

/// One sample as it came off the network: its stream, its CDR payload
/// (encapsulation header included), and when it arrived.
#[derive(Debug, Clone)]
pub struct Arrival {
    pub stream: LiveStream,
    pub payload: Vec<u8>,
    /// Wall clock at arrival, ns since the epoch: the MCAP log time.
    pub received_ns: u64,
    /// Monotonic clock at arrival (latency).
    pub at: Instant,
}

/// Counts per stream, shared by the network side and the recording.
#[derive(Debug, Default)]
pub struct StreamCounts {
    /// Samples taken from DDS.
    pub received: AtomicU64,
    /// Dropped because the queue was full.
    pub queue_dropped: AtomicU64,
    /// Lost before they reached catbench: gaps in the writer's sequence numbers.
    pub lost: AtomicU64,
}

/// Every counter of the network side.
#[derive(Debug, Default)]
pub struct InletCounts {
    pub streams: [StreamCounts; COUNT],
}

impl InletCounts {
    pub fn of(&self, s: LiveStream) -> &StreamCounts {
        &self.streams[s.index()]
    }

    /// A snapshot: (received, queue dropped, lost) of `s`.
    pub fn get(&self, s: LiveStream) -> (u64, u64, u64) {
        let c = self.of(s);
        (c.received.load(Ordering::Relaxed), c.queue_dropped.load(Ordering::Relaxed), c.lost.load(Ordering::Relaxed))
    }
}

/// The network side's end of the queue: `push` never blocks.
#[derive(Clone)]
pub struct Inlet {
    tx: Sender<Arrival>,
    counts: Arc<InletCounts>,
}

/// The recording's end of the queue.
pub struct Outlet {
    rx: Receiver<Arrival>,
    counts: Arc<InletCounts>,
}

/// A queue of `capacity` samples.
pub fn queue(capacity: usize) -> (Inlet, Outlet) {
    let (tx, rx) = crossbeam_channel::bounded(capacity.max(1));
    let counts = Arc::new(InletCounts::default());
    (Inlet { tx, counts: counts.clone() }, Outlet { rx, counts })
}

impl Inlet {
    /// Hand a sample over, or drop and count it if the queue is full.
    /// Returns whether it was queued.
    pub fn push(&self, arrival: Arrival) -> bool {
        let c = self.counts.of(arrival.stream);
        c.received.fetch_add(1, Ordering::Relaxed);
        match self.tx.try_send(arrival) {
            Ok(()) => true,
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                c.queue_dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Count `n` samples of `stream` lost before they reached us.
    pub fn lost(&self, stream: LiveStream, n: u64) {
        self.counts.of(stream).lost.fetch_add(n, Ordering::Relaxed);
    }

    pub fn counts(&self) -> &Arc<InletCounts> {
        &self.counts
    }
}

impl Outlet {
    /// The next sample, waiting at most `timeout`; `None` on time-out or
    /// when every inlet is gone.
    pub fn recv_timeout(&self, timeout: std::time::Duration) -> Result<Arrival, RecvTimeoutError> {
        self.rx.recv_timeout(timeout)
    }

    /// Whether a sample is waiting.
    pub fn is_empty(&self) -> bool {
        self.rx.is_empty()
    }

    /// How many samples are waiting.
    pub fn len(&self) -> usize {
        self.rx.len()
    }

    /// A waiting sample, without waiting.
    pub fn try_recv(&self) -> Option<Arrival> {
        self.rx.try_recv().ok()
    }

    pub fn counts(&self) -> &Arc<InletCounts> {
        &self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arrival(stream: LiveStream) -> Arrival {
        Arrival { stream, payload: vec![0, 1, 0, 0], received_ns: 1, at: Instant::now() }
    }

    #[test]
    fn a_full_queue_drops_the_newest_and_counts_it_without_blocking() {
        let (inlet, outlet) = queue(3);
        let queued: Vec<bool> = (0..5).map(|_| inlet.push(arrival(LiveStream::PoseA))).collect();
        assert_eq!(queued, [true, true, true, false, false]);
        assert!(!inlet.push(arrival(LiveStream::PoseB)));
        assert_eq!(outlet.counts().get(LiveStream::PoseA), (5, 2, 0));
        assert_eq!(outlet.counts().get(LiveStream::PoseB), (1, 1, 0));
        for _ in 0..3 {
            assert_eq!(outlet.recv_timeout(std::time::Duration::ZERO).unwrap().stream, LiveStream::PoseA);
        }
        assert!(outlet.is_empty());
    }
}
