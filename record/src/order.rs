//! Time order. Every container hands its messages on in log-time order,
//! whatever order its writer left them in (see `docs/FORMAT.md`, "Time
//! order"):
//!
//! - [`TimeOrder`]: what a file's index says of its order, and how the
//!   reader delivers it (`info --json`'s `time_ordered` and `chunk_overlap`);
//! - [`Merge`]: the merge of a chunked container's chunks by the time ranges
//!   its index gives them (MCAP's chunk indexes, ROS 1's chunk infos), as
//!   rosbag and the mcap readers do. Only the chunks that overlap the read
//!   position are held, decompressed; a chunk is loaded once the merge
//!   reaches its start time. When the index shows no overlap the containers
//!   do not use it: they read in file order, as fast as before;
//! - [`Window`]: a bounded re-ordering window, for a file with no index to
//!   tell (an unfinished recording, a bag whose index was cut off). What
//!   still comes out of order is counted, never hidden.
//!
//! Within a loaded chunk the messages are sorted by log time (stably: equal
//! times keep their file order); across chunks, equal times go in the
//! order of the chunks' offsets in the file.

use std::collections::VecDeque;
use std::ops::Range;
use std::sync::Arc;

use crate::container::{ChannelInfo, RawMessage};

/// How a container's messages are delivered in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OrderMethod {
    /// In file order: the index shows it is time order (the fast path).
    #[default]
    FileOrder,
    /// Chunks merged by their index's time ranges.
    IndexMerge,
    /// Rows read in timestamp order by the database (sqlite3).
    Query,
    /// No index: a bounded re-ordering window ([`Window`]).
    Window,
    /// Text files (TUM, EuRoC, Motive): checked in order row by row.
    Checked,
}

impl OrderMethod {
    /// The name `info --json` prints.
    pub fn name(self) -> &'static str {
        match self {
            OrderMethod::FileOrder => "file-order",
            OrderMethod::IndexMerge => "index-merge",
            OrderMethod::Query => "timestamp-query",
            OrderMethod::Window => "window",
            OrderMethod::Checked => "checked",
        }
    }
}

/// What a file's index says of its time order, and how it is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TimeOrder {
    /// Whether the file as written is in log-time order: `Some(true)` when
    /// no chunk (or row) starts before an earlier one ends, `Some(false)`
    /// when one does, `None` when nothing tells before reading (no index).
    pub time_ordered: Option<bool>,
    /// Chunks (or, for sqlite3, rows) the index lists.
    pub chunks: u64,
    /// Chunks that start before an earlier chunk (in the file) ends.
    pub overlapping_chunks: u64,
    /// The most chunks whose time ranges share one instant (1: none overlap).
    pub max_overlap: u64,
    /// How the reader delivers time order.
    pub method: OrderMethod,
    /// Messages delivered with a log time earlier than one delivered before
    /// them (a damaged index, a window overrun, disorder inside a chunk of
    /// a file read in file order); counted for every container by the
    /// container reader, complete once the reading has ended.
    pub late_messages: u64,
    /// The most chunks a merge held decompressed at once.
    pub peak_chunks_held: u64,
}

impl TimeOrder {
    /// The order of a file whose index lists these chunks' time ranges
    /// `(start_ns, end_ns)`, in file order; the method is set from it
    /// ([`OrderMethod::FileOrder`] or [`OrderMethod::IndexMerge`]).
    pub fn of_spans(spans: impl IntoIterator<Item = (u64, u64)>) -> TimeOrder {
        let spans: Vec<(u64, u64)> = spans.into_iter().collect();
        let mut end_so_far: Option<u64> = None;
        let mut overlapping = 0;
        for &(start, end) in &spans {
            if end_so_far.is_some_and(|e| start < e) {
                overlapping += 1;
            }
            end_so_far = Some(end_so_far.map_or(end, |e| e.max(end)));
        }
        let ordered = overlapping == 0;
        TimeOrder {
            time_ordered: Some(ordered),
            chunks: spans.len() as u64,
            overlapping_chunks: overlapping,
            max_overlap: max_overlap(&spans),
            method: if ordered { OrderMethod::FileOrder } else { OrderMethod::IndexMerge },
            late_messages: 0,
            peak_chunks_held: 0,
        }
    }

