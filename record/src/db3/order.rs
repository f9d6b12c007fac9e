//! Whether a file's rows are in time order in id order, decided at open,
//! and how far from it they are.
//!
//! rosbag2 writes `CREATE INDEX timestamp_idx ON messages (timestamp ASC)`:
//! its keys are `(timestamp, rowid)`, so the rows are in time order in id
//! order exactly when the index, walked in key order, gives ascending
//! rowids. The index is walked straight from its pages through a memory map
//! (interior pages `0x02` hold keys too, leaves `0x0a`), backwards, reading
//! only each key's rowid; the map is the one the direct scan then reads, so
//! the pages the walk faults in are not faulted in again. Where that walk
//! cannot be used (no such index, a `-wal` file with data, a page that does
//! not parse), SQLite walks the index (`ORDER BY timestamp DESC, id DESC`, a
//! covering index scan; not in a file cut short, whose last index page may
//! read as zeros). The index's word that the rows are in order is taken;
//! its word that they are not is checked against the table itself, its
//! timestamps in id order through SQLite (a damaged index, a flipped rowid
//! or a key SQLite misreads, can seem out of order): the table decides.
//! Past an error the table is read on from later ids (rows with bytes past
//! the end of a file cut short are not taken); a check that could not read
//! everything still tells disorder when it saw some, else the order is
//! unknown (and the file is read in id order, as before).

use super::*;
use crate::order::{OrderMethod, TimeOrder};

/// The index's rowids in reverse key order (a covering index scan).
pub(super) const INDEX_PASS: &str = "SELECT id FROM messages ORDER BY timestamp DESC, id DESC";
/// The table's timestamps in id order, from an id on (the table's b-tree).
pub(super) const TABLE_PASS: &str = "SELECT id, timestamp FROM messages WHERE id > ?1 ORDER BY id";

/// The most streams [`Disorder`] tells apart (its `max_overlap` is capped).
pub(super) const MAX_STREAMS: usize = 1024;

/// Keys measured against ascending order, one at a time: keys in order are
/// non-decreasing. For a file the keys are its timestamps in id order, or
/// equally the bitwise complement of its rowids along the timestamp index
/// walked backwards; both count the same rows late and the same streams.
#[derive(Debug)]
pub(super) struct Disorder {
    /// Keys fed, and rows counted without a key.
    pub(super) rows: u64,
    /// Keys below the largest one before them (late rows).
    pub(super) late: u64,
    max: i64,
    /// The tails of a patience sort's non-decreasing piles, but for the top
    /// pile (whose tail is `max`), ascending: the piles are as many as the
    /// longest strictly descending subsequence of the keys.
    tails: Vec<i64>,
}

impl Default for Disorder {
    fn default() -> Disorder {
        Disorder { rows: 0, late: 0, max: i64::MIN, tails: Vec::new() }
    }
}

impl Disorder {
    #[inline(always)]
    pub(super) fn push(&mut self, key: i64) {
        self.rows += 1;
        if key >= self.max {
            self.max = key;
        } else {
            self.behind(key);
        }
    }

    /// A key below the largest so far: on the pile whose tail is the
    /// largest at or below it, or on a new pile (while fewer than
    /// [`MAX_STREAMS`]).
    #[cold]
    fn behind(&mut self, key: i64) {
        self.late += 1;
        let p = self.tails.partition_point(|&t| t <= key);
        if p > 0 {
            self.tails[p - 1] = key;
        } else if self.tails.len() + 1 < MAX_STREAMS {
            self.tails.insert(0, key);
        } else {
            self.tails[0] = key;
        }
    }

    fn streams(&self) -> u64 {
        self.tails.len() as u64 + 1
    }

    /// The order of a file measured whole.
    pub(super) fn order(&self) -> TimeOrder {
        let ordered = self.late == 0;
        TimeOrder {
            time_ordered: Some(ordered),
            chunks: self.rows,
            overlapping_chunks: self.late,
            max_overlap: self.streams(),
            method: if ordered { OrderMethod::FileOrder } else { OrderMethod::Query },
            ..TimeOrder::default()
        }
    }

