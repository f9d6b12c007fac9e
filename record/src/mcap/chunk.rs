//! Chunk decoding for the reader: decompress (zstd, lz4 or none) with the output
//! bounded by the chunk's declared size and [`MAX_CHUNK_BYTES`], check size and
//! CRC, salvage a chunk cut by the end of the file; and the summary's message
//! count, read from the footer of a finished file.

use std::collections::BTreeMap;
use std::io::Read;

pub use crate::container::MAX_CHUNK_BYTES;
use crate::wire::{self, MAGIC, op};

pub(crate) struct ChunkLoad {
    pub partial: bool,
    /// Bytes of the chunk body used (header + compressed records).
    pub next: usize,
    /// An intact uncompressed chunk's records, where they lie in the body:
    /// read there, not copied (`out` is left empty).
    pub in_place: Option<std::ops::Range<usize>>,
}

/// Decompress and check a chunk body into `out`, or, when it is intact and
/// uncompressed, check it where it is ([`ChunkLoad::in_place`]). With
/// `may_be_cut`, a body shorter than its compressed size is salvaged up to
/// the cut.
pub(crate) fn decode_chunk(body: &[u8], may_be_cut: bool, out: &mut Vec<u8>) -> Result<ChunkLoad, String> {
    let header = wire::chunk_header(body).map_err(|e| e.0)?;
    let records = &body[header.header_len as usize..];
    if header.uncompressed_size > MAX_CHUNK_BYTES && header.uncompressed_size != u64::MAX {
        return Err(format!("claims {} uncompressed bytes (limit {MAX_CHUNK_BYTES})", header.uncompressed_size));
    }
    let partial = header.compressed_size > records.len() as u64;
    if partial && !may_be_cut {
        return Err(format!("compressed size {} exceeds the record ({} bytes)", header.compressed_size, records.len()));
    }
    let compressed = if partial { records } else { &records[..header.compressed_size as usize] };
    let limit = if partial { MAX_CHUNK_BYTES } else { header.uncompressed_size.min(MAX_CHUNK_BYTES) };
    out.clear();
    // What an uncompressed chunk holds: its records, at most the declared size.
    let stored = &compressed[..compressed.len().min(limit as usize)];
    let in_place = header.compression.is_empty() && !partial;
    let decoded = match header.compression.as_str() {
        "" if in_place => Ok(()),
        "" => {
            out.extend_from_slice(&compressed[..compressed.len().min(limit as usize)]);
            Ok(())
        }
        "zstd" => zstd::stream::read::Decoder::with_buffer(compressed).map_err(|e| format!("zstd: {e}")).and_then(|d| read_bounded(d, limit, out, "zstd")),
        "lz4" => read_bounded(lz4_flex::frame::FrameDecoder::new(compressed), limit, out, "lz4"),
        other => return Err(format!("unsupported compression {other:?}")),
    };
    // A cut chunk keeps what decompressed before the cut.
    if let Err(e) = decoded
        && !partial
    {
        return Err(e);
    }
    if !partial {
        let records = if in_place { stored } else { &out[..] };
        if records.len() as u64 != header.uncompressed_size {
            return Err(format!("decompressed to {} bytes, header says {}", records.len(), header.uncompressed_size));
        }
        if header.uncompressed_crc != 0 {
            let crc = crc32fast::hash(records);
            if crc != header.uncompressed_crc {
                return Err(format!("CRC mismatch (stored {:08x}, computed {crc:08x})", header.uncompressed_crc));
            }
        }
    }
    let next = header.header_len as usize + compressed.len();
    // A zeroed chunk header reads as a valid empty chunk: bytes left in the
    // record after the records field mean the header is damaged.
    if !may_be_cut && next < body.len() {
        return Err(format!("{} bytes after the chunk's records (damaged chunk header)", body.len() - next));
    }
    let start = header.header_len as usize;
    Ok(ChunkLoad { partial, next, in_place: in_place.then(|| start..start + stored.len()) })
}

