//! The raw log reader: streams the messages of one MCAP file or a rosbag2
//! folder (metadata.yaml + *.mcap) in file order, with no whole-file copy
//! (the file is memory-mapped; one chunk at a time is decompressed). It reads
//! unfinished and damaged files: a file without summary, a record or chunk
//! cut by the end of the file (the readable part of the chunk is salvaged),
//! a chunk whose CRC or compression is bad (skipped; reading resumes at the
//! next valid chunk). What could not be read is reported in [`Damage`].
//! Every length taken from the file is bounded by the bytes present; a
//! chunk's decompressed size is also capped at [`MAX_CHUNK_BYTES`].

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use memmap2::Mmap;

use super::chunk::{ChunkLoad, data_section_end, decode_chunk, expected_messages, indexed_metadata, plausible_chunk, summary_records};
use super::order::{Definitions, file_order, load_chunk};
use crate::container::{ChannelInfo, Container, Damage, Format, Probe, RawMessage};
use crate::error::{RecordError, Result};
use crate::order::{Merge, Span, TimeOrder};
use crate::topics::METADATA_NAME;
use crate::wire::{self, IdMap, MAGIC, op};

pub use crate::source::log_files;

/// The current chunk's records: in the file map or in the chunk's buffer
/// (a macro, so the borrow is of those fields alone).
macro_rules! chunk_records {
    ($reader:expr) => {
        match &$reader.chunk.in_map {
            Some(r) => &$reader.file.as_ref().expect("a chunk is read from an open file").map[r.clone()],
            None => &$reader.chunk.buf[..],
        }
    };
}

struct Chunk {
    /// A decompressed chunk's records.
    buf: Vec<u8>,
    /// An uncompressed chunk's records in the file map, read in place (then
    /// `buf` is unused).
    in_map: Option<std::ops::Range<usize>>,
    pos: usize,
    start: u64,
    partial: bool,
}

struct FileState {
    path: PathBuf,
    map: Mmap,
    pos: usize,
    schemas: IdMap<(String, String, Vec<u8>)>,
    channels: IdMap<Arc<ChannelInfo>>,
    saw_footer: bool,
}

/// Streams raw messages from MCAP files; see the module doc.
pub struct McapReader {
    files: Vec<PathBuf>,
    next_file: usize,
    file: Option<FileState>,
    chunk: Chunk,
    in_chunk: bool,
    damage: Damage,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    profile: Option<String>,
    topics: BTreeMap<String, String>,
    /// Each file's order, by its summary's chunk indexes or its chunks'
    /// headers, and those chunks (taken at open).
    orders: Vec<(TimeOrder, Option<Vec<Span>>)>,
    /// The merge of the current file's chunks, when they overlap in time.
    merge: Option<Merge>,
    /// The most chunks a merge has held at once.
    peak_chunks: usize,
}

enum Found {
    InChunk { channel_id: u16, sequence: u32, log_time: u64, publish_time: u64, start: usize, end: usize },
    InFile { channel_id: u16, sequence: u32, log_time: u64, publish_time: u64, start: usize, end: usize },
}

/// Register a Schema or Channel record of a file (other opcodes: nothing).
/// A channel keeps its first definition.
pub(crate) fn register_definition(
    schemas: &mut IdMap<(String, String, Vec<u8>)>,
    channels: &mut IdMap<Arc<ChannelInfo>>,
    topics: &mut BTreeMap<String, String>,
    opcode: u8,
    body: &[u8],
) -> Result<(), wire::WireError> {
    match opcode {
        op::SCHEMA => {
            let s = wire::schema(body)?;
            schemas.entry(s.id).or_insert_with(|| (s.name.to_string(), s.encoding.to_string(), s.data.to_vec()));
        }
        op::CHANNEL => {
            let c = wire::channel(body)?;
            if channels.contains_key(&c.id) {
                return Ok(());
            }
            let (schema_name, schema_encoding, schema_data) = schemas.get(&c.schema_id).cloned().unwrap_or_default();
            topics.entry(c.topic.to_string()).or_insert_with(|| schema_name.clone());
            let info = ChannelInfo {
                topic: c.topic.to_string(),
                message_encoding: c.message_encoding.to_string(),
                metadata: c.metadata,
                schema_name,
                schema_encoding,
                schema_data,
            };
            channels.insert(c.id, Arc::new(info));
        }
        _ => {}
    }
    Ok(())
}

