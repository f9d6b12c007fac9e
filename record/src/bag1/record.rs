//! The records of a ROS 1 bag (format 2.0), parsed from a byte slice with no
//! I/O. A record is `header_len: u32`, a header of fields (`len: u32`,
//! `name=value`), `data_len: u32`, data; all little-endian. Every length is
//! checked against the bytes given; nothing here allocates.

use std::collections::BTreeMap;

use crate::container::ChannelInfo;
use crate::container::MAX_CHUNK_BYTES;

/// The bag's first 13 bytes.
pub const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// Record opcodes (the header's `op` field).
pub(crate) mod op {
    pub const MESSAGE: u8 = 0x02;
    pub const BAG_HEADER: u8 = 0x03;
    pub const INDEX_DATA: u8 = 0x04;
    pub const CHUNK: u8 = 0x05;
    pub const CHUNK_INFO: u8 = 0x06;
    pub const CONNECTION: u8 = 0x07;
}

/// Largest record header taken as plausible when resynchronising (real ones
/// are under a kilobyte: the definition is in a connection's data).
const PLAUSIBLE_HEADER: usize = 1 << 16;

/// The fields of a record header or of a connection's data, first
/// occurrence of each name kept: the bytes, checked once by [`Fields::parse`]
/// and scanned for a name when asked (a header has a handful of fields; a
/// table of them, moved with every record, was a fifth of reading a bag).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fields<'a> {
    bytes: &'a [u8],
    /// The `op` field's value, found by the parse (every record is asked).
    op: Option<&'a [u8]>,
}

fn take_u32(b: &[u8]) -> Option<(u32, &[u8])> {
    let (head, rest) = b.split_first_chunk::<4>()?;
    Some((u32::from_le_bytes(*head), rest))
}

/// A field's name and value.
type Field<'a> = (&'a [u8], &'a [u8]);

/// The first field of `b` as (name, value), and the bytes after it.
fn split_field(b: &[u8]) -> Result<(Field<'_>, &[u8]), String> {
    let (len, rest) = take_u32(b).ok_or("a field length is cut")?;
    if len as usize > rest.len() {
        return Err(format!("a field claims {len} bytes, {} remain", rest.len()));
    }
    let (field, rest) = rest.split_at(len as usize);
    let eq = field.iter().position(|&c| c == b'=').ok_or("a field has no '='")?;
    Ok(((&field[..eq], &field[eq + 1..]), rest))
}

/// A message record's header as both ROS 1 writers lay it out (the genuine
/// `rosbag` and rosbags): `op=\x02`, `conn=` 4 bytes, `time=` 8 bytes, in
/// that order, nothing else. Every message of a bag has it, so its fields
/// are read at their offsets rather than walked (the walk was a fifth of
/// reading a ROS 1 bag); any other header is walked.
const STANDARD_MESSAGE_HEADER: usize = 38;

/// `conn` and `time` of a header laid out as [`STANDARD_MESSAGE_HEADER`]
/// says; `None` for any other.
#[inline]
fn standard_message_header(h: &[u8]) -> Option<([u8; 4], [u8; 8])> {
    let h: &[u8; STANDARD_MESSAGE_HEADER] = h.try_into().ok()?;
    let standard = h[..8] == *b"\x04\0\0\0op=\x02" && h[8..17] == *b"\x09\0\0\0conn=" && h[21..30] == *b"\x0d\0\0\0time=";
    standard.then(|| (h[17..21].try_into().expect("4 bytes"), h[30..38].try_into().expect("8 bytes")))
}

