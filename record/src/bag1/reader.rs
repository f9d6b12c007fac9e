//! The ROS 1 bag reader: walks the records of a bag held in memory (mapped or
//! owned) in file order, one chunk decompressed at a time, and tolerates
//! damage: see the module doc of [`crate::bag1`]. It also reads the index
//! section at open (connections, chunk infos), from which `merge` plans the
//! time order; when the chunks overlap, `next_raw` hands over to the merge,
//! which opens and walks each chunk with this module's chunk code.

use std::collections::BTreeMap;
use std::fs::File;
use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use memmap2::Mmap;

use super::decompress::decompress;
use super::record::{self, ChunkHeader, ChunkInfo, MAGIC, Next, Record, next_record, op, seek_plausible, seek_top};
use crate::container::{ChannelInfo, Container, Damage, Format, Probe, RawMessage};
use crate::error::{RecordError, Result};
use crate::order::{Merge, TimeOrder};
use crate::wire::ConnMap;

/// Records looked for when resynchronising inside a chunk.
const INNER_OPS: &[u8] = &[op::MESSAGE, op::CONNECTION];

pub(super) enum Bytes {
    Map(Mmap),
    Owned(Vec<u8>),
}

impl Deref for Bytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            Bytes::Map(m) => m,
            Bytes::Owned(v) => v,
        }
    }
}

/// The records of the current chunk: decompressed into `buf`, or, for an
/// intact uncompressed chunk, where they lie in the bag (`in_place`: no copy).
#[derive(Default)]
pub(super) struct Chunk {
    pub(super) buf: Vec<u8>,
    /// The records' range in the bag's bytes, when they are read in place.
    pub(super) in_place: Option<std::ops::Range<usize>>,
    pos: usize,
    /// File offset of the chunk record.
    offset: usize,
    /// Cut by the end of the file (or by a length past it).
    partial: bool,
    pub(super) active: bool,
}

impl Chunk {
    /// The chunk's records: in the bag's `bytes`, or decompressed.
    fn records<'a>(&'a self, bytes: &'a [u8]) -> &'a [u8] {
        match &self.in_place {
            Some(range) => &bytes[range.clone()],
            None => &self.buf,
        }
    }
}

/// A message found: connection, record time, and where its data lies.
pub(super) struct Found {
    pub(super) conn: u32,
    pub(super) time: u64,
    pub(super) start: usize,
    pub(super) end: usize,
    in_chunk: bool,
}

/// Everything but the bytes, so a record borrowed from the bytes can be
/// handled while the state changes.
#[derive(Default)]
pub(super) struct State {
    pub(super) pos: usize,
    /// Start of the index section, when the bag header names one that parses.
    pub(super) index_pos: Option<usize>,
    /// The index's chunk infos (in the index's order), when it lists one
    /// per chunk the bag header counts; taken at open to plan the order.
    pub(super) chunk_infos: Option<Vec<ChunkInfo>>,
    pub(super) chunk: Chunk,
    pub(super) conns: ConnMap<Arc<ChannelInfo>>,
    /// Connections of the index section, taken when a message needs one its
    /// chunks did not define (a damaged chunk held the definition).
    index_conns: ConnMap<ChannelInfo>,
    topics: BTreeMap<String, String>,
    pub(super) damage: Damage,
}

/// Reads a ROS 1 bag's messages in log-time order (in file order when the
/// index shows that is time order); see the module doc.
pub struct Bag1Reader {
    pub(super) path: PathBuf,
    pub(super) bytes: Bytes,
    pub(super) st: State,
    /// What the index says of the bag's time order, and how it is read.
    order: TimeOrder,
    /// The merge of the chunks by their time ranges, when they overlap.
    pub(super) merge: Option<Merge>,
}

