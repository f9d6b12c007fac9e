//! A full queue drops the newest message, says so, and counts it; nothing
//! else is lost and logging never blocks.

use std::time::Duration;

use record::msg::{Header, PointStamped};
use record::{FlightReader, Logged, Message, Params, Recorder, RecorderOptions};

#[test]
fn a_full_queue_drops_the_newest_and_counts_every_drop() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny-queue.mcap");
    let opts = RecorderOptions { queue_capacity: 8, flush_interval: Duration::from_millis(20), ..Default::default() };
    let rec = Recorder::create(&path, &Params::new(), opts).unwrap();
    let mut kept = Vec::new();
    let mut dropped = 0u64;
    for i in 0..200_000u64 {
        let m = PointStamped { header: Header::new(i as i64, "world"), ..Default::default() };
        match rec.log_lowest_point(&m, i).unwrap() {
            Logged::Queued => kept.push(i),
            Logged::Dropped => dropped += 1,
        }
    }
    let stats = rec.finish().unwrap();
    assert!(dropped > 0, "an 8-message queue must overflow at this rate");
    assert_eq!(stats.dropped, dropped);
    assert_eq!(stats.logged, 200_000);
    assert_eq!(stats.written, kept.len() as u64);
    // Exactly the queued messages are in the file, in order.
    let read: Vec<u64> = FlightReader::open(&path)
        .unwrap()
        .map(|e| match e.message {
            Message::Point(p) => p.header.stamp_ns as u64,
            other => panic!("unexpected {other:?}"),
        })
        .collect();
    assert_eq!(read, kept);
}
