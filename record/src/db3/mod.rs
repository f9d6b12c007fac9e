//! rosbag2 bags with sqlite3 storage (`.db3`, the default of ROS 2 up to
//! Humble): a single `.db3` file, or a rosbag2 folder whose `metadata.yaml`
//! says `storage_identifier: sqlite3` (its files read in
//! `relative_file_paths` order). Each file is an SQLite database with tables
//! `topics(id, name, type, serialization_format[, offered_qos_profiles][,
//! type_description_hash])` and `messages(id, topic_id, timestamp, data)`,
//! and in newer bags `schema`, `metadata` and `message_definitions`.
//!
//! Files are opened read-only and, unless a `-wal` file holds data beside
//! them, `immutable` (no lock, no journal, nothing ever written, so a damaged
//! file stays as it is). Messages stream in `id` order (file order), never
//! loading the table whole: a whole file with rosbag2's own `messages`
//! columns is read straight from its pages (the direct scan: the table's
//! b-tree walked in order through a memory map, payloads borrowed from it),
//! and SQLite takes over from the last row at anything unusual; otherwise
//! SQLite queries a batch at a time (`WHERE id >= ? ORDER BY id LIMIT n`, at
//! most [`BATCH_ROWS`] rows or about [`BATCH_BYTES`] of payload), copied into
//! one reused buffer.
//!
//! Damage: when SQLite fails mid-scan (“database disk image is malformed”,
//! a file cut short), the error is noted naming the file and id, and reading
//! resumes at the first readable id past the bad rows, found by probing
//! (`WHERE id >= s LIMIT 1` for growing `s`, then bisection). Each range
//! skipped counts in [`Damage::row_ranges_skipped`]; the rows lost in
//! [`Damage::messages_lost`]: from the file's row count (`count(*)`, often
//! still answerable from the timestamp index; taken at open, or for a file
//! the direct scan can read when its reading ends: the rows read if the
//! scan read the whole b-tree, else `count(*)` then) when it is known, else
//! from the ids skipped (rosbag2's ids are consecutive). Until a deferred
//! count is settled, [`Damage::expected_messages`] counts that file's ids
//! (max − min + 1). A row
//! with unusable fields (wrong type, negative time) is skipped and counted
//! lost, and so are ids missing between the rows read (SQLite passes over
//! cells a damaged b-tree no longer reaches without an error). A file shorter than its header says counts the missing bytes in
//! [`Damage::bytes_unread`]; so does a folder file that cannot be opened at
//! all (noted, skipped). The open fails only when no file is usable.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use memmap2::Mmap;
use rusqlite::config::DbConfig;
use rusqlite::types::ValueRef;
use rusqlite::{Connection, OpenFlags};

use crate::error::{RecordError, Result};
use crate::reader::{ChannelInfo, Damage, RawMessage};
use crate::source::{yaml_file_list, yaml_scalar};

/// The first 16 bytes of every SQLite 3 database file.
pub const SQLITE_MAGIC: &[u8; 16] = b"SQLite format 3\0";
/// The zstd frame magic (a file-compressed rosbag2 bag: `*.db3.zstd`).
const ZSTD_MAGIC: [u8; 4] = [0x28, 0xb5, 0x2f, 0xfd];
/// Rows fetched by one query, at most.
pub const BATCH_ROWS: usize = 4096;
/// A batch ends once its payloads pass this many bytes (large messages).
pub const BATCH_BYTES: usize = 8 << 20;
/// Queries spent finding the readable rows past one damaged range.
const MAX_PROBES_PER_HOLE: u32 = 256;
/// Queries spent on damage in one file before its rest is given up.
const MAX_PROBES_PER_FILE: u32 = 20_000;
/// Largest decompressed message accepted (message-compressed bags).
pub(crate) const MAX_MESSAGE_BYTES: u64 = 256 << 20;
/// Schema encoding of a ROS 2 type without a stored definition.
const ROS2MSG: &str = "ros2msg";

const SELECT_FROM: &str = "SELECT id, topic_id, timestamp, data FROM messages WHERE id >= ?1 ORDER BY id LIMIT ?2";

/// Whether `head` (a file's first bytes) is an SQLite 3 database.
pub fn is_sqlite(head: &[u8]) -> bool {
    head.starts_with(SQLITE_MAGIC)
}

