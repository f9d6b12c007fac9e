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
//! [`Damage::messages_lost`]: from the file's row count (`count(*)`, taken
//! at open, often still answerable from the timestamp index) when it is
//! known, else from the ids skipped (rosbag2's ids are consecutive). A row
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

fn sorted_files(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect();
    files.sort();
    files
}

/// The first 100 bytes (the SQLite header) of a file, or fewer if shorter.
fn read_head(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut head = Vec::with_capacity(100);
    std::fs::File::open(path)?.take(100).read_to_end(&mut head)?;
    Ok(head)
}

/// How the bag's messages are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Compression {
    None,
    /// rosbag2 `compression_mode: message`, `compression_format: zstd`.
    MessageZstd,
}

/// The compression named by a rosbag2 metadata text.
fn compression_of(path: &Path, yaml: &str) -> Result<Compression> {
    let mode = yaml_scalar(yaml, "compression_mode").unwrap_or_default().to_ascii_lowercase();
    let format = yaml_scalar(yaml, "compression_format").unwrap_or_default().to_ascii_lowercase();
    match (mode.as_str(), format.as_str()) {
        ("" | "none", _) | ("file", _) => Ok(Compression::None),
        ("message", "zstd") => Ok(Compression::MessageZstd),
        (m, f) => Err(RecordError::bad_file(path, format!("compression mode {m:?} with format {f:?} is not supported"))),
    }
}

/// `message_count` of each entry of a rosbag2 metadata text's `files:`
/// list, by `path`.
fn yaml_file_counts(yaml: &str) -> HashMap<String, u64> {
    let mut out = HashMap::new();
    let mut list = None;
    let (mut path, mut count) = (None, None);
    let mut flush = |path: &mut Option<String>, count: &mut Option<u64>| {
        if let (Some(p), Some(c)) = (path.take(), count.take()) {
            out.insert(p, c);
        }
    };
    for line in yaml.lines() {
        let indent = line.len() - line.trim_start().len();
        let t = line.trim();
        if t == "files:" {
            list = Some(indent);
            continue;
        }
        let Some(base) = list else { continue };
        if t.is_empty() {
            continue;
        }
        if indent < base || (indent == base && !t.starts_with('-')) {
            break;
        }
        let item = t.strip_prefix("- ");
        if item.is_some() {
            flush(&mut path, &mut count);
        }
        let kv = item.unwrap_or(t);
        if let Some(v) = kv.strip_prefix("path:") {
            path = Some(v.trim().trim_matches(['"', '\'']).to_string());
        } else if let Some(v) = kv.strip_prefix("message_count:") {
            count = v.trim().parse().ok();
        }
    }
    flush(&mut path, &mut count);
    out
}