impl Container for McapReader {
    fn formats() -> &'static [Format] {
        &[Format::Catbench, Format::Mcap, Format::Rosbag2Mcap]
    }

    /// A file by its magic (ours, rosbag2's or another, told apart once
    /// open); a rosbag2 folder whose storage is `mcap`, or unnamed.
    fn sniff(probe: &Probe<'_>) -> Option<Format> {
        match probe {
            Probe::File { head, .. } => head.starts_with(MAGIC).then_some(Format::Mcap),
            Probe::Folder(dir) => match crate::db3::storage_of_folder(dir).as_deref() {
                Some("mcap") | None => Some(Format::Rosbag2Mcap),
                Some(_) => None,
            },
        }
    }

    fn open(path: &Path, _: Format) -> Result<Self> {
        McapReader::open(path)
    }

    #[inline]
    fn next_raw(&mut self) -> Option<RawMessage<'_>> {
        self.next_message()
    }

    /// What the files' chunk indexes say of their time order, and how they
    /// are read: in file order when no chunk starts before an earlier one
    /// ends, by a merge of the chunks when one does, through the window
    /// when a file has no chunk index.
    fn time_order(&self) -> TimeOrder {
        let order = self.orders.iter().map(|o| o.0).reduce(TimeOrder::combine).unwrap_or_default();
        let peak = self.merge.as_ref().map_or(0, |m| m.peak).max(self.peak_chunks);
        TimeOrder { peak_chunks_held: peak as u64, ..order }
    }

    /// What has been lost so far (complete once iteration has ended).
    fn damage(&self) -> &Damage {
        &self.damage
    }

    fn damage_mut(&mut self) -> &mut Damage {
        &mut self.damage
    }

    /// Every topic defined so far, with its schema name.
    fn topics(&self) -> &BTreeMap<String, String> {
        &self.topics
    }

    /// The files being read.
    fn files(&self) -> Vec<PathBuf> {
        self.files.clone()
    }

    /// Metadata records: those known at open (see `prescan_metadata`), plus
    /// any the reading has passed since (past damage, or left out of the
    /// summary's index).
    fn metadata(&self) -> &[(String, BTreeMap<String, String>)] {
        &self.metadata
    }

    /// The MCAP profile of the first file (`ros2` for ours and rosbag2's).
    fn profile(&self) -> Option<&str> {
        self.profile.as_deref()
    }

    /// A file is a catbench log, a rosbag2 MCAP or another MCAP by its
    /// metadata records.
    fn refine(&self, sniffed: Format) -> Format {
        if sniffed != Format::Mcap {
            return sniffed;
        }
        let names: Vec<&str> = self.metadata.iter().map(|(n, _)| n.as_str()).collect();
        if names.contains(&METADATA_NAME) {
            Format::Catbench
        } else if names.contains(&"rosbag2") {
            Format::Rosbag2Mcap
        } else {
            Format::Mcap
        }
    }
}

impl McapReader {
    /// Open a log file or rosbag2 folder. Fails only if a file cannot be
    /// opened or is not MCAP at all; damage is reported as reading goes.
    pub fn open(path: impl AsRef<Path>) -> Result<McapReader> {
        let files = log_files(path.as_ref())?;
        let mut reader = McapReader {
            files,
            next_file: 0,
            file: None,
            chunk: Chunk { buf: Vec::new(), in_map: None, pos: 0, start: 0, partial: false },
            in_chunk: false,
            damage: Damage::default(),
            metadata: Vec::new(),
            profile: None,
            topics: BTreeMap::new(),
            orders: Vec::new(),
            merge: None,
            peak_chunks: 0,
        };
        for f in reader.files.clone() {
            reader.prescan_metadata(&f);
        }
        reader.open_next()?;
        Ok(reader)
    }