/// Decompress all of `stream` into `out`, but at most `limit` + 1 bytes (one
/// more than allowed shows a size mismatch without inflating a bomb).
fn read_bounded(stream: impl Read, limit: u64, out: &mut Vec<u8>, what: &str) -> Result<(), String> {
    stream.take(limit.saturating_add(1)).read_to_end(out).map(drop).map_err(|e| format!("{what}: {e}"))
}

/// Whether `data` starts with a chunk record that decodes and checks.
pub(crate) fn plausible_chunk(data: &[u8], scratch: &mut Vec<u8>) -> bool {
    let Some(Ok((_, body, _))) = wire::next_record(data) else {
        return false;
    };
    let Ok(h) = wire::chunk_header(body) else {
        return false;
    };
    if h.uncompressed_crc == 0 || h.compressed_size > body.len() as u64 - h.header_len || h.uncompressed_size > MAX_CHUNK_BYTES {
        return false;
    }
    decode_chunk(body, false, scratch).is_ok()
}

/// A finished file's footer: where it starts, and the summary start and
/// summary offset start it names (0: none). `None` when it does not parse.
fn footer(map: &[u8]) -> Option<(usize, usize, usize)> {
    let n = map.len();
    if n < 8 + 9 + 20 + 8 || &map[n - 8..] != MAGIC {
        return None;
    }
    let start = n - 8 - 29;
    let footer = &map[start..n - 8];
    if footer[0] != op::FOOTER {
        return None;
    }
    let at = |k: usize| u64::from_le_bytes(footer[k..k + 8].try_into().expect("8 bytes")) as usize;
    Some((start, at(9), at(17)))
}

/// The summary section of a finished file (the records between the summary
/// start its footer names and the footer), if the footer parses.
pub(crate) fn summary_section(map: &[u8]) -> Option<&[u8]> {
    let (footer_start, summary_start, _) = footer(map)?;
    if summary_start == 0 || summary_start >= footer_start {
        return None;
    }
    Some(&map[summary_start..footer_start])
}

/// Where a finished file's data section ends (its Data End record is the
/// 13 bytes before): the first of the summary start, the summary offset
/// start and the footer. `None` when the footer does not parse.
pub(crate) fn data_section_end(map: &[u8]) -> Option<usize> {
    let (footer_start, summary_start, offsets_start) = footer(map)?;
    [summary_start, offsets_start].into_iter().filter(|&start| start != 0 && start < footer_start).min().or(Some(footer_start))
}

/// The records of the summary section, `(opcode, body)`, up to the first
/// that does not parse.
pub(crate) fn summary_records(map: &[u8]) -> impl Iterator<Item = (u8, &[u8])> {
    let mut rest = summary_section(map).unwrap_or_default();
    std::iter::from_fn(move || {
        let (opcode, body, used) = wire::next_record(rest)?.ok()?;
        rest = &rest[used..];
        Some((opcode, body))
    })
}

/// The metadata records the summary's metadata index points at; `None`
/// when it has none, or one of them is not a metadata record where it
/// points.
pub(crate) fn indexed_metadata(map: &[u8]) -> Option<Vec<(String, BTreeMap<String, String>)>> {
    let mut found = Vec::new();
    for (_, body) in summary_records(map).filter(|(opcode, _)| *opcode == op::METADATA_INDEX) {
        let offset = wire::Cursor::new(body, "metadata index").u64().ok()?;
        let record = map.get(usize::try_from(offset).ok()?..)?;
        let (opcode, body, _) = wire::next_record(record)?.ok()?;
        if opcode != op::METADATA {
            return None;
        }
        found.push(wire::metadata(body).ok()?);
    }
    (!found.is_empty()).then_some(found)
}

/// The message count in the summary's Statistics record, if the file is
/// finished and its footer and summary parse.
pub(crate) fn expected_messages(map: &[u8]) -> Option<u64> {
    summary_records(map).find(|(opcode, _)| *opcode == 0x0B).and_then(|(_, body)| wire::Cursor::new(body, "statistics").u64().ok())
}
