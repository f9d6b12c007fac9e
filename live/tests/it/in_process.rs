//! An in-process transport: the lab is the test. Its messages go straight
//! into the live flight's [`Inlet`] (no socket, no thread of its own), and
//! what the flight writes is kept per topic for the test to read. It is the
//! whole of what a new transport needs: this one module, implementing
//! [`live::Transport`] and [`live::Writer`].
//!
//! Two ways to feed it:
//! - [`Lab::script`]: messages handed over the moment the flight subscribes,
//!   before it takes any, then the lab hangs up (the flight ends when it has
//!   taken them: `Ended::Disconnected`). Deterministic to the sample: what
//!   a full queue drops is known in advance. `live::record` runs on the
//!   test's own thread.
//! - [`Lab::send`] from the test's thread while `live::record` runs on
//!   another one, [`Lab::wait_subscribed`] first and [`Lab::hang_up`] (or
//!   the stop flag) at the end.
//!
//! Every wait is on an event (a condition variable), with a deadline that
//! fails the test rather than hang it.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use live::inlet::{Arrival, Inlet, LiveStream};
use live::{Subscription, Transport, TransportError, Writer};
use record::msg::RosMessage;

/// The most any one event may take before the test fails.
const DEADLINE: Duration = Duration::from_secs(60);

/// What the lab holds.
#[derive(Default)]
struct State {
    /// The flight's streams and their topics, once it has subscribed.
    streams: Vec<(LiveStream, String)>,
    /// The flight's end of the queue (`None`: not subscribed, or hung up).
    inlet: Option<Inlet>,
    /// Topics with a publisher of PoseStamped.
    publishers: BTreeSet<String>,
    /// Topics with a subscriber (`play`).
    subscribers: BTreeSet<String>,
    /// Handed over at the subscription, then the lab hangs up.
    script: Option<Vec<(String, Vec<u8>)>>,
    /// What the flight wrote, per topic.
    written: BTreeMap<String, Vec<Vec<u8>>>,
    /// Topics whose writes fail (a transport that cannot send now).
    refused: BTreeSet<String>,
}

/// The lab's side: the test's handle.
#[derive(Default)]
pub struct Lab {
    state: Mutex<State>,
    changed: Condvar,
}

/// The flight's side: the transport handed to `live::record` and `live::play::play`.
pub struct InProcess {
    lab: Arc<Lab>,
}

/// A transport and the lab behind it.
pub fn in_process() -> (InProcess, Arc<Lab>) {
    let lab = Arc::new(Lab::default());
    (InProcess { lab: lab.clone() }, lab)
}

impl Lab {
    fn state(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap()
    }

    /// Until `done` holds of the state, or the deadline fails the test.
    fn wait_until(&self, what: &str, done: impl Fn(&State) -> bool) -> MutexGuard<'_, State> {
        let deadline = Instant::now() + DEADLINE;
        let mut state = self.state();
        while !done(&state) {
            let left = deadline.saturating_duration_since(Instant::now());
            assert!(!left.is_zero(), "in-process lab: no {what} after {DEADLINE:?}");
            state = self.changed.wait_timeout(state, left).unwrap().0;
        }
        state
    }

    /// A publisher of PoseStamped appears on each of `topics`.
    pub fn advertise(&self, topics: &[&str]) {
        self.state().publishers.extend(topics.iter().map(|t| t.to_string()));
        self.changed.notify_all();
    }

    /// A subscriber appears on each of `topics`.
    pub fn listen(&self, topics: &[&str]) {
        self.state().subscribers.extend(topics.iter().map(|t| t.to_string()));
        self.changed.notify_all();
    }

    /// Hand `messages` (topic, CDR) over when the flight subscribes, then hang up.
    pub fn script(&self, messages: Vec<(String, Vec<u8>)>) {
        self.state().script = Some(messages);
    }

    /// Every write on `topic` fails from now on.
    pub fn refuse(&self, topic: &str) {
        self.state().refused.insert(topic.to_string());
    }

    /// Until the flight has subscribed: its streams and their topics.
    pub fn wait_subscribed(&self) -> Vec<(LiveStream, String)> {
        self.wait_until("subscription", |s| s.inlet.is_some()).streams.clone()
    }

    /// One message on `topic`, into the flight's queue; whether it was queued (not dropped as the queue was full).
    pub fn send(&self, topic: &str, cdr: Vec<u8>) -> bool {
        let state = self.state();
        let inlet = state.inlet.as_ref().expect("the flight has subscribed");
        push(inlet, &state.streams, topic, cdr)
    }

    /// `n` messages of `topic` lost on the way (a gap in the writer's sequence numbers).
    pub fn lose(&self, topic: &str, n: u64) {
        let state = self.state();
        let stream = stream_of(&state.streams, topic);
        state.inlet.as_ref().expect("the flight has subscribed").lost(stream, n);
    }

    /// The lab stops: the flight takes what is queued, then ends.
    pub fn hang_up(&self) {
        self.state().inlet = None;
    }

    /// What the flight wrote on `topic`, in order.
    pub fn written(&self, topic: &str) -> Vec<Vec<u8>> {
        self.state().written.get(topic).cloned().unwrap_or_default()
    }

    /// Until the flight has written `n` messages on `topic`.
    pub fn wait_written(&self, topic: &str, n: usize) {
        drop(self.wait_until(&format!("{n} messages on {topic}"), |s| s.written.get(topic).map_or(0, Vec::len) >= n));
    }
}

