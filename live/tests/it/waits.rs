//! Before a flight starts: a topic with no publisher, a body in no sample,
//! a lab that stops while the bodies are awaited. Each is one line naming
//! the topic or the body and the transport's graph, and no log is left.

use std::time::Duration;

use live::LiveError;
use record::TopicMap;
use record::msg::{Header, Pose, TfMessage, TransformStamped};

use crate::flight::{self, POSE_A, hover};
use crate::in_process::in_process;

#[test]
fn a_topic_with_no_publisher_is_the_transports_line_and_leaves_no_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("none.mcap");
    let (transport, lab) = in_process();
    lab.advertise(&[POSE_A]);
    let options = live::LiveOptions { wait: Duration::ZERO, ..flight::options() };
    let e = flight::record(&transport, &options, &log, hover()).0.unwrap_err();
    assert!(matches!(e, LiveError::Transport(_)), "{e:?}");
    assert_eq!(e.to_string(), "/cf2/pose: no publisher in the in-process lab after 0 s");
    assert!(!log.exists(), "no log is left for a flight that never started");
}

/// A `/tf` message with `children` (frames of `world`), as CDR.
fn tf(children: &[&str]) -> Vec<u8> {
    let transforms = children.iter().map(|c| TransformStamped::from_pose(Header::new(flight::stamp(0), "world"), *c, &Pose::default())).collect();
    record::cdr::encode(&TfMessage { transforms }).unwrap()
}

fn bodies_options(wait: Duration) -> live::LiveOptions {
    let bodies = TopicMap::default().with_bodies(Some("cf1".into()), Some("cf2".into()));
    live::LiveOptions { bodies: Some(bodies), wait, ..flight::options() }
}

#[test]
fn a_body_in_no_sample_is_named_with_its_topics_and_the_graph() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("none.mcap");
    let (transport, lab) = in_process();
    lab.script(vec![("/tf".into(), tf(&["cf1"]))]);
    let e = flight::record(&transport, &bodies_options(Duration::ZERO), &log, hover()).0.unwrap_err().to_string();
    assert!(
        e.starts_with("--body-a cf1: in no sample of /tf, /tf_static")
            && e.ends_with("/poses (motion_capture_tracking_interfaces/msg/NamedPoseArray names) on the in-process lab after 0 s"),
        "{e}"
    );
    assert!(!log.exists());
}

#[test]
fn a_lab_that_stops_while_the_bodies_are_awaited_is_the_transports_line() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("none.mcap");
    let (transport, lab) = in_process();
    lab.script(vec![("/tf".into(), tf(&["cf1"]))]);
    let e = flight::record(&transport, &bodies_options(Duration::from_secs(60)), &log, hover()).0.unwrap_err();
    assert!(matches!(e, LiveError::Transport(_)), "{e:?}");
    assert_eq!(e.to_string(), "the in-process lab: the in-process readers stopped");
    assert!(!log.exists());
}