impl Container for Bag1Reader {
    fn formats() -> &'static [Format] {
        &[Format::Rosbag1]
    }

    /// A file that starts `#ROSBAG V2.0`.
    fn sniff(probe: &Probe<'_>) -> Option<Format> {
        matches!(probe, Probe::File { head, .. } if super::is_bag1(head)).then_some(Format::Rosbag1)
    }

    fn open(path: &Path, _: Format) -> Result<Self> {
        Bag1Reader::open(path)
    }

    #[inline]
    fn next_raw(&mut self) -> Option<RawMessage<'_>> {
        self.next_message()
    }

    /// What the bag's index says of its time order, how it is read, and the
    /// most chunks the merge has held at once so far.
    fn time_order(&self) -> TimeOrder {
        TimeOrder { peak_chunks_held: self.merge.as_ref().map_or(0, |m| m.peak as u64), ..self.order }
    }

    /// What has been lost so far (complete once `next_raw` has returned `None`).
    fn damage(&self) -> &Damage {
        &self.st.damage
    }

    fn damage_mut(&mut self) -> &mut Damage {
        &mut self.st.damage
    }

    /// Every topic defined so far (the index section's at open), with its ROS 1 type.
    fn topics(&self) -> &BTreeMap<String, String> {
        &self.st.topics
    }

    fn files(&self) -> Vec<PathBuf> {
        vec![self.path.clone()]
    }
}

impl Bag1Reader {
    /// The next message in log-time order (file order when the index shows
    /// that is time order, or when there is no index to tell), or `None` at
    /// the end of the bag.
    fn next_message(&mut self) -> Option<RawMessage<'_>> {
        let found = loop {
            if !self.st.chunk.active && self.st.pos >= self.bytes.len() {
                // A merged bag starts at its end (no cost to a message read
                // in file order).
                return if self.merge.is_some() { self.next_merged() } else { None };
            }
            if let Some(f) = self.st.step(&self.path, &self.bytes) {
                break f;
            }
        };
        let data = if found.in_chunk { &self.st.chunk.records(&self.bytes)[found.start..found.end] } else { &self.bytes[found.start..found.end] };
        let channel = self.st.conns.get(&found.conn).expect("step checks the connection");
        Some(RawMessage { channel, sequence: 0, log_time: found.time, publish_time: found.time, data })
    }

    /// Map and open the bag at `path`. Fails only if it cannot be read or is
    /// not a ROS 1 bag (format 2.0); damage is reported as reading goes.
    pub fn open(path: &Path) -> Result<Bag1Reader> {
        let file = File::open(path).map_err(|e| RecordError::io(path, e))?;
        let len = file.metadata().map_err(|e| RecordError::io(path, e))?.len();
        if len < MAGIC.len() as u64 {
            return Err(RecordError::bad_file(path, "too short to be a ROS 1 bag"));
        }
        // SAFETY: the map is read-only and private to this reader; a bag is not
        // modified while it is read (a concurrent truncation would fault).
        let map = unsafe { Mmap::map(&file) }.map_err(|e| RecordError::io(path, e))?;
        Self::new(path, Bytes::Map(map))
    }

    /// Read a bag held in memory; `name` names it in errors.
    pub fn from_bytes(bytes: Vec<u8>, name: &Path) -> Result<Bag1Reader> {
        Self::new(name, Bytes::Owned(bytes))
    }

    fn new(path: &Path, bytes: Bytes) -> Result<Bag1Reader> {
        if bytes.len() < MAGIC.len() {
            return Err(RecordError::bad_file(path, "too short to be a ROS 1 bag"));
        }
        if !super::is_bag1(&bytes) {
            return Err(RecordError::bad_file(path, "not a ROS 1 bag (no #ROSBAG V2.0 magic)"));
        }
        let mut st = State { pos: MAGIC.len(), ..State::default() };
        st.read_bag_header(path, &bytes);
        let (order, merge) = super::merge::plan(path, &bytes, &mut st);
        Ok(Bag1Reader { path: path.to_path_buf(), bytes, st, order, merge })
    }
}

