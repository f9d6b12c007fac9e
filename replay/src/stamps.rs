//! Which clock a message is replayed on: its header stamp, or its log time
//! (the container's record time). Some drivers leave the header stamp at
//! zero, or constant; replayed on those stamps, every pose after the first
//! repeats the one before and is given up. `--stamps` chooses, per run:
//!
//! - `header`: the header stamps, always;
//! - `log`: the log times, for A's and B's poses and the setpoints (the
//!   logged controller outputs and the simulator's truth keep their header
//!   stamps, which a catbench log ties to A's);
//! - `auto` (the default): per stream, the header stamps unless the first
//!   [`PROBE_MESSAGES`] of the stream show header stamps that do not
//!   advance (zero, or the one before) while the log times do; then that
//!   stream's log times, with a warning that names the stream and what was
//!   seen.
//!
//! To decide, [`Restamper`] holds the events from a stream's first message
//! until it has seen enough of that stream (at most [`HOLD_MAX`] events, then
//! it decides on what it has), and hands them on in the order they came.

use std::collections::VecDeque;

use crate::event::Event;

/// Messages of a stream looked at to decide its stamps.
pub const PROBE_MESSAGES: u32 = 8;
/// Events held at most while a stream's stamps are undecided.
pub const HOLD_MAX: usize = 4096;

/// What `--stamps` asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StampChoice {
    /// Per stream: the header stamps unless they do not advance while the log times do.
    #[default]
    Auto,
    /// The header stamps.
    Header,
    /// The log times (poses and setpoints).
    Log,
}

/// The stamps a stream was replayed on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StampKind {
    Header,
    Log,
}

impl StampKind {
    /// `header` or `log`, as `--json` says it.
    pub fn name(self) -> &'static str {
        match self {
            StampKind::Header => "header",
            StampKind::Log => "log",
        }
    }
}

/// What [`Restamper::admit`] says of a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Send it on its header stamp.
    Header,
    /// Send it on its log time.
    Log,
    /// Hold it: its stream is undecided, or events are held before it.
    Hold,
}

/// The streams whose stamps are chosen, with their `--json` keys.
pub const STAMPED: [&str; 3] = ["pose_a", "pose_b", "setpoint"];

/// The stamps one stream was replayed on, and what its first messages showed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StreamStamps {
    /// `pose_a`, `pose_b` or `setpoint`.
    pub stream: &'static str,
    /// The topic (or body) it was read from.
    pub topic: String,
    pub used: StampKind,
    /// Its first messages looked at (at most [`PROBE_MESSAGES`]).
    pub probed: u32,
    /// Of them, header stamps that are zero or repeat the one before.
    pub stuck: u32,
    /// Steps between them where the log time advanced (of `probed - 1`).
    pub log_advances: u32,
}

impl StreamStamps {
    /// Whether its header stamps do not advance while its log times do:
    /// `auto`'s rule for using the log times.
    pub fn header_stuck(&self) -> bool {
        self.probed >= 2 && 2 * self.stuck > self.probed && 2 * self.log_advances > self.probed - 1
    }

    /// What was seen, in words.
    pub fn seen(&self) -> String {
        format!("{} of the first {} header stamps are zero or repeat the one before while log times advance", self.stuck, self.probed)
    }
}

/// The first messages of a stream: header stamp and log time.
#[derive(Debug, Clone, Copy, Default)]
struct Probe {
    probed: u32,
    stuck: u32,
    log_advances: u32,
    last: Option<(i64, i64)>,
}

impl Probe {
    fn see(&mut self, header: i64, log: i64) {
        if self.probed >= PROBE_MESSAGES {
            return;
        }
        self.probed += 1;
        self.stuck += u32::from(header == 0 || self.last.is_some_and(|(h, _)| h == header));
        self.log_advances += u32::from(self.last.is_some_and(|(_, l)| log > l));
        self.last = Some((header, log));
    }
}

/// One stamped stream.
#[derive(Debug, Clone, Default)]
struct Slot {
    topic: String,
    probe: Probe,
    /// `None`: undecided (`auto`, before enough of the stream was seen).
    used: Option<StampKind>,
}

impl Slot {
    fn report(&self, stream: &'static str) -> StreamStamps {
        let p = self.probe;
        StreamStamps {
            stream,
            topic: self.topic.clone(),
            used: self.used.unwrap_or(StampKind::Header),
            probed: p.probed,
            stuck: p.stuck,
            log_advances: p.log_advances,
        }
    }
}

/// The slot of a stamped event.
fn slot_of(e: &Event) -> Option<usize> {
    match e {
        Event::PoseA { .. } => Some(0),
        Event::PoseB { .. } => Some(1),
        Event::Setpoint { .. } => Some(2),
        _ => None,
    }
}

/// Puts each event on the stamps chosen for its stream; see the module doc.
#[derive(Debug)]
pub struct Restamper {
    /// Names the log in warnings.
    label: String,
    choice: StampChoice,
    slots: [Slot; 3],
    /// Events waiting for their stream's decision, with their log times.
    held: VecDeque<(Event, i64)>,
    /// Per slot, what [`Restamper::admit`] says at once: `None` while the
    /// stream is probed or undecided, or events are held.
    fast: [Option<Verdict>; 3],
}

impl Restamper {
    /// For `choice`, with the topics of A's and B's poses and the setpoints.
    pub fn new(label: String, choice: StampChoice, topics: [String; 3]) -> Restamper {
        let used = match choice {
            StampChoice::Auto => None,
            StampChoice::Header => Some(StampKind::Header),
            StampChoice::Log => Some(StampKind::Log),
        };
        let slots = topics.map(|topic| Slot { topic, used, ..Slot::default() });
        Restamper { label, choice, slots, held: VecDeque::new(), fast: [None; 3] }
    }