    /// The order of a file measured in part (the check met an error):
    /// disorder if it saw some, else unknown (read in file order).
    fn partial_order(&self) -> TimeOrder {
        TimeOrder { time_ordered: (self.late > 0).then_some(false), ..self.order() }
    }
}

/// What the check found of one file.
pub(super) struct Checked {
    pub(super) order: TimeOrder,
    /// The file's rows, when the check counted them all.
    pub(super) rows: Option<u64>,
    /// The root page of the file's index on `timestamp`, if it has one.
    pub(super) index: Option<u32>,
}

/// Decide a file's order (see the module doc). `pages`: the file mapped,
/// when it is whole (as long as its header says, no WAL data), so that its
/// pages can be walked; dropped (unmapped) unless the index finds the rows
/// in order, before SQLite reads the table.
pub(super) fn check_order(path: &Path, conn: &Connection, pages: &mut Option<FastScan>, cut_short: bool, past_end: &HashSet<i64>) -> Checked {
    let index = timestamp_index(conn);
    let (mut order, rows) = decide(path, conn, index, pages, cut_short, past_end);
    if index.is_none() && rows.is_none() {
        // Without an index SQLite sorts by reading the whole table, which
        // here it cannot: read in id order (what comes late is counted by
        // the reader above).
        order.method = OrderMethod::FileOrder;
    }
    Checked { order, rows, index }
}

fn decide(
    path: &Path,
    conn: &Connection,
    index: Option<u32>,
    pages: &mut Option<FastScan>,
    cut_short: bool,
    past_end: &HashSet<i64>,
) -> (TimeOrder, Option<u64>) {
    let mut by_index = None;
    if let (Some(scan), Some(root)) = (pages.as_ref(), index) {
        match walk_index(scan, root) {
            Ok(d) => by_index = Some(Ok(d)),
            Err(what) => tracing::debug!("{}: timestamp index not walked ({what}); SQLite checks the order", path.display()),
        }
    }
    if by_index.is_none() && index.is_some() && !cut_short {
        by_index = Some(index_pass(conn));
    }
    // The index's word that the rows are in order is taken as it is. Its
    // word that they are not is checked against the table: a damaged index
    // (a flipped rowid, a key misread) can seem out of order.
    if let Some(Ok(d)) = &by_index
        && d.late == 0
    {
        return (d.order(), Some(d.rows));
    }
    *pages = None;
    let (table, complete) = table_pass(conn, past_end);
    if complete {
        return (table.order(), Some(table.rows));
    }
    match by_index {
        Some(Ok(d)) => (d.order(), Some(d.rows)),
        Some(Err(d)) if d.late > 0 || table.late == 0 => (d.partial_order(), None),
        _ => (table.partial_order(), None),
    }
}

/// Failed queries the table pass of a damaged file spends at most.
const MAX_TABLE_RESTARTS: u32 = 200;

/// The table's timestamps in id order (rows with bytes past the end of a
/// file cut short, or a timestamp that is no integer, counted without a
/// key), and whether every row was read. Past an error it restarts at ids
/// growing by powers of two past the last row read, so that a damaged
/// file is still measured beyond its first bad page.
pub(super) fn table_pass(conn: &Connection, past_end: &HashSet<i64>) -> (Disorder, bool) {
    let mut d = Disorder::default();
    let Ok(mut stmt) = conn.prepare(TABLE_PASS) else {
        return (d, false);
    };
    let (mut from, mut step, mut restarts) = (i64::MIN, 1i64, 0u32);
    while restarts <= MAX_TABLE_RESTARTS {
        let mut read = false;
        if let Ok(mut rows) = stmt.query([from]) {
            loop {
                match rows.next() {
                    Ok(Some(row)) => match (row.get_ref_unwrap(0), row.get_ref_unwrap(1)) {
                        // Never back (a damaged b-tree): ids only grow.
                        (ValueRef::Integer(id), time) if id > from => {
                            (from, read) = (id, true);
                            match time {
                                ValueRef::Integer(t) if !past_end.contains(&id) => d.push(t),
                                _ => d.rows += 1,
                            }
                        }
                        _ => {}
                    },
                    Ok(None) if restarts == 0 => return (d, true),
                    Ok(None) => return (d, false),
                    Err(_) => break,
                }
            }
        }
        restarts += 1;
        (from, step) = match (read, from) {
            (true, _) => (from.saturating_add(1), 2),
            // rosbag2's ids start at 1: from below, try there first.
            (false, f) if f < 0 => (0, 1),
            (false, f) => (f.saturating_add(step), step.saturating_mul(2)),
        };
    }
    (d, false)
}

