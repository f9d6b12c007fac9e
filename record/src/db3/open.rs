//! Opening a bag: its files in order, the compression and per-file counts
//! its `metadata.yaml` gives, the read-only connection, and each file's
//! topics, definitions and checks.

use super::*;

pub(super) fn sorted_files(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect();
    files.sort();
    files
}

/// The first 100 bytes (the SQLite header) of a file, or fewer if shorter.
pub(super) fn read_head(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut head = Vec::with_capacity(100);
    std::fs::File::open(path)?.take(100).read_to_end(&mut head)?;
    Ok(head)
}

/// How the bag's messages are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Compression {
    None,
    /// rosbag2 `compression_mode: message`, `compression_format: zstd`.
    MessageZstd,
}

/// The compression named by a rosbag2 metadata text.
pub(super) fn compression_of(path: &Path, yaml: &str) -> Result<Compression> {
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
pub(super) fn yaml_file_counts(yaml: &str) -> HashMap<String, u64> {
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
pub(super) fn file_uri(path: &Path, immutable: bool) -> String {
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
pub(super) fn connect(path: &Path, immutable: bool) -> Result<Connection> {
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

pub(super) fn wal_has_data(path: &Path) -> bool {
    let mut wal = path.as_os_str().to_owned();
    wal.push("-wal");
    std::fs::metadata(PathBuf::from(wal)).is_ok_and(|m| m.len() > 0)
}

impl Db3Reader {
    /// Open one file and read its definitions. Returns the file and the
    /// metadata text its `metadata` table holds, if any.
    pub(super) fn check_file(
        &mut self,
        path: &Path,
        shared: &mut HashMap<(String, String, String, Vec<u8>), Arc<ChannelInfo>>,
    ) -> Result<(FileMeta, Option<String>)> {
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
        let min_id = one("SELECT min(id) FROM messages").ok().flatten();
        let max_id = one("SELECT max(id) FROM messages").ok().flatten();
        let past_end = if cut_short && !wal_has_data(path) { self.note_rows_past_end(path, &conn, &head, have) } else { HashSet::new() };
        let whole = !cut_short && !wal_has_data(path);
        // A whole file with rosbag2's own messages table is scanned directly.
        let fast_root = if whole { direct_scan_root(&conn) } else { None };
        // Its map serves the order check, and the first file's the scan too
        // (the pages the check faulted in stay mapped for it).
        let mut pages = if whole { FastScan::open(path, fast_root.unwrap_or(0)) } else { None };
        let checked = check_order(path, &conn, &mut pages, cut_short, &past_end);
        let by_time = checked.order.method == crate::order::OrderMethod::Query;
        let pages = pages.filter(|_| self.files.is_empty() && fast_root.is_some() && !by_time);
        // A file read in id order by the direct scan is counted when its
        // reading ends, if at all (see `FileMeta::count_deferred`); until
        // then rosbag2's ids (1 to n) say. One read in time order is
        // counted by its order check, when that read every row.
        let estimate = min_id.zip(max_id).and_then(|(lo, hi)| u64::try_from(i128::from(hi) - i128::from(lo) + 1).ok());
        let by_time_rows = checked.rows.filter(|_| by_time);
        let (count, count_deferred) = match (by_time_rows, fast_root, estimate) {
            (Some(rows), _, _) => (Some(rows), false),
            (None, Some(_), Some(n)) => (Some(n), true),
            _ => match count_messages(&conn, path) {
                Ok(n) => (n, false),
                Err(note) => {
                    self.damage.note(note);
                    (None, false)
                }
            },
        };
        if tables.iter().any(|t| t == "schema") && self.schema_version.is_none() {
            self.schema_version = one("SELECT max(schema_version) FROM schema").ok().flatten();
        }
        let stored_yaml = if tables.iter().any(|t| t == "metadata") {
            conn.query_row("SELECT metadata FROM metadata ORDER BY id DESC LIMIT 1", (), |r| r.get::<_, String>(0)).ok()
        } else {
            None
        };
        channels.sort_by_key(|c| c.0);
        let meta = FileMeta {
            path: path.to_path_buf(),
            conn: Some(conn),
            channels,
            count,
            count_deferred,
            listed_count: None,
            min_id,
            max_id,
            unknown_noted: false,
            past_end,
            fast_root,
            pages,
            order: checked.order,
            index: checked.index,
        };
        Ok((meta, stored_yaml))
    }

    /// The rows of a file cut short whose bytes reach past its end (see
    /// [`rows_past_end`]), noted when there are any.
    fn note_rows_past_end(&mut self, path: &Path, conn: &Connection, head: &[u8], have: u64) -> HashSet<i64> {
        let Some(page_size) = page_size(head) else {
            return HashSet::new();
        };
        let root = conn.query_row("SELECT rootpage FROM sqlite_master WHERE type = 'table' AND name = 'messages'", (), |r| r.get::<_, i64>(0));
        let past_end = root.map_or_else(|_| HashSet::new(), |root| rows_past_end(path, head, page_size, have, root));
        if !past_end.is_empty() {
            self.damage.row_ranges_skipped += 1;
            let text = format!("{}: {} rows have bytes past the end of the file (read as zeros); skipped", path.display(), past_end.len());
            self.damage.note(text);
        }
        past_end
    }

    /// `message_definitions` (schema 4+): type → (encoding, definition text).
    pub(super) fn definitions(&mut self, path: &Path, conn: &Connection) -> HashMap<String, (String, Vec<u8>)> {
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
}

/// `count(*)` of the messages table (`None`: no usable number); `Err`: the
/// note for a table SQLite cannot count.
pub(super) fn count_messages(conn: &Connection, path: &Path) -> std::result::Result<Option<u64>, String> {
    match conn.query_row("SELECT count(*) FROM messages", (), |r| r.get::<_, Option<i64>>(0)) {
        Ok(n) => Ok(n.and_then(|n| u64::try_from(n).ok())),
        Err(e) => Err(format!("{}: messages cannot be counted: {e}", path.display())),
    }
}