/// `file:` URI of `path` for SQLite, percent-encoded.
fn file_uri(path: &Path, immutable: bool) -> String {
    #[cfg(unix)]
    let bytes = {
        use std::os::unix::ffi::OsStrExt as _;
        path.as_os_str().as_bytes().to_vec()
    };
    #[cfg(not(unix))]
    let bytes = path.to_string_lossy().replace('\\', "/").into_bytes();
    let mut uri = String::from("file:");
    for b in bytes {
        if b.is_ascii_alphanumeric() || b"/._-~".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri.push_str(if immutable { "?mode=ro&immutable=1" } else { "?mode=ro" });
    uri
}

/// Open `path` read-only. `immutable` unless a WAL beside it holds data
/// (then SQLite must read it; the connection still never writes the bag).
fn connect(path: &Path, immutable: bool) -> Result<Connection> {
    let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_URI | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let err = |e: rusqlite::Error| RecordError::bad_file(path, format!("cannot open as SQLite: {e}"));
    let conn = Connection::open_with_flags(file_uri(path, immutable), flags).map_err(err)?;
    for (cfg, on) in [
        (DbConfig::SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, true),
        // A file cut short (fewer pages than its header says) is refused as
        // corrupt unless the schema is "writable"; the connection still
        // cannot write (read-only, immutable, query_only).
        (DbConfig::SQLITE_DBCONFIG_WRITABLE_SCHEMA, true),
        (DbConfig::SQLITE_DBCONFIG_TRUSTED_SCHEMA, false),
    ] {
        conn.set_db_config(cfg, on).map_err(err)?;
    }
    // Pages are read through a memory map (no copy per page: a scan runs
    // about 1.7× faster); SQLite maps only the bytes the file has (at most
    // 2 GiB, reading the rest), so a file cut short is read safely.
    conn.execute_batch("PRAGMA query_only = ON; PRAGMA cell_size_check = ON; PRAGMA mmap_size = 1099511627776;").map_err(err)?;
    Ok(conn)
}

fn wal_has_data(path: &Path) -> bool {
    let mut wal = path.as_os_str().to_owned();
    wal.push("-wal");
    std::fs::metadata(PathBuf::from(wal)).is_ok_and(|m| m.len() > 0)
}

/// One file of the bag, checked at open.
struct FileMeta {
    path: PathBuf,
    /// The connection opened at the check, taken when reading starts.
    conn: Option<Connection>,
    /// By topic id, sorted (looked up once a message: no hashing).
    channels: Vec<(i64, Arc<ChannelInfo>)>,
    /// `count(*)` of messages, if SQLite could answer.
    count: Option<u64>,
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
            for f in reader.files.iter_mut().filter(|f| f.count.is_none()) {
                let name = f.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                if let Some(&n) = listed.get(&name) {
                    f.count = Some(n);
                    reader.damage.note(format!("{}: counted by the bag's metadata: {n} messages", f.path.display()));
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

    /// Open one file and read its definitions. Returns the file and the
    /// metadata text its `metadata` table holds, if any.
    fn check_file(&mut self, path: &Path, shared: &mut HashMap<(String, String, String, Vec<u8>), Arc<ChannelInfo>>) -> Result<(FileMeta, Option<String>)> {
        let head = read_head(path).map_err(|e| RecordError::io(path, e))?;
        if head.starts_with(&ZSTD_MAGIC) {
            return Err(RecordError::bad_file(path, "zstd-compressed file (rosbag2 file compression): decompress it first (zstd -d)"));
        }
        if !is_sqlite(&head) {
            let what = if head.len() < SQLITE_MAGIC.len() { "too short to be an SQLite database" } else { "not an SQLite database (bad magic)" };
            return Err(RecordError::bad_file(path, what));
        }
        if head.len() < 100 {
            return Err(RecordError::bad_file(path, "too short to be an SQLite database (header cut)"));
        }
        let have = std::fs::metadata(path).map_err(|e| RecordError::io(path, e))?.len();
        let page_size = page_size(&head);
        let want = header_file_len(&head);
        let cut_short = want.is_some_and(|w| have < w) || page_size.is_some_and(|p| have % p != 0);
        if let Some(want) = want.filter(|&w| have < w) {
            self.damage.bytes_unread += want - have;
            let text = format!("{}: file of {have} bytes, its header says {want}: cut short", path.display());
            self.damage.note(text);
        }
        let wal = wal_has_data(path);
        let (conn, tables) = match connect(path, !wal).and_then(|c| table_names(path, &c).map(|t| (c, t))) {
            Ok(ok) => ok,
            Err(e) if wal => {
                self.damage.note(format!("{}: its -wal file cannot be read ({e}); reading the main file alone", path.display()));
                let c = connect(path, true)?;
                let t = table_names(path, &c)?;
                (c, t)
            }
            Err(e) => return Err(e),
        };
        let missing: Vec<&str> = ["topics", "messages"].into_iter().filter(|t| !tables.iter().any(|n| n == t)).collect();
        if !missing.is_empty() {
            return Err(RecordError::bad_file(path, format!("an SQLite database but not a rosbag2 bag: no {} table", missing.join(" or "))));
        }
        let bad = |what: &str, e: rusqlite::Error| RecordError::bad_file(path, format!("{what}: {e}"));
        let msg_cols = column_names(&conn, "messages").map_err(|e| bad("messages table unreadable", e))?;
        if let Some(c) = ["id", "topic_id", "timestamp", "data"].into_iter().find(|c| !msg_cols.iter().any(|n| n == c)) {
            return Err(RecordError::bad_file(path, format!("messages table has no {c} column")));
        }
        let defs = if tables.iter().any(|t| t == "message_definitions") { self.definitions(path, &conn) } else { HashMap::new() };
        let topic_cols = column_names(&conn, "topics").map_err(|e| bad("topics table unreadable", e))?;
        let col = |name: &str, default: &str| {
            if topic_cols.iter().any(|n| n == name) { name.to_string() } else { format!("'{default}'") }
        };
        if let Some(c) = ["id", "name", "type"].into_iter().find(|c| !topic_cols.iter().any(|n| n == c)) {
            return Err(RecordError::bad_file(path, format!("topics table has no {c} column")));
        }
        let sql = format!(
            "SELECT id, name, type, {}, {}, {} FROM topics ORDER BY id",
            col("serialization_format", "cdr"),
            col("offered_qos_profiles", ""),
            col("type_description_hash", "")
        );
        let mut channels: Vec<(i64, Arc<ChannelInfo>)> = Vec::new();
        {
            let mut stmt = conn.prepare(&sql).map_err(|e| bad("topics table unreadable", e))?;
            let mut rows = stmt.query(()).map_err(|e| bad("topics table unreadable", e))?;
            loop {
                match rows.next() {
                    Ok(Some(row)) => {
                        let text = |i: usize| match row.get_ref(i) {
                            Ok(ValueRef::Text(t) | ValueRef::Blob(t)) => Some(String::from_utf8_lossy(t).into_owned()),
                            _ => None,
                        };
                        let (Ok(ValueRef::Integer(id)), Some(topic), Some(type_name)) = (row.get_ref(0), text(1), text(2)) else {
                            self.damage.note(format!("{}: a topics row has an unusable id, name or type; skipped", path.display()));
                            continue;
                        };
                        let format = text(3).unwrap_or_else(|| "cdr".into());
                        let mut metadata = BTreeMap::new();
                        for (key, i) in [("offered_qos_profiles", 4), ("topic_type_hash", 5)] {
                            if let Some(v) = text(i).filter(|v| !v.is_empty()) {
                                metadata.insert(key.to_string(), v);
                            }
                        }
                        let (schema_encoding, schema_data) = defs.get(&type_name).cloned().unwrap_or_else(|| (ROS2MSG.to_string(), Vec::new()));
                        let key = (topic.clone(), type_name.clone(), format.clone(), schema_data.clone());
                        let info = shared
                            .entry(key)
                            .or_insert_with(|| {
                                Arc::new(ChannelInfo {
                                    topic: topic.clone(),
                                    message_encoding: format,
                                    metadata,
                                    schema_name: type_name.clone(),
                                    schema_encoding,
                                    schema_data,
                                })
                            })
                            .clone();
                        self.topics.entry(topic).or_insert(type_name);
                        if !channels.iter().any(|c| c.0 == id) {
                            channels.push((id, info));
                        }
                    }
                    Ok(None) => break,
                    Err(e) if channels.is_empty() => return Err(bad("topics table unreadable", e)),
                    Err(e) => {
                        self.damage.note(format!("{}: topics table partly unreadable: {e}", path.display()));
                        break;
                    }
                }
            }
        }
        let one = |sql: &str| conn.query_row(sql, (), |r| r.get::<_, Option<i64>>(0));
        let count = match one("SELECT count(*) FROM messages") {
            Ok(n) => n.and_then(|n| u64::try_from(n).ok()),
            Err(e) => {
                self.damage.note(format!("{}: messages cannot be counted: {e}", path.display()));
                None
            }
        };
        let min_id = one("SELECT min(id) FROM messages").ok().flatten();
        let max_id = one("SELECT max(id) FROM messages").ok().flatten();
        if tables.iter().any(|t| t == "schema") && self.schema_version.is_none() {
            self.schema_version = one("SELECT max(schema_version) FROM schema").ok().flatten();
        }
        let stored_yaml = if tables.iter().any(|t| t == "metadata") {
            conn.query_row("SELECT metadata FROM metadata ORDER BY id DESC LIMIT 1", (), |r| r.get::<_, String>(0)).ok()
        } else {
            None
        };
        channels.sort_by_key(|c| c.0);
        let mut past_end = HashSet::new();
        if let (true, false, Some(page_size)) = (cut_short, wal_has_data(path), page_size) {
            let root = conn.query_row("SELECT rootpage FROM sqlite_master WHERE type = 'table' AND name = 'messages'", (), |r| r.get::<_, i64>(0));
            if let Ok(root) = root {
                past_end = rows_past_end(path, &head, page_size, have, root);
            }
            if !past_end.is_empty() {
                self.damage.row_ranges_skipped += 1;
                let text = format!("{}: {} rows have bytes past the end of the file (read as zeros); skipped", path.display(), past_end.len());
                self.damage.note(text);
            }
        }
        // A whole file with rosbag2's own messages table is scanned directly.
        let fast_root = if cut_short || wal_has_data(path) { None } else { direct_scan_root(&conn) };
        Ok((FileMeta { path: path.to_path_buf(), conn: Some(conn), channels, count, min_id, max_id, unknown_noted: false, past_end, fast_root }, stored_yaml))
    }

    /// `message_definitions` (schema 4+): type → (encoding, definition text).
    fn definitions(&mut self, path: &Path, conn: &Connection) -> HashMap<String, (String, Vec<u8>)> {
        let mut out = HashMap::new();
        let sql = "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions ORDER BY id";
        let res = conn.prepare(sql).and_then(|mut stmt| {
            let mut rows = stmt.query(())?;
            while let Some(row) = rows.next()? {
                let text = |i: usize| match row.get_ref(i) {
                    Ok(ValueRef::Text(t) | ValueRef::Blob(t)) => Some(t.to_vec()),
                    _ => None,
                };
                if let (Some(name), Some(enc), Some(def)) = (text(0), text(1), text(2)) {
                    let enc = String::from_utf8_lossy(&enc).into_owned();
                    let enc = if enc.is_empty() { ROS2MSG.to_string() } else { enc };
                    out.entry(String::from_utf8_lossy(&name).into_owned()).or_insert((enc, def));
                }
            }
            Ok(())
        });
        if let Err(e) = res {
            self.damage.note(format!("{}: message_definitions unreadable: {e}", path.display()));
        }
        out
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
        if let Some(count) = self.files[cur.file].count {
            let lost = count.saturating_sub(cur.rows_seen);
            self.damage.messages_lost = self.damage.messages_lost - cur.lost_by_id + lost;
        }
    }
}

/// The file length an SQLite header claims (page size × pages), when its
/// page count is valid (“version-valid-for” equals the change counter).
fn header_file_len(head: &[u8]) -> Option<u64> {
    let be32 = |at: usize| u32::from_be_bytes(head[at..at + 4].try_into().expect("4 bytes"));
    if head.len() < 100 || be32(92) != be32(24) {
        return None;
    }
    let page = match u16::from_be_bytes([head[16], head[17]]) {
        1 => 65536,
        p if p >= 512 && p.is_power_of_two() => u64::from(p),
        _ => return None,
    };
    Some(page * u64::from(be32(28))).filter(|&n| n > 0)
}

/// The page size an SQLite header gives, if valid.
fn page_size(head: &[u8]) -> Option<u64> {
    match u16::from_be_bytes([*head.get(16)?, *head.get(17)?]) {
        1 => Some(65536),
        p if p >= 512 && p.is_power_of_two() => Some(u64::from(p)),
        _ => None,
    }
}

/// An SQLite varint at the start of `b` and its length; `None` if cut.
fn varint(b: &[u8]) -> Option<(u64, usize)> {
    let mut v = 0u64;
    for i in 0..9 {
        let byte = *b.get(i)?;
        if i == 8 {
            return Some(((v << 8) | u64::from(byte), 9));
        }
        v = (v << 7) | u64::from(byte & 0x7f);
        if byte & 0x80 == 0 {
            return Some((v, i + 1));
        }
    }
    None
}

/// The row ids of the messages table (b-tree rooted at page `root`) whose
/// cell or overflow pages reach past byte `len`, the end of a file cut
/// short. SQLite reads the missing bytes as zeros without complaint when
/// they fall inside a page it can otherwise parse (the page the cut falls
/// in, an overflow page), so such rows would come back with wrong data.
/// Walks the table's pages from the file's bytes; best effort (a page that
/// does not parse is passed over: SQLite reports those itself).
fn rows_past_end(path: &Path, head: &[u8], page_size: u64, len: u64, root: i64) -> HashSet<i64> {
    use std::io::{Seek, SeekFrom};
    let mut out = HashSet::new();
    let Ok(mut file) = std::fs::File::open(path) else {
        return out;
    };
    let usable = page_size - u64::from(head[20]);
    let pages = len.div_ceil(page_size);
    // Page `n` into `buf`, zero-filled past the end of the file.
    let mut read = |n: u64, buf: &mut Vec<u8>| -> bool {
        buf.clear();
        buf.resize(page_size as usize, 0);
        let at = (n - 1) * page_size;
        let want = (len - at).min(page_size) as usize;
        file.seek(SeekFrom::Start(at)).is_ok() && file.read_exact(&mut buf[..want]).is_ok()
    };
    let (max_local, min_local) = (usable - 35, (usable - 12) * 32 / 255 - 23);
    let mut seen = HashSet::new();
    let mut stack = vec![root as u64];
    let mut buf = Vec::new();
    let mut ovfl = Vec::new();
    while let Some(n) = stack.pop() {
        if n == 0 || n > pages || !seen.insert(n) || !read(n, &mut buf) {
            continue;
        }
        let start = (n - 1) * page_size;
        let present = (len - start).min(page_size) as usize;
        let base = if n == 1 { 100 } else { 0 };
        let page = &buf[..];
        let kind = page[base];
        let cells = u16::from_be_bytes([page[base + 3], page[base + 4]]) as usize;
        let header = base + if kind == 0x05 { 12 } else { 8 };
        let pointer = |k: usize| page.get(header + 2 * k..header + 2 * k + 2).map(|b| u16::from_be_bytes([b[0], b[1]]) as usize);
        match kind {
            0x05 => {
                for k in 0..cells {
                    if let Some(child) = pointer(k).and_then(|c| page.get(c..c + 4)) {
                        stack.push(u64::from(u32::from_be_bytes(child.try_into().expect("4 bytes"))));
                    }
                }
                stack.push(u64::from(u32::from_be_bytes(page[base + 8..base + 12].try_into().expect("4 bytes"))));
            }
            0x0d => {
                for k in 0..cells {
                    let Some(c) = pointer(k).filter(|&c| c < page.len()) else {
                        continue;
                    };
                    let Some((payload, a)) = varint(&page[c..]) else {
                        continue;
                    };
                    let Some((rowid, b)) = varint(&page[c + a..]) else {
                        continue;
                    };
                    let local = if payload <= max_local {
                        payload
                    } else {
                        let k = min_local + (payload - min_local) % (usable - 4);
                        if k <= max_local { k } else { min_local }
                    };
                    let overflow = payload > local;
                    let cell_end = c + a + b + local as usize + if overflow { 4 } else { 0 };
                    let mut cut = cell_end > present;
                    if overflow && !cut {
                        let at = c + a + b + local as usize;
                        let mut next = page.get(at..at + 4).map_or(0, |p| u64::from(u32::from_be_bytes(p.try_into().expect("4 bytes"))));
                        let mut left = (payload - local).div_ceil(usable - 4);
                        while left > 0 && !cut {
                            if next == 0 || next > pages || !read(next, &mut ovfl) {
                                break; // a broken chain: SQLite reports it
                            }
                            left -= 1;
                            if next * page_size > len {
                                cut = true;
                            }
                            next = u64::from(u32::from_be_bytes(ovfl[..4].try_into().expect("4 bytes")));
                        }
                        cut |= left > 0 && next > pages;
                    }
                    if cut {
                        out.insert(rowid as i64);
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// The messages table's root page when its rows can be read straight from
/// the pages: exactly the columns `id INTEGER PRIMARY KEY` (the rowid),
/// `topic_id`, `timestamp`, `data`, in that order.
fn direct_scan_root(conn: &Connection) -> Option<u32> {
    let mut stmt = conn.prepare("PRAGMA table_info(messages)").ok()?;
    let cols: Vec<(String, String, i64)> = stmt.query_map((), |r| Ok((r.get(1)?, r.get(2)?, r.get(5)?))).ok()?.collect::<rusqlite::Result<_>>().ok()?;
    let names: Vec<&str> = cols.iter().map(|c| c.0.as_str()).collect();
    let rowid_alias = cols.first().is_some_and(|c| c.1.eq_ignore_ascii_case("INTEGER") && c.2 == 1) && cols.iter().skip(1).all(|c| c.2 == 0);
    if names != ["id", "topic_id", "timestamp", "data"] || !rowid_alias {
        return None;
    }
    let root = conn.query_row("SELECT rootpage FROM sqlite_master WHERE type = 'table' AND name = 'messages'", (), |r| r.get::<_, i64>(0)).ok()?;
    u32::try_from(root).ok().filter(|&r| r > 1)
}

/// Where a message's bytes are.
#[derive(Debug, Clone, Copy)]
enum At {
    /// Row `i` of the batch.
    Batch(usize),
    /// A byte range of the direct scan's map.
    Map(usize, usize),
    /// The overflow buffer.
    Overflow,
}

/// One step of a [`FastScan`].
enum Fast {
    Row {
        id: i64,
        topic_id: i64,
        timestamp: i64,
        data: At,
    },
    End,
    /// Something a plain rosbag2 file does not hold: SQLite takes over.
    Surprise(&'static str),
}

/// The messages of one whole, unshared file (no WAL) read straight from its
/// pages through a memory map, in rowid order, without copying: an in-order
/// walk of the table's b-tree, its cells and records decoded as SQLite's file
/// format defines them. Anything unexpected — a page or cell that does not
/// parse, ids out of order, a record that is not (NULL, integer, integer,
/// blob), a broken overflow chain — ends the walk, and SQLite reads on from
/// the last row given; so damage is always judged by SQLite.
struct FastScan {
    map: Mmap,
    page_size: usize,
    usable: usize,
    pages: u32,
    /// The root, until the walk starts.
    root: Option<u32>,
    /// Interior pages on the way down: (page, next child).
    stack: Vec<(u32, u16)>,
    /// The leaf being read: (page, next cell, cells).
    leaf: Option<(u32, u16, u16)>,
    last_id: Option<i64>,
    /// Pages entered, bounded by the file's page count (no cycles).
    entered: u32,
}

const MAX_DEPTH: usize = 40;

fn be16(b: &[u8], at: usize) -> usize {
    usize::from(u16::from_be_bytes([b[at], b[at + 1]]))
}

fn be32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Bytes of a record column of serial type `t`: `None` for types other than
/// integers, blobs and text.
fn serial_size(t: u64) -> Option<usize> {
    Some(match t {
        0 | 8 | 9 => 0,
        1..=4 => t as usize,
        5 => 6,
        6 => 8,
        t if t >= 12 => ((t - 12) / 2) as usize,
        _ => return None,
    })
}

/// A big-endian two's complement integer column.
fn serial_int(t: u64, b: &[u8]) -> i64 {
    match t {
        8 => 0,
        9 => 1,
        _ => b.iter().fold(if b[0] & 0x80 != 0 { -1i64 } else { 0 }, |v, &x| (v << 8) | i64::from(x)),
    }
}

impl FastScan {
    fn open(path: &Path, root: u32) -> Option<FastScan> {
        let file = std::fs::File::open(path).ok()?;
        // SAFETY: read-only and private to this reader; a bag is not modified
        // while it is read (as for the MCAP reader's map).
        let map = unsafe { Mmap::map(&file) }.ok()?;
        let page_size = page_size(map.get(..100)?)? as usize;
        let usable = page_size.checked_sub(usize::from(map[20]))?;
        if usable < 480 || map.len() % page_size != 0 {
            return None;
        }
        let pages = u32::try_from(map.len() / page_size).ok()?;
        Some(FastScan { map, page_size, usable, pages, root: Some(root), stack: Vec::new(), leaf: None, last_id: None, entered: 0 })
    }

    fn page(&self, n: u32) -> &[u8] {
        let start = (n as usize - 1) * self.page_size;
        &self.map[start..start + self.usable]
    }

    fn next(&mut self, overflow: &mut Vec<u8>) -> Fast {
        loop {
            if let Some((page, cell, cells)) = self.leaf {
                if cell < cells {
                    self.leaf = Some((page, cell + 1, cells));
                    return self.cell(page, cell as usize, cells as usize, overflow);
                }
                self.leaf = None;
            }
            let target = match self.root.take() {
                Some(root) => root,
                None => loop {
                    let Some(&(page, next)) = self.stack.last() else {
                        return Fast::End;
                    };
                    let p = self.page(page);
                    let cells = be16(p, 3);
                    if usize::from(next) < cells {
                        let at = be16(p, 12 + 2 * usize::from(next));
                        if at + 4 > self.usable {
                            return Fast::Surprise("interior cell out of its page");
                        }
                        let child = be32(p, at);
                        self.stack.last_mut().expect("a page").1 += 1;
                        break child;
                    }
                    if usize::from(next) == cells {
                        let child = be32(p, 8);
                        self.stack.last_mut().expect("a page").1 += 1;
                        break child;
                    }
                    self.stack.pop();
                },
            };
            if target < 2 || target > self.pages {
                return Fast::Surprise("child page out of the file");
            }
            self.entered += 1;
            if self.entered > self.pages || self.stack.len() >= MAX_DEPTH {
                return Fast::Surprise("pages entered twice");
            }
            let p = self.page(target);
            let cells = be16(p, 3);
            match p[0] {
                0x05 if 12 + 2 * cells <= self.usable => self.stack.push((target, 0)),
                0x0d if 8 + 2 * cells <= self.usable => self.leaf = Some((target, 0, cells as u16)),
                _ => return Fast::Surprise("not a table b-tree page"),
            }
        }
    }

    /// Decode cell `k` of leaf `page`.
    fn cell(&mut self, page: u32, k: usize, cells: usize, overflow: &mut Vec<u8>) -> Fast {
        let usable = self.usable;
        let base = (page as usize - 1) * self.page_size;
        let p = self.page(page);
        let at = be16(p, 8 + 2 * k);
        if at < 8 + 2 * cells || at >= usable {
            return Fast::Surprise("cell out of its page");
        }
        let Some((payload, a)) = varint(&p[at..]) else {
            return Fast::Surprise("cell cut");
        };
        let Some((rowid, b)) = varint(&p[at + a..]) else {
            return Fast::Surprise("cell cut");
        };
        let id = rowid as i64;
        if self.last_id.is_some_and(|last| id <= last) {
            return Fast::Surprise("row ids out of order");
        }
        if payload > self.map.len() as u64 {
            return Fast::Surprise("payload larger than the file");
        }
        let payload = payload as usize;
        let (max_local, min_local) = (usable - 35, (usable - 12) * 32 / 255 - 23);
        let local = if payload <= max_local {
            payload
        } else {
            let k = min_local + (payload - min_local) % (usable - 4);
            if k <= max_local { k } else { min_local }
        };
        let start = at + a + b;
        let spills = payload > local;
        if start + local + if spills { 4 } else { 0 } > usable {
            return Fast::Surprise("cell past its page");
        }
        let rec = &p[start..start + local];
        // Record: header size, then serial types (NULL id, topic_id, timestamp, data).
        let Some((header, mut h)) = varint(rec) else {
            return Fast::Surprise("record cut");
        };
        let header = header as usize;
        let mut types = [0u64; 4];
        for t in &mut types {
            let Some((v, n)) = varint(&rec[h.min(rec.len())..]) else {
                return Fast::Surprise("record header cut");
            };
            *t = v;
            h += n;
        }
        let (Some(s1), Some(s2), Some(s3)) = (serial_size(types[1]), serial_size(types[2]), serial_size(types[3])) else {
            return Fast::Surprise("record column of another type");
        };
        let ints = |t: u64| matches!(t, 1..=6 | 8 | 9);
        if h != header || types[0] != 0 || !ints(types[1]) || !ints(types[2]) || types[3] < 12 || header + s1 + s2 > local || header + s1 + s2 + s3 != payload {
            return Fast::Surprise("record is not (NULL, integer, integer, blob)");
        }
        let topic_id = serial_int(types[1], &rec[header..header + s1]);
        let timestamp = serial_int(types[2], &rec[header + s1..header + s1 + s2]);
        let off = header + s1 + s2;
        let data = if !spills {
            At::Map(base + start + off, base + start + off + s3)
        } else {
            // The blob runs on through the overflow chain.
            overflow.clear();
            overflow.extend_from_slice(&rec[off..]);
            let mut next = be32(p, start + local);
            let mut left = payload - local;
            let mut hops = 0u32;
            while left > 0 {
                hops += 1;
                if next < 2 || next > self.pages || hops > self.pages {
                    return Fast::Surprise("overflow chain out of the file");
                }
                let o = self.page(next);
                let take = left.min(usable - 4);
                overflow.extend_from_slice(&o[4..4 + take]);
                left -= take;
                next = be32(o, 0);
            }
            At::Overflow
        };
        self.last_id = Some(id);
        Fast::Row { id, topic_id, timestamp, data }
    }
}

/// The table names of a database (`type = 'table'`).
fn table_names(path: &Path, conn: &Connection) -> Result<Vec<String>> {
    let err = |e: rusqlite::Error| RecordError::bad_file(path, format!("cannot read the SQLite schema: {e}"));
    let mut stmt = conn.prepare("SELECT name FROM sqlite_master WHERE type = 'table'").map_err(err)?;
    let names = stmt.query_map((), |r| r.get::<_, String>(0)).map_err(err)?;
    names.collect::<std::result::Result<Vec<_>, _>>().map_err(err)
}

fn column_names(conn: &Connection, table: &str) -> rusqlite::Result<Vec<String>> {
    let mut stmt = conn.prepare(&format!("PRAGMA table_info({table})"))?;
    let names = stmt.query_map((), |r| r.get::<_, String>(1))?;
    names.collect()
}

/// Count the ids between the one expected and `id` as lost: rosbag2 numbers
/// its rows 1, 2, 3, … and never deletes one, so a gap is rows a damaged
/// b-tree no longer reaches (SQLite passes over such cells without an error).
/// The file's row count, when known, settles the number at the end.
fn id_gap(next_id: Option<i64>, lost_by_id: &mut u64, path: &Path, id: i64, damage: &mut Damage) {
    let Some(expected) = next_id.filter(|&n| id > n) else {
        return;
    };
    let gap = (i128::from(id) - i128::from(expected)) as u64;
    *lost_by_id += gap;
    damage.messages_lost += gap;
    damage.row_ranges_skipped += 1;
    damage.note(format!("{}: ids {expected} to {} missing (read past without an error)", path.display(), id - 1));
}

/// Copy the next rows of `cur` into `batch`; on an SQLite error, note it and
/// move `cur.next_id` past the unreadable rows (or end the file).
fn fill_batch(cur: &mut Cursor, meta: &FileMeta, batch: &mut Batch, limit: usize, damage: &mut Damage) {
    let Some(from) = cur.next_id else { return };
    let path = &meta.path;
    let mut failure = None;
    let mut fetched = 0usize;
    let mut advanced = false;
    match cur.conn.prepare(SELECT_FROM) {
        Err(e) => failure = Some(e),
        Ok(mut stmt) => match stmt.query((from, limit as i64)) {
            Err(e) => failure = Some(e),
            Ok(mut rows) => loop {
                match rows.next() {
                    Ok(Some(row)) => {
                        fetched += 1;
                        // The statement has its four columns: `_unwrap` cannot panic
                        // (and spares building a Result per column).
                        let ValueRef::Integer(id) = row.get_ref_unwrap(0) else {
                            continue;
                        };
                        if cur.next_id.is_none_or(|n| id < n) {
                            continue; // out of order: a damaged b-tree; never go back
                        }
                        advanced = true;
                        id_gap(cur.next_id, &mut cur.lost_by_id, path, id, damage);
                        cur.next_id = id.checked_add(1);
                        cur.rows_seen += 1;
                        if meta.past_end.contains(&id) {
                            damage.messages_lost += 1;
                            continue;
                        }
                        let topic_id = row.get_ref_unwrap(1);
                        let timestamp = row.get_ref_unwrap(2);
                        let data = row.get_ref_unwrap(3);
                        match (topic_id, timestamp, data) {
                            (ValueRef::Integer(topic_id), ValueRef::Integer(t), ValueRef::Blob(d) | ValueRef::Text(d)) if t >= 0 => {
                                let start = batch.data.len();
                                batch.data.extend_from_slice(d);
                                batch.rows.push(Row { id, topic_id, timestamp: t as u64, start, end: batch.data.len() });
                            }
                            _ => {
                                damage.messages_lost += 1;
                                damage.note(format!("{}: row id {id}: topic_id, timestamp or data unusable; skipped", path.display()));
                            }
                        }
                        if batch.data.len() >= BATCH_BYTES {
                            break;
                        }
                    }
                    Ok(None) => {
                        if fetched < limit {
                            cur.next_id = None;
                        }
                        break;
                    }
                    Err(e) => {
                        failure = Some(e);
                        break;
                    }
                }
            },
        },
    }
    if failure.is_none() && fetched > 0 && !advanced {
        failure = Some(rusqlite::Error::InvalidQuery); // rows, but none past `from`: treat as damage
    }
    let Some(e) = failure else { return };
    let Some(at) = cur.next_id else { return };
    let resumed = resume(cur, meta, at);
    let text = match resumed {
        Some(next) => {
            let skipped = (next as i128 - at as i128) as u64;
            if skipped > 0 {
                damage.row_ranges_skipped += 1;
            }
            cur.lost_by_id += skipped;
            damage.messages_lost += skipped;
            cur.next_id = Some(next);
            format!("{}: messages from id {at}: {e}; resumed at id {next} ({skipped} ids skipped)", path.display())
        }
        None => {
            cur.next_id = None;
            damage.row_ranges_skipped += 1;
            let skipped = meta.max_id.filter(|&m| m >= at).map(|m| (m as i128 - at as i128 + 1) as u64);
            if let Some(n) = skipped {
                cur.lost_by_id += n;
                damage.messages_lost += n;
            }
            let n = skipped.map_or("an unknown number of".to_string(), |n| n.to_string());
            format!("{}: messages from id {at}: {e}; nothing readable after it ({n} ids lost)", path.display())
        }
    };
    damage.note(text);
}

/// The first id at or after `at` whose row reads, or `None` when no
/// readable row remains (or the probe budget is spent).
fn resume(cur: &mut Cursor, meta: &FileMeta, at: i64) -> Option<i64> {
    let Ok(mut stmt) = cur.conn.prepare(SELECT_FROM) else {
        return None;
    };
    let mut spent = 0u32;
    let mut probe = |s: i64| -> Option<Probe> {
        if spent >= MAX_PROBES_PER_HOLE || cur.probes >= MAX_PROBES_PER_FILE {
            return None;
        }
        spent += 1;
        cur.probes += 1;
        let Ok(mut rows) = stmt.query((s, 1i64)) else {
            return Some(Probe::Fail);
        };
        Some(match rows.next() {
            Ok(Some(row)) => match (row.get_ref(0), row.get_ref(3)) {
                (Ok(ValueRef::Integer(id)), Ok(_)) if id >= s => Probe::Row(id),
                _ => Probe::Fail,
            },
            Ok(None) => Probe::End,
            Err(_) => Probe::Fail,
        })
    };
    // The last id worth asking for: past the largest id there is nothing.
    let end = meta.max_id.map_or(i64::MAX, |m| m.saturating_add(1));
    // Grow the step until a probe reads (or finds the end).
    let (mut lo, mut hi) = (at, at);
    let mut step: i64 = 1;
    let mut found = loop {
        match probe(hi)? {
            Probe::Fail => {
                lo = hi;
                if hi >= end {
                    return None;
                }
                // rosbag2's ids start at 1: from below, try 1 first.
                let next = if hi < 1 {
                    1
                } else {
                    let n = hi.saturating_add(step);
                    step = step.saturating_mul(2);
                    n
                };
                hi = next.min(end);
            }
            other => break other,
        }
    };
    // Narrow down to the first start that reads: (lo fails, hi reads).
    if hi > at {
        while i128::from(hi) - i128::from(lo) > 1 {
            let mid = ((i128::from(lo) + i128::from(hi)) / 2) as i64;
            match probe(mid)? {
                Probe::Fail => lo = mid,
                other => {
                    hi = mid;
                    found = other;
                }
            }
        }
    }
    match found {
        Probe::Row(id) => Some(id),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bag the way rosbag2 (Humble, schema 3) lays it out, written here.
    pub(crate) fn humble_bag(path: &Path, rows: &[(i64, i64, Vec<u8>)]) {
        let c = Connection::open(path).unwrap();
        c.execute_batch(
            "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
             INSERT INTO schema VALUES (3, 'humble');
             CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
             CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
             CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
             CREATE INDEX timestamp_idx ON messages (timestamp ASC);
             INSERT INTO topics VALUES (1, '/cf1/pose', 'geometry_msgs/msg/PoseStamped', 'cdr', '- history: 3');
             INSERT INTO topics VALUES (2, '/cf2/pose', 'geometry_msgs/msg/PoseStamped', 'cdr', '');",
        )
        .unwrap();
        let tx = c.unchecked_transaction().unwrap();
        for (topic, t, data) in rows {
            tx.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)", (topic, t, data)).unwrap();
        }
        tx.commit().unwrap();
    }

    fn read(r: &mut Db3Reader) -> Vec<(String, u64, Vec<u8>)> {
        let mut out = Vec::new();
        while let Some(m) = r.next_raw() {
            out.push((m.channel.topic.clone(), m.log_time, m.data.to_vec()));
        }
        out
    }

    #[test]
    fn magic_and_folder_storage_are_found_from_content() {
        assert!(is_sqlite(b"SQLite format 3\0\x10\x00"));
        assert!(!is_sqlite(b"SQLite format 3"));
        assert!(!is_sqlite(b"\x89MCAP0\r\n"));
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(storage_of_folder(dir.path()), None);
        // No metadata.yaml: the file's bytes decide, whatever its name.
        humble_bag(&dir.path().join("bag_0.mcap"), &[]);
        assert_eq!(storage_of_folder(dir.path()).as_deref(), Some("sqlite3"));
        std::fs::write(dir.path().join("metadata.yaml"), "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n").unwrap();
        assert_eq!(storage_of_folder(dir.path()).as_deref(), Some("mcap"));
        let e = Db3Reader::open(dir.path()).err().unwrap().to_string();
        assert!(e.contains("not sqlite3"), "{e}");
    }

    #[test]
    fn per_file_counts_are_read_from_the_metadata() {
        let y = "rosbag2_bagfile_information:\n  files:\n  - duration:\n      nanoseconds: 5\n    message_count: 26\n    path: t1_0.db3\n  - path: \"t1_1.db3\"\n    message_count: 4\n  message_count: 30\n  relative_file_paths:\n  - t1_0.db3\n";
        let c = yaml_file_counts(y);
        assert_eq!((c.get("t1_0.db3"), c.get("t1_1.db3"), c.len()), (Some(&26), Some(&4), 2));
    }

    #[test]
    fn uris_escape_what_sqlite_would_parse() {
        assert_eq!(file_uri(Path::new("/tmp/a b?#%.db3"), true), "file:/tmp/a%20b%3F%23%25.db3?mode=ro&immutable=1");
        assert_eq!(file_uri(Path::new("rel/x.db3"), false), "file:rel/x.db3?mode=ro");
    }

    #[test]
    fn a_humble_bag_streams_in_id_order_across_batches() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("odd name?#.db3");
        let rows: Vec<(i64, i64, Vec<u8>)> = (0..1000).map(|i| (1 + i % 2, 5_000 - i, vec![i as u8; (i % 7) as usize])).collect();
        humble_bag(&path, &rows);
        let mut r = Db3Reader::open(&path).unwrap().with_batch_rows(33);
        assert_eq!(r.damage().expected_messages, Some(1000));
        assert_eq!(r.schema_version(), Some(3));
        assert_eq!(r.topics_line(), "/cf1/pose (geometry_msgs/msg/PoseStamped), /cf2/pose (geometry_msgs/msg/PoseStamped)");
        let got = read(&mut r);
        // File (id) order, not timestamp order.
        let want: Vec<_> = rows.iter().map(|(t, ts, d)| (format!("/cf{t}/pose"), *ts as u64, d.clone())).collect();
        assert_eq!(got, want);
        assert!(r.damage().is_clean(), "{}", r.damage().summary());
        let m = Db3Reader::open(&path).unwrap().next_raw().map(|m| (*m.channel).clone()).unwrap();
        assert_eq!((m.message_encoding.as_str(), m.schema_encoding.as_str(), m.schema_data.len()), ("cdr", "ros2msg", 0));
        assert_eq!(m.metadata.get("offered_qos_profiles").map(String::as_str), Some("- history: 3"));
        // Never written: no journal, WAL or shm file appeared.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn the_direct_scan_and_sqlite_give_the_same_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.db3");
        // Small rows, rows of every integer width, and rows spilling onto
        // one or several overflow pages.
        let rows: Vec<(i64, i64, Vec<u8>)> = (0..3000)
            .map(|i: i64| {
                let len = match i % 50 {
                    7 => 5000,
                    13 => 20_000,
                    21 => 0,
                    _ => (i % 97) as usize,
                };
                let t = [0, 1, 127, -3, 40_000, 1 << 40, i64::MAX, 1_700_000_000_000_000_000 + i][(i % 8) as usize];
                (1 + i % 2, t.max(0), (0..len).map(|k| (k as i64 * 31 + i) as u8).collect())
            })
            .collect();
        humble_bag(&path, &rows);
        let mut direct = Db3Reader::open(&path).unwrap();
        assert!(direct.next_raw().is_some());
        assert!(direct.cur.as_ref().unwrap().fast.is_some(), "read directly");
        let mut direct = Db3Reader::open(&path).unwrap();
        let fast = read(&mut direct);
        let slow = read(&mut Db3Reader::open(&path).unwrap().direct_scan(false));
        assert_eq!(fast.len(), rows.len());
        assert_eq!(fast, slow);
        assert_eq!(fast.iter().map(|r| r.2.len()).max(), Some(20_000));
        // A direct scan that meets something unusual hands over to SQLite
        // without losing or repeating a row: here a float where topic_id is.
        let c = Connection::open(&path).unwrap();
        c.execute("UPDATE messages SET topic_id = 1.5 WHERE id = 1500", ()).unwrap();
        drop(c);
        let mut r = Db3Reader::open(&path).unwrap();
        let got = read(&mut r);
        assert_eq!(got.len(), rows.len() - 1);
        assert_eq!(r.damage().messages_lost, 1, "{}", r.damage().summary());
        assert_eq!([&got[..1499], &got[1499..]].concat(), [&slow[..1499], &slow[1500..]].concat());
    }

    #[test]
    fn unknown_topics_and_bad_rows_are_counted_not_fatal() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.db3");
        humble_bag(&path, &[(1, 10, vec![1]), (7, 11, vec![2]), (2, 12, vec![3])]);
        let c = Connection::open(&path).unwrap();
        c.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (1, -5, x'00')", ()).unwrap();
        c.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (1, 'soon', x'00')", ()).unwrap();
        drop(c);
        let mut r = Db3Reader::open(&path).unwrap();
        let got = read(&mut r);
        assert_eq!(got.iter().map(|m| m.1).collect::<Vec<_>>(), [10, 12]);
        let d = r.damage();
        assert_eq!((d.unknown_channel, d.messages_lost, d.expected_messages), (1, 2, Some(5)));
        assert!(d.errors.iter().any(|e| e.contains("b.db3") && e.contains("topic id 7")), "{:?}", d.errors);
    }

    #[test]
    fn sqlite_files_that_are_not_bags_are_one_line_errors() {
        let dir = tempfile::tempdir().unwrap();
        let cases: [(&str, &[u8], &str); 3] = [
            ("text.db3", b"hello, this is not a bag at all\n", "not an SQLite database"),
            ("short.db3", b"SQLite form", "too short"),
            ("z.db3", &[0x28, 0xb5, 0x2f, 0xfd, 0, 0], "zstd-compressed"),
        ];
        for (name, bytes, want) in cases {
            let p = dir.path().join(name);
            std::fs::write(&p, bytes).unwrap();
            let e = Db3Reader::open(&p).err().unwrap().to_string();
            assert!(e.contains(name) && e.contains(want) && !e.contains('\n'), "{e}");
        }
        let p = dir.path().join("other.db3");
        Connection::open(&p).unwrap().execute_batch("CREATE TABLE t(x); CREATE TABLE topics(id, name, type);").unwrap();
        let e = Db3Reader::open(&p).err().unwrap().to_string();
        assert!(e.contains("other.db3") && e.contains("no messages table"), "{e}");
        let e = Db3Reader::open(dir.path().join("absent.db3")).err().unwrap().to_string();
        assert!(e.contains("absent.db3"), "{e}");
    }

    #[test]
    fn a_folder_reads_its_files_in_metadata_order() {
        let dir = tempfile::tempdir().unwrap();
        humble_bag(&dir.path().join("b_0.db3"), &[(1, 1, vec![0])]);
        humble_bag(&dir.path().join("a_1.db3"), &[(2, 2, vec![1]), (1, 3, vec![2])]);
        std::fs::write(dir.path().join("notes.txt"), "x").unwrap();
        let yaml = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths:\n    - b_0.db3\n    - a_1.db3\n";
        std::fs::write(dir.path().join("metadata.yaml"), yaml).unwrap();
        let mut r = Db3Reader::open(dir.path()).unwrap();
        assert_eq!(read(&mut r).iter().map(|m| m.1).collect::<Vec<_>>(), [1, 2, 3]);
        assert_eq!(r.damage().expected_messages, Some(3));
        // Without metadata.yaml: every SQLite file, by name.
        std::fs::remove_file(dir.path().join("metadata.yaml")).unwrap();
        let mut r = Db3Reader::open(dir.path()).unwrap();
        assert_eq!(read(&mut r).iter().map(|m| m.1).collect::<Vec<_>>(), [2, 3, 1]);
    }

    #[test]
    fn message_compressed_bags_are_decompressed() {
        let dir = tempfile::tempdir().unwrap();
        let payload = b"\x00\x01\x00\x00 a payload".to_vec();
        humble_bag(&dir.path().join("c_0.db3"), &[(1, 1, zstd::encode_all(&payload[..], 3).unwrap()), (1, 2, b"not zstd".to_vec())]);
        let yaml = "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  relative_file_paths:\n  - c_0.db3\n  compression_format: zstd\n  compression_mode: MESSAGE\n";
        std::fs::write(dir.path().join("metadata.yaml"), yaml).unwrap();
        let mut r = Db3Reader::open(dir.path()).unwrap();
        let got = read(&mut r);
        assert_eq!(got, [("/cf1/pose".to_string(), 1, payload)]);
        assert_eq!(r.damage().undecodable, 1);
    }
}
