//! The readers' thread: it only takes samples and hands them to the
//! [`Inlet`] (never blocking), counting the gaps in each writer's sequence
//! numbers as samples lost on the way.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rustdds::no_key::DataReader;
use rustdds::{GUID, mio1};

use super::raw::{RawAdapter, RawCdr};
use crate::inlet::{Arrival, Inlet, LiveStream};

/// The readers of one subscription.
pub type Readers = Vec<(LiveStream, DataReader<RawCdr, RawAdapter>)>;

/// The reader thread; stops (and joins) when dropped.
pub struct Listener {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Listener {
    /// Start the thread that takes `readers`' samples into `inlet`.
    pub fn start(readers: Readers, inlet: Inlet) -> std::io::Result<Listener> {
        let stop = Arc::new(AtomicBool::new(false));
        let thread_stop = stop.clone();
        let thread = std::thread::Builder::new().name("catbench-dds".into()).spawn(move || take_samples(readers, &inlet, &thread_stop))?;
        Ok(Listener { stop, thread: Some(thread) })
    }
}

impl Drop for Listener {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The readers registered with an event poll (`None`: none could be made).
fn poll_of(readers: &mut Readers) -> Option<mio1::Poll> {
    let poll = match mio1::Poll::new() {
        Ok(p) => p,
        Err(e) => {
            tracing::warn!("DDS readers: no event poll ({e}): polling every millisecond");
            return None;
        }
    };
    for (i, (_, reader)) in readers.iter_mut().enumerate() {
        if let Err(e) = poll.registry().register(reader, mio1::Token(i), mio1::Interest::READABLE) {
            tracing::warn!("DDS readers: cannot register a reader with the poll ({e})");
        }
    }
    Some(poll)
}

/// The reader thread's loop: wait for data, take every sample, hand it on
/// (never blocking), and count the gaps in each writer's sequence numbers.
fn take_samples(mut readers: Readers, inlet: &Inlet, stop: &AtomicBool) {
    let mut poll = poll_of(&mut readers);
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
}
