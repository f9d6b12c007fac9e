//! Damaged logs: cut at random offsets, a corrupted chunk, hostile lengths.
//! The truth for "what is readable" comes from the `mcap` crate's own chunk
//! index of the intact file, not from our reader.

use crate::common;
use crate::ros1_bags;
use record::Container;

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use record::{FlightReader, RawReader, Recorder, RecorderOptions, recover};

/// Small chunks so a cut falls between many of them; zstd, or stored
/// uncompressed (which the reader reads in place).
fn small_chunk_flight(path: &Path, steps: u64) -> u64 {
    small_chunk_flight_with(path, steps, true)
}

fn small_chunk_flight_with(path: &Path, steps: u64, compression: bool) -> u64 {
    let mut opts = RecorderOptions::default();
    opts.writer.chunk_size = 8 << 10;
    opts.writer.compression = compression;
    let rec = Recorder::create(path, &common::params(), opts).unwrap();
    for i in 0..steps {
        for (topic, m) in common::step(i) {
            common::log(&rec, topic, &m, common::log_time(i)).unwrap();
        }
    }
    rec.finish().unwrap().written
}

/// (end offset, messages) of each chunk, from the mcap crate's summary.
fn chunk_ends(bytes: &[u8]) -> Vec<(u64, u64)> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    let mut ends = Vec::new();
    for idx in &summary.chunk_indexes {
        let n = summary.stream_chunk(bytes, idx).unwrap().count() as u64;
        ends.push((idx.chunk_start_offset + idx.chunk_length, n));
    }
    ends
}

/// Raw messages as (topic, log_time, bytes).
fn read_all(path: &Path) -> (Vec<(String, u64, Vec<u8>)>, record::Damage) {
    let mut r = RawReader::open(path).unwrap();
    let mut out = Vec::new();
    while let Some(m) = r.next_raw() {
        out.push((m.channel.topic.clone(), m.log_time, m.data.to_vec()));
    }
    (out, r.damage().clone())
}

#[test]
fn a_log_cut_anywhere_yields_every_complete_chunk_and_recovers() {
    cut_anywhere(true);
}

#[test]
fn an_uncompressed_log_cut_anywhere_yields_every_complete_chunk_and_recovers() {
    cut_anywhere(false);
}

fn cut_anywhere(compression: bool) {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    let total = small_chunk_flight_with(&full, 300, compression);
    let bytes = std::fs::read(&full).unwrap();
    let ends = chunk_ends(&bytes);
    assert!(ends.len() > 20, "want many chunks, got {}", ends.len());
    let (all, clean) = read_all(&full);
    assert_eq!(all.len() as u64, total);
    assert!(clean.is_clean());

    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
    for trial in 0..60 {
        let cut = rng.random_range(8..bytes.len());
        let cut_path = dir.path().join("cut.mcap");
        std::fs::write(&cut_path, &bytes[..cut]).unwrap();
        let (got, damage) = read_all(&cut_path);
        let complete: u64 = ends.iter().filter(|(end, _)| *end as usize <= cut).map(|(_, n)| n).sum();
        assert!(got.len() as u64 >= complete, "trial {trial} cut {cut}: read {} < {complete} in complete chunks", got.len());
        assert_eq!(&all[..got.len()], &got[..], "trial {trial}: messages read are a prefix of the log");
        if (got.len() as u64) < total {
            assert!(!damage.is_clean() || damage.unfinished_files > 0, "trial {trial}: loss must be reported");
        }

        let fixed = dir.path().join("fixed.mcap");
        let report = recover(&cut_path, &fixed).unwrap();
        assert_eq!(report.kept, got.len() as u64);
        // The recovered file is valid and indexed for the mcap crate too.
        let fixed_bytes = std::fs::read(&fixed).unwrap();
        let summary = mcap::Summary::read(&fixed_bytes).unwrap().expect("recovered file has a summary");
        assert_eq!(summary.stats.unwrap().message_count, report.kept);
        let (again, d2) = read_all(&fixed);
        assert_eq!(again, got);
        assert!(d2.is_clean() && d2.unfinished_files == 0);
    }
}

#[test]
fn a_corrupted_chunk_is_skipped_and_reading_resumes_after_it() {
    corrupt_one_chunk(5);
}

/// The first chunk defines every channel; the summary repeats them, so a
/// finished log loses only that chunk's messages.
#[test]
fn a_corrupted_first_chunk_loses_only_its_own_messages() {
    corrupt_one_chunk(0);
}

/// An uncompressed chunk is checked where it lies in the file (its CRC),
/// not copied first: a flipped byte still loses that chunk alone.
#[test]
fn a_corrupted_uncompressed_chunk_is_skipped_and_reading_resumes_after_it() {
    let r = damage_one_chunk_with(5, false, |b, start, len| b[start + len / 2] ^= 0x40);
    assert_eq!(r.damage.chunks_skipped, 1, "{}", r.damage.summary());
    assert!(r.damage.summary().contains("CRC mismatch"), "{}", r.damage.summary());
    r.lost_only_the_victim();
}

/// One chunk of a 200-step log damaged by `corrupt` (given the file's bytes
/// and the chunk's start and length), read back.
struct OneChunkDamaged {
    /// The intact file's messages, and the damaged file's.
    all: Vec<(String, u64, Vec<u8>)>,
    got: Vec<(String, u64, Vec<u8>)>,
    damage: record::Damage,
    /// The victim's messages, those of the chunks before it, its length.
    lost: usize,
    before: usize,
    chunk_length: u64,
}