fn stream_of(streams: &[(LiveStream, String)], topic: &str) -> LiveStream {
    streams.iter().find(|(_, t)| t == topic).unwrap_or_else(|| panic!("{topic}: not subscribed ({streams:?})")).0
}

/// `cdr` on `topic` as it arrives now.
fn push(inlet: &Inlet, streams: &[(LiveStream, String)], topic: &str, cdr: Vec<u8>) -> bool {
    inlet.push(Arrival { stream: stream_of(streams, topic), payload: cdr, received_ns: record::now_ns(), at: Instant::now() })
}

/// Unsubscribing: the lab's end of the queue goes (as a transport's readers stop).
struct Unsubscribe(Arc<Lab>);

impl Drop for Unsubscribe {
    fn drop(&mut self) {
        self.0.hang_up();
    }
}

impl Transport for InProcess {
    fn name(&self) -> String {
        "the in-process lab".into()
    }

    fn kind(&self) -> &'static str {
        "in-process"
    }

    fn subscribe(&self, streams: &[(LiveStream, &str)], inlet: Inlet) -> Result<Subscription, TransportError> {
        let mut state = self.lab.state();
        state.streams = streams.iter().map(|&(s, t)| (s, t.to_string())).collect();
        match state.script.take() {
            Some(script) => script.into_iter().for_each(|(topic, cdr)| {
                push(&inlet, &state.streams, &topic, cdr);
            }),
            None => state.inlet = Some(inlet),
        }
        self.lab.changed.notify_all();
        Ok(Subscription::new(Unsubscribe(self.lab.clone())))
    }

    fn wait_for_publishers(&self, topics: &[String], wait: Duration, stop: &AtomicBool) -> Result<(), TransportError> {
        let deadline = Instant::now() + wait;
        let mut state = self.lab.state();
        loop {
            let Some(missing) = topics.iter().find(|t| !state.publishers.contains(*t)) else { return Ok(()) };
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() || stop.load(Ordering::Relaxed) {
                return Err(TransportError(format!("{missing}: no publisher in {} after {} s", self.name(), wait.as_secs_f64())));
            }
            state = self.lab.changed.wait_timeout(state, left).unwrap().0;
        }
    }

    fn estimate_writer(&self, topic: &str, _ros_type: &str) -> Result<Box<dyn Writer>, TransportError> {
        Ok(Box::new(LabWriter { lab: self.lab.clone(), topic: topic.to_string() }))
    }

    fn pose_writer(&self, topic: &str) -> Result<Box<dyn Writer>, TransportError> {
        self.estimate_writer(topic, record::msg::PoseStamped::TYPE)
    }

    fn wait_for_subscribers(&self, topics: &[&str], _wait: Duration, _stop: &AtomicBool) -> bool {
        let state = self.lab.state();
        topics.iter().all(|t| state.subscribers.contains(*t))
    }
}

/// A writer into the lab's record of `topic`.
struct LabWriter {
    lab: Arc<Lab>,
    topic: String,
}

impl Writer for LabWriter {
    fn write(&self, cdr: &[u8]) -> Result<(), TransportError> {
        let mut state = self.lab.state();
        if state.refused.contains(&self.topic) {
            return Err(TransportError(format!("{}: refused", self.topic)));
        }
        state.written.entry(self.topic.clone()).or_default().push(cdr.to_vec());
        self.lab.changed.notify_all();
        Ok(())
    }

    fn flush(&self, _max_wait: Duration) {}
}
