//! The live pipeline end to end through the in-process lab: the poses go in
//! from the test's thread while the flight runs on another, the log holds
//! every one bit for bit, the estimate published back is the log's, and a
//! later replay of the log gives it again, bit for bit.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use live::Ended;
use live::inlet::LiveStream;
use record::topics;

use crate::flight::{self, POSE_A, POSE_B, hover};
use crate::in_process::in_process;

#[test]
fn poses_sent_live_are_logged_bit_for_bit_and_the_estimate_published_is_what_a_replay_of_the_log_gives() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    let (transport, lab) = in_process();
    lab.advertise(&[POSE_A, POSE_B]);
    let sent = flight::frames(400);
    let (report, theirs) = std::thread::scope(|s| {
        let flying = s.spawn(|| flight::record(&transport, &flight::options(), &log, hover()));
        let streams = lab.wait_subscribed();
        assert_eq!(streams, [(LiveStream::PoseA, POSE_A.to_string()), (LiveStream::PoseB, POSE_B.to_string())]);
        for (topic, cdr) in &sent {
            assert!(lab.send(topic, cdr.clone()), "a queue of {} holds the flight", live::inlet::DEFAULT_CAPACITY);
        }
        lab.hang_up();
        flying.join().unwrap()
    });
    let report = report.unwrap();
    assert_eq!(report.ended, Some(Ended::Disconnected));
    // Every pose, bit for bit, in order.
    for (quad, topic, logged) in [(0, POSE_A, topics::POSE_A), (1, POSE_B, topics::POSE_B)] {
        let want: Vec<Vec<u8>> = sent.iter().filter(|(t, _)| t == topic).map(|(_, c)| c.clone()).collect();
        assert_eq!(flight::raw(&log, logged), want, "{logged}: every pose sent, as sent");
        assert_eq!((report.inlet[quad], report.source.poses[quad], report.source.malformed[quad]), ((400, 0, 0), 400, 0));
    }
    // The estimate: published as logged, and as a replay of the log gives it.
    let published = lab.written(topics::LOWEST_POINT);
    assert!(published.len() >= 398, "{} estimates of 400 mocap frames\n{}", published.len(), report.describe(&log));
    assert_eq!(published.len() as u64, report.published);
    assert_eq!((report.publish_dropped, report.summary.frames), (0, report.published));
    assert_eq!(flight::raw(&log, topics::LOWEST_POINT), published, "the log's lowest points are the published ones");
    assert_eq!(flight::raw(&log, topics::CATENARY_MARKER), lab.written(topics::CATENARY_MARKER), "and its markers");
    assert_eq!(flight::lowest_points(&flight::replayed(&log, Default::default()).unwrap()), published, "a replay of the log gives them");
    assert_eq!(flight::lowest_points(&theirs.frames), published, "the caller's sinks saw the same frames");
    let summary = report.describe(&log);
    assert!(summary.contains("A /cf1/pose: 400 poses logged of 400 received; 0 dropouts; 0 malformed; 0 dropped (queue full); 0 lost in transit"), "{summary}");
    assert!(summary.contains(&format!("published {} estimates (0 messages dropped", published.len())), "{summary}");
    assert_eq!(report.transport, "the in-process lab");
}

#[test]
fn the_stop_flag_ends_a_flight_with_a_finished_log_of_what_was_taken() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("stopped.mcap");
    let (transport, lab) = in_process();
    lab.advertise(&[POSE_A, POSE_B]);
    let stop = Arc::new(AtomicBool::new(false));
    let report = std::thread::scope(|s| {
        let flying = s.spawn(|| flight::record_until(&transport, &flight::options(), &log, hover(), stop.clone()).0);
        lab.wait_subscribed();
        for (topic, cdr) in flight::frames(100) {
            lab.send(&topic, cdr);
        }
        // Once the flight has estimated half of it, Ctrl-C.
        lab.wait_written(topics::LOWEST_POINT, 50);
        stop.store(true, Ordering::Relaxed);
        flying.join().unwrap()
    })
    .unwrap();
    assert_eq!(report.ended, Some(Ended::Interrupted));
    assert!(report.describe(&log).starts_with(&format!("recorded {} (interrupted): ", log.display())));
    // The log is finished and holds what the summary counts.
    let poses_a = flight::raw(&log, topics::POSE_A).len() as u64;
    assert_eq!(poses_a, report.source.poses[0]);
    assert!((50..=100).contains(&poses_a), "{poses_a} poses of A: at least those estimated before the stop");
    assert_eq!(flight::raw(&log, topics::LOWEST_POINT), lab.written(topics::LOWEST_POINT));
}

/// `/tf` messages of three bodies per stamp, as motion_capture_tracking
/// publishes them: each is logged as it came, and A's and B's poses are
/// those of their bodies, the ones a replay of the log with the same
/// bodies resolves.
#[test]
fn bodies_of_tf_messages_are_logged_as_they_came_and_replay_to_the_published_estimate() {
    use record::msg::{Header, Pose, TfMessage, TransformStamped};
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("bodies.mcap");
    let tf = |k: usize| {
        let (a, b) = flight::positions(k);
        let at = |p: catenary::Vec3| Pose { position: record::msg::Point { x: p.x, y: p.y, z: p.z }, ..Pose::default() };
        let bodies = [("cf1", at(a)), ("cf2", at(b)), ("cf3", at(catenary::Vec3::new(1.0, 1.0, 0.0)))];
        let transforms = bodies.iter().map(|(name, pose)| TransformStamped::from_pose(Header::new(flight::stamp(k), "world"), *name, pose)).collect();
        record::cdr::encode(&TfMessage { transforms }).unwrap()
    };
    let sent: Vec<Vec<u8>> = (0..200).map(tf).collect();
    let (transport, lab) = in_process();
    lab.script(sent.iter().map(|m| ("/tf".to_string(), m.clone())).collect());
    let map = record::TopicMap::default().with_bodies(Some("cf1".into()), Some("cf2".into()));
    let options = live::LiveOptions { bodies: Some(map.clone()), ..flight::options() };
    let report = flight::record(&transport, &options, &log, hover()).0.unwrap();
    assert_eq!(flight::raw(&log, topics::TF), sent, "every /tf message as it came, in order");
    assert!(flight::raw(&log, topics::POSE_A).is_empty(), "no PoseStamped of A beside the bodies (a replay would read A twice)");
    assert_eq!(report.source.poses, [200, 200], "one pose of each body per message");
    let published = lab.written(topics::LOWEST_POINT);
    assert!(published.len() >= 198, "{} estimates of 200 stamps", published.len());
    let replayed = flight::replayed_with(&log, replay::Overrides { topics: map, ..Default::default() }).unwrap();
    assert_eq!(flight::lowest_points(&replayed), published, "a replay of the log with the same bodies gives the published estimate");
    assert!(report.describe(&log).contains("A body cf1: 200 poses; 0 dropouts"), "{}", report.describe(&log));
}
