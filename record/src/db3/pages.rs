//! The SQLite file format read by hand: the header's sizes, varints, the
//! rows past a cut, and the direct scan of the `messages` b-tree through
//! the memory map.

use super::*;

/// The file length an SQLite header claims (page size × pages), when its
/// page count is valid (“version-valid-for” equals the change counter).
pub(super) fn header_file_len(head: &[u8]) -> Option<u64> {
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
pub(super) fn page_size(head: &[u8]) -> Option<u64> {
    match u16::from_be_bytes([*head.get(16)?, *head.get(17)?]) {
        1 => Some(65536),
        p if p >= 512 && p.is_power_of_two() => Some(u64::from(p)),
        _ => None,
    }
}

/// An SQLite varint at the start of `b` and its length; `None` if cut.
#[inline(always)]
pub(super) fn varint(b: &[u8]) -> Option<(u64, usize)> {
    // Most are one byte (a record's header size and serial types, small ids).
    if let Some(&byte) = b.first()
        && byte < 0x80
    {
        return Some((u64::from(byte), 1));
    }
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
pub(super) fn rows_past_end(path: &Path, head: &[u8], page_size: u64, len: u64, root: i64) -> HashSet<i64> {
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
pub(super) fn direct_scan_root(conn: &Connection) -> Option<u32> {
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
pub(super) enum At {
    /// Row `i` of the batch.
    Batch(usize),
    /// A byte range of the direct scan's map.
    Map(usize, usize),
    /// The overflow buffer.
    Overflow,
}

/// One step of a [`FastScan`].
pub(super) enum Fast {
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
pub(super) struct FastScan {
    pub(super) map: Mmap,
    pub(super) page_size: usize,
    pub(super) usable: usize,
    pub(super) pages: u32,
    /// The root, until the walk starts.
    pub(super) root: Option<u32>,
    /// Interior pages on the way down: (page, next child).
    pub(super) stack: Vec<(u32, u16)>,
    /// The leaf being read: (page, next cell, cells).
    pub(super) leaf: Option<(u32, u16, u16)>,
    pub(super) last_id: Option<i64>,
    /// Pages entered, bounded by the file's page count (no cycles).
    pub(super) entered: u32,
    /// The walk in time order, along the timestamp index, for a file whose
    /// rows are not in time order in id order (`timescan.rs`).
    pub(super) by_time: Option<Box<TimeScan>>,
}

pub(super) const MAX_DEPTH: usize = 40;

pub(super) fn be16(b: &[u8], at: usize) -> usize {
    usize::from(u16::from_be_bytes([b[at], b[at + 1]]))
}

pub(super) fn be32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Bytes of a record column of serial type `t`: `None` for types other than
/// integers, blobs and text.
pub(super) fn serial_size(t: u64) -> Option<usize> {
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
#[inline(always)]
pub(super) fn serial_int(t: u64, b: &[u8]) -> i64 {
    match t {
        8 => 0,
        9 => 1,
        // The two a bag's rows hold (a small topic id, a nanosecond stamp), whole.
        1 => i64::from(b[0] as i8),
        6 => i64::from_be_bytes(b[..8].try_into().expect("an 8-byte column")),
        _ => b.iter().fold(if b[0] & 0x80 != 0 { -1i64 } else { 0 }, |v, &x| (v << 8) | i64::from(x)),
    }
}

impl FastScan {
    pub(super) fn open(path: &Path, root: u32) -> Option<FastScan> {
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
        Some(FastScan { map, page_size, usable, pages, root: Some(root), stack: Vec::new(), leaf: None, last_id: None, entered: 0, by_time: None })
    }

    pub(super) fn page(&self, n: u32) -> &[u8] {
        let start = (n as usize - 1) * self.page_size;
        &self.map[start..start + self.usable]
    }

    // `next` and `cell` are the scan's loop, one row a call: always inlined
    // into `Db3Reader::next_raw` (left to the heuristics, they stopped
    // being so when `next_raw` grew, at 3 % more instructions a row).
    #[inline(always)]
    pub(super) fn next(&mut self, overflow: &mut Vec<u8>) -> Fast {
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
    #[inline(always)]
    pub(super) fn cell(&mut self, page: u32, k: usize, cells: usize, overflow: &mut Vec<u8>) -> Fast {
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