    /// The order of several files read one after the other (a split
    /// rosbag2 bag): ordered when every file is and each starts no earlier
    /// than the one before ends is not checked here (files are read in
    /// their listed order); counts add up, the method is the first file's
    /// unless another needs more.
    pub fn combine(self, other: TimeOrder) -> TimeOrder {
        let rank = |m: OrderMethod| match m {
            OrderMethod::FileOrder | OrderMethod::Checked => 0,
            OrderMethod::Query => 1,
            OrderMethod::IndexMerge => 2,
            OrderMethod::Window => 3,
        };
        TimeOrder {
            time_ordered: match (self.time_ordered, other.time_ordered) {
                (Some(false), _) | (_, Some(false)) => Some(false),
                (Some(true), Some(true)) => Some(true),
                _ => None,
            },
            chunks: self.chunks + other.chunks,
            overlapping_chunks: self.overlapping_chunks + other.overlapping_chunks,
            max_overlap: self.max_overlap.max(other.max_overlap),
            method: if rank(other.method) > rank(self.method) { other.method } else { self.method },
            late_messages: self.late_messages + other.late_messages,
            peak_chunks_held: self.peak_chunks_held.max(other.peak_chunks_held),
        }
    }

    /// One line for `info` and the replay's summary.
    pub fn summary(&self) -> String {
        let order = match self.time_ordered {
            Some(true) => "in time order".to_string(),
            // sqlite3's "chunks" are rows (see `Db3Reader::time_order`).
            Some(false) if self.method == OrderMethod::Query => format!(
                "not in time order ({} of {} rows logged before a row ahead of them in the file, up to {} streams interleaved)",
                self.overlapping_chunks, self.chunks, self.max_overlap
            ),
            Some(false) => {
                format!("not in time order ({} of {} chunks overlap an earlier one, up to {} at once)", self.overlapping_chunks, self.chunks, self.max_overlap)
            }
            None => "time order unknown (no index)".to_string(),
        };
        let late = if self.late_messages > 0 { format!(", {} messages still out of order", self.late_messages) } else { String::new() };
        format!("{order}; read by {}{late}", self.method.name())
    }
}

/// The most spans that share one instant (a sweep over starts and ends; a
/// span holds `[start, end]`, so touching spans share their instant).
fn max_overlap(spans: &[(u64, u64)]) -> u64 {
    let mut events: Vec<(u64, i8)> = spans.iter().flat_map(|&(s, e)| [(s, -1i8), (e.max(s), 1i8)]).collect();
    // Starts before ends at the same instant.
    events.sort_unstable();
    let (mut now, mut most) = (0i64, 0i64);
    for (_, kind) in events {
        now -= i64::from(kind);
        most = most.max(now);
    }
    most as u64
}

/// One chunk as the index lists it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Span {
    /// Log times of its first and last message, ns.
    pub start_ns: u64,
    pub end_ns: u64,
    /// Where its record starts in the file, and its length, bytes.
    pub offset: u64,
    pub len: u64,
}

/// A message inside a loaded chunk: its times, channel (the container's
/// id) and where its payload lies in the chunk's records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Slot {
    pub log_time: u64,
    pub publish_time: u64,
    pub sequence: u32,
    pub channel: u32,
    pub start: usize,
    pub end: usize,
}

/// A chunk held by the merge: its records (decompressed into `buf`, or a
/// range of the file map for an uncompressed chunk read in place) and its
/// messages, sorted by log time.
#[derive(Debug, Default)]
pub(crate) struct Loaded {
    pub buf: Vec<u8>,
    pub in_map: Option<Range<usize>>,
    pub slots: Vec<Slot>,
    pos: usize,
    offset: u64,
}