    /// What to do with a message of stamped stream `slot` (0: A's poses, 1:
    /// B's, 2: the setpoints, as [`STAMPED`]) with this header stamp and
    /// log time: send it on one of them, or [`Restamper::hold`] it (with its
    /// header stamp). Every pose of a flight passes here.
    #[inline]
    pub fn admit(&mut self, slot: usize, header_ns: i64, log_ns: i64) -> Verdict {
        match self.fast[slot] {
            Some(v) => v,
            None => self.admit_slow(slot, header_ns, log_ns),
        }
    }

    /// [`Restamper::admit`] while the stream is probed or undecided, or
    /// events are held.
    fn admit_slow(&mut self, slot: usize, header_ns: i64, log_ns: i64) -> Verdict {
        let s = &mut self.slots[slot];
        if s.probe.probed < PROBE_MESSAGES {
            s.probe.see(header_ns, log_ns);
            if s.used.is_none() && s.probe.probed >= PROBE_MESSAGES {
                self.decide(slot);
            }
        }
        self.refresh(slot);
        match self.slots[slot].used {
            _ if self.holding() => Verdict::Hold,
            Some(StampKind::Log) => Verdict::Log,
            Some(StampKind::Header) => Verdict::Header,
            None => Verdict::Hold,
        }
    }

    /// Set the slot's verdict at once, when it has one.
    fn refresh(&mut self, slot: usize) {
        let s = &self.slots[slot];
        let settled = !self.holding() && s.probe.probed >= PROBE_MESSAGES;
        self.fast[slot] = match s.used {
            Some(StampKind::Log) if settled => Some(Verdict::Log),
            Some(StampKind::Header) if settled => Some(Verdict::Header),
            _ => None,
        };
    }

    /// What to do with a message of a stream whose stamps are not chosen
    /// (it keeps its header stamp): hold it behind the held ones, if any.
    #[inline]
    pub fn unstamped(&self) -> Verdict {
        if self.holding() { Verdict::Hold } else { Verdict::Header }
    }

    /// Whether events are held.
    #[inline]
    pub fn holding(&self) -> bool {
        !self.held.is_empty()
    }

    /// Hold an event (on its header stamp) [`Restamper::admit`] said to hold.
    pub fn hold(&mut self, event: Event, log_ns: i64) {
        self.held.push_back((event, log_ns));
        self.fast = [None; 3];
    }

    /// The event (on its header stamp), restamped if it can go at once, else
    /// held: [`Restamper::admit`] and [`Restamper::hold`] for an event.
    pub fn pass(&mut self, mut event: Event, log_ns: i64) -> Option<Event> {
        let verdict = match slot_of(&event) {
            Some(i) => self.admit(i, *stamp_mut(&mut event), log_ns),
            None => self.unstamped(),
        };
        match verdict {
            Verdict::Header => Some(event),
            Verdict::Log => {
                *stamp_mut(&mut event) = log_ns;
                Some(event)
            }
            Verdict::Hold => {
                self.hold(event, log_ns);
                None
            }
        }
    }

    /// The next held event that can go, restamped.
    #[inline]
    pub fn pop(&mut self) -> Option<Event> {
        if !self.holding() {
            return None;
        }
        self.pop_held()
    }

    fn pop_held(&mut self) -> Option<Event> {
        let slot = slot_of(&self.held.front()?.0);
        if let Some(i) = slot.filter(|i| self.slots[*i].used.is_none()) {
            if self.held.len() <= HOLD_MAX {
                return None;
            }
            self.decide(i);
        }
        let (event, log_ns) = self.held.pop_front()?;
        if !self.holding() {
            (0..self.slots.len()).for_each(|i| self.refresh(i));
        }
        Some(self.restamp(event, log_ns))
    }

    /// The source has ended: decide every stream on what was seen.
    pub fn end(&mut self) {
        for i in 0..self.slots.len() {
            if self.slots[i].used.is_none() {
                self.decide(i);
            }
            self.refresh(i);
        }
    }

    /// The stamps of every stream that had a message.
    pub fn report(&self) -> Vec<StreamStamps> {
        self.slots.iter().zip(STAMPED).filter(|(s, _)| s.probe.probed > 0).map(|(s, name)| s.report(name)).collect()
    }

    fn decide(&mut self, i: usize) {
        let report = self.slots[i].report(STAMPED[i]);
        let log = self.choice == StampChoice::Auto && report.header_stuck();
        if log {
            tracing::warn!("{}: {}: {}; using log times (--stamps log)", self.label, report.topic, report.seen());
        }
        self.slots[i].used = Some(if log { StampKind::Log } else { StampKind::Header });
    }

    /// A held event, on its stream's stamps (decided by now).
    fn restamp(&self, mut event: Event, log_ns: i64) -> Event {
        if let Some(i) = slot_of(&event)
            && self.slots[i].used == Some(StampKind::Log)
        {
            *stamp_mut(&mut event) = log_ns;
        }
        event
    }
}

/// An event's stamp.
fn stamp_mut(e: &mut Event) -> &mut i64 {
    match e {
        Event::PoseA { stamp_ns, .. }
        | Event::PoseB { stamp_ns, .. }
        | Event::Setpoint { stamp_ns, .. }
        | Event::ControlA { stamp_ns, .. }
        | Event::ControlB { stamp_ns, .. }
        | Event::TruthLowestPoint { stamp_ns, .. }
        | Event::TruthPositionA { stamp_ns, .. }
        | Event::TruthPositionB { stamp_ns, .. } => stamp_ns,
    }
}

#[cfg(test)]
#[path = "stamps_tests.rs"]
mod tests;
