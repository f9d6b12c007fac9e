//! What the network does wrong, through the in-process lab: a truncated
//! sample, a NaN pose, a stamp that goes back, samples lost on the way, a
//! queue that overflows, a send that fails. Each is counted where the DDS
//! loopback tests count it (`tests/it/live_dds.rs`), and kept out of the
//! estimate; what a replay of the log gives is still what was published.

use live::inlet::LiveStream;
use record::topics;
use replay::SkipReason;

use crate::flight::{self, POSE_A, POSE_B, hover, pose_cdr, positions, stamp};
use crate::in_process::in_process;

#[test]
fn malformed_nan_backward_and_lost_samples_are_counted_and_kept_out_of_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("faults.mcap");
    let (transport, lab) = in_process();
    lab.advertise(&[POSE_A, POSE_B]);
    let nan_stamp = stamp(100) + 2_500_000;
    let (report, _) = std::thread::scope(|s| {
        let flying = s.spawn(|| flight::record(&transport, &flight::options(), &log, hover()));
        lab.wait_subscribed();
        for k in 0..300 {
            for (topic, cdr) in flight::frame(k) {
                lab.send(&topic, cdr);
            }
            let fault = match k {
                50 => Some(pose_cdr(stamp(50), positions(50).0)[..30].to_vec()),
                100 => Some(pose_cdr(nan_stamp, positions(100).0.map(|_| f64::NAN))),
                150 => Some(pose_cdr(stamp(150) - 1_000_000, positions(150).0)),
                _ => None,
            };
            if let Some(cdr) = fault {
                lab.send(POSE_A, cdr);
            }
        }
        lab.lose(POSE_B, 3);
        lab.hang_up();
        flying.join().unwrap()
    });
    let report = report.unwrap();
    let (a, b) = (LiveStream::PoseA.index(), LiveStream::PoseB.index());
    assert_eq!((report.inlet[a], report.inlet[b]), ((303, 0, 0), (300, 0, 3)), "taken, dropped, lost");
    assert_eq!((report.source.malformed[a], report.source.poses), (1, [302, 300]), "the truncated sample is counted, not logged");
    assert_eq!(flight::raw(&log, topics::POSE_A).len(), 302, "the NaN and the backward poses are logged as they came");
    let counts = &report.summary.counts;
    assert_eq!((counts.get(SkipReason::NonFinitePoseA), counts.get(SkipReason::OutOfOrderA)), (1, 1), "skipped and counted");
    let summary = report.describe(&log);
    assert!(
        summary.contains("1 malformed") && summary.contains("B /cf2/pose: 300 poses logged of 300 received") && summary.contains("3 lost in transit"),
        "{summary}"
    );
    assert!(summary.contains("1 non_finite_pose_a") && summary.contains("1 out_of_order_a"), "{summary}");
    let published = lab.written(topics::LOWEST_POINT);
    let decoded: Vec<(i64, catenary::Vec3)> = published.iter().map(|p| decoded_point(p)).collect();
    assert!(decoded.iter().all(|(s, p)| *s != nan_stamp && p.iter().all(|v| v.is_finite())), "no estimate from the NaN pose; every one finite");
    assert_eq!(flight::lowest_points(&flight::replayed(&log, Default::default()).unwrap()), published, "a replay of the log gives the published estimate");
}

fn decoded_point(cdr: &[u8]) -> (i64, catenary::Vec3) {
    let p: record::msg::PointStamped = record::cdr::decode(cdr).unwrap();
    (p.header.stamp_ns, catenary::Vec3::new(p.point.x, p.point.y, p.point.z))
}

/// The whole flight is handed over before the flight takes any, into a
/// queue of 4: the first two mocap frames are queued, everything after is
/// dropped and counted, to the sample.
#[test]
fn a_full_queue_drops_the_newest_and_counts_each_one() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flood.mcap");
    let (transport, lab) = in_process();
    lab.advertise(&[POSE_A, POSE_B]);
    lab.script(flight::frames(50));
    lab.refuse(topics::CATENARY_MARKER);
    let options = live::LiveOptions { queue_capacity: 4, ..flight::options() };
    let report = flight::record(&transport, &options, &log, hover()).0.unwrap();
    assert_eq!((report.inlet[0], report.inlet[1]), ((50, 48, 0), (50, 48, 0)), "taken, dropped, lost");
    assert_eq!(flight::raw(&log, topics::POSE_A), flight::frames(2).into_iter().filter(|(t, _)| t == POSE_A).map(|(_, c)| c).collect::<Vec<_>>());
    let summary = report.describe(&log);
    assert!(summary.contains("A /cf1/pose: 2 poses logged of 50 received; 0 dropouts; 0 malformed; 48 dropped (queue full); 0 lost in transit"), "{summary}");
    // A send that fails drops that message, counted; the others go out.
    assert!(report.published > 0 && lab.written(topics::CATENARY_MARKER).is_empty());
    assert_eq!(
        (report.publish_dropped, lab.written(topics::LOWEST_POINT).len() as u64),
        (report.published, report.published),
        "one marker dropped per estimate"
    );
    assert!(summary.contains(&format!("({} messages dropped, send window full)", report.published)), "{summary}");
}
