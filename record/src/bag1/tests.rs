//! The reader's time order, on bags built here record by record (the
//! genuine writer's bags are checked end to end by the integration tests).

use crate::container::Container;
use std::io::Write;
use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::Bag1Reader;
use super::record::op;
use super::record::tests::{field, record};
use crate::container::Damage;
use crate::order::{OrderMethod, TimeOrder};

/// One message: connection (0 is `/a`, 1 is `/b`), record time (ns), data.
type Msg = (u32, u64, Vec<u8>);
/// One message read: topic, log time, data.
type Out = (String, u64, Vec<u8>);

const TOPICS: [&str; 2] = ["/a", "/b"];
/// 2023-11-14, so that the times have seconds and nanoseconds.
const T0: u64 = 1_700_000_000_000_000_000;
const MS: u64 = 1_000_000;

fn ros_time(ns: u64) -> [u8; 8] {
    let (sec, nsec) = ((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32);
    [sec.to_le_bytes(), nsec.to_le_bytes()].concat().try_into().unwrap()
}

fn connection(conn: u32) -> Vec<u8> {
    let data =
        [field("type", b"std_msgs/String"), field("md5sum", b"992ce8a1687cec8c8bd883ec73ca41d1"), field("message_definition", b"string data\n")].concat();
    record(&[("op", &[op::CONNECTION]), ("conn", &conn.to_le_bytes()), ("topic", TOPICS[conn as usize].as_bytes())], &data)
}

fn compress(compression: &str, plain: &[u8]) -> Vec<u8> {
    match compression {
        "none" => plain.to_vec(),
        "lz4" => {
            let mut e = lz4_flex::frame::FrameEncoder::new(Vec::new());
            e.write_all(plain).unwrap();
            e.finish().unwrap()
        }
        "bz2" => {
            let mut e = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::fast());
            e.write_all(plain).unwrap();
            e.finish().unwrap()
        }
        other => panic!("{other}"),
    }
}

/// A bag as rosbag lays one out, and where its chunk records start.
struct Built {
    bytes: Vec<u8>,
    chunk_pos: Vec<usize>,
}

fn bag_header(index_pos: u64, conns: u32, chunks: u32) -> Vec<u8> {
    let fields: [(&str, &[u8]); 4] =
        [("op", &[op::BAG_HEADER]), ("index_pos", &index_pos.to_le_bytes()), ("conn_count", &conns.to_le_bytes()), ("chunk_count", &chunks.to_le_bytes())];
    record(&fields, &[])
}

/// One chunk record and its index data records; a connection record before
/// each connection's first message (an empty chunk holds both connections
/// only, as a writer's last chunk may).
fn chunk(msgs: &[Msg], compression: &str, defined: &mut [bool; 2]) -> Vec<u8> {
    let mut plain = Vec::new();
    let mut index: [Vec<u8>; 2] = Default::default();
    let conns: Vec<u32> = if msgs.is_empty() { vec![0, 1] } else { msgs.iter().map(|m| m.0).collect() };
    for (k, conn) in conns.into_iter().enumerate() {
        if !std::mem::replace(&mut defined[conn as usize], true) || msgs.is_empty() {
            plain.extend(connection(conn));
        }
        let Some((conn, time, data)) = msgs.get(k) else { continue };
        index[*conn as usize].extend([&ros_time(*time)[..], &(plain.len() as u32).to_le_bytes()].concat());
        plain.extend(record(&[("op", &[op::MESSAGE]), ("conn", &conn.to_le_bytes()), ("time", &ros_time(*time))], data));
    }
    let size = (plain.len() as u32).to_le_bytes();
    let mut out = record(&[("op", &[op::CHUNK]), ("compression", compression.as_bytes()), ("size", &size)], &compress(compression, &plain));
    for (conn, entries) in index.iter().enumerate().filter(|(_, e)| !e.is_empty()) {
        let count = ((entries.len() / 12) as u32).to_le_bytes();
        out.extend(record(&[("op", &[op::INDEX_DATA]), ("ver", &1u32.to_le_bytes()), ("conn", &(conn as u32).to_le_bytes()), ("count", &count)], entries));
    }
    out
}

