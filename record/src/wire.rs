//! Bounded parsing of the MCAP records the reader needs. Every length read
//! from the file is checked against the bytes actually present before it is
//! used, so a hostile length fails with an error and allocates nothing
//! (the `mcap` crate's parsers reserve a string's claimed length up front).

use std::collections::BTreeMap;

/// MCAP magic, at the start and end of a file.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Record opcodes (MCAP spec).
pub mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const DATA_END: u8 = 0x0F;
}

/// A parse failure: what was being read.
#[derive(Debug, Clone, PartialEq)]
pub struct WireError(pub String);

pub type WireResult<T> = Result<T, WireError>;

/// A little-endian cursor over a record body.
pub struct Cursor<'a> {
    rest: &'a [u8],
    what: &'static str,
}

impl<'a> Cursor<'a> {
    pub fn new(body: &'a [u8], what: &'static str) -> Self {
        Cursor { rest: body, what }
    }
    pub fn rest(&self) -> &'a [u8] {
        self.rest
    }
    pub fn bytes(&mut self, n: u64) -> WireResult<&'a [u8]> {
        if n > self.rest.len() as u64 {
            return Err(WireError(format!("{}: field of {n} bytes but only {} remain", self.what, self.rest.len())));
        }
        let (head, tail) = self.rest.split_at(n as usize);
        self.rest = tail;
        Ok(head)
    }
    fn array<const N: usize>(&mut self) -> WireResult<[u8; N]> {
        Ok(self.bytes(N as u64)?.try_into().expect("length checked"))
    }
    pub fn u16(&mut self) -> WireResult<u16> {
        self.array().map(u16::from_le_bytes)
    }
    pub fn u32(&mut self) -> WireResult<u32> {
        self.array().map(u32::from_le_bytes)
    }
    pub fn u64(&mut self) -> WireResult<u64> {
        self.array().map(u64::from_le_bytes)
    }
    pub fn string(&mut self) -> WireResult<&'a str> {
        let n = self.u32()?;
        let b = self.bytes(u64::from(n))?;
        std::str::from_utf8(b).map_err(|_| WireError(format!("{}: string is not UTF-8", self.what)))
    }
    pub fn string_map(&mut self) -> WireResult<BTreeMap<String, String>> {
        let n = self.u32()?;
        let mut inner = Cursor::new(self.bytes(u64::from(n))?, self.what);
        let mut map = BTreeMap::new();
        while !inner.rest.is_empty() {
            let k = inner.string()?.to_string();
            let v = inner.string()?.to_string();
            map.insert(k, v);
        }
        Ok(map)
    }
}

/// A Schema record.
#[derive(Debug, Clone, PartialEq)]
pub struct Schema<'a> {
    pub id: u16,
    pub name: &'a str,
    pub encoding: &'a str,
    pub data: &'a [u8],
}

pub fn schema(body: &[u8]) -> WireResult<Schema<'_>> {
    let mut c = Cursor::new(body, "schema record");
    let id = c.u16()?;
    let name = c.string()?;
    let encoding = c.string()?;
    let n = c.u32()?;
    Ok(Schema { id, name, encoding, data: c.bytes(u64::from(n))? })
}

/// A Channel record.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel<'a> {
    pub id: u16,
    pub schema_id: u16,
    pub topic: &'a str,
    pub message_encoding: &'a str,
    pub metadata: BTreeMap<String, String>,
}

pub fn channel(body: &[u8]) -> WireResult<Channel<'_>> {
    let mut c = Cursor::new(body, "channel record");
    Ok(Channel { id: c.u16()?, schema_id: c.u16()?, topic: c.string()?, message_encoding: c.string()?, metadata: c.string_map()? })
}

/// A Message record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Message<'a> {
    pub channel_id: u16,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: &'a [u8],
}

pub fn message(body: &[u8]) -> WireResult<Message<'_>> {
    let mut c = Cursor::new(body, "message record");
    Ok(Message { channel_id: c.u16()?, sequence: c.u32()?, log_time: c.u64()?, publish_time: c.u64()?, data: c.rest() })
}

/// A Metadata record.
pub fn metadata(body: &[u8]) -> WireResult<(String, BTreeMap<String, String>)> {
    let mut c = Cursor::new(body, "metadata record");
    Ok((c.string()?.to_string(), c.string_map()?))
}