impl State {
    /// Read the bag header at the current position and, when it names one,
    /// the index section (connections, chunk infos: the expected count).
    fn read_bag_header(&mut self, path: &Path, bytes: &[u8]) {
        let at = self.pos;
        let header = match next_record(&bytes[at..]) {
            Next::Record(r) if r.op == op::BAG_HEADER => record::bag_header(&r.fields).map(|h| (h, r.len)),
            Next::Record(r) => Err(format!("op 0x{:02x} where the bag header belongs", r.op)),
            Next::Cut(_) => Err("the bag header is cut by the end of the file".into()),
            Next::Bad(what) => Err(what),
        };
        match header {
            Ok((h, len)) => {
                self.pos = at + len;
                if h.index_pos == 0 {
                    self.damage.unfinished_files += 1;
                } else {
                    self.read_index(path, bytes, h.index_pos, h.chunk_count);
                }
            }
            Err(what) => {
                self.resync(path, bytes, at, &format!("no bag header: {what}"));
            }
        }
    }

    fn read_index(&mut self, path: &Path, bytes: &[u8], index_pos: u64, chunk_count: u32) {
        let start = usize::try_from(index_pos).unwrap_or(usize::MAX);
        if start > bytes.len() {
            // The file was cut: at least the bytes up to the index are missing.
            let missing = index_pos - bytes.len() as u64;
            self.damage.bytes_unread += missing;
            self.damage.note(format!(
                "{}: the file ends at offset {} before its index at {index_pos}: it was cut, {missing} bytes or more are missing",
                path.display(),
                bytes.len()
            ));
            return;
        }
        if start < self.pos {
            self.damage.note(format!("{}: the bag header puts the index at offset {index_pos}, inside the header", path.display()));
            return;
        }
        let (mut at, mut infos) = (start, Vec::new());
        while let Next::Record(r) = next_record(&bytes[at..]) {
            match r.op {
                op::CONNECTION => match record::connection(&r.fields, r.data) {
                    Ok((conn, info)) => {
                        self.topics.entry(info.topic.clone()).or_insert_with(|| info.schema_name.clone());
                        self.index_conns.entry(conn).or_insert(info);
                    }
                    Err(_) => break,
                },
                op::CHUNK_INFO => match record::chunk_info(&r.fields, r.data) {
                    Ok(info) => infos.push(info),
                    Err(_) => break,
                },
                _ => break,
            }
            at += r.len;
        }
        if at == start && start < bytes.len() {
            self.damage.note(format!("{}: no index record at offset {start}, where the bag header puts the index", path.display()));
            return;
        }
        self.index_pos = Some(start);
        if at < bytes.len() {
            // The file walk stops at the index: what it could not read is counted here.
            let rest = bytes.len() - at;
            self.damage.bytes_unread += rest as u64;
            self.damage.note(format!("{}: the index is cut short or damaged at offset {at}: {rest} bytes unread", path.display()));
        }
        if infos.len() == chunk_count as usize {
            self.damage.expected_messages = Some(infos.iter().map(|c| c.messages).sum());
            self.chunk_infos = Some(infos);
        } else {
            let text = format!(
                "{}: the index at offset {start} lists {} chunk infos, the bag header counts {chunk_count} chunks: the chunks' times are not known",
                path.display(),
                infos.len()
            );
            self.damage.note(text);
        }
    }

    /// Advance over one record; `Some` when it is a message.
    fn step(&mut self, path: &Path, bytes: &[u8]) -> Option<Found> {
        if self.chunk.active {
            return self.step_chunk(path, bytes);
        }
        if self.index_pos == Some(self.pos) {
            // The index section was read at open.
            self.pos = bytes.len();
            return None;
        }
        let offset = self.pos;
        match next_record(&bytes[offset..]) {
            Next::Record(r) => {
                self.pos = offset + r.len;
                self.top_record(path, bytes, offset, r)
            }
            Next::Cut(r) if r.op == op::CHUNK => {
                self.load_chunk(path, bytes, offset, r, true);
                None
            }
            Next::Cut(r) => {
                self.resync(path, bytes, offset, &format!("record op 0x{:02x} runs past the end of the file", r.op));
                None
            }
            Next::Bad(what) => {
                self.resync(path, bytes, offset, &what);
                None
            }
        }
    }