impl Loaded {
    /// The chunk's records: in the file `map`, or decompressed.
    pub fn records<'a>(&'a self, map: &'a [u8]) -> &'a [u8] {
        match &self.in_map {
            Some(r) => &map[r.clone()],
            None => &self.buf,
        }
    }

    fn head(&self) -> Option<(u64, u64)> {
        self.slots.get(self.pos).map(|s| (s.log_time, self.offset))
    }
}

/// Merges a file's chunks by their index's time ranges; see the module doc.
#[derive(Debug, Default)]
pub(crate) struct Merge {
    /// The chunks by start time (then offset).
    plan: Vec<Span>,
    next: usize,
    active: Vec<Loaded>,
    spare: Vec<Loaded>,
    /// The chunk the last message came from, and the (log time, offset)
    /// its next message must come before to be the next one too.
    cur: Option<usize>,
    limit: (u64, u64),
    /// The most chunks held at once.
    pub peak: usize,
}

impl Merge {
    /// A merge of these chunks (any order).
    pub fn new(mut spans: Vec<Span>) -> Merge {
        spans.sort_by_key(|s| (s.start_ns, s.offset));
        Merge { plan: spans, ..Merge::default() }
    }

    /// The next message in log time: the index of the chunk that holds it
    /// (for [`Merge::loaded`]) and its slot. `load` fills a chunk's records
    /// and slots (cleared before; any slot order) and says whether it could
    /// be read (an unreadable chunk is the caller's damage to count). `None`
    /// once every chunk is read.
    ///
    /// Most messages come from the chunk the last one came from: while its
    /// next message is before every other chunk's head and the next chunk's
    /// start (`limit`), it is taken with no search.
    #[inline]
    pub fn next(&mut self, load: impl FnMut(&Span, &mut Loaded) -> bool) -> Option<(usize, Slot)> {
        if let Some(i) = self.cur {
            let chunk = &mut self.active[i];
            if let Some(&slot) = chunk.slots.get(chunk.pos)
                && (slot.log_time, chunk.offset) < self.limit
            {
                chunk.pos += 1;
                return Some((i, slot));
            }
        }
        self.search(load)
    }

    /// [`Merge::next`] by a search over the held chunks, loading those due.
    fn search(&mut self, mut load: impl FnMut(&Span, &mut Loaded) -> bool) -> Option<(usize, Slot)> {
        // A chunk read to its end is returned to the spares (its last
        // message was borrowed until this call).
        let mut k = 0;
        while k < self.active.len() {
            if self.active[k].head().is_none() {
                let done = self.active.swap_remove(k);
                self.spare.push(done);
            } else {
                k += 1;
            }
        }
        self.cur = None;
        loop {
            let head = self.active.iter().enumerate().filter_map(|(i, l)| l.head().map(|h| (h, i))).min();
            let due = self.plan.get(self.next).copied().filter(|s| head.is_none_or(|((t, _), _)| s.start_ns <= t));
            if let Some(span) = due {
                self.next += 1;
                self.load(span, &mut load);
                continue;
            }
            let (_, i) = head?;
            let chunk = &mut self.active[i];
            let slot = chunk.slots[chunk.pos];
            chunk.pos += 1;
            // What the chunk's next message must come before to go next too.
            let others = self.active.iter().enumerate().filter(|&(j, _)| j != i).filter_map(|(_, l)| l.head()).min();
            let start = self.plan.get(self.next).map(|s| (s.start_ns, 0));
            self.limit = others.into_iter().chain(start).min().unwrap_or((u64::MAX, u64::MAX));
            self.cur = Some(i);
            return Some((i, slot));
        }
    }

    /// Load the chunk of `span` and hold it (unless unreadable or empty).
    fn load(&mut self, span: Span, load: &mut impl FnMut(&Span, &mut Loaded) -> bool) {
        let mut chunk = self.spare.pop().unwrap_or_default();
        chunk.buf.clear();
        chunk.in_map = None;
        chunk.slots.clear();
        chunk.pos = 0;
        chunk.offset = span.offset;
        if load(&span, &mut chunk) && !chunk.slots.is_empty() {
            if !chunk.slots.is_sorted_by_key(|s| s.log_time) {
                chunk.slots.sort_by_key(|s| s.log_time);
            }
            self.active.push(chunk);
            self.peak = self.peak.max(self.active.len());
        } else {
            self.spare.push(chunk);
        }
    }