/// A Chunk record's header; `header_len` counts the bytes before the records.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkHeader {
    pub message_start_time: u64,
    pub message_end_time: u64,
    pub uncompressed_size: u64,
    pub uncompressed_crc: u32,
    pub compression: String,
    pub compressed_size: u64,
    pub header_len: u64,
}

/// Parse a chunk header from the bytes following the record's opcode and length.
pub fn chunk_header(body: &[u8]) -> WireResult<ChunkHeader> {
    let mut c = Cursor::new(body, "chunk header");
    let message_start_time = c.u64()?;
    let message_end_time = c.u64()?;
    let uncompressed_size = c.u64()?;
    let uncompressed_crc = c.u32()?;
    let compression = c.string()?.to_string();
    let compressed_size = c.u64()?;
    let header_len = (body.len() - c.rest().len()) as u64;
    Ok(ChunkHeader { message_start_time, message_end_time, uncompressed_size, uncompressed_crc, compression, compressed_size, header_len })
}

/// A record: opcode, body, bytes used including opcode and length.
pub type Record<'a> = (u8, &'a [u8], usize);

/// Split `data` into the next record: (opcode, body, bytes used). `None` if
/// fewer than 9 bytes remain; `Err` (with the claimed length) if the body runs
/// past the end.
pub fn next_record(data: &[u8]) -> Option<Result<Record<'_>, u64>> {
    let (&[opcode], rest) = data.split_first_chunk::<1>()?;
    let (len, rest) = rest.split_first_chunk::<8>()?;
    let len = u64::from_le_bytes(*len);
    if len > rest.len() as u64 {
        return Some(Err(len));
    }
    Some(Ok((opcode, &rest[..len as usize], 9 + len as usize)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_string_claiming_4_gib_is_an_error() {
        let mut body = vec![1, 0];
        body.extend_from_slice(&u32::MAX.to_le_bytes());
        body.extend_from_slice(b"abc");
        let e = schema(&body).unwrap_err();
        assert!(e.0.contains("4294967295 bytes"), "{e:?}");
    }

    #[test]
    fn a_record_longer_than_the_data_reports_its_claim() {
        let mut data = vec![op::CHUNK];
        data.extend_from_slice(&u64::MAX.to_le_bytes());
        data.extend_from_slice(&[0; 20]);
        assert_eq!(next_record(&data), Some(Err(u64::MAX)));
        assert_eq!(next_record(&data[..5]), None);
    }

    #[test]
    fn channel_with_metadata_parses() {
        let mut body = Vec::new();
        body.extend_from_slice(&7u16.to_le_bytes());
        body.extend_from_slice(&2u16.to_le_bytes());
        for s in ["/cf_a/pose", "cdr"] {
            body.extend_from_slice(&(s.len() as u32).to_le_bytes());
            body.extend_from_slice(s.as_bytes());
        }
        let mut map = Vec::new();
        for s in ["k", "v"] {
            map.extend_from_slice(&(s.len() as u32).to_le_bytes());
            map.extend_from_slice(s.as_bytes());
        }
        body.extend_from_slice(&(map.len() as u32).to_le_bytes());
        body.extend_from_slice(&map);
        let c = channel(&body).unwrap();
        assert_eq!((c.id, c.schema_id, c.topic, c.message_encoding), (7, 2, "/cf_a/pose", "cdr"));
        assert_eq!(c.metadata["k"], "v");
    }
}

/// A map keyed by MCAP schema or channel id. Looked up once per message:
/// the ids are small integers the file chose, so they are spread by one
/// multiplication (Fibonacci hashing) rather than SipHash, which was 2 % of
/// a replay of poses.
pub(crate) type IdMap<V> = std::collections::HashMap<u16, V, std::hash::BuildHasherDefault<IdHasher>>;

/// [`IdMap`] for a ROS 1 bag's connection ids (u32, small integers too).
pub(crate) type ConnMap<V> = std::collections::HashMap<u32, V, std::hash::BuildHasherDefault<IdHasher>>;

/// The hasher of [`IdMap`]: the id times 2⁶⁴/φ.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct IdHasher(u64);

impl std::hash::Hasher for IdHasher {
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 << 8 | u64::from(*b)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        }
    }
    fn write_u16(&mut self, id: u16) {
        self.0 = u64::from(id).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn write_u32(&mut self, id: u32) {
        self.0 = u64::from(id).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}