impl<'a> Fields<'a> {
    /// Parse `b` as fields; every byte must belong to one.
    pub fn parse(bytes: &'a [u8]) -> Result<Fields<'a>, String> {
        if standard_message_header(bytes).is_some() {
            return Ok(Fields { bytes, op: Some(&bytes[7..8]) });
        }
        let (mut b, mut op) = (bytes, None);
        while !b.is_empty() {
            let ((name, value), rest) = split_field(b)?;
            if name == b"op" && op.is_none() {
                op = Some(value);
            }
            b = rest;
        }
        Ok(Fields { bytes, op })
    }

    /// Every field, in order.
    fn iter(&self) -> impl Iterator<Item = Field<'a>> {
        let mut b = self.bytes;
        std::iter::from_fn(move || {
            let (field, rest) = split_field(b).ok()?;
            b = rest;
            Some(field)
        })
    }

    fn get_bytes(&self, name: &[u8]) -> Option<&'a [u8]> {
        self.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }

    pub fn get(&self, name: &str) -> Option<&'a [u8]> {
        self.get_bytes(name.as_bytes())
    }

    fn fixed<const N: usize>(&self, name: &str) -> Result<[u8; N], String> {
        fixed(name, self.get(name))
    }

    pub fn u32(&self, name: &str) -> Result<u32, String> {
        self.fixed::<4>(name).map(u32::from_le_bytes)
    }

    pub fn u64(&self, name: &str) -> Result<u64, String> {
        self.fixed::<8>(name).map(u64::from_le_bytes)
    }

    pub fn string(&self, name: &str) -> Result<String, String> {
        let v = self.get(name).ok_or_else(|| format!("no {name} field"))?;
        Ok(String::from_utf8_lossy(v).into_owned())
    }

    pub fn op(&self) -> Result<u8, String> {
        fixed::<1>("op", self.op).map(|b| b[0])
    }
}

/// The value of the field `name`, if found, as `N` bytes.
fn fixed<const N: usize>(name: &str, value: Option<&[u8]>) -> Result<[u8; N], String> {
    let v = value.ok_or_else(|| format!("no {name} field"))?;
    v.try_into().map_err(|_| format!("field {name} has {} bytes, expected {N}", v.len()))
}

/// A ROS time (u32 sec, u32 nsec) as nanoseconds.
fn ros_time_ns(b: [u8; 8]) -> u64 {
    let sec = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    let nsec = u32::from_le_bytes([b[4], b[5], b[6], b[7]]);
    u64::from(sec) * 1_000_000_000 + u64::from(nsec)
}

/// One record. `len` is its whole length in the bytes parsed (for a cut
/// record: every byte that was left); `data_at` is where its data starts.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Record<'a> {
    pub op: u8,
    pub fields: Fields<'a>,
    pub data: &'a [u8],
    pub data_at: usize,
    pub len: usize,
}

/// What starts at a position.
#[derive(Debug)]
pub(crate) enum Next<'a> {
    Record(Record<'a>),
    /// The header parsed but the data runs past the end: `data` is what is present.
    Cut(Record<'a>),
    /// No record: the text says why.
    Bad(String),
}

/// Parse the record at the start of `b`.
pub(crate) fn next_record(b: &[u8]) -> Next<'_> {
    let Some((header_len, rest)) = take_u32(b) else {
        return Next::Bad(format!("a record header length is cut ({} bytes left)", b.len()));
    };
    let header_len = header_len as usize;
    if header_len > rest.len() {
        return Next::Bad(format!("a record header claims {header_len} bytes, {} remain", rest.len()));
    }
    let (header, rest) = rest.split_at(header_len);
    let fields = match Fields::parse(header) {
        Ok(f) => f,
        Err(e) => return Next::Bad(format!("bad record header: {e}")),
    };
    let op = match fields.op() {
        Ok(op) => op,
        Err(e) => return Next::Bad(format!("bad record header: {e}")),
    };
    let data_at = 4 + header_len + 4;
    let Some((data_len, rest)) = take_u32(rest) else {
        return Next::Cut(Record { op, fields, data: &[], data_at: b.len(), len: b.len() });
    };
    let data_len = data_len as usize;
    if data_len > rest.len() {
        return Next::Cut(Record { op, fields, data: rest, data_at, len: b.len() });
    }
    Next::Record(Record { op, fields, data: &rest[..data_len], data_at, len: data_at + data_len })
}