fn chunk_info(pos: usize, msgs: &[Msg]) -> Vec<u8> {
    let (start, end) = (msgs.iter().map(|m| m.1).min().unwrap_or(0), msgs.iter().map(|m| m.1).max().unwrap_or(0));
    let counts: Vec<[u8; 8]> = (0..2u32)
        .map(|c| (c, msgs.iter().filter(|m| m.0 == c).count() as u32))
        .filter(|(_, n)| *n > 0)
        .map(|(c, n)| [c.to_le_bytes(), n.to_le_bytes()].concat().try_into().unwrap())
        .collect();
    let fields: [(&str, &[u8]); 6] = [
        ("op", &[op::CHUNK_INFO]),
        ("ver", &1u32.to_le_bytes()),
        ("chunk_pos", &(pos as u64).to_le_bytes()),
        ("start_time", &ros_time(start)),
        ("end_time", &ros_time(end)),
        ("count", &(counts.len() as u32).to_le_bytes()),
    ];
    record(&fields, &counts.concat())
}

/// A bag of these chunks in this order; `finished: false` leaves it as a
/// writer that was killed does (no index, index position 0).
fn build(chunks: &[Vec<Msg>], compression: &str, finished: bool) -> Built {
    let mut bytes = super::MAGIC.to_vec();
    let header_at = bytes.len();
    bytes.extend(bag_header(0, 2, chunks.len() as u32));
    let (mut chunk_pos, mut defined) = (Vec::new(), [false; 2]);
    for msgs in chunks {
        chunk_pos.push(bytes.len());
        bytes.extend(chunk(msgs, compression, &mut defined));
    }
    if finished {
        let index_pos = bytes.len();
        bytes.extend(connection(0));
        bytes.extend(connection(1));
        for (pos, msgs) in chunk_pos.iter().zip(chunks) {
            bytes.extend(chunk_info(*pos, msgs));
        }
        let header = bag_header(index_pos as u64, 2, chunks.len() as u32);
        bytes[header_at..header_at + header.len()].copy_from_slice(&header);
    }
    Built { bytes, chunk_pos }
}

fn read(bytes: &[u8]) -> (Vec<Out>, TimeOrder, Damage) {
    let mut r = Bag1Reader::from_bytes(bytes.to_vec(), Path::new("merged.bag")).unwrap();
    let mut out = Vec::new();
    while let Some(m) = r.next_raw() {
        out.push((m.channel.topic.clone(), m.log_time, m.data.to_vec()));
    }
    (out, r.time_order(), r.damage().clone())
}

/// Every message of the chunks in file order, then sorted by time, stably.
fn in_time_order(chunks: &[Vec<Msg>]) -> Vec<Out> {
    let mut all: Vec<Out> = chunks.iter().flatten().map(|(c, t, d)| (TOPICS[*c as usize].to_string(), *t, d.clone())).collect();
    all.sort_by_key(|m| m.1);
    all
}

/// `n` messages of `conn` from `start` every `step` ms.
fn stream(conn: u32, start: u64, step: u64, n: u64) -> Vec<Msg> {
    (0..n).map(|i| (conn, T0 + (start + i * step) * MS, format!("{}{i}", TOPICS[conn as usize]).into_bytes())).collect()
}

fn chunks_of(msgs: Vec<Msg>, n: usize) -> Vec<Vec<Msg>> {
    msgs.chunks(n).map(<[Msg]>::to_vec).collect()
}

/// A's chunks, then B's, over the same span; and the same messages in time order.
fn by_topic() -> (Vec<Vec<Msg>>, Vec<Vec<Msg>>) {
    let (a, b) = (stream(0, 0, 10, 40), stream(1, 5, 10, 40));
    let mut ordered: Vec<Msg> = [a.clone(), b.clone()].concat();
    ordered.sort_by_key(|m| m.1);
    ([chunks_of(a, 8), chunks_of(b, 8)].concat(), chunks_of(ordered, 8))
}

#[test]
fn a_bag_written_topic_by_topic_reads_as_the_same_bag_written_in_time_order() {
    let (by_topic, ordered) = by_topic();
    for compression in ["none", "lz4", "bz2"] {
        let (got, order, damage) = read(&build(&by_topic, compression, true).bytes);
        let (want, ordered_order, ordered_damage) = read(&build(&ordered, compression, true).bytes);
        assert_eq!(want, in_time_order(&ordered), "{compression}: the ordered bag reads in file order");
        assert_eq!(got, want, "{compression}");
        assert!(damage.is_clean() && damage.errors.is_empty() && ordered_damage.errors.is_empty(), "{compression}: {:?}", damage.errors);
        assert_eq!(damage.expected_messages, Some(80));
        assert_eq!((order.time_ordered, order.method, order.chunks, order.overlapping_chunks), (Some(false), OrderMethod::IndexMerge, 10, 5));
        assert_eq!((order.max_overlap, order.peak_chunks_held), (2, 2), "{compression}: one chunk of each topic at a time");
        assert_eq!((ordered_order.time_ordered, ordered_order.method, ordered_order.peak_chunks_held), (Some(true), OrderMethod::FileOrder, 0));
    }
}

