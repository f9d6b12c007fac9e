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
//! file stays as it is). Messages stream in log-time order, never loading
//! the table whole. At open each file's order is checked (`order.rs`): its
//! rows are in time order in id order exactly when rosbag2's timestamp
//! index, walked in key order, gives ascending rowids (the index's pages
//! read through a memory map; SQLite answers when they cannot be). Such a
//! file, the common one, streams in `id` order (file order): a whole file
//! with rosbag2's own `messages` columns is read straight from its pages
//! (the direct scan: the table's b-tree walked in order through a memory
//! map, payloads borrowed from it), and SQLite takes over from the last row
//! at anything unusual; otherwise SQLite queries a batch at a time (`WHERE
//! id >= ? ORDER BY id LIMIT n`, at most [`BATCH_ROWS`] rows or about
//! [`BATCH_BYTES`] of payload), copied into one reused buffer. A file whose
//! rows are not in time order (rows inserted topic by topic, or by
//! interleaved writers) is read through SQLite in `ORDER BY timestamp, id`
//! (`timed.rs`: keyset batches along the index, into the same buffer;
//! equal timestamps in id order), and [`Db3Reader::time_order`] says which
//! files were read how. A file whose check met damage before it saw any
//! disorder is read in id order (its order unknown), and so is one without
//! a timestamp index whose table SQLite cannot read whole to sort it.
//!
//! Damage: when SQLite fails mid-scan (“database disk image is malformed”,
//! a file cut short), the error is noted naming the file and id, and reading
//! resumes at the first readable id past the bad rows, found by probing
//! (`WHERE id >= s LIMIT 1` for growing `s`, then bisection); read in time
//! order, past the one row whose table page failed when the index still
//! names it, else at the first readable time past a damaged stretch of the
//! index, found the same way (see `timed.rs`). Each range
//! skipped counts in [`Damage::row_ranges_skipped`]; the rows lost in
//! [`Damage::messages_lost`]: from the file's row count (`count(*)`, often
//! still answerable from the timestamp index; taken at open, or for a file
//! the direct scan can read when its reading ends: the rows read if the
//! scan read the whole b-tree, else `count(*)` then; for a file read in time
//! order, the rows its order check counted) when it is known, else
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

use crate::container::{self, ChannelInfo, Container, Damage, Format, RawMessage};
use crate::error::{RecordError, Result};
use crate::order::TimeOrder;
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
    /// The direct scan of the first file, its map opened for the order
    /// check at open (other files are mapped again when they are read).
    pages: Option<FastScan>,
    /// Whether its rows are in time order in id order (checked at open).
    order: TimeOrder,
    /// The root page of its index on `timestamp` (read in time order along it).
    index: Option<u32>,
}

impl FileMeta {
    /// Read in timestamp order through SQLite: its rows are not in time
    /// order in id order (and SQLite can sort them).
    fn by_time(&self) -> bool {
        self.order.method == crate::order::OrderMethod::Query
    }
}

/// Reading state of the current file.
struct Cursor {
    file: usize,
    conn: Connection,
    /// The next id to ask for; `None` once the file is done (read in time
    /// order: `Some` until then).
    next_id: Option<i64>,
    /// Rows SQLite returned, usable or not.
    rows_seen: u64,
    /// Rows counted lost by ids skipped (replaced by the row count at the end).
    lost_by_id: u64,
    probes: u32,
    /// The direct scan of the table's pages while it meets nothing unusual.
    fast: Option<FastScan>,
    /// Where a file read in time order is (`None`: read in id order).
    time: Option<TimeKey>,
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

impl Container for Db3Reader {
    fn formats() -> &'static [Format] {
        &[Format::Rosbag2Sqlite3]
    }

    /// A file with SQLite's magic; a rosbag2 folder whose storage is `sqlite3`.
    fn sniff(probe: &container::Probe<'_>) -> Option<Format> {
        let found = match probe {
            container::Probe::File { head, .. } => is_sqlite(head),
            container::Probe::Folder(dir) => storage_of_folder(dir).as_deref() == Some("sqlite3"),
        };
        found.then_some(Format::Rosbag2Sqlite3)
    }

    fn open(path: &Path, _: Format) -> Result<Self> {
        Db3Reader::open(path)
    }