/// The bag header record (op 0x03).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BagHeader {
    pub index_pos: u64,
    pub conn_count: u32,
    pub chunk_count: u32,
}

pub(crate) fn bag_header(f: &Fields) -> Result<BagHeader, String> {
    Ok(BagHeader { index_pos: f.u64("index_pos")?, conn_count: f.u32("conn_count")?, chunk_count: f.u32("chunk_count")? })
}

/// A chunk's compression and uncompressed size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChunkHeader<'a> {
    pub compression: &'a [u8],
    pub size: u32,
}

pub(crate) fn chunk_header<'a>(f: &Fields<'a>) -> Result<ChunkHeader<'a>, String> {
    let compression = f.get("compression").ok_or("no compression field")?;
    Ok(ChunkHeader { compression, size: f.u32("size")? })
}

/// A message data record's connection id and record time (ns).
pub(crate) fn message_header(f: &Fields) -> Result<(u32, u64), String> {
    if let Some((conn, time)) = standard_message_header(f.bytes) {
        return Ok((u32::from_le_bytes(conn), ros_time_ns(time)));
    }
    // One walk for both (the first of each name, as `Fields::get`): every
    // message of a bag is asked.
    let (mut conn, mut time) = (None, None);
    for (name, value) in f.iter() {
        match name {
            b"conn" if conn.is_none() => conn = Some(value),
            b"time" if time.is_none() => time = Some(value),
            _ => continue,
        }
        if conn.is_some() && time.is_some() {
            break;
        }
    }
    Ok((fixed::<4>("conn", conn).map(u32::from_le_bytes)?, fixed::<8>("time", time).map(ros_time_ns)?))
}

/// A connection record (op 0x07): its id and the channel it defines. The
/// header's `topic` is the topic; the data holds `type`, `md5sum`,
/// `message_definition` and optionally `callerid` and `latching`.
pub(crate) fn connection(f: &Fields, data: &[u8]) -> Result<(u32, ChannelInfo), String> {
    let conn = f.u32("conn")?;
    let topic = f.string("topic")?;
    let d = Fields::parse(data).map_err(|e| format!("connection {conn}: {e}"))?;
    let schema_name = d.string("type").map_err(|e| format!("connection {conn}: {e}"))?;
    let definition = d.get("message_definition").unwrap_or_default();
    let mut metadata = BTreeMap::new();
    for key in ["md5sum", "callerid", "latching"] {
        if let Some(v) = d.get(key) {
            metadata.insert(key.to_string(), String::from_utf8_lossy(v).into_owned());
        }
    }
    let info =
        ChannelInfo { topic, message_encoding: "ros1".into(), metadata, schema_name, schema_encoding: "ros1msg".into(), schema_data: definition.to_vec() };
    Ok((conn, info))
}

/// A chunk info record (op 0x06): where its chunk record starts, the time
/// range of its messages (ns) and how many it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ChunkInfo {
    pub chunk_pos: u64,
    pub start_ns: u64,
    pub end_ns: u64,
    /// The sum of its per-connection counts.
    pub messages: u64,
}

/// A chunk info record's header fields (`ver` 1, `chunk_pos`, `start_time`,
/// `end_time`, `count`) and data (`count` pairs of connection id, message
/// count).
pub(crate) fn chunk_info(f: &Fields, data: &[u8]) -> Result<ChunkInfo, String> {
    let ver = f.u32("ver")?;
    if ver != 1 {
        return Err(format!("chunk info version {ver}"));
    }
    let chunk_pos = f.u64("chunk_pos")?;
    let (start_ns, end_ns) = (f.fixed::<8>("start_time").map(ros_time_ns)?, f.fixed::<8>("end_time").map(ros_time_ns)?);
    let count = f.u32("count")? as usize;
    if data.len() / 8 != count || !data.len().is_multiple_of(8) {
        return Err(format!("chunk info lists {count} connections in {} bytes", data.len()));
    }
    let messages = data.chunks_exact(8).map(|e| u64::from(u32::from_le_bytes([e[4], e[5], e[6], e[7]]))).sum();
    Ok(ChunkInfo { chunk_pos, start_ns, end_ns, messages })
}

