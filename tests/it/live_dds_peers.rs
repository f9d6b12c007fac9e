//! `ROS_STATIC_PEERS`: catbench contacts a static peer itself. Cyclone DDS
//! plays a lab node that announces itself to nobody (no multicast, no
//! peers) and takes participant index 20, above the localhost indices
//! RustDDS announces to (0–11), so only catbench's relay can reach it
//! (`live::dds::static_peers`). Loopback-only, as every live test (`live_dds`).

use crate::live_dds::{Proc, decode, lab_with, loopback_only, poses, record_command, run_flight};
use crate::python_support::python;

/// Cyclone on the loopback interface, participant index 20, contacting nobody.
const SILENT_NODE: &str = r#"<CycloneDDS><Domain><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>20</ParticipantIndex><Peers AddLocalhost="false"></Peers></Discovery></Domain></CycloneDDS>"#;

/// `record --ros2` on `domain` with `ROS_STATIC_PEERS=peers` (unset: `None`).
fn record(domain: u16, out: &std::path::Path, peers: Option<&str>, wait: &str) -> Proc {
    let mut cmd = record_command(domain, out, &["--reference", "hover"], wait);
    cmd.arg("--publish");
    if let Some(p) = peers {
        cmd.env("ROS_STATIC_PEERS", p);
    }
    Proc::spawn("catbench record", cmd)
}

#[test]
fn a_static_peer_that_announces_itself_to_nobody_is_found_by_catbench() {
    let Some(py) = python() else { return };
    loopback_only("static peers", || {
        let dir = tempfile::tempdir().unwrap();
        let lab_json = dir.path().join("lab.json");
        let args = ["flight", lab_json.to_str().unwrap(), "--a", "/cf1/pose", "--b", "/cf2/pose", "--count", "200", "--listen", "/catenary/lowest_point"];
        let lab = lab_with(&py, 57, SILENT_NODE, &args);
        // Without the peer, nothing finds the silent node: the control that makes the rest mean something.
        let (status, _, stderr) = record(57, &dir.path().join("alone.mcap"), None, "3").wait();
        assert_eq!(status.code(), Some(2), "catbench found the silent node with no static peer: {stderr}");
        assert!(stderr.contains("/cf1/pose: no publisher on ROS 2 domain 57"), "{stderr}");
        let log = dir.path().join("flight.mcap");
        let (report, lab_out) = run_flight(lab, record(57, &log, Some("127.0.0.1"), "60"), &lab_json);
        let logged = decode(&py, &log);
        let sent = lab_out["published"]["a"].as_array().unwrap().len();
        assert!(poses(&logged, "/cf_a/pose").len() + 2 >= sent, "A's poses logged of {sent}\n{report}");
    });
}
