//! What a source hands the replay: typed log messages in log order, each with
//! its stamp: its header stamp, or its log time where `--stamps` says so
//! ([`crate::stamps`]). A source is a flight log, a foreign ROS 2 bag (through
//! topic mapping) or a synthetic stream in tests.

use catenary::{CatenarySetpoint, ControlOutput, Vec3};

use crate::stamps::StreamStamps;
use crate::{Pose, SourceError};

/// One message of a flight, with its header stamp (nanoseconds). The
/// setpoint and controller outputs (over 100 bytes each, and rare in lab
/// bags) are boxed, so that an event is a pose's size: every pose of a
/// flight is moved as an event from the source to the associator.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// Mocap pose of quadrotor A (the sample clock).
    PoseA { stamp_ns: i64, pose: Pose },
    /// Mocap pose of quadrotor B.
    PoseB { stamp_ns: i64, pose: Pose },
    /// The logged catenary setpoint (`/catenary/setpoint`).
    Setpoint { stamp_ns: i64, setpoint: Box<CatenarySetpoint> },
    /// Logged controller outputs of A (`/cf_a/control`).
    ControlA { stamp_ns: i64, control: Box<ControlOutput> },
    /// Logged controller outputs of B (`/cf_b/control`).
    ControlB { stamp_ns: i64, control: Box<ControlOutput> },
    /// Simulator ground truth: the true lowest point of the cable, metres.
    TruthLowestPoint { stamp_ns: i64, point: Vec3 },
    /// Simulator ground truth: the true position of A, metres.
    TruthPositionA { stamp_ns: i64, position: Vec3 },
    /// Simulator ground truth: the true position of B, metres.
    TruthPositionB { stamp_ns: i64, position: Vec3 },
}

/// The most an [`Event`] may take, bytes: a pose and its stamp, tagged.
pub const EVENT_MAX_BYTES: usize = 72;
const _: () = assert!(size_of::<Event>() <= EVENT_MAX_BYTES, "Event grew past EVENT_MAX_BYTES: box the new variant's payload");

/// A stream of events in log order. Time order within each topic is expected
/// but not trusted: the replay counts and drops what breaks it.
pub trait Source {
    /// The next event, `None` at the end, or an error that ends the stream.
    fn next_event(&mut self) -> Option<Result<Event, SourceError>>;

    /// Work done and total work (bytes, say) for a progress bar.
    fn progress(&self) -> (u64, Option<u64>) {
        (0, None)
    }

    /// Whether nothing more is ready right now: a live source waiting on the
    /// network. The replay then hands out what it has associated at once,
    /// instead of filling a batch first. A file is never idle.
    fn idle(&self) -> bool {
        false
    }

    /// Which stamps each stream was replayed on (a log's; asked at the end).
    fn stamps(&self) -> Vec<StreamStamps> {
        Vec::new()
    }

    /// How the container delivered time order, and what still came out of
    /// order (a log's; asked at the end).
    fn time_order(&self) -> Option<record::order::TimeOrder> {
        None
    }
}

/// A source over any iterator of events (tests, synthetic flights).
pub struct IterSource<I> {
    iter: I,
    done: u64,
    total: Option<u64>,
}

impl<I> IterSource<I> {
    /// `total` is the number of events, if known, for the progress bar.
    pub fn new(iter: I, total: Option<u64>) -> Self {
        IterSource { iter, done: 0, total }
    }
}

impl<I: Iterator<Item = Event>> Source for IterSource<I> {
    fn next_event(&mut self) -> Option<Result<Event, SourceError>> {
        let e = self.iter.next()?;
        self.done += 1;
        Some(Ok(e))
    }

    fn progress(&self) -> (u64, Option<u64>) {
        (self.done, self.total)
    }
}
