//! Time order of an MCAP file (see [`crate::order`]): its chunks' time
//! ranges from the summary's Chunk Index records, and the loading of one
//! chunk for the merge of a file whose chunks overlap.
//!
//! A file with no summary, or a summary without chunk indexes (an
//! unfinished recording, a file cut short), has nothing that tells its
//! order before it is read: it is read through the bounded window.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use super::chunk::{decode_chunk, summary_records};
use crate::container::{ChannelInfo, Damage};
use crate::order::{Loaded, OrderMethod, Slot, Span, TimeOrder};
use crate::wire::{self, Cursor, IdMap, MAGIC, op};

/// The Chunk Index record's opcode.
const CHUNK_INDEX: u8 = 0x08;

/// The chunks a finished file's summary indexes, in file order; `None`
/// when it has no summary, no chunk index, or one that does not parse or
/// points outside the file.
pub(crate) fn chunk_spans(map: &[u8]) -> Option<Vec<Span>> {
    let mut spans = Vec::new();
    for (_, body) in summary_records(map).filter(|(opcode, _)| *opcode == CHUNK_INDEX) {
        let mut c = Cursor::new(body, "chunk index");
        let (start_ns, end_ns, offset, len) = (c.u64().ok()?, c.u64().ok()?, c.u64().ok()?, c.u64().ok()?);
        if offset.checked_add(len).is_none_or(|end| end > map.len() as u64) || end_ns < start_ns {
            return None;
        }
        spans.push(Span { start_ns, end_ns, offset, len });
    }
    if spans.is_empty() {
        return None;
    }
    spans.sort_by_key(|s| s.offset);
    Some(spans)
}

/// The chunks of a file without a usable summary, from the chunk records'
/// own headers (each names its first and last log time), found by a walk
/// over the top-level records that skips each chunk by its length. `None`
/// unless the walk reaches the Data End record, the footer or the exact end
/// of the file with nothing unusual on the way (a record cut short, one
/// that does not parse, a message outside any chunk): then the window
/// orders the file, and the file-order reading salvages what it can.
pub(crate) fn walked_spans(map: &[u8]) -> Option<Vec<Span>> {
    let mut spans = Vec::new();
    let mut pos = MAGIC.len();
    while pos < map.len() {
        let (opcode, body, used) = wire::next_record(&map[pos..])?.ok()?;
        match opcode {
            op::CHUNK => {
                let h = wire::chunk_header(body).ok()?;
                if h.message_end_time < h.message_start_time {
                    return None;
                }
                spans.push(Span { start_ns: h.message_start_time, end_ns: h.message_end_time, offset: pos as u64, len: used as u64 });
            }
            op::MESSAGE => return None,
            op::DATA_END | op::FOOTER => break,
            _ => {}
        }
        pos += used;
    }
    (!spans.is_empty()).then_some(spans)
}

/// What a file says of its order: by its summary's chunk indexes, else by
/// its chunks' headers ([`walked_spans`]), else unknown (read through the
/// window).
pub(crate) fn file_order(map: &[u8]) -> (TimeOrder, Option<Vec<Span>>) {
    match chunk_spans(map).or_else(|| walked_spans(map)) {
        Some(spans) => (TimeOrder::of_spans(spans.iter().map(|s| (s.start_ns, s.end_ns))), Some(spans)),
        None => (TimeOrder { method: OrderMethod::Window, ..TimeOrder::default() }, None),
    }
}

/// A file's definitions, which a chunk's records may add to.
pub(crate) struct Definitions<'a> {
    pub schemas: &'a mut IdMap<(String, String, Vec<u8>)>,
    pub channels: &'a mut IdMap<Arc<ChannelInfo>>,
    pub topics: &'a mut BTreeMap<String, String>,
    pub metadata: &'a mut Vec<(String, BTreeMap<String, String>)>,
}

/// Load the chunk of `span` from the file `map` into `out`: decompress and
/// check it, take in its definitions and list its messages. `false` (the
/// loss counted and noted in `damage`) when it cannot be read.
pub(crate) fn load_chunk(path: &Path, map: &[u8], span: &Span, out: &mut Loaded, defs: &mut Definitions, damage: &mut Damage) -> bool {
    let offset = span.offset as usize;
    let record = match wire::next_record(&map[offset..]) {
        Some(Ok((op::CHUNK, body, _))) => Ok(body),
        Some(Ok((opcode, _, _))) => Err(format!("the chunk index points at a record 0x{opcode:02x}, not a chunk")),
        _ => Err("the chunk index points at no whole record".to_string()),
    };
    let loaded = record.and_then(|body| decode_chunk(body, false, &mut out.buf));
    let in_place = match loaded {
        Ok(load) => load.in_place,
        Err(what) => {
            damage.chunks_skipped += 1;
            damage.bytes_unread += span.len;
            damage.note(format!("{}: chunk at offset {offset} skipped: {what}", path.display()));
            return false;
        }
    };
    out.in_map = in_place.map(|r| offset + 9 + r.start..offset + 9 + r.end);
    let Loaded { buf, in_map, slots, .. } = out;
    let records = match in_map {
        Some(r) => &map[r.clone()],
        None => &buf[..],
    };
    list_messages(path, offset, records, slots, defs, damage);
    true
}