/// The storage of a rosbag2 folder: `storage_identifier` of its
/// `metadata.yaml` (`sqlite3`, `mcap`); without one, found from the files'
/// first bytes (SQLite or MCAP magic). `None` if neither tells.
pub fn storage_of_folder(dir: &Path) -> Option<String> {
    if let Ok(yaml) = std::fs::read_to_string(dir.join("metadata.yaml"))
        && let Some(s) = yaml_scalar(&yaml, "storage_identifier").filter(|s| !s.is_empty())
    {
        return Some(s);
    }
    sorted_files(dir).into_iter().find_map(|p| {
        let head = read_head(&p).ok()?;
        if is_sqlite(&head) {
            Some("sqlite3".to_string())
        } else if head.starts_with(crate::wire::MAGIC) {
            Some("mcap".to_string())
        } else {
            None
        }
    })
}

/// One file of the bag, checked at open.
struct FileMeta {
    path: PathBuf,
    /// The connection opened at the check, taken when reading starts.
    conn: Option<Connection>,
    /// By topic id, sorted (looked up once a message: no hashing).
    channels: Vec<(i64, Arc<ChannelInfo>)>,
    /// `count(*)` of messages, if SQLite could answer; while
    /// `count_deferred`, rosbag2's ids' count (max − min + 1) instead.
    count: Option<u64>,
    /// A file the direct scan can read is counted when its reading ends,
    /// not at open (`count(*)` walks a whole b-tree: a few per cent of
    /// reading the file): by the rows read, when the direct scan read every
    /// row of the table's b-tree to its end, else by `count(*)` then.
    count_deferred: bool,
    /// The count `metadata.yaml` lists for the file, for a deferred count
    /// SQLite cannot give.
    listed_count: Option<u64>,
    min_id: Option<i64>,
    max_id: Option<i64>,
    /// A row on an undefined topic id was noted already.
    unknown_noted: bool,
    /// Rows with bytes past the end of a file cut short: SQLite would read
    /// those bytes as zeros and return them as data.
    past_end: HashSet<i64>,
    /// The messages table's root page, when the file can be scanned
    /// directly (see [`FastScan`]).
    fast_root: Option<u32>,
}

/// Reading state of the current file.
struct Cursor {
    file: usize,
    conn: Connection,
    /// The next id to ask for; `None` once the file is done.
    next_id: Option<i64>,
    /// Rows SQLite returned, usable or not.
    rows_seen: u64,
    /// Rows counted lost by ids skipped (replaced by the row count at the end).
    lost_by_id: u64,
    probes: u32,
    /// The direct scan of the table's pages while it meets nothing unusual.
    fast: Option<FastScan>,
}

struct Row {
    id: i64,
    topic_id: i64,
    timestamp: u64,
    start: usize,
    end: usize,
}

#[derive(Default)]
struct Batch {
    file: usize,
    data: Vec<u8>,
    rows: Vec<Row>,
    pos: usize,
}

/// What one `WHERE id >= s LIMIT 1` probe found.
enum Probe {
    Row(i64),
    End,
    Fail,
}

/// Streams the messages of a sqlite3 rosbag2 bag; see the module doc.
pub struct Db3Reader {
    files: Vec<FileMeta>,
    paths: Vec<PathBuf>,
    next_file: usize,
    cur: Option<Cursor>,
    batch: Batch,
    batch_rows: usize,
    direct: bool,
    compression: Compression,
    /// Decompressed message (message-compressed bags).
    scratch: Vec<u8>,
    /// A payload gathered from overflow pages by the direct scan.
    overflow: Vec<u8>,
    damage: Damage,
    topics: BTreeMap<String, String>,
    schema_version: Option<i64>,
}