fn damage_one_chunk(index: usize, corrupt: impl FnOnce(&mut [u8], usize, usize)) -> OneChunkDamaged {
    damage_one_chunk_with(index, true, corrupt)
}

fn damage_one_chunk_with(index: usize, compression: bool, corrupt: impl FnOnce(&mut [u8], usize, usize)) -> OneChunkDamaged {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    small_chunk_flight_with(&full, 200, compression);
    let mut bytes = std::fs::read(&full).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let victim = &summary.chunk_indexes[index];
    let lost = summary.stream_chunk(&bytes, victim).unwrap().count();
    let before = summary.chunk_indexes[..index].iter().map(|c| summary.stream_chunk(&bytes, c).unwrap().count()).sum();
    let (all, _) = read_all(&full);
    corrupt(&mut bytes, victim.chunk_start_offset as usize, victim.chunk_length as usize);
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let (got, damage) = read_all(&bad);
    OneChunkDamaged { all, got, damage, lost, before, chunk_length: victim.chunk_length }
}

impl OneChunkDamaged {
    /// Exactly the victim's messages are missing, the rest in order.
    fn lost_only_the_victim(&self) {
        let (all, got, before, lost) = (&self.all, &self.got, self.before, self.lost);
        assert_eq!(got.len(), all.len() - lost, "{}", self.damage.summary());
        assert_eq!(&got[..before], &all[..before]);
        assert_eq!(&got[before..], &all[before + lost..]);
    }
}

fn corrupt_one_chunk(index: usize) {
    // Flip a byte in the middle of the chunk's compressed records.
    let r = damage_one_chunk(index, |b, start, len| b[start + len / 2] ^= 0x40);
    assert_eq!(r.damage.chunks_skipped, 1, "{}", r.damage.summary());
    assert_eq!(r.damage.unknown_channel, 0, "{}", r.damage.summary());
    r.lost_only_the_victim();
    assert!(r.damage.summary().contains("chunks skipped"));
}

/// A flipped opcode that makes a chunk read as a Data End record must not
/// end the file early and silently: the footer says where data ends.
#[test]
fn a_chunk_turned_into_data_end_is_damage_and_reading_goes_on() {
    let r = damage_one_chunk(1, |b, start, _| {
        assert_eq!(b[start], 0x06, "a chunk record");
        b[start] = 0x0F; // DATA_END
    });
    assert!(!r.damage.is_clean(), "a lost chunk reported as {}", r.damage.summary());
    assert_eq!(r.damage.bytes_unread, r.chunk_length, "{}", r.damage.summary());
    r.lost_only_the_victim();
}

#[test]
fn a_broken_chunk_length_resyncs_at_the_next_chunk() {
    // Zero the chunk's opcode and length: the record is unrecognisable.
    let r = damage_one_chunk(3, |b, start, _| b[start..start + 9].fill(0));
    assert_eq!(r.got.len(), r.all.len() - r.lost, "{}", r.damage.summary());
    assert!(r.damage.bytes_unread >= r.chunk_length);
}

#[test]
fn hostile_lengths_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    small_chunk_flight(&full, 20);
    let bytes = std::fs::read(&full).unwrap();
    let (all, _) = read_all(&full);
    // After the magic and header: a chunk claiming u64::MAX bytes, and a
    // schema record whose name claims 4 GiB.
    let header_end = 8 + 9 + u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
    for patch in [
        {
            let mut b = vec![0x06];
            b.extend_from_slice(&u64::MAX.to_le_bytes());
            b.extend_from_slice(&[0xff; 40]);
            b
        },
        {
            let mut b = vec![0x03];
            b.extend_from_slice(&10u64.to_le_bytes());
            b.extend_from_slice(&[1, 0, 0xff, 0xff, 0xff, 0xff, 0, 0, 0, 0]);
            b
        },
        {
            let mut b = vec![0x05];
            b.extend_from_slice(&(u64::MAX - 3).to_le_bytes());
            b
        },
    ] {
        let mut hostile = bytes[..header_end].to_vec();
        hostile.extend_from_slice(&patch);
        hostile.extend_from_slice(&bytes[header_end..]);
        let path = dir.path().join("hostile.mcap");
        std::fs::write(&path, &hostile).unwrap();
        let (got, damage) = read_all(&path);
        assert!(!damage.is_clean() || !damage.errors.is_empty(), "hostile record must be reported");
        assert_eq!(got.len(), all.len(), "{}", damage.summary());
    }
}

#[test]
fn not_an_mcap_file_is_a_one_line_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("notes.txt");
    std::fs::write(&path, "hello, this is not a log\n").unwrap();
    let e = FlightReader::open(&path).err().unwrap().to_string();
    assert!(e.contains("notes.txt") && e.contains("unknown format: not MCAP") && !e.contains('\n'), "{e}");
}