/// Walk a chunk's records: a slot per message on a defined channel, its
/// definitions registered; a record that does not parse ends the walk,
/// its bytes counted unread.
fn list_messages(path: &Path, offset: usize, records: &[u8], slots: &mut Vec<Slot>, defs: &mut Definitions, damage: &mut Damage) {
    let mut pos = 0;
    while pos < records.len() {
        let Some(Ok((opcode, body, used))) = wire::next_record(&records[pos..]) else {
            damage.bytes_unread += (records.len() - pos) as u64;
            damage.note(format!("{}: chunk at offset {offset}: a record runs past the chunk's end", path.display()));
            return;
        };
        let start = pos + 9;
        pos += used;
        let parsed = match opcode {
            op::MESSAGE => wire::message(body).map(|m| {
                if defs.channels.contains_key(&m.channel_id) {
                    let data_start = start + (body.len() - m.data.len());
                    let end = start + body.len();
                    let (log_time, publish_time, sequence, channel) = (m.log_time, m.publish_time, m.sequence, u32::from(m.channel_id));
                    slots.push(Slot { log_time, publish_time, sequence, channel, start: data_start, end });
                } else {
                    damage.unknown_channel += 1;
                }
            }),
            op::METADATA => wire::metadata(body).map(|m| {
                if !defs.metadata.contains(&m) {
                    defs.metadata.push(m);
                }
            }),
            _ => super::reader::register_definition(defs.schemas, defs.channels, defs.topics, opcode, body),
        };
        if let Err(e) = parsed {
            damage.note(format!("{}: chunk at offset {offset}: {}", path.display(), e.0));
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;
    use std::path::Path;

    use crate::container::RawReader;
    use crate::order::OrderMethod;

    const S: u64 = 1_000_000_000;

    /// Write blocks of `(channel, log times)` with the mcap crate's writer,
    /// each block ending its chunk (with `flush`; else chunks of its size).
    fn write_with(path: &Path, blocks: &[(u16, Vec<u64>)], flush: bool) {
        let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
        let mut w = mcap::WriteOptions::new().profile("ros2").compression(Some(mcap::Compression::Zstd)).create(file).unwrap();
        let schema = w.add_schema("std_msgs/msg/Empty", "ros2msg", b"").unwrap();
        let ids = [w.add_channel(schema, "/a", "cdr", &BTreeMap::new()).unwrap(), w.add_channel(schema, "/b", "cdr", &BTreeMap::new()).unwrap()];
        for (which, times) in blocks {
            for (k, &t) in times.iter().enumerate() {
                let header = mcap::records::MessageHeader { channel_id: ids[*which as usize], sequence: k as u32, log_time: t, publish_time: t };
                w.write_to_known_channel(&header, &[t.to_le_bytes(), [*which as u8; 8]].concat()).unwrap();
            }
            if flush {
                w.flush().unwrap();
            }
        }
        w.finish().unwrap();
    }

    fn write(path: &Path, blocks: &[(u16, Vec<u64>)]) {
        write_with(path, blocks, true)
    }

    /// Every message as (log time, topic, payload), as read.
    fn read(path: &Path) -> (Vec<(u64, String, Vec<u8>)>, crate::order::TimeOrder) {
        let mut r = RawReader::open(path).unwrap();
        let mut out = Vec::new();
        while let Some(m) = r.next_raw() {
            out.push((m.log_time, m.channel.topic.clone(), m.data.to_vec()));
        }
        assert!(r.damage().is_clean(), "{}", r.damage().summary());
        (out, r.time_order())
    }

    fn sorted(mut v: Vec<(u64, String, Vec<u8>)>) -> Vec<(u64, String, Vec<u8>)> {
        v.sort();
        v
    }

    /// A's 10 s in chunks of 2 s, then B's.
    fn by_topic() -> Vec<(u16, Vec<u64>)> {
        let mut blocks = Vec::new();
        for which in 0..2u16 {
            for c in 0..5u64 {
                blocks.push((which, (0..200).map(|k| c * 2 * S + k * 10_000_000 + u64::from(which) * 3_000_000).collect()));
            }
        }
        blocks
    }

    #[test]
    fn chunks_written_topic_by_topic_are_merged_into_time_order() {
        let dir = tempfile::tempdir().unwrap();
        let (unordered, ordered) = (dir.path().join("by_topic.mcap"), dir.path().join("ordered.mcap"));
        let blocks = by_topic();
        write(&unordered, &blocks);
        let mut all: Vec<(u16, u64)> = blocks.iter().flat_map(|(w, t)| t.iter().map(move |&t| (*w, t))).collect();
        all.sort_by_key(|&(w, t)| (t, w));
        // The same messages in time order, in runs of one channel.
        let mut runs: Vec<(u16, Vec<u64>)> = Vec::new();
        for (w, t) in all {
            match runs.last_mut() {
                Some((last, ts)) if *last == w => ts.push(t),
                _ => runs.push((w, vec![t])),
            }
        }
        write_with(&ordered, &runs, false);
        let (got, order) = read(&unordered);
        let (want, want_order) = read(&ordered);
        assert_eq!(got.len(), 2000);
        assert!(got.windows(2).all(|w| w[0].0 <= w[1].0), "time order");
        assert_eq!(got, want, "the same messages as the file written in time order");
        assert_eq!(
            (order.time_ordered, order.method, order.chunks, order.overlapping_chunks, order.max_overlap),
            (Some(false), OrderMethod::IndexMerge, 10, 5, 2)
        );
        assert_eq!(order.peak_chunks_held, 2, "one chunk of each topic held at a time");
        assert_eq!(order.late_messages, 0);
        assert_eq!((want_order.time_ordered, want_order.method, want_order.overlapping_chunks), (Some(true), OrderMethod::FileOrder, 0));
    }

    #[test]
    fn chunks_that_overlap_in_part_are_merged() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("interleaved.mcap");
        // Blocks of 3 s, A then B, over the same 3 s each.
        let blocks: Vec<(u16, Vec<u64>)> =
            (0..8u64).map(|k| ((k % 2) as u16, (0..300).map(|i| (k / 2) * 3 * S + i * 10_000_000 + (k % 2) * 5_000_000).collect())).collect();
        write(&path, &blocks);
        let (got, order) = read(&path);
        let want: Vec<_> = sorted(got.clone());
        assert_eq!(got.len(), 2400);
        assert_eq!(got, want, "time order (no two messages share a time)");
        assert_eq!((order.time_ordered, order.overlapping_chunks, order.max_overlap), (Some(false), 4, 2));
    }

    /// `path`'s bytes up to `end`, as `cut.mcap` beside it.
    /// The log times `RawReader` delivers from `path`, and the reader.
    fn log_times(path: &Path) -> (Vec<u64>, RawReader) {
        let mut r = RawReader::open(path).unwrap();
        let mut times = Vec::new();
        while let Some(m) = r.next_raw() {
            times.push(m.log_time);
        }
        (times, r)
    }

    fn cut_at(path: &Path, end: impl FnOnce(&[u8]) -> usize) -> std::path::PathBuf {
        let bytes = std::fs::read(path).unwrap();
        let cut = path.with_file_name("cut.mcap");
        std::fs::write(&cut, &bytes[..end(&bytes)]).unwrap();
        cut
    }

    #[test]
    fn a_file_without_summary_is_merged_by_its_chunk_headers() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("by_topic.mcap");
        write(&path, &by_topic());
        // The data section alone (no Data End, summary or footer), as a crash leaves it.
        let cut = cut_at(&path, |b| crate::mcap::chunk::data_section_end(b).unwrap() - 13);
        let (times, r) = log_times(&cut);
        let order = r.time_order();
        assert_eq!(times.len(), 2000, "nothing lost");
        assert!(times.is_sorted());
        assert_eq!((order.time_ordered, order.method, order.chunks, order.late_messages), (Some(false), OrderMethod::IndexMerge, 10, 0));
        assert_eq!(r.damage().unfinished_files, 1, "still an unfinished recording");
    }

    #[test]
    fn a_file_cut_in_a_chunk_goes_through_the_window_and_counts_what_is_late() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("by_topic.mcap");
        write(&path, &by_topic());
        // Cut in the middle of the last chunk: no index, no whole chunk list.
        let cut = cut_at(&path, |b| {
            let last = super::chunk_spans(b).unwrap().pop().unwrap();
            (last.offset + last.len / 2) as usize
        });
        let (times, r) = log_times(&cut);
        let order = r.time_order();
        assert_eq!((order.time_ordered, order.method), (None, OrderMethod::Window));
        assert_eq!(r.damage().chunks_partial, 1, "{}", r.damage().summary());
        assert!(times.len() >= 1800, "every whole chunk read: {}", times.len());
        // B's first 8 s or so arrive more than the window behind A's last:
        // they come out late, each counted (counted here from the output).
        let mut latest = 0;
        let behind = times
            .iter()
            .filter(|&&t| {
                let late = t < latest;
                latest = latest.max(t);
                late
            })
            .count() as u64;
        assert_eq!(order.late_messages, behind);
        assert!((780..=800).contains(&behind), "{behind}");
        // Within the window's span, B is put in its place.
        let blocks = vec![
            (0u16, (0..100).map(|k| k * 10_000_000).collect()),
            (1u16, (0..100).map(|k| k * 10_000_000 + 5_000_000).collect()),
            (0u16, (100..120).map(|k| k * 10_000_000).collect()),
        ];
        write(&path, &blocks);
        let cut = cut_at(&path, |b| {
            let last = super::chunk_spans(b).unwrap().pop().unwrap();
            (last.offset + last.len / 2) as usize
        });
        let (times, r) = log_times(&cut);
        assert!(times.len() == 200 && times.is_sorted(), "{times:?}");
        assert_eq!((r.time_order().method, r.time_order().late_messages), (OrderMethod::Window, 0));
    }
}