    fn top_record(&mut self, path: &Path, bytes: &[u8], offset: usize, r: Record) -> Option<Found> {
        match r.op {
            op::MESSAGE => match record::message_header(&r.fields) {
                Ok((conn, time)) => {
                    let (start, end) = (offset + r.data_at, offset + r.len);
                    return self.known(conn).then_some(Found { conn, time, start, end, in_chunk: false });
                }
                Err(e) => self.lose(format!("{}: offset {offset}: message record: {e}", path.display()), r.len),
            },
            op::CHUNK => self.load_chunk(path, bytes, offset, r, false),
            op::CONNECTION => match record::connection(&r.fields, r.data) {
                Ok((conn, info)) => self.register(conn, info),
                Err(e) => self.damage.note(format!("{}: offset {offset}: connection record: {e}", path.display())),
            },
            op::BAG_HEADER | op::INDEX_DATA | op::CHUNK_INFO => {}
            other => self.lose(format!("{}: offset {offset}: unknown record op 0x{other:02x}; skipped", path.display()), r.len),
        }
        None
    }

    /// Register a connection; the first definition of an id stays.
    fn register(&mut self, conn: u32, info: ChannelInfo) {
        if self.conns.contains_key(&conn) {
            return;
        }
        self.topics.entry(info.topic.clone()).or_insert_with(|| info.schema_name.clone());
        self.conns.insert(conn, Arc::new(info));
    }

    /// Whether connection `conn` is defined (taking the index's definition
    /// if the chunks gave none); counts the message as lost if not.
    #[inline(always)]
    fn known(&mut self, conn: u32) -> bool {
        if !self.conns.contains_key(&conn) {
            match self.index_conns.remove(&conn) {
                Some(info) => self.register(conn, info),
                None => {
                    self.damage.unknown_channel += 1;
                    return false;
                }
            }
        }
        true
    }

    pub(super) fn lose(&mut self, text: String, n: usize) {
        self.damage.bytes_unread += n as u64;
        self.damage.note(text);
    }

    /// Load the chunk record `r` at `offset`. A chunk that fails is skipped
    /// to the next plausible record. A `cut` one (its data runs past the end
    /// of the file, or claims to) is salvaged: an uncompressed one by walking
    /// its records in place, a compressed one by keeping what decompresses;
    /// reading then goes on at the next plausible record after its header
    /// (a bogus length may be what cut it).
    fn load_chunk(&mut self, path: &Path, bytes: &[u8], offset: usize, r: Record, cut: bool) {
        let data_start = offset + r.data_at.min(r.len);
        let header = match record::chunk_header(&r.fields) {
            Ok(h) if cut && h.compression == b"none" => {
                self.note_partial(path, offset, r.data.len());
                self.pos = data_start;
                return;
            }
            Ok(h) => h,
            Err(what) => return self.skip_chunk(path, bytes, offset, &what),
        };
        if let Err(what) = self.open_chunk(offset, &r, &header, cut) {
            return self.skip_chunk(path, bytes, offset, &what);
        }
        if cut {
            self.note_partial(path, offset, r.data.len());
            self.pos = seek_top(bytes, data_start);
        }
    }

    /// Make the chunk record `r` at `offset` the current chunk: its records
    /// where they lie (an intact uncompressed chunk) or decompressed.
    pub(super) fn open_chunk(&mut self, offset: usize, r: &Record, header: &ChunkHeader, cut: bool) -> std::result::Result<(), String> {
        let data_start = offset + r.data_at.min(r.len);
        self.chunk.in_place = None;
        if header.compression == b"none" && !cut && r.data.len() == header.size as usize {
            self.chunk.in_place = Some(data_start..data_start + r.data.len());
        } else {
            decompress(header, r.data, cut, &mut self.chunk.buf)?;
        }
        self.chunk.pos = 0;
        self.chunk.offset = offset;
        self.chunk.partial = cut;
        self.chunk.active = true;
        Ok(())
    }