impl Db3Reader {
    /// Open a `.db3` file or a rosbag2 folder with sqlite3 storage. Fails
    /// (naming the file) when no file is a usable rosbag2 database: not
    /// SQLite, no `topics`/`messages` tables, an unreadable schema or
    /// `topics` table. Damage in the messages is reported as reading goes.
    pub fn open(path: impl AsRef<Path>) -> Result<Db3Reader> {
        let path = path.as_ref();
        let (files, yaml) = if path.is_dir() {
            let yaml = std::fs::read_to_string(path.join("metadata.yaml")).ok();
            if let Some(s) = storage_of_folder(path).filter(|s| s != "sqlite3") {
                return Err(RecordError::bad_file(path, format!("rosbag2 storage is {s:?}, not sqlite3")));
            }
            let listed: Vec<PathBuf> = yaml.as_deref().map(yaml_file_list).unwrap_or_default().iter().map(|f| path.join(f)).collect();
            let files = if listed.is_empty() { sorted_files(path).into_iter().filter(|p| read_head(p).is_ok_and(|h| is_sqlite(&h))).collect() } else { listed };
            if files.is_empty() {
                return Err(RecordError::bad_file(path, "folder holds no sqlite3 bag file"));
            }
            (files, yaml)
        } else {
            (vec![path.to_path_buf()], None)
        };
        let mut reader = Db3Reader {
            files: Vec::new(),
            paths: Vec::new(),
            next_file: 0,
            cur: None,
            batch: Batch::default(),
            batch_rows: BATCH_ROWS,
            direct: true,
            compression: Compression::None,
            scratch: Vec::new(),
            overflow: Vec::new(),
            damage: Damage::default(),
            topics: BTreeMap::new(),
            schema_version: None,
        };
        let mut shared = HashMap::new();
        let mut first_err = None;
        let mut lone_yaml = None;
        for f in &files {
            match reader.check_file(f, &mut shared) {
                Ok((meta, stored_yaml)) => {
                    lone_yaml = lone_yaml.or(stored_yaml);
                    reader.paths.push(meta.path.clone());
                    reader.files.push(meta);
                }
                Err(e) => {
                    reader.damage.bytes_unread += std::fs::metadata(f).map_or(0, |m| m.len());
                    reader.damage.note(e.to_string());
                    first_err.get_or_insert(e);
                }
            }
        }
        if reader.files.is_empty() {
            return Err(first_err.unwrap_or_else(|| RecordError::bad_file(path, "no sqlite3 bag file")));
        }
        // A folder's metadata.yaml rules; a lone file may carry its own copy.
        if let Some(y) = yaml.or(lone_yaml) {
            reader.compression = compression_of(path, &y)?;
            // A file SQLite cannot count (its index damaged too) is counted
            // by the metadata, so that rows lost without an error still show.
            let listed = yaml_file_counts(&y);
            for f in reader.files.iter_mut() {
                let name = f.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                f.listed_count = listed.get(&name).copied();
            }
            for f in reader.files.iter_mut().filter(|f| f.count.is_none()) {
                if let Some(n) = f.listed_count {
                    f.count = Some(n);
                    reader.damage.note(counted_by_metadata(&f.path, n));
                }
            }
        }
        let counts: Option<u64> = reader.files.iter().map(|f| f.count).sum();
        reader.damage.expected_messages = counts;
        Ok(reader)
    }

    /// Read whole files straight from their pages (the default) or every
    /// row through SQLite queries; for comparisons and tests. Set before the
    /// first message.
    pub fn direct_scan(mut self, on: bool) -> Self {
        self.direct = on;
        self
    }

    /// Rows per query (default [`BATCH_ROWS`]); for measurements.
    pub fn with_batch_rows(mut self, rows: usize) -> Self {
        self.batch_rows = rows.max(1);
        self
    }

    /// What has been lost so far (complete once iteration has ended).
    /// What the bag's index says of its time order, and how it is read.
    pub fn time_order(&self) -> crate::order::TimeOrder {
        crate::order::TimeOrder::default()
    }

    pub fn damage(&self) -> &Damage {
        &self.damage
    }

    pub(crate) fn damage_mut(&mut self) -> &mut Damage {
        &mut self.damage
    }

    /// Every topic of the bag's files, with its type.
    pub fn topics(&self) -> &BTreeMap<String, String> {
        &self.topics
    }

    /// The topics as one line: `"/a (pkg/msg/T), /b (…)"`.
    pub fn topics_line(&self) -> String {
        if self.topics.is_empty() {
            return "none".into();
        }
        self.topics.iter().map(|(t, s)| format!("{t} ({s})")).collect::<Vec<_>>().join(", ")
    }

    /// The files being read (those that opened), in order.
    pub fn files(&self) -> &[PathBuf] {
        &self.paths
    }