#[test]
fn hundreds_of_damaged_copies_read_and_recover_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    small_chunk_flight(&full, 120);
    let bytes = std::fs::read(&full).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let chunks: Vec<(usize, usize)> = summary.chunk_indexes.iter().map(|c| (c.chunk_start_offset as usize, c.chunk_length as usize)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let path = dir.path().join("damaged.mcap");
    let fixed = dir.path().join("fixed.mcap");
    for trial in 0..300 {
        let mut b = bytes.clone();
        match trial % 4 {
            0 => {
                for _ in 0..rng.random_range(1..=8) {
                    let at = rng.random_range(8..b.len());
                    b[at] ^= 1u8 << rng.random_range(0..8);
                }
            }
            1 => {
                let at = rng.random_range(8..b.len());
                let len = rng.random_range(0..4096usize).min(b.len() - at);
                b[at..at + len].fill(0);
            }
            2 => {
                // Swap two chunks of equal length, or duplicate one after another.
                let (a0, al) = chunks[rng.random_range(0..chunks.len())];
                let (c0, cl) = chunks[rng.random_range(0..chunks.len())];
                let copy = b[a0..a0 + al].to_vec();
                b.splice(c0 + cl..c0 + cl, copy);
            }
            _ => b.truncate(rng.random_range(8..b.len())),
        }
        std::fs::write(&path, &b).unwrap();
        match FlightReader::open(&path) {
            Ok(reader) => {
                let mut reader = reader.all_topics(true);
                let n = reader.by_ref().count();
                let _ = (n, reader.damage().summary());
                let report = recover(&path, &fixed).unwrap();
                assert!(mcap::Summary::read(&std::fs::read(&fixed).unwrap()).unwrap().is_some());
                let _ = report.summary();
            }
            Err(e) => assert!(!e.to_string().contains('\n')),
        }
    }
}

/// A genuine ROS 1 bag of `n` frames (Debian's rosbag), its messages as our
/// reader gives them intact, and its chunks' (end, messages) from rosbag's index.
fn ros1_bag(py: &Path, dir: &Path, compression: &str, n: u32) -> (Vec<u8>, Vec<ros1_bags::Raw>, Vec<(usize, usize)>) {
    let path = dir.join(format!("full-{compression}.bag"));
    let written = ros1_bags::write_bag(py, "rosbag", &path, n, compression);
    let bytes = std::fs::read(&path).unwrap();
    let ends = ros1_bags::chunk_ends(py, &path);
    let (all, undecodable, damage) = read_bag(&bytes);
    assert_eq!((all.len(), undecodable), (written.len(), 0), "{compression}");
    assert!(damage.is_clean() && damage.errors.is_empty(), "{compression}: {}", damage.summary());
    assert_eq!(ends.iter().map(|(_, n)| n).sum::<usize>(), all.len());
    assert!(ends.len() >= 5, "{compression}: want many chunks, got {}", ends.len());
    (bytes, all, ends)
}

/// `got` is the first messages of `all`, data and all (reported by the first difference).
fn assert_prefix(all: &[ros1_bags::Raw], got: &[ros1_bags::Raw], label: &str) {
    assert!(got.len() <= all.len(), "{label}: {} messages read, the bag has {}", got.len(), all.len());
    if let Some(i) = (0..got.len()).find(|&i| got[i] != all[i]) {
        panic!(
            "{label}: message {i} differs: read {} at {} ({} bytes), the bag has {} at {} ({} bytes)",
            got[i].0,
            got[i].2,
            got[i].3.len(),
            all[i].0,
            all[i].2,
            all[i].3.len()
        );
    }
}

fn read_bag(bytes: &[u8]) -> (Vec<ros1_bags::Raw>, usize, record::Damage) {
    let mut r = record::bag1::Bag1Reader::from_bytes(bytes.to_vec(), Path::new("damaged.bag")).unwrap();
    let (raw, undecodable) = ros1_bags::read_raw(&mut r);
    (raw, undecodable, r.damage().clone())
}

#[test]
fn a_ros1_bag_cut_anywhere_keeps_every_complete_chunk_and_salvages_the_cut_one() {
    let Some(py) = ros1_bags::rosbag_python() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(0xba9);
    for compression in ["none", "bz2", "lz4"] {
        let (bytes, all, ends) = ros1_bag(&py, dir.path(), compression, 200);
        let mut cuts: Vec<usize> = (0..80).map(|_| rng.random_range(13..bytes.len())).collect();
        cuts.extend(ends.iter().flat_map(|(e, _)| [e - 1, *e, e + 1]));
        let (mut salvaged, trials) = (0, cuts.len());
        for cut in cuts {
            let (got, undecodable, damage) = read_bag(&bytes[..cut]);
            let complete: usize = ends.iter().filter(|(end, _)| *end <= cut).map(|(_, n)| n).sum();
            assert!(got.len() >= complete, "{compression} cut {cut}: read {} < {complete} in complete chunks", got.len());
            assert_prefix(&all, &got, &format!("{compression} cut {cut}"));
            assert_eq!(undecodable, 0, "{compression} cut {cut}: every message kept decodes");
            if got.len() < all.len() {
                assert!(!damage.is_clean(), "{compression} cut {cut}: the loss must be counted");
                assert!(damage.errors.iter().any(|e| e.contains("damaged.bag") && e.contains("offset")), "{compression} cut {cut}: {:?}", damage.errors);
            }
            salvaged += usize::from(got.len() > complete);
        }
        println!(
            "{compression}: {} bytes, {} chunks, {} messages; {trials} cuts, {salvaged} kept messages of the cut chunk",
            bytes.len(),
            ends.len(),
            all.len()
        );
        // The cut chunk's complete messages are kept: uncompressed, always;
        // lz4 block by block; bz2 only once a whole block decompresses.
        if compression != "bz2" {
            assert!(salvaged > 20, "{compression}: messages of a cut chunk were salvaged only {salvaged} times");
        }
    }
}

