//! `play` through the in-process lab: every pose (and setpoint) of a log
//! goes out on its topic, in order, bit for bit. The pace is the DDS
//! loopback test's to check (`tests/it/live_dds.rs`); here the log plays
//! 1000 times as fast as it was recorded.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use live::play::{PlayOptions, PlayReport};
use record::msg::{PoseStamped, QuadSetpoint};
use record::{FlightInput, TopicMap, topics};
use testkit::log::{SyntheticFlight, write_log};

use crate::flight;
use crate::in_process::in_process;

fn options(setpoints: bool) -> PlayOptions {
    PlayOptions {
        topic_a: "/cf1/pose".into(),
        topic_b: "/cf2/pose".into(),
        setpoint_topics: setpoints.then(|| ["/cf1/setpoint".into(), "/cf2/setpoint".into()]),
        rate: 1000.0,
        looping: false,
        wait: Duration::ZERO,
    }
}

#[test]
fn play_publishes_every_pose_of_a_log_in_order_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flower.mcap");
    write_log(&log, &SyntheticFlight::flower(2.0)).unwrap();
    let (transport, lab) = in_process();
    lab.listen(&["/cf1/pose", "/cf2/pose"]);
    let mut shown = 0;
    let report =
        live::play::play(&transport, &FlightInput::Log(log.clone()), TopicMap::default(), &options(false), &AtomicBool::new(false), &mut |n| shown = n)
            .unwrap();
    let (a, b) = (flight::raw(&log, topics::POSE_A), flight::raw(&log, topics::POSE_B));
    assert!(a.len() > 200);
    assert_eq!(report, PlayReport { published: [a.len() as u64, b.len() as u64], setpoints: [0, 0], passes: 1, interrupted: false });
    assert_eq!((lab.written("/cf1/pose"), lab.written("/cf2/pose")), (a.clone(), b.clone()), "every pose of the log, in order, bit for bit");
    assert_eq!(shown, (a.len() + b.len()) as u64, "the progress counted every one");
}

#[test]
fn play_publishes_a_logs_setpoints_as_a_planner_does() {
    let dir = tempfile::tempdir().unwrap();
    let flown = dir.path().join("flown.mcap");
    // A log with quadrotor setpoints: a live recording of a hover through the in-process lab.
    let (transport, lab) = in_process();
    lab.advertise(&[flight::POSE_A, flight::POSE_B]);
    lab.script(flight::frames(200));
    flight::record(&transport, &flight::options(), &flown, flight::hover()).0.unwrap();
    let want = flight::raw(&flown, topics::SETPOINT_A);
    assert!(want.len() > 100);
    let (transport, lab) = in_process();
    let report =
        live::play::play(&transport, &FlightInput::Log(flown.clone()), TopicMap::default(), &options(true), &AtomicBool::new(false), &mut |_| {}).unwrap();
    assert_eq!(report.setpoints[0], want.len() as u64);
    let heard = lab.written("/cf1/setpoint");
    assert_eq!(heard.len(), want.len());
    for (h, w) in heard.iter().zip(&want) {
        let (h, w): (PoseStamped, QuadSetpoint) = (record::cdr::decode(h).unwrap(), record::cdr::decode(w).unwrap());
        assert_eq!(h, PoseStamped::from_setpoint(&w), "each setpoint as the PoseStamped a planner publishes");
    }
}
