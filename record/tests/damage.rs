//! Damaged logs: cut at random offsets, a corrupted chunk, hostile lengths.
//! The truth for "what is readable" comes from the `mcap` crate's own chunk
//! index of the intact file, not from our reader.

mod common;

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use record::{FlightReader, RawReader, Recorder, RecorderOptions, recover};

/// Small chunks so a cut falls between many of them.
fn small_chunk_flight(path: &Path, steps: u64) -> u64 {
    let mut opts = RecorderOptions::default();
    opts.writer.chunk_size = 8 << 10;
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
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    let total = small_chunk_flight(&full, 300);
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
        let complete: u64 = ends
            .iter()
            .filter(|(end, _)| *end as usize <= cut)
            .map(|(_, n)| n)
            .sum();
        assert!(
            got.len() as u64 >= complete,
            "trial {trial} cut {cut}: read {} < {complete} in complete chunks",
            got.len()
        );
        assert_eq!(
            &all[..got.len()],
            &got[..],
            "trial {trial}: messages read are a prefix of the log"
        );
        if (got.len() as u64) < total {
            assert!(
                !damage.is_clean() || damage.unfinished_files > 0,
                "trial {trial}: loss must be reported"
            );
        }

        let fixed = dir.path().join("fixed.mcap");
        let report = recover(&cut_path, &fixed).unwrap();
        assert_eq!(report.kept, got.len() as u64);
        // The recovered file is valid and indexed for the mcap crate too.
        let fixed_bytes = std::fs::read(&fixed).unwrap();
        let summary = mcap::Summary::read(&fixed_bytes)
            .unwrap()
            .expect("recovered file has a summary");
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

fn corrupt_one_chunk(index: usize) {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    small_chunk_flight(&full, 200);
    let mut bytes = std::fs::read(&full).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let victim = &summary.chunk_indexes[index];
    let lost = summary.stream_chunk(&bytes, victim).unwrap().count();
    let (all, _) = read_all(&full);
    // Flip a byte in the middle of the chunk's compressed records.
    let at = (victim.chunk_start_offset + victim.chunk_length / 2) as usize;
    bytes[at] ^= 0x40;
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let (got, damage) = read_all(&bad);
    assert_eq!(damage.chunks_skipped, 1, "{}", damage.summary());
    assert_eq!(damage.unknown_channel, 0, "{}", damage.summary());
    assert_eq!(got.len(), all.len() - lost);
    let before: u64 = summary.chunk_indexes[..index]
        .iter()
        .map(|c| summary.stream_chunk(&bytes, c).unwrap().count() as u64)
        .sum();
    assert_eq!(&got[..before as usize], &all[..before as usize]);
    assert_eq!(&got[before as usize..], &all[before as usize + lost..]);
    assert!(damage.summary().contains("chunks skipped"));
}

#[test]
fn a_broken_chunk_length_resyncs_at_the_next_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    small_chunk_flight(&full, 200);
    let mut bytes = std::fs::read(&full).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let victim = &summary.chunk_indexes[3];
    let lost = summary.stream_chunk(&bytes, victim).unwrap().count();
    let (all, _) = read_all(&full);
    // Zero the chunk's opcode and length: the record is unrecognisable.
    let at = victim.chunk_start_offset as usize;
    bytes[at..at + 9].fill(0);
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let (got, damage) = read_all(&bad);
    assert_eq!(got.len(), all.len() - lost, "{}", damage.summary());
    assert!(damage.bytes_unread >= victim.chunk_length);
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
        assert!(
            !damage.is_clean() || !damage.errors.is_empty(),
            "hostile record must be reported"
        );
        assert_eq!(got.len(), all.len(), "{}", damage.summary());
    }
}

#[test]
fn not_an_mcap_file_is_a_one_line_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("notes.txt");
    std::fs::write(&path, "hello, this is not a log\n").unwrap();
    let e = FlightReader::open(&path).err().unwrap().to_string();
    assert!(
        e.contains("notes.txt") && e.contains("unknown format: not MCAP") && !e.contains('\n'),
        "{e}"
    );
}

#[test]
fn hundreds_of_damaged_copies_read_and_recover_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    small_chunk_flight(&full, 120);
    let bytes = std::fs::read(&full).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let chunks: Vec<(usize, usize)> = summary
        .chunk_indexes
        .iter()
        .map(|c| (c.chunk_start_offset as usize, c.chunk_length as usize))
        .collect();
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
        let start = std::time::Instant::now();
        match FlightReader::open(&path) {
            Ok(reader) => {
                let mut reader = reader.all_topics(true);
                let n = reader.by_ref().count();
                let _ = (n, reader.damage().summary());
                let report = recover(&path, &fixed).unwrap();
                assert!(
                    mcap::Summary::read(&std::fs::read(&fixed).unwrap())
                        .unwrap()
                        .is_some()
                );
                let _ = report.summary();
            }
            Err(e) => assert!(!e.to_string().contains('\n')),
        }
        assert!(
            start.elapsed().as_secs() < 10,
            "trial {trial} took too long"
        );
    }
}