#[test]
fn flipped_bytes_in_a_ros1_bag_keep_the_messages_before_them() {
    let Some(py) = ros1_bags::rosbag_python() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(0xf11b);
    for compression in ["none", "bz2", "lz4"] {
        let (bytes, all, ends) = ros1_bag(&py, dir.path(), compression, 120);
        let (mut skipped, mut lossy, mut kept) = (0, 0, 0);
        for trial in 0..150 {
            let mut b = bytes.clone();
            let flips: Vec<usize> = (0..rng.random_range(1..=8)).map(|_| rng.random_range(13..b.len())).collect();
            for &at in &flips {
                b[at] ^= 1u8 << rng.random_range(0..8);
            }
            let first = *flips.iter().min().unwrap();
            let before: usize = ends.iter().take_while(|(end, _)| *end <= first).map(|(_, n)| n).sum();
            let (got, _, damage) = read_bag(&b);
            assert!(got.len() >= before, "{compression} trial {trial}: read {} < {before} before the first flip at {first}", got.len());
            assert_prefix(&all, &got[..before], &format!("{compression} trial {trial}"));
            if got.len() < all.len() {
                assert!(!damage.is_clean(), "{compression} trial {trial}: the loss must be counted ({} of {})", got.len(), all.len());
            }
            skipped += damage.chunks_skipped;
            lossy += usize::from(got.len() < all.len());
            kept += got.len();
        }
        println!(
            "{compression}: 150 copies with 1-8 flipped bits: {skipped} chunks skipped, {lossy} copies lost messages (each counted), {kept} of {} messages read",
            150 * all.len()
        );
        if compression != "none" {
            assert!(skipped > 30, "{compression}: a flip in compressed data must skip its chunk ({skipped} skipped)");
        }
    }
}

#[test]
fn hostile_ros1_records_are_skipped_and_the_bag_still_reads() {
    let Some(py) = ros1_bags::rosbag_python() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for compression in ["none", "lz4"] {
        let (bytes, all, _) = ros1_bag(&py, dir.path(), compression, 40);
        // The first chunk starts right after the bag header record.
        let header_len = u32::from_le_bytes(bytes[13..17].try_into().unwrap()) as usize;
        let data_len = u32::from_le_bytes(bytes[17 + header_len..21 + header_len].try_into().unwrap()) as usize;
        let first_chunk = 13 + 8 + header_len + data_len;
        let field = |name: &str, v: &[u8]| [&((name.len() + 1 + v.len()) as u32).to_le_bytes()[..], name.as_bytes(), b"=", v].concat();
        let rec = |fields: Vec<u8>, data_len: u32, data: &[u8]| [&(fields.len() as u32).to_le_bytes()[..], &fields, &data_len.to_le_bytes(), data].concat();
        let chunk = |c: &[u8], size: u32| [field("op", &[5]), field("compression", c), field("size", &size.to_le_bytes())].concat();
        let message = [field("op", &[2]), field("conn", &99u32.to_le_bytes()), field("time", &[0; 8])].concat();
        for (what, patch) in [
            ("a header claiming 4 GiB", u32::MAX.to_le_bytes().to_vec()),
            ("a chunk claiming 4 GiB uncompressed", rec(chunk(b"lz4", u32::MAX), 40, &[0x55; 40])),
            ("an uncompressed chunk claiming 4 GiB of data", rec(chunk(b"none", 10), u32::MAX - 3, b"")),
            ("an lz4 chunk claiming 4 GiB of data", rec(chunk(b"lz4", 10), u32::MAX - 3, b"")),
            ("a message on an undefined connection", rec(message.clone(), 4, b"data")),
            ("zstd", rec(chunk(b"zstd", 4), 4, b"data")),
        ] {
            let hostile = [&bytes[..first_chunk], &patch, &bytes[first_chunk..]].concat();
            let (got, undecodable, damage) = read_bag(&hostile);
            assert!(!damage.is_clean(), "{compression}, {what}: must be reported");
            assert_eq!((got.len(), undecodable), (all.len(), 0), "{compression}, {what}: {}", damage.summary());
            assert_prefix(&all, &got, &format!("{compression}, {what}"));
        }
    }
}

#[test]
fn a_non_bag_is_a_one_line_error_naming_it_and_garbage_after_the_magic_reads_nothing() {
    use record::bag1::Bag1Reader;
    let dir = tempfile::tempdir().unwrap();
    for (name, content, needle) in
        [("empty.bag", &b""[..], "too short"), ("short.bag", b"#ROSBAG", "too short"), ("notes.bag", b"hello, this is not a bag\n", "not a ROS 1 bag")]
    {
        let path = dir.path().join(name);
        std::fs::write(&path, content).unwrap();
        let e = Bag1Reader::open(&path).err().unwrap().to_string();
        assert!(e.contains(name) && e.contains(needle) && !e.contains('\n'), "{e}");
        assert!(Bag1Reader::from_bytes(content.to_vec(), &path).is_err());
    }
    assert!(matches!(Bag1Reader::open(&dir.path().join("missing.bag")), Err(record::RecordError::Io { .. })));
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for len in [0usize, 1, 7, 100, 5000] {
        let mut b = record::bag1::MAGIC.to_vec();
        b.extend((0..len).map(|_| rng.random::<u8>()));
        let mut r = Bag1Reader::from_bytes(b, Path::new("garbage.bag")).unwrap();
        assert!(r.next_raw().is_none(), "len {len}");
        let d = r.damage();
        assert_eq!(d.bytes_unread, len as u64, "len {len}: {}", d.summary());
        assert!(d.errors.iter().all(|e| e.contains("garbage.bag")) && !d.errors.is_empty(), "{:?}", d.errors);
    }
}