#[test]
fn chunks_that_overlap_in_part_are_merged_and_ties_keep_file_order() {
    // Two writers taking turns, each chunk reaching into the next; equal
    // times across chunks and inside one, and disorder inside a chunk.
    let at = |conn: u32, ms: u64, tag: &str| (conn, T0 + ms * MS, tag.as_bytes().to_vec());
    let chunks = vec![
        stream(0, 0, 2, 11),
        [stream(1, 10, 2, 10), vec![at(1, 20, "tie-b")]].concat(),
        [vec![at(0, 20, "tie-a"), at(0, 40, "late"), at(1, 22, "early")], stream(0, 22, 2, 10)].concat(),
        stream(1, 41, 1, 10),
    ];
    for compression in ["none", "lz4"] {
        let (got, order, damage) = read(&build(&chunks, compression, true).bytes);
        assert_eq!(got, in_time_order(&chunks), "{compression}");
        assert!(damage.is_clean() && damage.errors.is_empty(), "{:?}", damage.errors);
        assert_eq!((order.method, order.overlapping_chunks, order.max_overlap), (OrderMethod::IndexMerge, 2, 3));
        let at_20: Vec<&[u8]> = got.iter().filter(|m| m.1 == T0 + 20 * MS).map(|m| &m.2[..]).collect();
        assert_eq!(at_20, [&b"/a10"[..], b"/b5", b"tie-b", b"tie-a"], "equal times in the chunks' file order, then record order");
    }
}

#[test]
fn a_bag_without_a_usable_index_is_read_in_file_order_for_the_window() {
    let (by_topic, _) = by_topic();
    let file_order: Vec<Out> = by_topic.iter().flatten().map(|(c, t, d)| (TOPICS[*c as usize].to_string(), *t, d.clone())).collect();
    let window = |order: TimeOrder| (order.time_ordered, order.method);
    // Unfinished: no index at all.
    let (got, order, damage) = read(&build(&by_topic, "lz4", false).bytes);
    assert_eq!((got, window(order)), (file_order.clone(), (None, OrderMethod::Window)));
    assert!(damage.is_clean() && damage.unfinished_files == 1);
    let built = build(&by_topic, "lz4", true);
    let index_at = |b: &[u8]| b.windows(4).rposition(|w| w == b"op=\x06").unwrap() - 8;
    // The last chunk info lost: the index no longer covers every chunk.
    let cut = built.bytes[..index_at(&built.bytes)].to_vec();
    // A chunk info that points at no chunk, and one that ends before it starts.
    let mut moved = built.bytes.clone();
    let pos = moved.windows(10).rposition(|w| w == b"chunk_pos=").unwrap() + 10;
    moved[pos..pos + 8].copy_from_slice(&(built.chunk_pos[9] as u64 + 1).to_le_bytes());
    let mut reversed = built.bytes.clone();
    let end = reversed.windows(9).rposition(|w| w == b"end_time=").unwrap() + 9;
    reversed[end..end + 8].copy_from_slice(&[0; 8]);
    for (what, bytes, needle) in
        [("cut", cut, "lists 9 chunk infos"), ("moved", moved, "where a chunk info puts one"), ("reversed", reversed, "ends before it starts")]
    {
        let (got, order, damage) = read(&bytes);
        assert_eq!((got, window(order)), (file_order.clone(), (None, OrderMethod::Window)), "{what}");
        assert!(damage.errors.iter().any(|e| e.contains("merged.bag") && e.contains(needle)), "{what}: {:?}", damage.errors);
    }
}

#[test]
fn a_last_chunk_holding_only_connections_does_not_make_an_ordered_bag_overlap() {
    let (_, mut ordered) = by_topic();
    ordered.push(Vec::new());
    let (got, order, damage) = read(&build(&ordered, "none", true).bytes);
    assert_eq!(got, in_time_order(&ordered));
    assert_eq!((order.time_ordered, order.method, order.chunks), (Some(true), OrderMethod::FileOrder, 10));
    assert!(damage.errors.is_empty(), "{:?}", damage.errors);
}