/// The index's rowids through SQLite, in reverse key order (a covering
/// index scan), fed complemented; `Err` with what was measured when SQLite
/// fails before the end.
pub(super) fn index_pass(conn: &Connection) -> std::result::Result<Disorder, Disorder> {
    let mut d = Disorder::default();
    let Ok(mut stmt) = conn.prepare(INDEX_PASS) else {
        return Err(d);
    };
    let Ok(mut rows) = stmt.query(()) else { return Err(d) };
    loop {
        match rows.next() {
            Ok(Some(row)) => match row.get_ref_unwrap(0) {
                ValueRef::Integer(id) => d.push(!id),
                _ => d.rows += 1,
            },
            Ok(None) => return Ok(d),
            Err(_) => return Err(d),
        }
    }
}

/// The root page of an index on `messages (timestamp ASC)` alone (not
/// partial, binary collation), as rosbag2 and rosbags write it.
pub(super) fn timestamp_index(conn: &Connection) -> Option<u32> {
    let mut list = conn.prepare("PRAGMA index_list(messages)").ok()?;
    let names: Vec<(String, i64)> = list.query_map((), |r| Ok((r.get(1)?, r.get(4)?))).ok()?.filter_map(|r| r.ok()).collect();
    for (name, partial) in names {
        if partial != 0 {
            continue;
        }
        let Ok(mut info) = conn.prepare("SELECT name, desc, coll FROM pragma_index_xinfo(?1) WHERE key = 1") else { continue };
        let Ok(keys) = info.query_map([&name], |r| Ok((r.get::<_, Option<String>>(0)?, r.get::<_, i64>(1)?, r.get::<_, Option<String>>(2)?))) else {
            continue;
        };
        let keys: Vec<_> = keys.filter_map(|r| r.ok()).collect();
        let plain = matches!(&keys[..], [(Some(col), 0, coll)] if col == "timestamp" && coll.as_deref().is_none_or(|c| c.eq_ignore_ascii_case("BINARY")));
        if !plain {
            continue;
        }
        let root = conn.query_row("SELECT rootpage FROM sqlite_master WHERE type = 'index' AND name = ?1", [&name], |r| r.get::<_, i64>(0));
        if let Some(root) = root.ok().and_then(|r| u32::try_from(r).ok()).filter(|&r| r > 1) {
            return Some(root);
        }
    }
    None
}

/// The timestamp index rooted at `root` walked from the file's pages (the
/// map of `scan`, its own walk untouched) in reverse key order, each key's
/// rowid fed (complemented) to a [`Disorder`]; `Err` at anything unusual
/// (SQLite checks instead).
pub(super) fn walk_index(scan: &FastScan, root: u32) -> std::result::Result<Disorder, &'static str> {
    let mut d = Disorder::default();
    IndexWalk { scan, entered: 0, max_local: max_local(scan.usable) }.visit(root, 0, &mut d)?;
    Ok(d)
}

struct IndexWalk<'a> {
    scan: &'a FastScan,
    /// Pages entered, bounded by the file's page count (no cycles).
    entered: u32,
    /// The largest key payload kept on its page (larger ones overflow).
    max_local: usize,
}