/// The fuzz seeds are genuine rosbag bags; one is the `none` seed as rosbag
/// leaves it when killed (bag header not rewritten: index position 0), cut
/// in a chunk. Needs no Python.
#[test]
fn an_unfinished_ros1_bag_cut_in_a_chunk_reads_up_to_the_cut() {
    let seeds = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/bag1_reader");
    let read = |name: &str| read_bag(&std::fs::read(seeds.join(name)).unwrap());
    let (full, undecodable, damage) = read("seed-none.bag");
    // 12 frames: two poses and a /tf each, /tf_legacy every 5th, /note every 10th.
    assert_eq!((full.len(), undecodable), (12 * 3 + 3 + 2, 0));
    assert!(damage.is_clean() && damage.expected_messages == Some(full.len() as u64), "{}", damage.summary());
    for name in ["seed-bz2.bag", "seed-lz4.bag"] {
        let (other, undecodable, damage) = read(name);
        assert_eq!(undecodable, 0, "{name}");
        assert!(damage.is_clean(), "{name}: {}", damage.summary());
        assert_prefix(&full, &other, name);
        assert_eq!(other.len(), full.len(), "{name}");
    }
    let (cut, undecodable, damage) = read("seed-unfinished-cut.bag");
    assert!(!cut.is_empty() && cut.len() < full.len(), "{} of {}", cut.len(), full.len());
    assert_prefix(&full, &cut, "unfinished cut");
    assert_eq!(undecodable, 0);
    assert_eq!((damage.unfinished_files, damage.expected_messages), (1, None));
    assert!(damage.chunks_partial == 1 && !damage.is_clean(), "{}", damage.summary());
}

// ---- rosbag2 with sqlite3 storage (.db3) ----
//
// The truth for "what is readable" comes from the file's bytes, walked here
// page by page (the messages table's b-tree), not from SQLite or our reader.

use record::db3::Db3Reader;
use record::msg::{Header, Point, Pose, PoseStamped, Quaternion};

/// The tables as ROS 2 Humble's rosbag2 (schema 3) creates them.
const HUMBLE_SCHEMA: &str = "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
    INSERT INTO schema VALUES (3, 'humble');
    CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
    CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
    CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
    CREATE INDEX timestamp_idx ON messages (timestamp ASC);
    INSERT INTO topics VALUES (1, '/cf1/pose', 'geometry_msgs/msg/PoseStamped', 'cdr', '');
    INSERT INTO topics VALUES (2, '/cf2/pose', 'geometry_msgs/msg/PoseStamped', 'cdr', '');";

type Db3Row = (String, u64, Vec<u8>);
/// The rows read, by id, the damage and the order the reader found.
type Db3Read = (Vec<(i64, Db3Row)>, record::Damage, record::order::TimeOrder);

/// `n` PoseStamped alternating between /cf1/pose and /cf2/pose; row id i + 1
/// holds element i.
fn db3_bag(path: &Path, n: u64) -> Vec<Db3Row> {
    db3_bag_framed(path, n, "world")
}

/// The same with another frame id: a long one makes rows spill onto overflow pages.
fn db3_bag_framed(path: &Path, n: u64, frame: &str) -> Vec<Db3Row> {
    let c = rusqlite::Connection::open(path).unwrap();
    c.execute_batch(HUMBLE_SCHEMA).unwrap();
    let tx = c.unchecked_transaction().unwrap();
    let mut rows = Vec::new();
    for i in 0..n {
        let stamp = 1_700_000_000_000_000_000 + i as i64 * 8_333_333;
        let x = i as f64 * 1e-3;
        let pose = PoseStamped {
            header: Header::new(stamp, frame),
            pose: Pose {
                position: Point { x: x.sin(), y: x.cos(), z: 1.0 + x },
                orientation: Quaternion { x: 0.0, y: 0.0, z: (x / 2.0).sin(), w: (x / 2.0).cos() },
            },
        };
        let data = record::cdr::encode(&pose).unwrap();
        let topic = 1 + i % 2;
        tx.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)", (topic as i64, stamp + 1_000, &data)).unwrap();
        rows.push((format!("/cf{topic}/pose"), (stamp + 1_000) as u64, data));
    }
    tx.commit().unwrap();
    rows
}

/// (row id, topic, log time, payload) of every message, and the damage.
fn read_db3(path: &Path) -> record::Result<(Vec<(i64, Db3Row)>, record::Damage)> {
    read_db3_ordered(path).map(|(rows, damage, _)| (rows, damage))
}

/// The same through `RawReader`, and the order it found (and read the
/// file in), with its count of messages delivered late.
fn read_db3_ordered(path: &Path) -> record::Result<Db3Read> {
    let mut r = record::RawReader::open(path)?;
    let mut out = Vec::new();
    while let Some(m) = r.next_raw() {
        out.push((i64::from(m.sequence), (m.channel.topic.clone(), m.log_time, m.data.to_vec())));
    }
    Ok((out, r.damage().clone(), r.time_order()))
}

fn be32(b: &[u8]) -> u32 {
    u32::from_be_bytes(b[..4].try_into().unwrap())
}

/// An SQLite varint and its length.
fn varint(b: &[u8]) -> (u64, usize) {
    let mut v = 0u64;
    for (i, &byte) in b.iter().take(8).enumerate() {
        v = (v << 7) | u64::from(byte & 0x7f);
        if byte & 0x80 == 0 {
            return (v, i + 1);
        }
    }
    ((v << 8) | u64::from(b[8]), 9)
}