/// Whether an index data record (op 0x04) is well formed.
fn index_data_ok(f: &Fields, data: &[u8]) -> bool {
    matches!((f.u32("ver"), f.u32("conn"), f.u32("count")), (Ok(1), Ok(_), Ok(n)) if data.len() / 12 == n as usize && data.len().is_multiple_of(12))
}

/// Whether a complete record of one of `ops` that checks for its kind starts
/// at `b` (a chunk may be cut by the end). Used to resynchronise after damage.
pub(crate) fn plausible(b: &[u8], ops: &[u8]) -> bool {
    match take_u32(b) {
        Some((n, rest)) if (8..=PLAUSIBLE_HEADER).contains(&(n as usize)) && n as usize <= rest.len() => {}
        _ => return false,
    }
    let (r, cut) = match next_record(b) {
        Next::Record(r) => (r, false),
        Next::Cut(r) => (r, true),
        Next::Bad(_) => return false,
    };
    if !ops.contains(&r.op) || (cut && r.op != op::CHUNK) {
        return false;
    }
    match r.op {
        op::MESSAGE => message_header(&r.fields).is_ok(),
        op::CHUNK => chunk_header(&r.fields).is_ok_and(|h| known_compression(h.compression) && u64::from(h.size) <= MAX_CHUNK_BYTES),
        op::CONNECTION => connection(&r.fields, r.data).is_ok(),
        op::CHUNK_INFO => chunk_info(&r.fields, r.data).is_ok(),
        op::INDEX_DATA => index_data_ok(&r.fields, r.data),
        op::BAG_HEADER => bag_header(&r.fields).is_ok(),
        _ => false,
    }
}

pub(crate) fn known_compression(c: &[u8]) -> bool {
    matches!(c, b"none" | b"bz2" | b"lz4")
}

/// The first offset at or after `from` where a plausible record of `ops`
/// starts, or `b.len()`.
pub(crate) fn seek_plausible(b: &[u8], from: usize, ops: &[u8]) -> usize {
    (from..b.len()).find(|&i| plausible(&b[i..], ops)).unwrap_or(b.len())
}

/// Records that stand only at the top level of a bag, never inside a chunk.
const STRUCTURAL: &[u8] = &[op::CHUNK, op::INDEX_DATA, op::CHUNK_INFO];
/// Records looked for when resynchronising at the top level: the structural
/// ones, and the message and connection records of an uncompressed chunk.
const TOP_OPS: &[u8] = &[op::CHUNK, op::INDEX_DATA, op::CHUNK_INFO, op::MESSAGE, op::CONNECTION];
/// Records of a run checked before a message or connection record found by
/// resynchronising is believed.
const MAX_RUN: usize = 64;

/// Whether a top-level record starts at `b`: a structural record, or a run
/// of message and connection records (an uncompressed chunk's) that ends at
/// a structural record or the end of the bytes. A lone record-like sequence
/// is not enough: LZ4 literals inside compressed chunks hold verbatim copies
/// of records, and taking one would yield a message that is not one.
pub(crate) fn plausible_top(b: &[u8]) -> bool {
    if !plausible(b, TOP_OPS) {
        return false;
    }
    let mut at = 0;
    for _ in 0..MAX_RUN {
        let rest = &b[at..];
        match next_record(rest) {
            Next::Record(r) if matches!(r.op, op::MESSAGE | op::CONNECTION) && plausible(rest, &[r.op]) => at += r.len,
            Next::Record(_) => return plausible(rest, STRUCTURAL),
            Next::Cut(_) => return true,
            Next::Bad(_) => return rest.is_empty(),
        }
    }
    true
}

