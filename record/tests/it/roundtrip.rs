//! Everything recorded reads back bit-identical: every message type on every
//! topic, log times, and the metadata record.

use crate::common;

use record::{FlightReader, Message};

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
