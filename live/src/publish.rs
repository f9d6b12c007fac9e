//! `--publish`: each frame's lowest point, state and marker into the
//! graph through the transport's writers, stamped with the mocap stamp,
//! encoded by record's CDR encoder (the bytes the log holds). A message
//! the transport cannot send now is dropped and counted; the recording
//! goes on.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use record::msg::{self, Header, RosMessage};
use record::topics::{self, WORLD_FRAME};
use replay::mcap_sink::CURVE_POINTS;
use replay::{CONTINUE, Flow, Frame, RunSummary, Sink, SinkError};

use crate::latency::Latency;
use crate::transport::{Transport, TransportError, Writer};

/// Publishes each frame's estimate; see the module doc.
pub struct PublishSink {
    lowest_point: Box<dyn Writer>,
    state: Box<dyn Writer>,
    marker: Box<dyn Writer>,
    arrival: (Arc<AtomicU64>, Instant),
    latency: Latency,
    published: u64,
    dropped: u64,
    buf: Vec<u8>,
}

impl PublishSink {
    /// The writers of `/catenary/lowest_point`, `/catenary/state` and
    /// `/catenary/marker` on `transport`; latency counts from `arrival`
    /// (the shared ns counter, its epoch).
    pub fn new(transport: &dyn Transport, arrival: (Arc<AtomicU64>, Instant)) -> Result<PublishSink, TransportError> {
        let lowest_point = transport.estimate_writer(topics::LOWEST_POINT, msg::PointStamped::TYPE)?;
        let state = transport.estimate_writer(topics::CATENARY_STATE, msg::CatenaryState::TYPE)?;
        let marker = transport.estimate_writer(topics::CATENARY_MARKER, msg::Marker::TYPE)?;
        Ok(PublishSink { lowest_point, state, marker, arrival, latency: Latency::default(), published: 0, dropped: 0, buf: Vec::with_capacity(1024) })
    }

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

    /// Messages dropped (the transport could not send them).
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
        // What was written reaches the subscribers before the transport leaves.
        for w in [&self.lowest_point, &self.state, &self.marker] {
            w.flush(Duration::from_secs(2));
        }
        Ok(())
    }
}