    #[inline]
    fn next_raw(&mut self) -> Option<RawMessage<'_>> {
        self.next_message()
    }

    /// Whether the bag's rows are in time order in id order, and how they
    /// are read, decided at open for each file (see the module doc) and
    /// combined over the files ([`TimeOrder::combine`]). For sqlite3 the
    /// "chunks" are rows: `chunks` counts the rows (those the check read,
    /// when it could not finish); `overlapping_chunks` the rows with a
    /// timestamp earlier than a row before them in the file (id order);
    /// `max_overlap` the most rows pairwise out of order: the longest run
    /// of rows, in id order, each at an earlier time than the one before
    /// it (1 when in order; a bag written topic by topic over one span
    /// gives its number of topics; counted up to 1024).
    /// `method` is [`OrderMethod::FileOrder`] (the id path) or
    /// [`OrderMethod::Query`] (timestamp order through SQLite).
    /// `time_ordered` is `None` when the check met damage before it saw
    /// disorder; such a file is read in id order, and so is one without a
    /// timestamp index whose table the check could not read whole
    /// (`Some(false)` with [`OrderMethod::FileOrder`]): what comes late is
    /// counted by the reader above ([`TimeOrder::late_messages`]).
    ///
    /// [`OrderMethod::FileOrder`]: crate::order::OrderMethod::FileOrder
    /// [`OrderMethod::Query`]: crate::order::OrderMethod::Query
    fn time_order(&self) -> TimeOrder {
        self.files.iter().map(|f| f.order).reduce(TimeOrder::combine).unwrap_or_default()
    }

    /// What has been lost so far (complete once iteration has ended).
    fn damage(&self) -> &Damage {
        &self.damage
    }

    fn damage_mut(&mut self) -> &mut Damage {
        &mut self.damage
    }

    /// Every topic of the bag's files, with its type.
    fn topics(&self) -> &BTreeMap<String, String> {
        &self.topics
    }

    fn files(&self) -> Vec<PathBuf> {
        self.paths.clone()
    }
}

impl Db3Reader {
    /// The next message, or `None` at the end of the last file.
    fn next_message(&mut self) -> Option<RawMessage<'_>> {
        let (id, timestamp, file, channel, at) = loop {
            let (id, timestamp, file, channel, at) = loop {
                if let Some(step) = self.fast_step() {
                    match step {
                        Fast::Row { id, topic_id, timestamp, data } => {
                            let cur = self.cur.as_mut().expect("a fast scan has a cursor");
                            match cur.time.as_mut() {
                                None => id_gap(cur.next_id, &mut cur.lost_by_id, &self.files[cur.file].path, id, &mut self.damage),
                                Some(key) => key.delivered(timestamp, id),
                            }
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

    /// The `schema` table's version of the first file (rosbag2 storage
    /// schema; absent in the oldest bags).
    pub fn schema_version(&self) -> Option<i64> {
        self.schema_version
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
        Some(if fast.by_time.is_some() { fast.next_by_time(&mut self.overflow) } else { fast.next(&mut self.overflow) })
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
            if cur.time.is_some() {
                fill_by_time(cur, meta, &mut self.batch, self.batch_rows, &mut self.damage);
            } else {
                fill_batch(cur, meta, &mut self.batch, self.batch_rows, &mut self.damage);
            }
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
            let time = meta.by_time().then(TimeKey::default);
            let mapped = meta.pages.take();
            let fast = match (meta.fast_root.filter(|_| self.direct), &time, meta.index) {
                (Some(root), None, _) => mapped.or_else(|| FastScan::open(&meta.path, root)),
                // Read in time order: along the index, straight from the pages too.
                (Some(root), Some(_), Some(index)) => FastScan::open(&meta.path, root).map(|mut scan| {
                    scan.by_time = Some(Box::new(TimeScan::new(&scan, index, root)));
                    scan
                }),
                _ => None,
            };
            self.cur = Some(Cursor { file: i, conn, next_id, rows_seen: 0, lost_by_id: 0, probes: 0, fast, time });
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
mod order;
mod pages;
#[cfg(test)]
mod tests;
mod timed;
mod timescan;

use batch::*;
use open::*;
use order::*;
use pages::*;
use timed::*;
use timescan::*;
