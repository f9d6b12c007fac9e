//! Time order for a ROS 1 bag, from its index. At open, [`plan`] reads the
//! chunk infos' time ranges (in the chunks' file order) with
//! [`TimeOrder::of_spans`]: chunks that do not overlap are read in file
//! order by the reader's own walk (the fast path, unchanged); chunks that
//! do are merged by [`Merge`], as rosbag reads through its index. Each
//! chunk the merge reaches is opened and walked by the file-order code
//! (the same decompression, record parsing, connection registration and
//! damage handling), its messages becoming [`Slot`]s. A bag with no index
//! to trust (unfinished, cut, chunk infos missing or not matching the
//! chunks) is read in file order and reported as [`OrderMethod::Window`]:
//! the container reader re-orders it through its bounded window.

use std::path::Path;

use super::reader::{Bag1Reader, State};
use super::record::{self, ChunkInfo, Next, next_record, op};
use crate::container::RawMessage;
use crate::order::{Loaded, Merge, OrderMethod, Slot, Span, TimeOrder};

/// How the bag is read in time, from the chunk infos `st` holds (taken):
/// its order and, when its chunks overlap, the merge of them.
pub(super) fn plan(path: &Path, bytes: &[u8], st: &mut State) -> (TimeOrder, Option<Merge>) {
    let window = TimeOrder { time_ordered: None, method: OrderMethod::Window, ..TimeOrder::default() };
    let (Some(mut infos), Some(index_pos)) = (st.chunk_infos.take(), st.index_pos) else {
        return (window, None);
    };
    infos.sort_by_key(|c| c.chunk_pos);
    if let Some(c) = infos.iter().find(|c| c.start_ns > c.end_ns) {
        let text = format!("{}: the chunk info of the chunk at offset {} ends before it starts", path.display(), c.chunk_pos);
        st.damage.note(format!("{text}: its time order is not known from the index"));
        return (window, None);
    }
    // A chunk with no message (connections only: rosbags gives it times 0)
    // has no time range to order; the merge still reads it, in case its
    // info is what is wrong.
    let order = TimeOrder::of_spans(infos.iter().filter(|c| c.messages > 0).map(|c| (c.start_ns, c.end_ns)));
    if order.method != OrderMethod::IndexMerge {
        return (order, None);
    }
    match spans(bytes, st.pos, index_pos, &infos) {
        Ok(spans) => {
            // The file-order walk has nothing to read: `next_raw` goes to the merge.
            st.pos = bytes.len();
            (order, Some(Merge::new(spans)))
        }
        Err(what) => {
            st.damage.note(format!("{}: {what}: its time order is not known from the index", path.display()));
            (window, None)
        }
    }
}

/// The chunks as the merge plans them, each checked to be a whole chunk
/// record where its chunk info puts it, after the bag header, before the
/// index and clear of the chunk before it; the first that is not is the
/// error.
fn spans(bytes: &[u8], first: usize, index_pos: usize, infos: &[ChunkInfo]) -> Result<Vec<Span>, String> {
    let mut spans = Vec::with_capacity(infos.len());
    let mut free = first;
    for c in infos {
        let pos = c.chunk_pos;
        let at = usize::try_from(pos).ok().filter(|at| (free..index_pos).contains(at));
        let Some(at) = at else {
            return Err(format!("a chunk info puts a chunk at offset {pos}, outside the chunks' bytes ({free}..{index_pos})"));
        };
        let len = match next_record(&bytes[at..index_pos]) {
            Next::Record(r) if r.op == op::CHUNK => r.len,
            _ => return Err(format!("no whole chunk record at offset {at}, where a chunk info puts one")),
        };
        free = at + len;
        spans.push(Span { start_ns: c.start_ns, end_ns: c.end_ns, offset: at as u64, len: len as u64 });
    }
    Ok(spans)
}

impl Bag1Reader {
    /// The next message of the merge, or `None` once every chunk is read.
    pub(super) fn next_merged(&mut self) -> Option<RawMessage<'_>> {
        let Bag1Reader { path, bytes, st, merge, .. } = self;
        let (merge, bytes): (&mut Merge, &[u8]) = (merge.as_mut()?, bytes);
        let (i, slot) = merge.next(|span, loaded| st.load_slots(path, bytes, span, loaded))?;
        let data = &merge.loaded(i).records(bytes)[slot.start..slot.end];
        let channel = st.conns.get(&slot.channel).expect("load_slots checks the connection");
        Some(RawMessage { channel, sequence: 0, log_time: slot.log_time, publish_time: slot.publish_time, data })
    }
}

impl State {
    /// Fill `loaded` with the chunk of `span`: opened and walked as in file
    /// order, each message a slot. `false` when the chunk cannot be read
    /// (counted and noted as the file-order walk does).
    fn load_slots(&mut self, path: &Path, bytes: &[u8], span: &Span, loaded: &mut Loaded) -> bool {
        let offset = span.offset as usize;
        // The merge's buffer is lent to the chunk cursor, and given back.
        std::mem::swap(&mut self.chunk.buf, &mut loaded.buf);
        let opened = self.open_at(bytes, offset);
        match &opened {
            Ok(()) => self.walk(path, bytes, span, &mut loaded.slots),
            Err(what) => {
                self.damage.chunks_skipped += 1;
                let len = span.len as usize;
                self.lose(format!("{}: offset {offset}: chunk skipped: {what}; skipped {len} bytes", path.display()), len);
            }
        }
        loaded.in_map = self.chunk.in_place.take();
        std::mem::swap(&mut self.chunk.buf, &mut loaded.buf);
        opened.is_ok()
    }

    /// Open the chunk record at `offset` (checked at open to be one).
    fn open_at(&mut self, bytes: &[u8], offset: usize) -> Result<(), String> {
        self.chunk.in_place = None;
        let Next::Record(r) = next_record(&bytes[offset..]) else {
            return Err("no whole chunk record".into());
        };
        let header = record::chunk_header(&r.fields)?;
        self.open_chunk(offset, &r, &header, false)
    }

    /// Walk the open chunk to its end, a slot for every message on a known
    /// connection; a message outside the chunk info's time range is noted
    /// (the merge may deliver it late).
    fn walk(&mut self, path: &Path, bytes: &[u8], span: &Span, slots: &mut Vec<Slot>) {
        let mut outside = 0u64;
        while self.chunk.active {
            if let Some(f) = self.step_chunk(path, bytes) {
                outside += u64::from(f.time < span.start_ns || f.time > span.end_ns);
                slots.push(Slot { log_time: f.time, publish_time: f.time, sequence: 0, channel: f.conn, start: f.start, end: f.end });
            }
        }
        if outside > 0 {
            let text = format!(
                "{}: chunk at offset {}: {outside} messages lie outside its chunk info's time range [{}, {}] ns; they may come out of order",
                path.display(),
                span.offset,
                span.start_ns,
                span.end_ns
            );
            self.damage.note(text);
        }
    }
}