    /// The chunk `i` of the last [`Merge::next`].
    pub fn loaded(&self, i: usize) -> &Loaded {
        &self.active[i]
    }
}

/// Log time a message may arrive behind the newest one seen and still be
/// put in its place by the [`Window`], ns.
pub const WINDOW_NS: u64 = 2_000_000_000;
/// Messages the [`Window`] holds at most (a bound on memory whatever the
/// rates).
pub const WINDOW_MESSAGES: usize = 65_536;

/// A message copied out of its container, held by the [`Window`].
#[derive(Debug)]
struct Held {
    channel: Arc<ChannelInfo>,
    sequence: u32,
    log_time: u64,
    publish_time: u64,
    data: Vec<u8>,
}

/// A bounded re-ordering window: messages are held until the newest log
/// time seen is [`WINDOW_NS`] past theirs (or [`WINDOW_MESSAGES`] are
/// held), then released in log-time order. One that arrives behind a
/// message already released cannot be put back in its place: it is
/// released next, and counted late by the reader above.
#[derive(Debug, Default)]
pub(crate) struct Window {
    /// Held messages, sorted by log time (stably).
    held: VecDeque<Held>,
    newest: u64,
    /// The message last released (its payload borrowed until the next call).
    out: Option<Held>,
    spare: Vec<Vec<u8>>,
    ended: bool,
}

impl Window {
    /// Whether the window needs another message before it can release one
    /// (call [`Window::hold`] with the container's next message, or
    /// [`Window::end`] when there is none). Returns the last released
    /// message's buffer to the spares: call it before each release.
    pub fn wants_more(&mut self) -> bool {
        if let Some(done) = self.out.take() {
            self.spare.push(done.data);
        }
        !self.ended && !self.ripe()
    }

    /// The container has no more messages.
    pub fn end(&mut self) {
        self.ended = true;
    }