struct Layout {
    page_size: usize,
    /// Pages SQLite needs to open the bag: the schema, the topics table's and the messages table's roots.
    needed_pages: u32,
    messages_root: u32,
    /// The messages table's leaf pages: (page number, row ids), in id order.
    leaves: Vec<(u32, Vec<i64>)>,
}

fn layout(path: &Path) -> Layout {
    let c = rusqlite::Connection::open(path).unwrap();
    let root = |name: &str| c.query_row("SELECT rootpage FROM sqlite_master WHERE name = ?1", [name], |r| r.get::<_, u32>(0)).unwrap();
    let (messages_root, topics_root) = (root("messages"), root("topics"));
    let bytes = std::fs::read(path).unwrap();
    let page_size = match u16::from_be_bytes([bytes[16], bytes[17]]) {
        1 => 65536,
        p => p as usize,
    };
    let mut leaves = Vec::new();
    let mut stack = vec![messages_root];
    while let Some(n) = stack.pop() {
        let page = &bytes[(n as usize - 1) * page_size..n as usize * page_size];
        let cells = u16::from_be_bytes([page[3], page[4]]) as usize;
        match page[0] {
            0x05 => {
                let mut children: Vec<u32> = (0..cells).map(|k| be32(&page[u16::from_be_bytes([page[12 + 2 * k], page[13 + 2 * k]]) as usize..])).collect();
                children.push(be32(&page[8..]));
                stack.extend(children.into_iter().rev());
            }
            0x0d => {
                let ids = (0..cells)
                    .map(|k| {
                        let at = u16::from_be_bytes([page[8 + 2 * k], page[9 + 2 * k]]) as usize;
                        let (_, used) = varint(&page[at..]);
                        varint(&page[at + used..]).0 as i64
                    })
                    .collect();
                leaves.push((n, ids));
            }
            t => panic!("page {n}: type {t:#x} in the messages b-tree"),
        }
    }
    Layout { page_size, needed_pages: messages_root.max(topics_root).max(1), messages_root, leaves }
}

fn assert_rows_are_the_bags(what: &str, got: &[(i64, Db3Row)], all: &[Db3Row]) {
    for w in got.windows(2) {
        assert!(w[0].0 < w[1].0, "{what}: ids in file order");
    }
    for (id, row) in got {
        assert_eq!(row, &all[*id as usize - 1], "{what}: row id {id} read as written");
    }
}

#[test]
fn a_db3_cut_anywhere_yields_every_row_on_the_pages_before_the_cut() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.db3");
    let all = db3_bag(&full, 3000);
    let bytes = std::fs::read(&full).unwrap();
    let l = layout(&full);
    assert!(l.leaves.len() > 40, "want many leaf pages, got {}", l.leaves.len());
    let (got, clean) = read_db3(&full).unwrap();
    assert_eq!(got.len(), all.len());
    assert!(clean.is_clean(), "{}", clean.summary());

    let mut rng = ChaCha8Rng::seed_from_u64(0xdb3);
    let sub = dir.path().join("cut");
    std::fs::create_dir(&sub).unwrap();
    let path = sub.join("cut.db3");
    for trial in 0..80 {
        let cut = if trial < 4 { [16, 99, 100, l.page_size + 7][trial] } else { rng.random_range(0..bytes.len()) };
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let what = format!("trial {trial}, cut at {cut} of {}", bytes.len());
        match read_db3(&path) {
            Err(e) => {
                let e = e.to_string();
                assert!(cut < l.needed_pages as usize * l.page_size, "{what}: the schema and roots are there, yet: {e}");
                assert!(e.contains("cut.db3") && !e.contains('\n'), "{what}: {e}");
            }
            Ok((got, damage)) => {
                assert_rows_are_the_bags(&what, &got, &all);
                let complete: Vec<i64> = l.leaves.iter().filter(|(n, _)| *n as usize * l.page_size <= cut).flat_map(|(_, ids)| ids.clone()).collect();
                let read: std::collections::HashSet<i64> = got.iter().map(|(id, _)| *id).collect();
                if cut >= l.messages_root as usize * l.page_size {
                    let missing = complete.iter().filter(|id| !read.contains(id)).count();
                    assert_eq!(missing, 0, "{what}: {missing} rows on complete pages not read; {}", damage.summary());
                }
                if got.len() < all.len() {
                    assert!(!damage.is_clean(), "{what}: loss must be reported");
                    assert!(damage.errors.iter().all(|e| e.contains("cut.db3")), "{what}: {:?}", damage.errors);
                }
            }
        }
        assert_eq!(std::fs::read(&path).unwrap(), &bytes[..cut], "{what}: the file was written to");
        assert_eq!(std::fs::read_dir(&sub).unwrap().count(), 1, "{what}: a journal or WAL appeared");
    }
}

/// Rows of 10 kB spill onto overflow pages; wherever the cut falls (a leaf,
/// an overflow page, the index), no row comes back unlike the one written.
#[test]
fn a_db3_of_large_rows_cut_anywhere_never_yields_a_row_unlike_the_written_one() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.db3");
    let all = db3_bag_framed(&full, 300, &"frame/".repeat(1700));
    let bytes = std::fs::read(&full).unwrap();
    let page = layout(&full).page_size;
    assert!(all[0].2.len() > 2 * page);
    let mut rng = ChaCha8Rng::seed_from_u64(0x0f1);
    let path = dir.path().join("cut.db3");
    let mut salvaged = 0;
    for trial in 0..60 {
        let cut = rng.random_range(bytes.len() / 10..bytes.len());
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let (got, damage) = read_db3(&path).unwrap();
        let what = format!("trial {trial}, cut at {cut} of {}", bytes.len());
        assert_rows_are_the_bags(&what, &got, &all);
        assert!(got.len() < all.len() && !damage.is_clean(), "{what}: {}", damage.summary());
        salvaged += got.len();
    }
    println!("60 cuts of a bag of {} rows of 10 kB: {salvaged} rows salvaged, each as written", all.len());
    assert!(salvaged > 60 * all.len() / 4, "salvaged only {salvaged} rows in 60 cuts");
}