#[test]
fn a_damaged_chunk_of_an_overlapping_bag_is_skipped_counted_and_named() {
    let (by_topic, _) = by_topic();
    for compression in ["lz4", "bz2", "none"] {
        let built = build(&by_topic, compression, true);
        let (at, next) = (built.chunk_pos[6], built.chunk_pos[7]);
        let mut bytes = built.bytes.clone();
        if compression == "none" {
            // The chunk's size field one less than its data: it is refused whole.
            let size = bytes[at..].windows(5).position(|w| w == b"size=").unwrap() + at + 5;
            let declared = u32::from_le_bytes(bytes[size..size + 4].try_into().unwrap());
            bytes[size..size + 4].copy_from_slice(&(declared - 1).to_le_bytes());
        } else {
            for b in &mut bytes[at + 60..next - 60] {
                *b ^= 0x5a;
            }
        }
        let (got, order, damage) = read(&bytes);
        let mut want = by_topic.clone();
        want.remove(6);
        assert_eq!(got, in_time_order(&want), "{compression}");
        assert_eq!(order.method, OrderMethod::IndexMerge);
        assert_eq!(damage.chunks_skipped, 1, "{compression}: {:?}", damage.errors);
        let word = |at: usize| u32::from_le_bytes(built.bytes[at..at + 4].try_into().unwrap()) as usize;
        let record_len = 8 + word(at) + word(at + 4 + word(at));
        assert!(record_len < next - at);
        assert_eq!(damage.bytes_unread, record_len as u64, "{compression}: the chunk record is what is lost");
        assert!(damage.errors.iter().any(|e| e.contains("merged.bag") && e.contains(&format!("offset {at}: chunk skipped"))), "{:?}", damage.errors);
    }
}

#[test]
fn a_bad_record_inside_a_merged_chunk_costs_only_that_record() {
    let (by_topic, _) = by_topic();
    let built = build(&by_topic, "none", true);
    let mut bytes = built.bytes.clone();
    // The fourth message of chunk 5 (B's first): its header length made huge.
    let records = built.chunk_pos[5] + bytes[built.chunk_pos[5]..].windows(5).position(|w| w == b"size=").unwrap() + 9 + 4;
    let mut at = records;
    for _ in 0..4 {
        let header = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        at += 4 + header + 4 + u32::from_le_bytes(bytes[at + 4 + header..at + 8 + header].try_into().unwrap()) as usize;
    }
    bytes[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let (got, order, damage) = read(&bytes);
    let mut want = by_topic.clone();
    want[5].remove(3);
    assert_eq!(order.method, OrderMethod::IndexMerge);
    assert_eq!(got, in_time_order(&want));
    assert!(damage.bytes_unread > 0 && damage.chunks_skipped == 0, "{}", damage.summary());
    assert!(damage.errors.iter().any(|e| e.contains(&format!("chunk at offset {}", built.chunk_pos[5]))), "{:?}", damage.errors);
}

#[test]
fn flipped_bytes_in_an_overlapping_bag_never_panic_and_every_loss_is_counted() {
    let (by_topic, _) = by_topic();
    let mut rng = ChaCha8Rng::seed_from_u64(0x0b1);
    for compression in ["none", "lz4", "bz2"] {
        let bytes = build(&by_topic, compression, true).bytes;
        let mut merged = 0;
        for trial in 0..200 {
            let mut b = bytes.clone();
            for _ in 0..rng.random_range(1..=4) {
                let at = rng.random_range(13..b.len());
                b[at] ^= 1 << rng.random_range(0..8);
            }
            let (got, order, damage) = read(&b);
            if got.len() < 80 {
                assert!(!damage.is_clean(), "{compression} trial {trial}: {} of 80 read, nothing counted; {:?}", got.len(), damage.errors);
            }
            merged += usize::from(order.method == OrderMethod::IndexMerge);
        }
        assert!(merged > 100, "{compression}: {merged} of 200 copies were merged");
    }
}

#[test]
fn an_unfinished_bag_through_the_container_reader_comes_out_in_time_order() {
    let (by_topic, _) = by_topic();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("unfinished.bag");
    std::fs::write(&path, build(&by_topic, "lz4", false).bytes).unwrap();
    let mut r = crate::container::RawReader::open(&path).unwrap();
    let mut got = Vec::new();
    while let Some(m) = r.next_raw() {
        got.push((m.channel.topic.clone(), m.log_time, m.data.to_vec()));
    }
    // The whole bag spans 0.4 s, inside the window.
    assert_eq!(got, in_time_order(&by_topic));
    let order = r.time_order();
    assert_eq!((order.time_ordered, order.method, order.late_messages), (None, OrderMethod::Window, 0));
}