    /// The next message in order, once [`Window::wants_more`] is false.
    pub fn release(&mut self) -> Option<RawMessage<'_>> {
        let out = self.held.pop_front()?;
        let out = self.out.insert(out);
        Some(RawMessage { channel: &out.channel, sequence: out.sequence, log_time: out.log_time, publish_time: out.publish_time, data: &out.data })
    }

    /// Whether the oldest held message may go.
    fn ripe(&self) -> bool {
        self.held.len() >= WINDOW_MESSAGES || self.held.front().is_some_and(|h| self.newest.saturating_sub(h.log_time) > WINDOW_NS)
    }

    /// Hold a copy of the container's next message.
    pub fn hold(&mut self, m: RawMessage<'_>) {
        let mut data = self.spare.pop().unwrap_or_default();
        data.clear();
        data.extend_from_slice(m.data);
        let held = Held { channel: Arc::clone(m.channel), sequence: m.sequence, log_time: m.log_time, publish_time: m.publish_time, data };
        self.newest = self.newest.max(m.log_time);
        // In order (the common case): at the back; else after the last
        // message at or before its time.
        let at = if self.held.back().is_none_or(|b| b.log_time <= held.log_time) {
            self.held.len()
        } else {
            self.held.partition_point(|h| h.log_time <= held.log_time)
        };
        self.held.insert(at, held);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_in_order_are_the_fast_path_and_overlap_is_measured() {
        let ordered = TimeOrder::of_spans([(0, 10), (10, 20), (21, 30)]);
        assert_eq!((ordered.time_ordered, ordered.overlapping_chunks, ordered.max_overlap, ordered.method), (Some(true), 0, 2, OrderMethod::FileOrder));
        // A's chunks then B's over the same span: every B chunk overlaps.
        let by_topic = TimeOrder::of_spans([(0, 10), (11, 20), (1, 9), (10, 21)]);
        assert_eq!((by_topic.time_ordered, by_topic.overlapping_chunks, by_topic.max_overlap), (Some(false), 2, 2));
        assert_eq!(by_topic.method, OrderMethod::IndexMerge);
        assert_eq!(TimeOrder::of_spans([(0, 10), (20, 30)]).max_overlap, 1);
    }

    /// Chunks of slots `(log_time, offset-in-file tag)`.
    fn merged(chunks: &[(u64, Vec<u64>)]) -> (Vec<u64>, usize) {
        let spans: Vec<Span> = chunks
            .iter()
            .enumerate()
            .map(|(i, (_, t))| Span { start_ns: *t.iter().min().unwrap(), end_ns: *t.iter().max().unwrap(), offset: i as u64 * 100, len: 1 })
            .collect();
        let mut m = Merge::new(spans);
        let mut out = Vec::new();
        while let Some((i, s)) = m.next(|span, l| {
            let k = (span.offset / 100) as usize;
            l.slots.extend(chunks[k].1.iter().map(|&t| Slot { log_time: t, publish_time: t, sequence: k as u32, channel: 0, start: 0, end: 0 }));
            chunks[k].0 != 0
        }) {
            assert!(!m.loaded(i).slots.is_empty());
            out.push(s.log_time * 10 + u64::from(s.sequence));
        }
        (out, m.peak)
    }

    #[test]
    fn the_merge_gives_time_order_holding_only_overlapping_chunks() {
        // A in chunks 0, 1; B in chunks 2, 3 (written topic by topic).
        let (out, peak) = merged(&[(1, vec![0, 2, 4]), (1, vec![6, 8]), (1, vec![1, 3, 5]), (1, vec![7, 9])]);
        let times: Vec<u64> = out.iter().map(|v| v / 10).collect();
        assert_eq!(times, (0..10).collect::<Vec<_>>());
        assert_eq!(peak, 2, "one chunk of each topic at a time");
        // Disorder inside a chunk is sorted; equal times keep the chunks' file order.
        let (out, _) = merged(&[(1, vec![5, 3, 4]), (1, vec![3, 6])]);
        assert_eq!(out, vec![30, 31, 40, 50, 61]);
        // An unreadable chunk is left out (its loss is the caller's to count).
        let (out, _) = merged(&[(1, vec![1, 2]), (0, vec![3]), (1, vec![4])]);
        assert_eq!(out.iter().map(|v| v / 10).collect::<Vec<_>>(), vec![1, 2, 4]);
    }

    #[test]
    fn the_window_reorders_within_its_span_and_passes_later_ones_on() {
        let ch = Arc::new(ChannelInfo {
            topic: "/t".into(),
            message_encoding: "cdr".into(),
            metadata: Default::default(),
            schema_name: String::new(),
            schema_encoding: String::new(),
            schema_data: Vec::new(),
        });
        let s = 1_000_000_000u64;
        // 3 s behind the newest is past the window: it comes out where it arrives.
        let times = [0, 2 * s / 10, s / 10, 3 * s, 5 * s, s / 2, 4 * s];
        let data: Vec<[u8; 8]> = times.iter().map(|t| t.to_le_bytes()).collect();
        let mut w = Window::default();
        let mut k = 0;
        let mut out = Vec::new();
        loop {
            while w.wants_more() {
                match data.get(k) {
                    Some(d) => w.hold(RawMessage { channel: &ch, sequence: k as u32, log_time: times[k], publish_time: 0, data: d }),
                    None => w.end(),
                }
                k += 1;
            }
            let Some(m) = w.release() else { break };
            assert_eq!(m.data, &m.log_time.to_le_bytes());
            out.push(m.log_time);
        }
        // 0.5 s arrives 4.5 s behind the newest, after 0.2 s went: it goes next (late).
        assert_eq!(out, vec![0, s / 10, 2 * s / 10, s / 2, 3 * s, 4 * s, 5 * s]);
    }
}