impl IndexWalk<'_> {
    /// Page `n` and its subtree, right to left, each key's rowid fed.
    fn visit(&mut self, n: u32, depth: usize, d: &mut Disorder) -> std::result::Result<(), &'static str> {
        if n < 2 || n > self.scan.pages {
            return Err("child page out of the file");
        }
        self.entered += 1;
        if self.entered > self.scan.pages || depth >= MAX_DEPTH {
            return Err("pages entered twice");
        }
        let p = self.scan.page(n);
        let cells = be16(p, 3);
        match p[0] {
            0x0a if 8 + 2 * cells <= p.len() => {
                // `Disorder::push` with the count and the largest key kept
                // out of memory (the hot loop of the check).
                d.rows += cells as u64;
                let mut max = d.max;
                for ptr in p[8..8 + 2 * cells].chunks_exact(2).rev() {
                    let at = usize::from(u16::from_be_bytes([ptr[0], ptr[1]]));
                    let key = !match plain_rowid(p, at) {
                        Some(r) => r,
                        None => key_rowid(p, at, self.max_local)?,
                    };
                    if key >= max {
                        max = key;
                    } else {
                        d.behind(key);
                    }
                }
                d.max = max;
            }
            0x02 if 12 + 2 * cells <= p.len() => {
                self.visit(be32(p, 8), depth + 1, d)?;
                for k in (0..cells).rev() {
                    let at = be16(p, 12 + 2 * k);
                    if at + 4 > p.len() {
                        return Err("interior cell out of its page");
                    }
                    d.push(!key_rowid(p, at + 4, self.max_local)?);
                    self.visit(be32(p, at), depth + 1, d)?;
                }
            }
            _ => return Err("not an index b-tree page"),
        }
        Ok(())
    }
}

/// The rowid of a leaf key in the layout of a bag's keys, in a few
/// instructions: a one-byte payload size, a record header of 3 bytes (its
/// size and two one-byte serial types), an 8-byte integer timestamp (any
/// time since 1970 in ns), a rowid of 1 to 8 bytes. `None` for anything
/// else, and for a key within 20 bytes of its page's end (then
/// [`key_rowid`] decides).
#[inline(always)]
pub(super) fn plain_rowid(p: &[u8], at: usize) -> Option<i64> {
    let c: &[u8; 20] = p.get(at..at + 20)?.try_into().ok()?;
    if c[1] != 3 || c[2] != 6 {
        return None;
    }
    let id_len = match c[3] {
        t @ 1..=4 => usize::from(t),
        5 => 6,
        6 => 8,
        _ => return None,
    };
    if usize::from(c[0]) != 11 + id_len {
        return None;
    }
    // The 8 bytes ending with the rowid, its bytes sign-extended.
    let v = u64::from_be_bytes(c[4 + id_len..12 + id_len].try_into().ok()?);
    let shift = 64 - 8 * id_len as u32;
    Some(((v << shift) as i64) >> shift)
}

/// The rowid of the key whose payload starts at `at` (its size varint): a
/// record of two columns, any timestamp and an integer rowid.
pub(super) fn key_rowid(p: &[u8], at: usize, max_local: usize) -> std::result::Result<i64, &'static str> {
    const CUT: &str = "index cell cut";
    let (len, a) = varint(p.get(at..).ok_or(CUT)?).ok_or(CUT)?;
    let len = usize::try_from(len).ok().filter(|&l| l <= max_local).ok_or("index key overflows its page")?;
    let rec = p.get(at + a..at + a + len).ok_or(CUT)?;
    let (header, h1) = varint(rec).ok_or(CUT)?;
    let (t_time, h2) = varint(&rec[h1..]).ok_or(CUT)?;
    let (t_id, h3) = varint(&rec[h1 + h2..]).ok_or(CUT)?;
    if header != (h1 + h2 + h3) as u64 || !matches!(t_id, 1..=6 | 8 | 9) {
        return Err("index key is not (timestamp, rowid)");
    }
    let time_len = match t_time {
        7 => 8,
        t => serial_size(t).ok_or("index key of another type")?,
    };
    let body = h1 + h2 + h3 + time_len;
    if body + serial_size(t_id).unwrap_or(0) != len {
        return Err("index key is not (timestamp, rowid)");
    }
    Ok(serial_int(t_id, &rec[body..]))
}

/// The largest payload an index page keeps on itself (larger ones overflow).
pub(super) fn max_local(usable: usize) -> usize {
    (usable - 12) * 64 / 255 - 23
}