#[test]
fn db3_leaf_pages_destroyed_lose_exactly_their_rows_and_reading_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.db3");
    let all = db3_bag(&full, 3000);
    let l = layout(&full);
    let mut bytes = std::fs::read(&full).unwrap();
    // Three leaves apart from each other, the first and the last: five ranges.
    let victims = [0, 5, 17, 30, l.leaves.len() - 1];
    let mut lost = std::collections::HashSet::new();
    for (k, &v) in victims.iter().enumerate() {
        let (page, ids) = &l.leaves[v];
        let at = (*page as usize - 1) * l.page_size;
        // Zeros, or bytes that are no b-tree page either.
        let fill = if k % 2 == 0 { 0 } else { 0xa5 };
        bytes[at..at + l.page_size].fill(fill);
        lost.extend(ids.iter().copied());
    }
    let bad = dir.path().join("bad.db3");
    std::fs::write(&bad, &bytes).unwrap();
    let (got, damage) = read_db3(&bad).unwrap();
    assert_rows_are_the_bags("destroyed leaves", &got, &all);
    let want: Vec<i64> = (1..=all.len() as i64).filter(|id| !lost.contains(id)).collect();
    assert_eq!(got.iter().map(|(id, _)| *id).collect::<Vec<_>>(), want, "{}", damage.summary());
    assert_eq!(damage.expected_messages, Some(all.len() as u64), "count(*) still answers from the index");
    assert_eq!(damage.messages_lost, lost.len() as u64, "{}", damage.summary());
    assert_eq!(damage.row_ranges_skipped, victims.len() as u64, "{}", damage.summary());
    assert!(damage.errors.iter().any(|e| e.contains("bad.db3") && e.contains("malformed")), "{:?}", damage.errors);
    assert!(damage.summary().contains("messages lost"));

    // The messages table's root destroyed: nothing of it is reachable.
    let mut bytes = std::fs::read(&full).unwrap();
    let at = (l.messages_root as usize - 1) * l.page_size;
    bytes[at..at + l.page_size].fill(0);
    std::fs::write(&bad, &bytes).unwrap();
    let (got, damage) = read_db3(&bad).unwrap();
    assert!(got.is_empty());
    assert_eq!(damage.messages_lost, all.len() as u64, "{}", damage.summary());
    assert!(!damage.is_clean());
}

#[test]
fn inputs_that_are_no_db3_bag_are_one_line_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.db3");
    db3_bag(&full, 10);
    let head = std::fs::read(&full).unwrap()[..100].to_vec();
    let no_tables = dir.path().join("plain.db3");
    rusqlite::Connection::open(&no_tables).unwrap().execute_batch("CREATE TABLE readings(t INTEGER, v REAL); INSERT INTO readings VALUES (1, 2.5);").unwrap();
    let mut random = vec![0u8; 8192];
    ChaCha8Rng::seed_from_u64(7).fill(&mut random[..]);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.db3", Vec::new(), "too short"),
        ("text.db3", b"timestamp tx ty tz qx qy qz qw\n".to_vec(), "not an SQLite database"),
        ("random.db3", random, "not an SQLite database"),
        ("header_only.db3", head, "full.db3-like"),
    ];
    for (name, bytes, want) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, &bytes).unwrap();
        let e = Db3Reader::open(&p).err().unwrap_or_else(|| panic!("{name} opened")).to_string();
        assert!(e.contains(name) && !e.contains('\n'), "{name}: {e}");
        if want != "full.db3-like" {
            assert!(e.contains(want), "{name}: {e}");
        }
    }
    let e = Db3Reader::open(&no_tables).err().unwrap().to_string();
    assert!(e.contains("plain.db3") && e.contains("not a rosbag2 bag: no topics or messages table"), "{e}");
}

#[test]
fn a_db3_folder_with_one_unusable_file_reads_the_others() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    let first = db3_bag(&bag.join("bag_0.db3"), 20);
    std::fs::write(bag.join("bag_1.db3"), b"SQLite format 3\0 but nothing after the magic").unwrap();
    let third = db3_bag(&bag.join("bag_2.db3"), 30);
    let yaml =
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths:\n  - bag_0.db3\n  - bag_1.db3\n  - bag_2.db3\n";
    std::fs::write(bag.join("metadata.yaml"), yaml).unwrap();
    let (got, damage) = read_db3(&bag).unwrap();
    let rows: Vec<Db3Row> = got.into_iter().map(|(_, r)| r).collect();
    assert_eq!(rows, [first, third].concat());
    assert!(damage.errors.iter().any(|e| e.contains("bag_1.db3")), "{:?}", damage.errors);
    assert!(damage.bytes_unread > 0 && !damage.is_clean());
    assert_eq!(damage.expected_messages, Some(50));
}