    fn note_partial(&mut self, path: &Path, offset: usize, have: usize) {
        self.damage.chunks_partial += 1;
        let text =
            format!("{}: chunk at offset {offset} runs past the end of the file ({have} bytes of its data left); its readable part was kept", path.display());
        self.damage.note(text);
    }

    /// Resync rather than trust the chunk's length: it may be the damage.
    /// The records of an uncompressed chunk are found again there.
    fn skip_chunk(&mut self, path: &Path, bytes: &[u8], offset: usize, what: &str) {
        self.damage.chunks_skipped += 1;
        self.resync(path, bytes, offset, &format!("chunk skipped: {what}"));
    }

    // Inlined into both callers (`next_raw`'s walk and the merge's): out
    // of line, the calls cost the file-order read an eighth more instructions.
    #[inline(always)]
    pub(super) fn step_chunk(&mut self, path: &Path, bytes: &[u8]) -> Option<Found> {
        let buf = match &self.chunk.in_place {
            Some(range) => &bytes[range.clone()],
            None => &self.chunk.buf[..],
        };
        let at = self.chunk.pos;
        if at >= buf.len() {
            self.chunk.active = false;
            return None;
        }
        let r = match next_record(&buf[at..]) {
            Next::Record(r) => r,
            Next::Cut(_) => {
                return self.chunk_resync(path, bytes, at, "a record runs past the chunk's end".into());
            }
            Next::Bad(what) => return self.chunk_resync(path, bytes, at, what),
        };
        self.chunk.pos = at + r.len;
        match r.op {
            op::MESSAGE => match record::message_header(&r.fields) {
                Ok((conn, time)) => {
                    let (start, end) = (at + r.data_at, at + r.len);
                    return self.known(conn).then_some(Found { conn, time, start, end, in_chunk: true });
                }
                Err(e) => self.lose(format!("{}: chunk at offset {}: message record: {e}", path.display(), self.chunk.offset), r.len),
            },
            op::CONNECTION => {
                let conn = record::connection(&r.fields, r.data);
                match conn {
                    Ok((conn, info)) => self.register(conn, info),
                    Err(e) => self.damage.note(format!("{}: chunk at offset {}: connection record: {e}", path.display(), self.chunk.offset)),
                }
            }
            other => {
                let text = format!("{}: chunk at offset {}: record op 0x{other:02x} inside a chunk; skipped", path.display(), self.chunk.offset);
                self.lose(text, r.len);
            }
        }
        None
    }

    /// Skip from `at` in the chunk to its next plausible record.
    fn chunk_resync(&mut self, path: &Path, bytes: &[u8], at: usize, what: String) -> Option<Found> {
        let records = self.chunk.records(bytes);
        let (next, len) = (seek_plausible(records, at + 1, INNER_OPS), records.len());
        self.damage.bytes_unread += (next - at) as u64;
        // The tail of a cut chunk is the expected loss, already noted.
        if !(self.chunk.partial && next == len) {
            let text = format!("{}: chunk at offset {}: {what} at byte {at} of its records; skipped {} bytes", path.display(), self.chunk.offset, next - at);
            self.damage.note(text);
        }
        self.chunk.pos = next;
        None
    }

    /// Skip from `offset` to the next plausible record (or the index, or the
    /// end); count what was skipped.
    fn resync(&mut self, path: &Path, bytes: &[u8], offset: usize, what: &str) {
        let mut next = seek_top(bytes, offset + 1);
        if let Some(index) = self.index_pos.filter(|&i| i > offset) {
            next = next.min(index);
        }
        let text = format!("{}: offset {offset}: {what}; skipped {} bytes", path.display(), next - offset);
        self.lose(text, next - offset);
        self.pos = next;
    }
}
