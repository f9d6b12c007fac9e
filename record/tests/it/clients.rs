//! Real clients read what the recorder writes, from the embedded schemas
//! alone: Python `mcap` + `mcap-ros2-support`, `rosbags`, evo (`bag2`) and `rerun mcap
//! convert`. Needs `CATBENCH_PYTHON` (the venv's python) and the venv's bin
//! on PATH; without it the tests print a note and pass, unless `CI` is set.
//! ROS 1 bags written by Debian's genuine `rosbag` and by `rosbags` are read
//! back by our `bag1` reader and `ros1` decoder, bit for bit.

use crate::common;
use crate::ros1_bags;
use record::Container;

use crate::python_support;
use python_support::python;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{Value, json};

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/python").join(name)
}

fn run_decode(py: &Path, mode: &str, log: &Path) -> Vec<Value> {
    let out = Command::new(py).arg(script("record_decode.py")).arg(mode).arg(log).output().unwrap();
    assert!(out.status.success(), "{mode}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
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
                record::Message::Marker(x) => serde_json::to_value(x),
            };
            all.push((topic.to_string(), common::log_time(i), float_bits(v.unwrap())));
        }
    }
    all
}

fn assert_same(client: &str, got: &[Value], want: &[(String, u64, Value)]) {
    assert_eq!(got.len(), want.len(), "{client}: message count");
    for (g, (topic, t, msg)) in got.iter().zip(want) {
        assert_eq!(g["topic"], Value::from(topic.as_str()), "{client}");
        assert_eq!(g["log_time"], Value::from(*t), "{client}: {topic}");
        assert_eq!(lift_stamps(g["msg"].clone()), *msg, "{client}: {topic} at {t}");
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
    assert_eq!(summary["topics"]["/cf_a/pose"]["schema"], "geometry_msgs/msg/PoseStamped");
    assert_eq!(summary["topics"]["/catenary/state"]["schema_encoding"], "ros2msg");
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
    let out = Command::new("rerun").args(["mcap", "convert"]).arg(&log).arg("-o").arg(&rrd).env_remove("RERUN").output().expect("rerun on PATH");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "rerun mcap convert failed: {stderr}");
    assert!(!stderr.contains("ERROR"), "rerun reported errors: {stderr}");
    assert!(stderr.contains("/cf_a/pose") && stderr.contains("/catenary/state"), "{stderr}");
    let verify = Command::new("rerun").args(["rrd", "verify"]).arg(&rrd).output().unwrap();
    assert!(verify.status.success(), "{}", String::from_utf8_lossy(&verify.stderr));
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
    assert!(out.status.success(), "evo_traj failed: {stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("name:\t/cf_a/pose\ninfos:\t40 poses"), "{stdout}");
    assert!(stdout.contains("name:\t/catenary/lowest_point\ninfos:\t40 poses"), "{stdout}");
}

fn float_bits_of(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A decoded ROS 1 message the way `ros1_write_bag.py` prints it.
fn ros1_json(m: &record::Message) -> Value {
    let tf = |t: &record::msg::TransformStamped| {
        let (tr, r) = (&t.transform.translation, &t.transform.rotation);
        json!({"frame_id": t.header.frame_id, "child": t.child_frame_id, "stamp_ns": t.header.stamp_ns,
               "t": float_bits_of(&[tr.x, tr.y, tr.z]), "r": float_bits_of(&[r.x, r.y, r.z, r.w])})
    };
    match m {
        record::Message::Pose(p) => {
            let (a, q) = (&p.pose.position, &p.pose.orientation);
            json!({"frame_id": p.header.frame_id, "stamp_ns": p.header.stamp_ns, "p": float_bits_of(&[a.x, a.y, a.z]), "q": float_bits_of(&[q.x, q.y, q.z, q.w])})
        }
        record::Message::Tf(t) => json!({"transforms": t.transforms.iter().map(tf).collect::<Vec<_>>()}),
        other => panic!("unexpected message {other:?}"),
    }
}

/// Our reader gives back every message the writer wrote, in order: topics,
/// types, record times, and the decoded values bit for bit.
fn check_ros1_bag(label: &str, mut r: record::bag1::Bag1Reader, written: &[ros1_bags::Written]) {
    use record::ros1::Ros1Decoder;
    let topics = r.topics().clone();
    assert_eq!(topics.len(), 5, "{label}: {topics:?}");
    assert_eq!(topics["/vrpn_client_node/cf2/pose"], "geometry_msgs/PoseStamped", "{label}");
    assert_eq!(topics["/tf"], "tf2_msgs/TFMessage", "{label}");
    assert_eq!(topics["/tf_legacy"], "tf/tfMessage", "{label}");
    let mut decoders: std::collections::HashMap<String, Option<Ros1Decoder>> = Default::default();
    let mut n = 0;
    while let Some(m) = r.next_raw() {
        let w = &written[n];
        let ch = m.channel;
        assert_eq!(
            (ch.topic.as_str(), ch.schema_name.as_str(), m.log_time, m.publish_time),
            (w.topic.as_str(), w.type_name.as_str(), w.log_time, w.log_time),
            "{label}: message {n}"
        );
        assert_eq!((ch.message_encoding.as_str(), ch.schema_encoding.as_str(), m.sequence), ("ros1", "ros1msg", 0), "{label}");
        assert_eq!(ch.metadata["md5sum"].len(), 32, "{label}: {:?}", ch.metadata);
        let d = decoders.entry(ch.topic.clone()).or_insert_with(|| Ros1Decoder::for_channel(ch).unwrap());
        match d {
            Some(d) => assert_eq!(ros1_json(&d.decode(m.data).unwrap()), w.msg, "{label}: message {n} on {}", w.topic),
            None => {
                assert_eq!(w.type_name, "std_msgs/String", "{label}");
                let text = w.msg["data"].as_str().unwrap();
                assert_eq!(m.data, [&(text.len() as u32).to_le_bytes()[..], text.as_bytes()].concat(), "{label}");
            }
        }
        n += 1;
    }
    assert_eq!(n, written.len(), "{label}: message count");
    let damage = r.damage();
    assert!(damage.is_clean() && damage.errors.is_empty() && damage.unfinished_files == 0, "{label}: {}", damage.summary());
    assert_eq!(damage.expected_messages, Some(n as u64), "{label}: the index's count");
    assert!(decoders.values().filter(|d| d.is_some()).count() == 4, "{label}: four decoded topics");
}

#[test]
fn genuine_ros1_rosbag_bags_read_bit_for_bit_in_every_compression() {
    let Some(py) = ros1_bags::rosbag_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    for compression in ["none", "bz2", "lz4"] {
        let path = dir.path().join(format!("vrpn-{compression}.bag"));
        let written = ros1_bags::write_bag(&py, "rosbag", &path, 120, compression);
        assert_eq!(written.len(), 120 * 3 + 24 + 12);
        check_ros1_bag(&format!("rosbag {compression}"), record::bag1::Bag1Reader::open(&path).unwrap(), &written);
        let bytes = std::fs::read(&path).unwrap();
        assert!(record::bag1::is_bag1(&bytes));
        check_ros1_bag(&format!("rosbag {compression} from bytes"), record::bag1::Bag1Reader::from_bytes(bytes, &path).unwrap(), &written);
        assert!(ros1_bags::chunk_ends(&py, &path).len() > 10, "many chunks");
    }
}

#[test]
fn rosbags_ros1_bags_read_bit_for_bit_in_every_compression() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    for compression in ["none", "bz2", "lz4"] {
        let path = dir.path().join(format!("vrpn-{compression}.bag"));
        let written = ros1_bags::write_bag(&py, "rosbags", &path, 120, compression);
        check_ros1_bag(&format!("rosbags {compression}"), record::bag1::Bag1Reader::open(&path).unwrap(), &written);
    }
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

fn bits_of(v: &Value) -> Vec<u64> {
    v.as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect()
}

/// rosbags writes rosbag2 bags with sqlite3 storage (formats 8 and 9, plain
/// and zstd per message); `Db3Reader` gives back every message as written:
/// topic, type, timestamp and payload bytes, and the payload decodes (and
/// re-encodes) bit for bit.
#[test]
fn rosbags_sqlite3_bags_read_back_bit_for_bit() {
    let Some(py) = python() else { return };
    for extra in [&["--version", "8"][..], &["--version", "9"], &["--version", "9", "--compress-message"]] {
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path().join("bag");
        let out = Command::new(&py).arg(script("db3_write_bag.py")).arg(&bag).arg("50").args(extra).output().unwrap();
        assert!(out.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
        let mut want: Vec<Value> = String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(want.len(), 105);
        // Each frame's /cf2/pose is logged 1 ms before the /cf1/pose written
        // ahead of it: read in time order (a stable sort keeps ties in file order).
        want.sort_by_key(|w| w["timestamp"].as_u64().unwrap());
        // The folder, and its .db3 file alone (which carries its own metadata copy).
        for path in [bag.clone(), bag.join("bag.db3")] {
            assert_eq!(record::db3::storage_of_folder(&bag).as_deref(), Some("sqlite3"));
            let mut r = record::db3::Db3Reader::open(&path).unwrap();
            assert_eq!(r.damage().expected_messages, Some(want.len() as u64), "{extra:?}");
            assert_eq!(r.schema_version(), Some(4));
            assert_eq!(r.topics().len(), 3);
            let mut n = 0;
            while let Some(m) = r.next_raw() {
                let w = &want[n];
                n += 1;
                let ctx = format!("{extra:?} {} message {n}", path.display());
                assert_eq!(m.channel.topic, w["topic"].as_str().unwrap(), "{ctx}");
                assert_eq!(m.channel.schema_name, w["type"].as_str().unwrap(), "{ctx}");
                assert_eq!((m.channel.message_encoding.as_str(), m.channel.schema_encoding.as_str()), ("cdr", "ros2msg"));
                let def = String::from_utf8_lossy(&m.channel.schema_data);
                assert!(def.starts_with(if w["type"] == "std_msgs/msg/Float32" { "float32 data" } else { "std_msgs/Header header" }), "{ctx}: {def}");
                assert_eq!(m.log_time, w["timestamp"].as_u64().unwrap(), "{ctx}");
                assert_eq!(hex(m.data), w["data"].as_str().unwrap(), "{ctx}");
                if w["type"] == "geometry_msgs/msg/PoseStamped" {
                    let p: record::msg::PoseStamped = record::cdr::decode(m.data).unwrap();
                    assert_eq!(p.header.stamp_ns, w["stamp_ns"].as_i64().unwrap(), "{ctx}");
                    assert_eq!(p.header.frame_id, w["frame_id"].as_str().unwrap(), "{ctx}");
                    let (pos, q) = (p.pose.position, p.pose.orientation);
                    assert_eq!([pos.x, pos.y, pos.z].map(f64::to_bits).to_vec(), bits_of(&w["p"]), "{ctx}");
                    assert_eq!([q.x, q.y, q.z, q.w].map(f64::to_bits).to_vec(), bits_of(&w["q"]), "{ctx}");
                    assert_eq!(record::cdr::encode(&p).unwrap(), m.data, "{ctx}: re-encoded");
                }
            }
            assert_eq!(n, want.len(), "{extra:?}");
            assert!(r.damage().is_clean() && r.damage().errors.is_empty(), "{}", r.damage().summary());
        }
        // Reading changed nothing beside the bag.
        let mut names: Vec<_> = std::fs::read_dir(&bag).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        names.sort();
        assert_eq!(names, ["bag.db3", "metadata.yaml"]);
    }
}

fn evo_reads(py: &Path, kind: &str, file: &Path) -> Value {
    let out = Command::new(py).arg(script("trajectory_evo.py")).arg(kind).arg(file).output().unwrap();
    assert!(out.status.success(), "evo {kind}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Our stamp as the f64 seconds evo would hold for it: the exact decimal,
/// correctly rounded.
fn ns_as_seconds(ns: i64) -> f64 {
    format!("{}.{:09}", ns.div_euclid(1_000_000_000), ns.rem_euclid(1_000_000_000)).parse().unwrap()
}

fn assert_same_as_evo(what: &str, ours: &[(i64, record::msg::PoseStamped)], evo: &Value, stamp: impl Fn(i64) -> f64) {
    let stamps = bits_of(&evo["stamps"]);
    assert_eq!(stamps.len(), ours.len(), "{what}: pose count");
    for (i, (ns, p)) in ours.iter().enumerate() {
        assert_eq!(stamp(*ns).to_bits(), stamps[i], "{what} pose {i}: stamp {ns} ns vs evo {}", f64::from_bits(stamps[i]));
        let (pos, q) = (p.pose.position, p.pose.orientation);
        assert_eq!([pos.x, pos.y, pos.z].map(f64::to_bits).to_vec(), bits_of(&evo["xyz"][i]), "{what} pose {i}: position");
        assert_eq!([q.w, q.x, q.y, q.z].map(f64::to_bits).to_vec(), bits_of(&evo["quat_wxyz"][i]), "{what} pose {i}: quaternion");
        assert_eq!(p.header.stamp_ns, *ns);
    }
}

/// evo reads the same TUM and EuRoC files the same way: positions and
/// quaternions bit for bit, stamps to the ns evo keeps (an f64 of seconds);
/// and what `evo_traj euroc --save_as_tum` writes reads back to evo's values.
#[test]
fn evo_reads_trajectory_files_as_we_do() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let tum = dir.path().join("cf1.tum");
    // (evo refuses blank lines in TUM files; we skip them, see the unit tests.)
    let tum_text = "# timestamp tx ty tz qx qy qz qw\n\
        1403636579.758555699 0.1 -2.5e-3 1e-300 0 0 0.3826834323650898 0.9238795325112867\n\
        1403636579.7585557 123456.78901234567890123 -0.0 3 0.5 0.5 0.5 0.5\n\
        # a comment between poses\n\
        1.4036365800e+09 0.30000000000000004 2.2250738585072014e-308 -1.7976931348623157e308 1 0 0 0\n\
        1403636580.000000001 1 2 3 0 0 0 2\n";
    std::fs::write(&tum, tum_text).unwrap();
    let ours = record::trajectory::read_trajectory(&tum).unwrap();
    assert_eq!(ours[0].0, 1_403_636_579_758_555_699);
    assert_eq!(ours[3].0, 1_403_636_580_000_000_001);
    assert_same_as_evo("tum", &ours, &evo_reads(&py, "tum", &tum), ns_as_seconds);

    let euroc = dir.path().join("data.csv");
    let euroc_text = "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],v_RS_R_x [m s^-1],v_RS_R_y [m s^-1]\n\
        1403636579758555699,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,-0.027876,0.033207\n\
        1403636579763555584,4.688177,-1.786770,0.787350,0.534640,-0.152990,-0.826976,-0.082863,-0.029272,0.033992\n\
        1403636579768555520,4.688028,-1.786598,0.791382,0.535178,-0.152945,-0.826562,-0.083605,-0.030696,0.034767\n";
    std::fs::write(&euroc, euroc_text).unwrap();
    let ours = record::trajectory::read_trajectory(&euroc).unwrap();
    assert_eq!(ours[0].0, 1_403_636_579_758_555_699);
    assert_eq!(ours[0].1.pose.orientation.w, 0.534108);
    assert_same_as_evo("euroc", &ours, &evo_reads(&py, "euroc", &euroc), |ns| ns as f64 / 1e9);

    // evo's own TUM output (`%.18e`) of the EuRoC file.
    let out = Command::new("evo_traj").args(["euroc", "data.csv", "--save_as_tum"]).current_dir(dir.path()).output().expect("evo_traj on PATH");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let saved = record::trajectory::read_trajectory(dir.path().join("data.tum")).unwrap();
    assert_eq!(saved.len(), ours.len());
    for ((ns, p), (orig_ns, orig)) in saved.iter().zip(&ours) {
        assert_eq!(p.pose, orig.pose);
        assert_eq!(ns_as_seconds(*ns), *orig_ns as f64 / 1e9, "evo kept {orig_ns} ns as {ns} ns");
    }
}