    /// Collect the metadata records of `path` up front, so parameters are
    /// known before the first message: those the summary's metadata index
    /// points at (`indexed_metadata`), or else those found by walking the
    /// top-level records (chunks are skipped by their length, not read; the
    /// walk stops at damage). The index touches only the file's end; the
    /// walk faults in a page at every chunk. A metadata record the index
    /// leaves out is still taken in when the reading passes it.
    fn prescan_metadata(&mut self, path: &Path) {
        let unknown = TimeOrder { method: crate::order::OrderMethod::Window, ..TimeOrder::default() };
        let Ok(file) = File::open(path) else {
            self.orders.push((unknown, None));
            return;
        };
        // SAFETY: as in `open_next`.
        let Ok(map) = (unsafe { Mmap::map(&file) }) else {
            self.orders.push((unknown, None));
            return;
        };
        if map.len() < MAGIC.len() || &map[..MAGIC.len()] != MAGIC {
            self.orders.push((unknown, None));
            return;
        }
        self.orders.push(file_order(&map));
        if let Some(found) = indexed_metadata(&map) {
            self.metadata.extend(found);
            return;
        }
        let mut rest = &map[MAGIC.len()..];
        while let Some(Ok((opcode, body, used))) = wire::next_record(rest) {
            match opcode {
                op::METADATA => match wire::metadata(body) {
                    Ok(m) => self.metadata.push(m),
                    Err(_) => break,
                },
                op::DATA_END | op::FOOTER => break,
                _ => {}
            }
            rest = &rest[used..];
        }
    }

    fn open_next(&mut self) -> Result<bool> {
        let Some(path) = self.files.get(self.next_file).cloned() else {
            self.file = None;
            return Ok(false);
        };
        self.next_file += 1;
        let file = File::open(&path).map_err(|e| RecordError::io(&path, e))?;
        // SAFETY: the map is read-only and private to this reader; a log is not
        // modified while it is read (a concurrent truncation would fault).
        let map = unsafe { Mmap::map(&file) }.map_err(|e| RecordError::io(&path, e))?;
        if map.len() < MAGIC.len() || &map[..MAGIC.len()] != MAGIC {
            let what = if map.len() < MAGIC.len() { "too short to be an MCAP file" } else { "not an MCAP file (bad magic)" };
            return Err(RecordError::bad_file(&path, what));
        }
        if let Some(n) = expected_messages(&map) {
            *self.damage.expected_messages.get_or_insert(0) += n;
        }
        let spans = self.orders.get(self.next_file - 1).and_then(|o| o.1.clone());
        self.file = Some(FileState { path, map, pos: MAGIC.len(), schemas: IdMap::default(), channels: IdMap::default(), saw_footer: false });
        self.define_from_summary();
        if let Some(done) = self.merge.take() {
            self.peak_chunks = self.peak_chunks.max(done.peak);
        }
        // Chunks that overlap in time are merged; in order, they are read
        // in file order (the fast path), as is a file with no chunk index.
        let overlap = spans.as_ref().is_some_and(|s| TimeOrder::of_spans(s.iter().map(|s| (s.start_ns, s.end_ns))).time_ordered == Some(false));
        if overlap {
            self.define_from_top_level();
            self.merge = spans.map(Merge::new);
        }
        Ok(true)
    }

    /// Take the schemas and channels a finished file repeats in its summary,
    /// before reading its data: a channel is otherwise defined only in the
    /// chunk where it is first used, and a damaged first chunk would leave
    /// every later message of the file on an undefined channel. Definitions
    /// met in the data later change nothing (the first one stays).
    fn define_from_summary(&mut self) {
        let Some(FileState { map, schemas, channels, .. }) = self.file.as_mut() else {
            return;
        };
        for pass in [op::SCHEMA, op::CHANNEL] {
            for (opcode, body) in summary_records(map).filter(|(opcode, _)| *opcode == pass) {
                // A summary record that does not parse is only a lost shortcut.
                let _ = register_definition(schemas, channels, &mut self.topics, opcode, body);
            }
        }
    }

