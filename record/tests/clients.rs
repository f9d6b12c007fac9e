//! Real clients read what the recorder writes, from the embedded schemas
//! alone: Python `mcap` + `mcap-ros2-support`, `rosbags`, evo (`bag2`) and `rerun mcap
//! convert`. Needs `CATBENCH_PYTHON` (the venv's python) and the venv's bin
//! on PATH; without it the tests print a note and pass, unless `CI` is set.

mod common;

#[path = "../../tests/support/python.rs"]
mod python_support;
use python_support::python;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/python")
        .join(name)
}

fn run_decode(py: &Path, mode: &str, log: &Path) -> Vec<Value> {
    let out = Command::new(py)
        .arg(script("record_decode.py"))
        .arg(mode)
        .arg(log)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{mode}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Floats as their bit patterns, the way the Python side prints them.
fn float_bits(v: Value) -> Value {
    match v {
        Value::Number(n) if n.is_f64() => Value::from(n.as_f64().unwrap().to_bits()),
        Value::Array(a) => Value::Array(a.into_iter().map(float_bits).collect()),
        Value::Object(m) => Value::Object(m.into_iter().map(|(k, v)| (k, float_bits(v))).collect()),
        other => other,
    }
}

/// ROS nests the stamp (`header.stamp.sec`); our Header flattens it on the wire
/// the same way, so lift `stamp`'s fields into the header.
fn lift_stamps(v: Value) -> Value {
    match v {
        Value::Array(a) => Value::Array(a.into_iter().map(lift_stamps).collect()),
        Value::Object(m) => {
            let mut out = serde_json::Map::new();
            for (k, v) in m {
                match (k.as_str(), v) {
                    ("stamp", Value::Object(s)) => out.extend(s),
                    (_, v) => {
                        out.insert(k, lift_stamps(v));
                    }
                }
            }
            Value::Object(out)
        }
        other => other,
    }
}

fn expected(steps: u64) -> Vec<(String, u64, Value)> {
    let mut all = Vec::new();
    for i in 0..steps {
        for (topic, m) in common::step(i) {
            let v = match &m {
                record::Message::Pose(x) => serde_json::to_value(x),
                record::Message::Point(x) => serde_json::to_value(x),
                record::Message::Transform(x) => serde_json::to_value(x),
                record::Message::Tf(x) => serde_json::to_value(x),
                record::Message::CatenarySetpoint(x) => serde_json::to_value(x),
                record::Message::QuadSetpoint(x) => serde_json::to_value(x),
                record::Message::CatenaryState(x) => serde_json::to_value(x),
                record::Message::QuadControl(x) => serde_json::to_value(x),
                record::Message::NamedPoses(x) => serde_json::to_value(x),
            };
            all.push((
                topic.to_string(),
                common::log_time(i),
                float_bits(v.unwrap()),
            ));
        }
    }
    all
}

fn assert_same(client: &str, got: &[Value], want: &[(String, u64, Value)]) {
    assert_eq!(got.len(), want.len(), "{client}: message count");
    for (g, (topic, t, msg)) in got.iter().zip(want) {
        assert_eq!(g["topic"], Value::from(topic.as_str()), "{client}");
        assert_eq!(g["log_time"], Value::from(*t), "{client}: {topic}");
        assert_eq!(
            lift_stamps(g["msg"].clone()),
            *msg,
            "{client}: {topic} at {t}"
        );
    }
}

#[test]
fn mcap_ros2_support_and_rosbags_decode_every_message_exactly() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    let steps = 60;
    common::record_flight(&log, steps);
    let want = expected(steps);
    assert_same("mcap-ros2-support", &run_decode(&py, "mcap", &log), &want);
    assert_same("rosbags", &run_decode(&py, "rosbags", &log), &want);

    let summary = &run_decode(&py, "summary", &log)[0];
    assert_eq!(summary["profile"], "ros2");
    assert_eq!(summary["messages"], Value::from(want.len() as u64));
    assert_eq!(
        summary["topics"]["/cf_a/pose"]["schema"],
        "geometry_msgs/msg/PoseStamped"
    );
    assert_eq!(
        summary["topics"]["/catenary/state"]["schema_encoding"],
        "ros2msg"
    );
    assert_eq!(summary["topics"]["/tf"]["message_encoding"], "cdr");
    assert_eq!(summary["topics"]["/sim/cable"]["count"], Value::from(steps));
    let params = &summary["metadata"]["catbench"];
    assert_eq!(params["cable_length"], "0.30000000000000004");
    assert_eq!(params["scenario"], "round-trip");
}

#[test]
fn rerun_converts_the_log_without_errors() {
    if python().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    let rrd = dir.path().join("flight.rrd");
    common::record_flight(&log, 30);
    let out = Command::new("rerun")
        .args(["mcap", "convert"])
        .arg(&log)
        .arg("-o")
        .arg(&rrd)
        .env_remove("RERUN")
        .output()
        .expect("rerun on PATH");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "rerun mcap convert failed: {stderr}");
    assert!(!stderr.contains("ERROR"), "rerun reported errors: {stderr}");
    assert!(
        stderr.contains("/cf_a/pose") && stderr.contains("/catenary/state"),
        "{stderr}"
    );
    let verify = Command::new("rerun")
        .args(["rrd", "verify"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(
        verify.status.success(),
        "{}",
        String::from_utf8_lossy(&verify.stderr)
    );
}

#[test]
fn evo_reads_the_pose_and_lowest_point_topics() {
    if python().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    common::record_flight(&log, 40);
    let out = Command::new("evo_traj")
        .arg("bag2")
        .arg(&log)
        .args(["/cf_a/pose", "/catenary/lowest_point"])
        .current_dir(dir.path())
        .output()
        .expect("evo_traj on PATH");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "evo_traj failed: {stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("name:\t/cf_a/pose\ninfos:\t40 poses"),
        "{stdout}"
    );
    assert!(
        stdout.contains("name:\t/catenary/lowest_point\ninfos:\t40 poses"),
        "{stdout}"
    );
}