/// The first offset at or after `from` where [`plausible_top`] holds, or `b.len()`.
pub(crate) fn seek_top(b: &[u8], from: usize) -> usize {
    (from..b.len()).find(|&i| plausible_top(&b[i..])).unwrap_or(b.len())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub fn field(name: &str, value: &[u8]) -> Vec<u8> {
        let mut f = ((name.len() + 1 + value.len()) as u32).to_le_bytes().to_vec();
        f.extend_from_slice(name.as_bytes());
        f.push(b'=');
        f.extend_from_slice(value);
        f
    }

    pub fn record(fields: &[(&str, &[u8])], data: &[u8]) -> Vec<u8> {
        let header: Vec<u8> = fields.iter().flat_map(|(n, v)| field(n, v)).collect();
        let mut r = (header.len() as u32).to_le_bytes().to_vec();
        r.extend_from_slice(&header);
        r.extend_from_slice(&(data.len() as u32).to_le_bytes());
        r.extend_from_slice(data);
        r
    }

    #[test]
    fn a_record_parses_and_its_cut_prefixes_do_not() {
        let time = [1, 0, 0, 0, 2, 0, 0, 0];
        let r = record(&[("op", &[op::MESSAGE]), ("conn", &7u32.to_le_bytes()), ("time", &time)], b"payload");
        let Next::Record(rec) = next_record(&r) else { panic!() };
        assert_eq!((rec.op, rec.data, rec.len), (op::MESSAGE, &b"payload"[..], r.len()));
        assert_eq!(message_header(&rec.fields), Ok((7, 1_000_000_002)));
        assert!(plausible(&r, &[op::MESSAGE]) && !plausible(&r, &[op::CHUNK]));
        for cut in 0..r.len() {
            match next_record(&r[..cut]) {
                Next::Record(_) => panic!("cut at {cut} parsed whole"),
                Next::Cut(c) => assert_eq!(c.len, cut),
                Next::Bad(_) => {}
            }
            assert!(!plausible(&r[..cut], &[op::MESSAGE]));
        }
    }

    #[test]
    fn a_standard_message_header_reads_as_the_walk_reads_it() {
        // The writers' layout takes the offsets; any other order, an extra
        // field or a value of another size takes the walk, with its answer.
        let (conn, time) = (9u32.to_le_bytes(), [3, 0, 0, 0, 4, 0, 0, 0]);
        let layouts: [&[(&str, &[u8])]; 5] = [
            &[("op", &[op::MESSAGE]), ("conn", &conn), ("time", &time)],
            &[("time", &time), ("conn", &conn), ("op", &[op::MESSAGE])],
            &[("op", &[op::MESSAGE]), ("conn", &conn), ("time", &time), ("x", b"")],
            &[("op", &[op::MESSAGE]), ("conn", &conn[..3]), ("time", &[0; 9])],
            &[("op", &[op::MESSAGE]), ("conm", &conn), ("time", &time)],
        ];
        for (k, fields) in layouts.into_iter().enumerate() {
            let r = record(fields, b"d");
            let Next::Record(rec) = next_record(&r) else { panic!("layout {k}") };
            let header = &r[4..4 + u32::from_le_bytes(r[..4].try_into().unwrap()) as usize];
            assert_eq!(standard_message_header(header).is_some(), k == 0, "layout {k}");
            assert_eq!(rec.op, op::MESSAGE, "layout {k}");
            let want = if k < 3 { Ok((9, 3_000_000_004)) } else { Err(()) };
            assert_eq!(message_header(&rec.fields).map_err(|_| ()), want, "layout {k}");
        }
    }

    #[test]
    fn hostile_field_lengths_are_refused() {
        let mut r = record(&[("op", &[op::CHUNK])], b"");
        r[4..8].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(next_record(&r), Next::Bad(_)));
        assert!(matches!(next_record(&u32::MAX.to_le_bytes()), Next::Bad(_)));
        assert!(Fields::parse(&field("op", b"x")[..4]).is_err(), "a field claiming more than is left");
        assert!(Fields::parse(b"\x08\0\0\0noequals").is_err());
    }
}