#[test]
fn hundreds_of_damaged_db3_copies_read_without_panic_and_stay_unwritten() {
    // Not cut short, most copies are read by the direct page scan until it
    // meets the damage, then by SQLite.
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.db3");
    let all = db3_bag(&full, 1500);
    let bytes = std::fs::read(&full).unwrap();
    let page = layout(&full).page_size;
    let mut rng = ChaCha8Rng::seed_from_u64(0xbad);
    let sub = dir.path().join("damaged");
    std::fs::create_dir(&sub).unwrap();
    let path = sub.join("damaged.db3");
    let (mut opened, mut lossy, mut by_time_reads) = (0, 0, 0);
    let trials = 400;
    for trial in 0..trials {
        let mut b = bytes.clone();
        match trial % 5 {
            0 => {
                for _ in 0..rng.random_range(1..=8) {
                    let at = rng.random_range(0..b.len());
                    b[at] ^= 1u8 << rng.random_range(0..8);
                }
            }
            4 => {
                // Page headers, cell pointers and the first cells: what a b-tree walk parses.
                for _ in 0..rng.random_range(1..=4) {
                    let at = rng.random_range(0..b.len() / page) * page + rng.random_range(0..64);
                    b[at] ^= 1u8 << rng.random_range(0..8);
                }
            }
            1 => {
                let at = rng.random_range(0..b.len());
                let len = rng.random_range(0..4096usize).min(b.len() - at);
                b[at..at + len].fill(0);
            }
            2 => {
                // A whole page of noise.
                let p = rng.random_range(0..b.len() / page);
                rng.fill(&mut b[p * page..(p + 1) * page]);
            }
            _ => b.truncate(rng.random_range(0..b.len())),
        }
        std::fs::write(&path, &b).unwrap();
        match read_db3_ordered(&path) {
            Ok((got, damage, order)) => {
                opened += 1;
                // A flipped timestamp can put the file out of time order:
                // then it is read by (timestamp, id), else in id order.
                let by_time = order.method == record::order::OrderMethod::Query;
                by_time_reads += usize::from(by_time);
                // A damaged index can misplace a row read along it: then
                // it comes late, and is counted so (never hidden).
                let mut latest = 0;
                let late = got
                    .iter()
                    .filter(|(_, (_, t, _))| {
                        let behind = *t < latest;
                        latest = latest.max(*t);
                        behind
                    })
                    .count();
                assert_eq!(order.late_messages, late as u64, "trial {trial}: late messages counted");
                for w in got.windows(2) {
                    let ((i, (_, t, _)), (j, (_, u, _))) = (&w[0], &w[1]);
                    let ascending = if by_time { (t, i) < (u, j) || !damage.is_clean() } else { i < j };
                    assert!(ascending, "trial {trial}: rows in {} order: {:?} then {:?}", if by_time { "time" } else { "id" }, (i, t), (j, u));
                }
                if got.len() < all.len() {
                    lossy += 1;
                    assert!(!damage.is_clean(), "trial {trial}: {} of {} rows read, yet no damage reported", got.len(), all.len());
                }
            }
            Err(e) => assert!(!e.to_string().contains('\n') && e.to_string().contains("damaged.db3"), "trial {trial}: {e}"),
        }
        assert_eq!(std::fs::read(&path).unwrap(), b, "trial {trial}: the file was written to");
        assert_eq!(std::fs::read_dir(&sub).unwrap().count(), 1, "trial {trial}: a journal or WAL appeared");
    }
    println!(
        "{opened} of {trials} damaged copies opened ({by_time_reads} read in time order), {lossy} of them read with loss (each reported), {} refused with a one-line error",
        trials - opened
    );
    assert!(opened > 200 && lossy > 40, "opened {opened}, lossy {lossy}: the damage should mostly leave something readable");
}

/// A bag whose recorder was killed in WAL mode (rosbag2's `resilient`
/// preset): the rows are in the `-wal` file beside it. Reading sees them and
/// leaves the bag and its WAL as they were.
#[test]
fn an_unfinished_db3_in_wal_mode_reads_its_wal_and_writes_neither_file() {
    let dir = tempfile::tempdir().unwrap();
    let live = dir.path().join("live.db3");
    let c = rusqlite::Connection::open(&live).unwrap();
    c.execute_batch("PRAGMA journal_mode = WAL; PRAGMA wal_autocheckpoint = 0;").unwrap();
    drop(c);
    let all = db3_bag(&live, 500);
    // Reopen, append more and copy the files while the writer still holds them.
    let c = rusqlite::Connection::open(&live).unwrap();
    c.execute_batch("PRAGMA wal_autocheckpoint = 0;").unwrap();
    c.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (1, 5, x'00010000')", ()).unwrap();
    let copy = dir.path().join("copy");
    std::fs::create_dir(&copy).unwrap();
    let (db, wal) = (copy.join("bag_0.db3"), copy.join("bag_0.db3-wal"));
    std::fs::copy(&live, &db).unwrap();
    std::fs::copy(dir.path().join("live.db3-wal"), &wal).unwrap();
    let before = (std::fs::read(&db).unwrap(), std::fs::read(&wal).unwrap());
    assert!(before.1.len() > 4096, "the rows are in the WAL");
    let (got, damage) = read_db3(&db).unwrap();
    assert_eq!(got.len(), all.len() + 1, "{}", damage.summary());
    // The row appended at time 5 ns comes first, in time order.
    assert_eq!((got[0].0, got[0].1.1), (all.len() as i64 + 1, 5), "the WAL's row first, by its time");
    assert_rows_are_the_bags("wal", &got[1..], &all);
    assert!(damage.is_clean(), "{}", damage.summary());
    assert_eq!((std::fs::read(&db).unwrap(), std::fs::read(&wal).unwrap()), before, "bag or WAL written");
    drop(c);
}
