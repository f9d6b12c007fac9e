//! Everything recorded reads back bit-identical: every message type on every
//! topic, log times, and the metadata record.

use crate::common;

use record::{Container, FlightReader, Message};

#[test]
fn every_message_and_the_params_read_back_identically() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flight.mcap");
    let steps = 400;
    let stats = common::record_flight(&path, steps);
    let per_step = common::step(0).len() as u64;
    assert_eq!(stats.written, steps * per_step);
    assert_eq!(stats.dropped, 0);

    let mut reader = FlightReader::open(&path).unwrap().all_topics(true);
    let mut expected = (0..steps).flat_map(|i| common::step(i).into_iter().map(move |(t, m)| (i, t, m)));
    let mut n = 0;
    for entry in reader.by_ref() {
        let (i, topic, msg) = expected.next().expect("no more messages than recorded");
        assert_eq!(&*entry.topic, topic);
        assert_eq!(entry.log_time_ns, common::log_time(i));
        // Every topic is its stream's, but the marker's: only tools draw it.
        assert_eq!(entry.stream.map(|s| s.topic()), (topic != record::topics::CATENARY_MARKER).then_some(topic));
        assert_eq!(entry.message, msg, "step {i} topic {topic}");
        if let (Message::Pose(a), Message::Pose(b)) = (&entry.message, &msg) {
            assert_eq!(a.pose.position.x.to_bits(), b.pose.position.x.to_bits());
        }
        n += 1;
    }
    assert_eq!(n, steps * per_step);
    assert!(reader.damage().is_clean(), "{}", reader.damage().summary());
    assert_eq!(reader.damage().expected_messages, Some(n));
    assert_eq!(reader.damage().unfinished_files, 0);
    assert_eq!(reader.params().unwrap(), common::params());
    assert_eq!(reader.raw().profile(), Some("ros2"));
}

#[test]
fn default_map_yields_only_mapped_streams_and_skips_unmapped_topics() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flight.mcap");
    common::record_flight(&path, 10);
    let n = FlightReader::open(&path).unwrap().count();
    // Every default topic is a stream but `/catenary/marker`, so only it is skipped.
    let marker = common::step(0).iter().filter(|(t, _)| *t == record::topics::CATENARY_MARKER).count();
    assert_eq!(marker, 1);
    assert_eq!(n as u64, 10 * (common::step(0).len() - marker) as u64);
}

#[test]
fn entries_on_stream_are_the_entries_without_their_topics() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flight.mcap");
    common::record_flight(&path, 50);
    // The default map, and /tf bodies (entries the reader makes on the way).
    let bodies = record::TopicMap::default().with_bodies(Some(record::topics::FRAME_A.into()), Some(record::topics::FRAME_B.into()));
    for map in [record::TopicMap::default(), bodies] {
        let want: Vec<_> = FlightReader::with_map(&path, map.clone()).unwrap().map(|e| (e.stream, e.log_time_ns, e.message)).collect();
        let mut reader = FlightReader::with_map(&path, map).unwrap();
        let got: Vec<_> = std::iter::from_fn(|| reader.next_on_stream()).map(|e| (e.stream, e.log_time_ns, e.message)).collect();
        assert!(want.len() >= 50 * 10, "{}", want.len());
        assert_eq!(got, want);
    }
}

/// An MCAP file of 3 chunks of messages with metadata records at the start
/// and at the end, written by the mcap crate with `options`.
fn metadata_file(options: mcap::WriteOptions) -> Vec<u8> {
    let mut w = options.chunk_size(Some(256)).create(std::io::Cursor::new(Vec::new())).unwrap();
    let meta = |name: &str, v: &str| mcap::records::Metadata { name: name.into(), metadata: [("k".to_string(), v.to_string())].into() };
    w.write_metadata(&meta("first", "1")).unwrap();
    let schema = w.add_schema("std_msgs/msg/Empty", "ros2msg", b"").unwrap();
    let channel = w.add_channel(schema, "/x", "cdr", &Default::default()).unwrap();
    for i in 0..30u64 {
        let header = mcap::records::MessageHeader { channel_id: channel, sequence: i as u32, log_time: i, publish_time: i };
        w.write_to_known_channel(&header, &[0, 1, 0, 0, 0, 0, 0, 0]).unwrap();
    }
    w.write_metadata(&meta("last", "2")).unwrap();
    w.finish().unwrap();
    w.into_inner().into_inner()
}

/// Where the first record with `opcode` is, walking the records from `at`.
fn first_record(bytes: &[u8], mut at: usize, opcode: u8) -> usize {
    loop {
        let (op, _, used) = record::wire::next_record(&bytes[at..]).unwrap().unwrap();
        if op == opcode {
            return at;
        }
        at += used;
    }
}

/// Where the summary's first metadata index record's offset field is.
fn metadata_index_offset_field(bytes: &[u8]) -> usize {
    let footer = bytes.len() - 8 - (1 + 8 + 20);
    let summary_start = u64::from_le_bytes(bytes[footer + 9..footer + 17].try_into().unwrap()) as usize;
    first_record(bytes, summary_start, record::wire::op::METADATA_INDEX) + 9
}

/// Metadata is known at open, before the first message: through the
/// summary's metadata index when there is one, by walking the records when
/// there is none or it points elsewhere.
#[test]
fn metadata_is_known_at_open_through_the_index_or_the_walk() {
    let dir = tempfile::tempdir().unwrap();
    let indexed = metadata_file(mcap::WriteOptions::new());
    let mut misleading = indexed.clone();
    let field = metadata_index_offset_field(&misleading);
    misleading[field..field + 8].copy_from_slice(&8u64.to_le_bytes()); // the Header record
    let cases = [
        ("indexed", indexed),
        ("not indexed", metadata_file(mcap::WriteOptions::new().emit_metadata_indexes(false))),
        ("no summary", metadata_file(mcap::WriteOptions::new().emit_summary_records(false).emit_metadata_indexes(false))),
        ("index pointing at the header", misleading),
    ];
    for (what, bytes) in cases {
        let path = dir.path().join(format!("{what}.mcap"));
        std::fs::write(&path, &bytes).unwrap();
        let mut reader = record::McapReader::open(&path).unwrap();
        let names: Vec<&str> = reader.metadata().iter().map(|(name, _)| name.as_str()).collect();
        assert_eq!(names, ["first", "last"], "{what}");
        assert_eq!(reader.metadata()[1].1["k"], "2", "{what}");
        let mut n = 0;
        while reader.next_raw().is_some() {
            n += 1;
        }
        assert_eq!(n, 30, "{what}");
        assert_eq!(reader.metadata().len(), 2, "{what}: no record twice");
        assert!(reader.damage().is_clean(), "{what}: {}", reader.damage().summary());
    }
    // A chunk whose length runs past the end stops the walk before the last
    // record; the index still finds it at open.
    for (indexes, names) in [(true, &["first", "last"][..]), (false, &["first"][..])] {
        let mut bytes = metadata_file(mcap::WriteOptions::new().emit_metadata_indexes(indexes));
        let chunk = first_record(&bytes, record::wire::MAGIC.len(), record::wire::op::CHUNK);
        bytes[chunk + 1..chunk + 9].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
        let path = dir.path().join(format!("damaged {indexes}.mcap"));
        std::fs::write(&path, &bytes).unwrap();
        let reader = record::McapReader::open(&path).unwrap();
        let found: Vec<&str> = reader.metadata().iter().map(|(name, _)| name.as_str()).collect();
        assert_eq!(found, names, "indexes {indexes}");
    }
}
