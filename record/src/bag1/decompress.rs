//! A ROS 1 chunk's records, decompressed (`none`, `bz2`, `lz4`) with the output
//! bounded by the chunk's declared size and [`MAX_CHUNK_BYTES`]. roslz4 writes
//! standard LZ4 frames, read by `lz4_flex`; bz2 is read by the `bzip2` crate
//! (its pure-Rust backend).

use std::io::Read;

use super::record::ChunkHeader;
use crate::container::MAX_CHUNK_BYTES;

/// Decompress a chunk's data into `out`. A complete chunk must decompress
/// cleanly to exactly its declared size. A `cut` chunk (its data runs past
/// the end of the file) keeps whatever decompressed before the cut.
pub(crate) fn decompress(h: &ChunkHeader, data: &[u8], cut: bool, out: &mut Vec<u8>) -> Result<(), String> {
    let size = u64::from(h.size);
    if size > MAX_CHUNK_BYTES {
        return Err(format!("claims {size} uncompressed bytes (limit {MAX_CHUNK_BYTES})"));
    }
    out.clear();
    let decoded = match h.compression {
        b"none" if !cut && data.len() as u64 != size => {
            return Err(format!("holds {} bytes, header says {size}", data.len()));
        }
        b"none" => {
            out.extend_from_slice(&data[..data.len().min(h.size as usize)]);
            Ok(())
        }
        b"bz2" => whole_stream(bzip2::bufread::BzDecoder::new(data), size, out, "bz2", |d| d.into_inner().len()),
        b"lz4" => whole_stream(lz4_flex::frame::FrameDecoder::new(data), size, out, "lz4", |d| d.into_inner().len()),
        other => {
            return Err(format!("unsupported compression {:?}", String::from_utf8_lossy(other)));
        }
    };
    if cut {
        out.truncate(h.size as usize);
        return Ok(());
    }
    decoded?;
    if out.len() as u64 != size {
        return Err(format!("decompressed to {} bytes, header says {size}", out.len()));
    }
    Ok(())
}

/// Decompress one stream (a bz2 stream, an LZ4 frame, as ROS 1 writes per
/// chunk) into `out`, at most `limit` + 1 bytes: one more than allowed shows
/// a size mismatch without inflating a bomb. The stream must use all of the
/// data (`left` gives what the decoder did not read): bytes after it mean the
/// chunk's length is wrong and would swallow the records that follow.
fn whole_stream<D: Read>(decoder: D, limit: u64, out: &mut Vec<u8>, what: &str, left: impl FnOnce(D) -> usize) -> Result<(), String> {
    let mut stream = decoder.take(limit + 1);
    stream.read_to_end(out).map_err(|e| format!("{what}: {e}"))?;
    match left(stream.into_inner()) {
        0 => Ok(()),
        n => Err(format!("{n} bytes after the {what} stream")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn bz2(data: &[u8]) -> Vec<u8> {
        let mut e = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::best());
        e.write_all(data).unwrap();
        e.finish().unwrap()
    }

    fn lz4(data: &[u8]) -> Vec<u8> {
        let mut e = lz4_flex::frame::FrameEncoder::new(Vec::new());
        e.write_all(data).unwrap();
        e.finish().unwrap()
    }

    #[test]
    fn each_compression_round_trips_and_a_wrong_size_is_refused() {
        let plain: Vec<u8> = (0..50_000u32).flat_map(|i| (i % 251).to_le_bytes()).collect();
        for (name, packed) in [("none", plain.clone()), ("bz2", bz2(&plain)), ("lz4", lz4(&plain))] {
            let h = ChunkHeader { compression: name.as_bytes(), size: plain.len() as u32 };
            let mut out = Vec::new();
            decompress(&h, &packed, false, &mut out).unwrap();
            assert_eq!(out, plain, "{name}");
            let wrong = ChunkHeader { size: h.size - 1, ..h };
            assert!(decompress(&wrong, &packed, false, &mut out).is_err(), "{name}: size mismatch");
            let mut bad = packed.clone();
            let mid = bad.len() / 2;
            bad.truncate(mid);
            assert!(decompress(&h, &bad, false, &mut out).is_err(), "{name}: a cut stream is an error when complete");
            let mut long = packed.clone();
            long.extend_from_slice(b"\x04\0\0\0op=\x04");
            assert!(decompress(&h, &long, false, &mut out).is_err(), "{name}: bytes after the stream");
            decompress(&h, &bad, true, &mut out).unwrap();
            assert!(out.len() <= plain.len() && plain.starts_with(&out), "{name}: a cut keeps a prefix");
        }
    }

    #[test]
    fn a_bomb_is_capped_by_the_declared_size() {
        let zeros = vec![0u8; 1 << 20];
        let h = ChunkHeader { compression: b"bz2", size: 1000 };
        let mut out = Vec::new();
        assert!(decompress(&h, &bz2(&zeros), false, &mut out).is_err());
        assert!(out.len() <= 1001);
        let huge = ChunkHeader { compression: b"lz4", size: u32::MAX };
        assert!(decompress(&huge, &lz4(&zeros), false, &mut out).unwrap_err().contains("limit"));
        assert!(decompress(&ChunkHeader { compression: b"zstd", size: 1 }, b"x", false, &mut out).is_err());
    }
}