    /// Take the schemas, channels and metadata records that lie outside
    /// the chunks of a file to be merged (the merge reads only its chunks):
    /// a file without summary may define its channels there.
    fn define_from_top_level(&mut self) {
        let Some(FileState { map, schemas, channels, .. }) = self.file.as_mut() else {
            return;
        };
        let mut pos = MAGIC.len();
        while let Some(Ok((opcode, body, used))) = wire::next_record(&map[pos..]) {
            match opcode {
                op::METADATA => {
                    if let Ok(m) = wire::metadata(body)
                        && !self.metadata.contains(&m)
                    {
                        self.metadata.push(m);
                    }
                }
                op::DATA_END | op::FOOTER => break,
                // As in the summary: a definition that does not parse is only a lost shortcut.
                _ => drop(register_definition(schemas, channels, &mut self.topics, opcode, body)),
            }
            pos += used;
        }
    }

    /// The next message, or `None` at the end of the last file.
    fn next_message(&mut self) -> Option<RawMessage<'_>> {
        if self.merge.is_some()
            && let Some((i, slot)) = self.merge_step()
        {
            let file = self.file.as_ref().expect("a merge reads an open file");
            let data = &self.merge.as_ref().expect("a merge is on").loaded(i).records(&file.map)[slot.start..slot.end];
            let channel = file.channels.get(&(slot.channel as u16)).expect("load_chunk checks the channel");
            return Some(RawMessage { channel, sequence: slot.sequence, log_time: slot.log_time, publish_time: slot.publish_time, data });
        }
        let found = loop {
            self.file.as_ref()?;
            if let Some(f) = self.step() {
                break f;
            }
        };
        let file = self.file.as_ref().expect("a file is open while messages are found");
        let (channel_id, sequence, log_time, publish_time, data) = match found {
            Found::InChunk { channel_id, sequence, log_time, publish_time, start, end } => {
                (channel_id, sequence, log_time, publish_time, &chunk_records!(self)[start..end])
            }
            Found::InFile { channel_id, sequence, log_time, publish_time, start, end } => (channel_id, sequence, log_time, publish_time, &file.map[start..end]),
        };
        let channel = file.channels.get(&channel_id).expect("step checks the channel");
        Some(RawMessage { channel, sequence, log_time, publish_time, data })
    }

    /// The next message of the current file's merge; at its end, the file
    /// is done and the merge is off.
    fn merge_step(&mut self) -> Option<(usize, crate::order::Slot)> {
        let McapReader { merge, file, damage, topics, metadata, peak_chunks, .. } = self;
        let (m, f) = (merge.as_mut()?, file.as_mut()?);
        let FileState { path, map, schemas, channels, .. } = f;
        let mut defs = Definitions { schemas, channels, topics, metadata };
        let next = m.next(|span, out| load_chunk(path, map, span, out, &mut defs, damage));
        if next.is_none() {
            *peak_chunks = (*peak_chunks).max(m.peak);
            *merge = None;
            f.pos = f.map.len();
            // A file merged by its chunks' headers has no footer.
            f.saw_footer = data_section_end(&f.map).is_some();
        }
        next
    }

    /// Advance over one record; `Some` when it is a message.
    fn step(&mut self) -> Option<Found> {
        if self.in_chunk {
            return self.step_chunk();
        }
        let file = self.file.as_mut().expect("step needs a file");
        let rest = &file.map[file.pos..];
        if rest.is_empty() {
            if !file.saw_footer {
                self.damage.unfinished_files += 1;
            }
            if let Err(e) = self.open_next() {
                self.damage.note(e.to_string());
                self.file = None;
                let _ = self.open_next_skipping();
            }
            return None;
        }
        let offset = file.pos;
        match wire::next_record(rest) {
            None => {
                let n = rest.len();
                self.lose_tail(offset, n, "record header cut by the end of the file");
                None
            }
            Some(Err(claimed)) => {
                let opcode = rest[0];
                if opcode == op::CHUNK {
                    self.load_chunk(offset, None);
                } else {
                    let n = rest.len();
                    let what = format!("record 0x{opcode:02x} claims {claimed} bytes, {} remain", n - 9);
                    self.resync(offset, &what);
                }
                None
            }
            Some(Ok((opcode, body, used))) => {
                let body_len = body.len();
                self.top_record(offset, opcode, body_len, used)
            }
        }
    }

    fn open_next_skipping(&mut self) -> bool {
        while self.next_file < self.files.len() {
            match self.open_next() {
                Ok(ok) => return ok,
                Err(e) => self.damage.note(e.to_string()),
            }
        }
        false
    }

    fn top_record(&mut self, offset: usize, opcode: u8, body_len: usize, used: usize) -> Option<Found> {
        let file = self.file.as_mut().expect("a file is open");
        let body_start = offset + 9;
        let body = &file.map[body_start..body_start + body_len];
        file.pos = offset + used;
        match opcode {
            op::MESSAGE => match wire::message(body) {
                Ok(m) => {
                    if !file.channels.contains_key(&m.channel_id) {
                        self.damage.unknown_channel += 1;
                        return None;
                    }
                    let start = body_start + (body.len() - m.data.len());
                    return Some(Found::InFile {
                        channel_id: m.channel_id,
                        sequence: m.sequence,
                        log_time: m.log_time,
                        publish_time: m.publish_time,
                        start,
                        end: body_start + body_len,
                    });
                }
                Err(e) => {
                    let text = format!("{}: offset {offset}: {}", file.path.display(), e.0);
                    self.damage.bytes_unread += used as u64;
                    self.damage.note(text);
                }
            },
            op::CHUNK => {
                file.pos = offset;
                self.load_chunk(offset, Some(used));
            }
            op::HEADER => {
                let mut c = wire::Cursor::new(body, "header record");
                if let (Ok(profile), None) = (c.string(), &self.profile) {
                    self.profile = Some(profile.to_string());
                }
            }
            op::DATA_END => match data_section_end(&file.map) {
                // A Data End record before the end its footer names is a
                // damaged record (a flipped opcode): skip it, and read on.
                Some(end) if offset + used < end => {
                    let text = format!(
                        "{}: offset {offset}: a Data End record {} bytes before the summary (a damaged record): skipped {used} bytes",
                        file.path.display(),
                        end - offset - used
                    );
                    self.damage.bytes_unread += used as u64;
                    self.damage.note(text);
                }
                // The summary repeats schemas and channels but holds no messages.
                Some(_) => {
                    file.pos = file.map.len();
                    file.saw_footer = true;
                }
                // A Data End record, and no footer: the file was cut in its
                // summary. Every message was read; its index is lost.
                None => {
                    let rest = file.map.len() - (offset + used);
                    let text =
                        format!("{}: offset {}: the summary is cut short ({rest} bytes, no footer): its index is lost", file.path.display(), offset + used);
                    self.damage.bytes_unread += rest as u64;
                    self.damage.note(text);
                    file.pos = file.map.len();
                }
            },
            op::FOOTER => file.saw_footer = true,
            op::SCHEMA | op::CHANNEL | op::METADATA => {
                let path = file.path.clone();
                if let Err(e) = self.definition(opcode, body_start, body_len, false) {
                    self.damage.note(format!("{}: offset {offset}: {}", path.display(), e.0));
                }
            }
            0x07..=0x0E => {}
            0x80..=0xff => {}
            _ => {
                let what = format!("unknown record opcode 0x{opcode:02x}");
                file.pos = offset;
                self.resync(offset, &what);
            }
        }
        None
    }

    /// Register a schema/channel/metadata record from the file map or the chunk.
    fn definition(&mut self, opcode: u8, start: usize, len: usize, in_chunk: bool) -> Result<(), wire::WireError> {
        // Copied (definitions are few): the records may lie in the file map itself.
        let body = if in_chunk {
            chunk_records!(self)[start..start + len].to_vec()
        } else {
            self.file.as_ref().expect("a file is open").map[start..start + len].to_vec()
        };
        let body = &body[..];
        let file = self.file.as_mut().expect("a file is open");
        if opcode == op::METADATA {
            let m = wire::metadata(body)?;
            if !self.metadata.contains(&m) {
                self.metadata.push(m);
            }
            return Ok(());
        }
        register_definition(&mut file.schemas, &mut file.channels, &mut self.topics, opcode, body)
    }

    fn step_chunk(&mut self) -> Option<Found> {
        let rest = &chunk_records!(self)[self.chunk.pos..];
        if rest.is_empty() {
            self.in_chunk = false;
            return None;
        }
        let offset = self.chunk.pos;
        match wire::next_record(rest) {
            None | Some(Err(_)) => {
                let n = rest.len();
                self.in_chunk = false;
                if !self.chunk.partial {
                    let file = self.file.as_ref().expect("a file is open");
                    let text = format!("{}: chunk at offset {}: a record runs past the chunk's end", file.path.display(), self.chunk.start);
                    self.damage.note(text);
                }
                self.damage.bytes_unread += n as u64;
                None
            }
            Some(Ok((opcode, body, used))) => {
                self.chunk.pos += used;
                let start = offset + 9;
                if opcode == op::MESSAGE {
                    let m = match wire::message(body) {
                        Ok(m) => m,
                        Err(e) => {
                            self.damage.note(format!("chunk at offset {}: {}", self.chunk.start, e.0));
                            return None;
                        }
                    };
                    let file = self.file.as_ref().expect("a file is open");
                    if !file.channels.contains_key(&m.channel_id) {
                        self.damage.unknown_channel += 1;
                        return None;
                    }
                    let data_start = start + (body.len() - m.data.len());
                    return Some(Found::InChunk {
                        channel_id: m.channel_id,
                        sequence: m.sequence,
                        log_time: m.log_time,
                        publish_time: m.publish_time,
                        start: data_start,
                        end: start + body.len(),
                    });
                }
                let len = body.len();
                if let Err(e) = self.definition(opcode, start, len, true) {
                    self.damage.note(format!("chunk at offset {}: {}", self.chunk.start, e.0));
                }
                None
            }
        }
    }

    /// Load the chunk at `offset`. `used` is the record's whole length when it
    /// fits in the file; `None` when the record claims more than remains.
    fn load_chunk(&mut self, offset: usize, used: Option<usize>) {
        let file = self.file.as_mut().expect("a file is open");
        let avail = &file.map[offset + 9..];
        let avail = match used {
            Some(u) => &avail[..u - 9],
            None => avail,
        };
        match decode_chunk(avail, used.is_none(), &mut self.chunk.buf) {
            Ok(ChunkLoad { partial, next, in_place }) => {
                self.chunk.in_map = in_place.map(|r| offset + 9 + r.start..offset + 9 + r.end);
                file.pos = if partial { file.map.len() } else { used.map_or(offset + 9 + next, |u| offset + u) };
                if partial {
                    self.damage.chunks_partial += 1;
                    let text = format!("{}: chunk at offset {offset} cut by the end of the file; its readable part was kept", file.path.display());
                    self.damage.note(text);
                }
                self.chunk.pos = 0;
                self.chunk.start = offset as u64;
                self.chunk.partial = partial;
                self.in_chunk = true;
            }
            Err(what) => {
                self.damage.chunks_skipped += 1;
                match used {
                    Some(u) => {
                        file.pos = offset + u;
                        self.damage.bytes_unread += u as u64;
                        let text = format!("{}: chunk at offset {offset} skipped: {what}", file.path.display());
                        self.damage.note(text);
                    }
                    None => self.resync(offset, &format!("chunk {what}")),
                }
            }
        }
    }

    /// Skip from `offset` to the next chunk that loads and checks, or to the
    /// end of the data section; count what was skipped.
    fn resync(&mut self, offset: usize, what: &str) {
        let file = self.file.as_mut().expect("a file is open");
        let map = &file.map;
        let mut scratch = Vec::new();
        let mut next = map.len();
        for i in offset + 1..map.len() {
            if map[i] == op::CHUNK && plausible_chunk(&map[i..], &mut scratch) {
                next = i;
                break;
            }
        }
        let text = format!("{}: offset {offset}: {what}; skipped {} bytes", file.path.display(), next - offset);
        self.damage.bytes_unread += (next - offset) as u64;
        file.pos = next;
        self.damage.note(text);
    }

    fn lose_tail(&mut self, offset: usize, n: usize, what: &str) {
        let file = self.file.as_mut().expect("a file is open");
        file.pos = file.map.len();
        let text = format!("{}: offset {offset}: {what} ({n} bytes)", file.path.display());
        self.damage.bytes_unread += n as u64;
        self.damage.note(text);
    }
}
