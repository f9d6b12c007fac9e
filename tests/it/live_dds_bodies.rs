//! Live flights whose poses are named bodies (`record --ros2 --body-a
//! --body-b`): Cyclone DDS publishes three bodies per stamp in one message,
//! as motion_capture_tracking does, on `/tf` (tf2_msgs/msg/TFMessage) or on
//! `/poses` (Crazyswarm2's NamedPoseArray). The log holds each message as
//! Cyclone serialized it, and a replay of the log with the same bodies gives
//! the live estimate. Loopback-only, as every live test (`live_dds`).

use std::path::Path;
use std::process::Command;

use crate::cli_support::{catbench, text};
use crate::live_dds::{Proc, catbench_live, check_received, decode, lab, loopback_only, points, run_flight, summary_count};
use crate::python_support::python;

/// `catbench record --ros2 --body-a cf1 --body-b cf2` on `domain` into `out`.
fn record_bodies(domain: u16, out: &Path, bodies: [&str; 2], wait: &str) -> Command {
    let mut cmd = catbench_live();
    cmd.args(["record", "--ros2", "-o"]).arg(out);
    cmd.args(["--body-a", bodies[0], "--body-b", bodies[1], "--reference", "hover", "--cable-length", "2", "--cable-mass", "0.056"]);
    cmd.args(["--domain", &domain.to_string(), "--wait", wait, "--publish", "-v"]);
    cmd
}

/// Every message of `topic` in `log`, as its bytes.
fn raw_messages(log: &Path, topic: &str) -> Vec<Vec<u8>> {
    let mut raw = record::RawReader::open(log).unwrap();
    let mut out = Vec::new();
    while let Some(m) = raw.next_raw() {
        if m.channel.topic == topic {
            out.push(m.data.to_vec());
        }
    }
    out
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A flight of `count` stamps through `via` (`tf` or `poses`): the log
/// against what Cyclone published, and a replay against the live estimate.
fn fly_bodies(domain: u16, via: &str, count: usize) {
    let Some(py) = python() else { return };
    loopback_only(via, || {
        let dir = tempfile::tempdir().unwrap();
        let (log, lab_json) = (dir.path().join("flight.mcap"), dir.path().join("lab.json"));
        let n = count.to_string();
        let lab = lab(&py, domain, &["bodies", lab_json.to_str().unwrap(), "--via", via, "--count", &n, "--listen", "/catenary/lowest_point"]);
        let rec = Proc::spawn("catbench record", record_bodies(domain, &log, ["cf1", "cf2"], "60"));
        let (report, lab_out) = run_flight(lab, rec, &lab_json);
        let topic = lab_out["topic"].as_str().unwrap();
        // Each message as Cyclone serialized it, bit for bit, in order, apart from the drops catbench counted.
        let sent: Vec<&str> = lab_out["published"]["cdr"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
        let got: Vec<String> = raw_messages(&log, topic).iter().map(|m| hex(m)).collect();
        let counted = summary_count(&report, topic, "dropped (queue full)") + summary_count(&report, topic, "lost in transit");
        assert_eq!(got.len() as u64 + counted, sent.len() as u64, "{topic}: logged + counted drops = published\n{report}");
        let mut rest = sent.iter();
        assert!(got.iter().all(|g| rest.any(|s| s == g)), "{topic}: the log holds the published messages, in order, bit for bit");
        assert!(counted <= 2, "{counted} messages dropped on loopback at 200 Hz\n{report}");
        assert!(raw_messages(&log, "/cf_a/pose").is_empty(), "no PoseStamped of A beside the bodies (a replay would read A twice)");
        assert_eq!(summary_count(&report, "A", "poses;"), got.len() as u64, "one pose of A per message\n{report}");
        // The live estimate against a later replay of the log with the same bodies.
        let logged = decode(&py, &log);
        let live = points(&logged, "/catenary/lowest_point");
        assert!(live.len() + 10 >= count, "{} lowest points logged of {count} stamps\n{report}", live.len());
        let replayed = dir.path().join("replayed.mcap");
        let out = catbench().arg("replay").arg(&log).args(["--body-a", "cf1", "--body-b", "cf2", "--quiet", "--mcap"]).arg(&replayed).output().unwrap();
        assert!(out.status.success(), "replay: {}", text(&out.stderr));
        assert_eq!(points(&decode(&py, &replayed), "/catenary/lowest_point"), live, "the replay of the log gives the live lowest points");
        check_received(&lab_out, &live, &report);
    });
}

#[test]
fn bodies_from_tf_child_frames_are_logged_as_published_and_replay_to_the_live_estimate() {
    fly_bodies(51, "tf", 400);
}

#[test]
fn bodies_from_named_pose_arrays_are_logged_as_published_and_replay_to_the_live_estimate() {
    fly_bodies(52, "poses", 400);
}

#[test]
fn a_body_that_never_appears_is_named_with_its_topics_and_domain() {
    let Some(_py) = python() else { return };
    loopback_only("missing body", || {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("none.mcap");
        let (status, _, stderr) = Proc::spawn("catbench record", record_bodies(53, &log, ["cf1", "cf2"], "1")).wait();
        assert_eq!(status.code(), Some(2), "{stderr}");
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("catbench:")).collect();
        assert_eq!(errors.len(), 1, "one error line: {stderr}");
        let line = errors[0];
        assert!(line.contains("--body-a cf1") && line.contains("/tf") && line.contains("/poses") && line.contains("domain 53"), "{line}");
        assert!(!log.exists(), "no log is left for a flight that never started");
    });
}
