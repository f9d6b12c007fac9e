//! `/catenary/marker` read by the real ROS 2 tooling (`tests/python/marker_check.py`):
//! mcap-ros2-support decodes it from the embedded schema; rosbags finds that
//! schema to be ROS 2 Jazzy's `visualization_msgs/msg/Marker` type for type
//! and decodes the bytes with Jazzy's own definition; and the line strip in
//! frame `world` runs from A's logged pose to B's, through the logged lowest
//! point, every point on the catenary of the log's cable length and the
//! state's `a` (computed in Python, not by catbench's sampler). Both a
//! simulated log and a `replay --mcap` output carry it.

use crate::cli_support;
use crate::python_support;
use cli_support::{catbench, run, text};
use python_support::python;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;

use testkit::log::{SyntheticFlight, write_log};

fn marker_check(py: &Path, log: &Path) -> Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/marker_check.py");
    let out = run(Command::new(py).arg(script).arg(log));
    assert!(out.status.success(), "marker_check.py: {}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// What every log's markers satisfy: one per `/catenary/state`, each a
/// genuine Jazzy Marker, a green 16 mm LINE_STRIP of `points` points in
/// `world`, through the ends and the lowest point, on the catenary.
fn assert_cable_markers(j: &Value, points: u64, what: &str) {
    let n = j["markers"].as_u64().unwrap();
    assert!(n > 100, "{what}: {j}");
    assert_eq!(j["states"], n, "{what}: a marker per /catenary/state");
    assert_eq!(j["schema_differs_from_jazzy"], json!([]), "{what}: {j}");
    let types = j["schema_types"].as_array().unwrap();
    assert!(types.len() == 12 && types.contains(&json!("sensor_msgs/msg/CompressedImage")), "{what}: {types:?}");
    assert_eq!((&j["types"], &j["actions"], &j["frames"], &j["ns_ids"]), (&json!([4]), &json!([0]), &json!(["world"]), &json!(["catenary/0"])), "{what}");
    assert_eq!(j["widths"], json!([0.016]), "{what}");
    assert_eq!(j["colors"].as_array().unwrap().len(), 1, "{what}");
    assert_eq!(j["points"], json!([points]), "{what}");
    for key in ["jazzy_decodes_same", "identity_pose", "plain", "first_is_a", "last_is_b", "lowest_among_points", "lowest_is_min_z", "equal_state_curve"] {
        assert_eq!(j[key], n, "{what}: {key} for every marker: {j}");
    }
    let (ez, ep) = (j["max_curve_error"].as_f64().unwrap(), j["max_plane_error"].as_f64().unwrap());
    assert!(ez <= 1e-12 && ep <= 1e-12, "{what}: points off the catenary by {ez:e} m (z), {ep:e} m (plane)");
    println!("{what}: {n} markers of {points} points, worst distance from the catenary {ez:.1e} m");
}

#[test]
fn a_simulated_log_carries_the_cable_marker() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("sim.mcap");
    let out = run(catbench().args(["simulate", "--scenario", "flower", "--duration", "5", "--seed", "3", "-q", "-o"]).arg(&log));
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_cable_markers(&marker_check(&py, &log), 16, "simulate");
    // Rerun's MCAP importer takes the schema too (the cable itself it draws from the scene).
    let rrd = dir.path().join("sim.rrd");
    let out = run(Command::new("rerun").args(["mcap", "convert"]).arg(&log).arg("-o").arg(&rrd));
    let stderr = text(&out.stderr);
    assert!(out.status.success() && !stderr.contains("ERROR"), "rerun mcap convert: {stderr}");
}

#[test]
fn a_replay_mcap_output_carries_the_cable_marker() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (log, replayed): (PathBuf, PathBuf) = (dir.path().join("flight.mcap"), dir.path().join("replayed.mcap"));
    write_log(&log, &SyntheticFlight::flower(5.0)).unwrap();
    let out = run(catbench().arg("replay").arg(&log).arg("--mcap").arg(&replayed).arg("-q"));
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_cable_markers(&marker_check(&py, &replayed), replay::mcap_sink::CURVE_POINTS as u64, "replay --mcap");
}