    /// The `schema` table's version of the first file (rosbag2 storage
    /// schema; absent in the oldest bags).
    pub fn schema_version(&self) -> Option<i64> {
        self.schema_version
    }

    /// The next message, or `None` at the end of the last file.
    #[allow(clippy::should_implement_trait)]
    pub fn next_raw(&mut self) -> Option<RawMessage<'_>> {
        let (id, timestamp, file, channel, at) = loop {
            let (id, timestamp, file, channel, at) = loop {
                if let Some(step) = self.fast_step() {
                    match step {
                        Fast::Row { id, topic_id, timestamp, data } => {
                            let cur = self.cur.as_mut().expect("a fast scan has a cursor");
                            id_gap(cur.next_id, &mut cur.lost_by_id, &self.files[cur.file].path, id, &mut self.damage);
                            cur.rows_seen += 1;
                            cur.next_id = id.checked_add(1);
                            let file = cur.file;
                            if timestamp < 0 {
                                self.damage.messages_lost += 1;
                                let text = format!("{}: row id {id}: negative timestamp; skipped", self.files[file].path.display());
                                self.damage.note(text);
                                continue;
                            }
                            if let Some(channel) = self.channel_of(file, id, topic_id) {
                                break (id, timestamp as u64, file, channel, data);
                            }
                        }
                        Fast::End => {
                            if let Some(cur) = self.cur.as_mut() {
                                cur.next_id = None;
                            }
                            self.finish_file();
                        }
                        Fast::Surprise(what) => {
                            // SQLite reads on from the last row given (and judges the damage, if any).
                            let cur = self.cur.as_mut().expect("a fast scan has a cursor");
                            tracing::debug!("{}: direct scan stops ({what}); SQLite reads on from id {:?}", self.files[cur.file].path.display(), cur.next_id);
                            cur.fast = None;
                        }
                    }
                    continue;
                }
                if self.batch.pos < self.batch.rows.len() {
                    let i = self.batch.pos;
                    self.batch.pos += 1;
                    let (id, topic_id, timestamp) = {
                        let row = &self.batch.rows[i];
                        (row.id, row.topic_id, row.timestamp)
                    };
                    if let Some(channel) = self.channel_of(self.batch.file, id, topic_id) {
                        break (id, timestamp, self.batch.file, channel, At::Batch(i));
                    }
                    continue;
                }
                if !self.refill() {
                    return None;
                }
            };
            if self.compression == Compression::MessageZstd {
                let mut out = std::mem::take(&mut self.scratch);
                out.clear();
                let src = self.bytes(at);
                let res = zstd::stream::read::Decoder::new(src).and_then(|d| d.take(MAX_MESSAGE_BYTES + 1).read_to_end(&mut out));
                self.scratch = out;
                let what = match res {
                    Ok(n) if n as u64 > MAX_MESSAGE_BYTES => Some(format!("decompresses to more than {MAX_MESSAGE_BYTES} bytes")),
                    Ok(_) => None,
                    Err(e) => Some(format!("zstd: {e}")),
                };
                if let Some(what) = what {
                    self.damage.undecodable += 1;
                    let text = format!("{}: row id {id}: {what}", self.files[file].path.display());
                    self.damage.note(text);
                    continue;
                }
            }
            break (id, timestamp, file, channel, at);
        };
        let data = match self.compression {
            Compression::None => self.bytes(at),
            Compression::MessageZstd => &self.scratch[..],
        };
        let channel = &self.files[file].channels[channel].1;
        Some(RawMessage { channel, sequence: id as u32, log_time: timestamp, publish_time: timestamp, data })
    }

    /// The bytes of a message where they lie.
    fn bytes(&self, at: At) -> &[u8] {
        match at {
            At::Batch(i) => {
                let row = &self.batch.rows[i];
                &self.batch.data[row.start..row.end]
            }
            At::Map(start, end) => &self.cur.as_ref().and_then(|c| c.fast.as_ref()).expect("a fast scan holds the map").map[start..end],
            At::Overflow => &self.overflow[..],
        }
    }

    /// One step of the current file's direct scan, if it has one.
    fn fast_step(&mut self) -> Option<Fast> {
        let fast = self.cur.as_mut()?.fast.as_mut()?;
        Some(fast.next(&mut self.overflow))
    }

    /// The index of `topic_id`'s channel in `file`; `None` (counted, noted
    /// once a file) when the topics table does not define it.
    fn channel_of(&mut self, file: usize, id: i64, topic_id: i64) -> Option<usize> {
        let meta = &mut self.files[file];
        match meta.channels.binary_search_by_key(&topic_id, |c| c.0) {
            Ok(i) => Some(i),
            Err(_) => {
                self.damage.unknown_channel += 1;
                if !meta.unknown_noted {
                    meta.unknown_noted = true;
                    let text = format!("{}: row id {id}: topic id {topic_id} is not in the topics table", meta.path.display());
                    self.damage.note(text);
                }
                None
            }
        }
    }

    /// Fill the batch with the next rows; `false` at the end of the bag.
    fn refill(&mut self) -> bool {
        self.batch.rows.clear();
        self.batch.data.clear();
        self.batch.pos = 0;
        loop {
            if self.cur.is_none() && !self.start_next_file() {
                return false;
            }
            let cur = self.cur.as_mut().expect("a file is open");
            if cur.fast.is_some() {
                return true; // next_raw reads it directly
            }
            self.batch.file = cur.file;
            let meta = &self.files[cur.file];
            fill_batch(cur, meta, &mut self.batch, self.batch_rows, &mut self.damage);
            if cur.next_id.is_none() {
                self.finish_file();
            }
            if !self.batch.rows.is_empty() {
                return true;
            }
        }
    }

    /// The deferred row count of the file `cur` has just read: the rows it
    /// read if the direct scan reached the end of the table's b-tree (every
    /// row it holds), else `count(*)` now, as at open (the file is opened
    /// immutable: the answer is the same), else the count `metadata.yaml`
    /// lists. The expected messages follow. Once a file: out of line.
    #[cold]
    fn settle_count(&mut self, cur: &Cursor) {
        let meta = &mut self.files[cur.file];
        meta.count_deferred = false;
        meta.count = if cur.fast.is_some() {
            Some(cur.rows_seen)
        } else {
            match count_messages(&cur.conn, &meta.path) {
                Ok(n) => n,
                Err(note) => {
                    self.damage.note(note);
                    if let Some(n) = meta.listed_count {
                        self.damage.note(counted_by_metadata(&meta.path, n));
                    }
                    meta.listed_count
                }
            }
        };
        self.damage.expected_messages = self.files.iter().map(|f| f.count).sum();
    }

    fn start_next_file(&mut self) -> bool {
        while self.next_file < self.files.len() {
            let i = self.next_file;
            self.next_file += 1;
            let meta = &mut self.files[i];
            let conn = match meta.conn.take() {
                Some(c) => c,
                None => match connect(&meta.path, !wal_has_data(&meta.path)) {
                    Ok(c) => c,
                    Err(e) => {
                        self.damage.note(e.to_string());
                        continue;
                    }
                },
            };
            // rosbag2 numbers rows from 1: rows below the first SQLite finds
            // are missing ones (see `id_gap`).
            let next_id = Some(meta.min_id.map_or(1, |m| m.min(1)));
            let fast = meta.fast_root.filter(|_| self.direct).and_then(|root| FastScan::open(&meta.path, root));
            self.cur = Some(Cursor { file: i, conn, next_id, rows_seen: 0, lost_by_id: 0, probes: 0, fast });
            return true;
        }
        false
    }

    /// The current file is done: settle its loss by its row count, if known.
    fn finish_file(&mut self) {
        let Some(cur) = self.cur.take() else { return };
        if self.files[cur.file].count_deferred {
            self.settle_count(&cur);
        }
        if let Some(count) = self.files[cur.file].count {
            let lost = count.saturating_sub(cur.rows_seen);
            self.damage.messages_lost = self.damage.messages_lost - cur.lost_by_id + lost;
        }
    }
}

/// The note for a file counted by its bag's metadata, SQLite unable to.
fn counted_by_metadata(path: &Path, n: u64) -> String {
    format!("{}: counted by the bag's metadata: {n} messages", path.display())
}

mod batch;
mod open;
mod pages;
#[cfg(test)]
mod tests;

use batch::*;
use open::*;
use pages::*;
