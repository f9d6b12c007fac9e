//! `catbench import` of data not written by catbench: a rosbag2 bag written
//! by the Python `rosbags` library (PoseStamped topics, /tf child frames,
//! NamedPoseArray), an LZ4-chunked MCAP written by mcap-ros2-support, and Motive CSV exports written here by hand in the
//! documented layout (millimetres and metres, Y-up, occluded frames).

use crate::python_support;
use python_support::python;
use std::ffi::OsString;
use std::path::Path;
use std::process::{Command, Output};

use record::{FlightReader, Message};
use serde_json::Value;

fn catbench(args: Vec<OsString>) -> Output {
    Command::new(env!("CARGO_BIN_EXE_catbench")).arg("--quiet").args(args).output().unwrap()
}

/// Command-line arguments from strings and paths.
macro_rules! args {
    ($($x:expr),* $(,)?) => { vec![$(OsString::from(&$x)),*] };
}

/// One pose as bits: (stamp, log time, position, quaternion).
type PoseBits = (i64, u64, [u64; 3], [u64; 4]);

/// Poses of A and B in an imported log.
fn poses(log: &Path) -> [Vec<PoseBits>; 2] {
    let mut out = [Vec::new(), Vec::new()];
    for e in FlightReader::open(log).unwrap() {
        let (Some(s), Message::Pose(p)) = (e.stream, &e.message) else { continue };
        let i = match s {
            record::Stream::PoseA => 0,
            record::Stream::PoseB => 1,
            _ => continue,
        };
        let (a, q) = (p.pose.position, p.pose.orientation);
        out[i].push((
            p.header.stamp_ns,
            e.log_time_ns,
            [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()],
            [q.x.to_bits(), q.y.to_bits(), q.z.to_bits(), q.w.to_bits()],
        ));
    }
    out
}

#[test]
fn a_bag_written_by_rosbags_imports_by_topic_by_tf_and_by_named_poses() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/record_write_bag.py");
    let out = Command::new(&py).arg(&script).arg(&bag).arg("50").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let written: Vec<Value> = String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    // Expected: every finite pose of cf1 (A) and cf2 (B); cf2's frame 5 has a NaN orientation.
    let want = |body: &str| -> Vec<(i64, u64, [u64; 3], [u64; 4])> {
        written
            .iter()
            .filter(|w| w["body"] == body)
            .filter(|w| w["q"].as_array().unwrap().iter().all(|b| f64::from_bits(b.as_u64().unwrap()).is_finite()))
            .map(|w| {
                let v = |k: &str, i: usize| w[k][i].as_u64().unwrap();
                (
                    w["stamp_ns"].as_i64().unwrap(),
                    w["log_time"].as_u64().unwrap(),
                    [v("p", 0), v("p", 1), v("p", 2)],
                    [v("q", 0), v("q", 1), v("q", 2), v("q", 3)],
                )
            })
            .collect()
    };
    let (want_a, want_b) = (want("cf1"), want("cf2"));
    assert_eq!((want_a.len(), want_b.len()), (50, 49));

    let cases: [(&str, Vec<&str>); 3] = [
        ("topics", vec!["--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose"]),
        ("tf", vec!["--body-a", "cf1", "--body-b", "cf2"]),
        ("single-file", vec!["--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose"]),
    ];
    for (name, flags) in cases {
        let log = dir.path().join(format!("{name}.mcap"));
        let input = if name == "single-file" { bag.join("bag.mcap") } else { bag.clone() };
        let mut args = args!["import", input, "-o", log];
        args.extend(flags.iter().map(OsString::from));
        args.extend(args!["--cable-length", "2", "--cable-mass", "0.056"]);
        let out = catbench(args);
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("1 dropouts"), "{name}: {stdout}");
        let [a, b] = poses(&log);
        assert_eq!(a, want_a, "{name}: A");
        assert_eq!(b, want_b, "{name}: B");
        let params = FlightReader::open(&log).unwrap().params().unwrap();
        assert_eq!((params.cable_length, params.cable_mass), (Some(2.0), Some(0.056)));
    }

    // A bag whose mocap comes only as Crazyswarm2 NamedPoseArray on /poses.
    let named = dir.path().join("named");
    let out = Command::new(&py).arg(&script).arg(&named).arg("50").arg("--named-poses-only").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = dir.path().join("named.mcap");
    let out = catbench(args!["import", named, "-o", log, "--body-a", "cf1", "--body-b", "cf2"]);
    assert!(out.status.success(), "named: {}", String::from_utf8_lossy(&out.stderr));
    let [a, b] = poses(&log);
    assert_eq!((a, b), (want_a.clone(), want_b.clone()), "NamedPoseArray");

    // The same poses in one MCAP file written by mcap-ros2-support with LZ4
    // chunks of 4 KiB (many chunks): every pose reads back, no damage.
    let lz4 = dir.path().join("lz4.mcap");
    let out = Command::new(&py).arg(&script).arg(&lz4).arg("50").arg("--mcap-lz4").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let again: Vec<Value> = String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(again, written, "the script writes the same poses both ways");
    let info = catbench(args!["info", lz4]);
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(info.status.success() && text.contains("damage: no damage") && text.contains("messages: 100"), "{text}");
    let log = dir.path().join("from-lz4.mcap");
    let out = catbench(args!["import", lz4, "-o", log, "--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose"]);
    assert!(out.status.success(), "lz4: {}", String::from_utf8_lossy(&out.stderr));
    let [a, b] = poses(&log);
    assert_eq!((a, b), (want_a.clone(), want_b.clone()), "LZ4 chunks");

    // A missing topic is one line naming it and listing the topics present; exit 2.
    let log = dir.path().join("missing.mcap");
    let out = catbench(args!["import", bag, "-o", log, "--pose-a", "/cf9/pose"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("/cf9/pose") && err.contains("/cf1/pose (geometry_msgs/msg/PoseStamped)") && err.contains("/battery"), "{err}");
}

const MOTIVE_HEAD: &str = "Format Version,1.23,Take Name,take1,Capture Frame Rate,100.000000,Export Frame Rate,100.000000,Capture Start Time,2021-03-05 02.45.39.123 PM,Total Frames in Take,4,Total Exported Frames,4,Rotation Type,Quaternion,Length Units,{UNITS},Coordinate Space,Global\n\
\n\
,Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Marker\n\
,Name,cfA,cfA,cfA,cfA,cfA,cfA,cfA,cfA,cfB,cfB,cfB,cfB,cfB,cfB,cfB,cfB,cfA:Marker1\n\
,ID,1,1,1,1,1,1,1,1,2,2,2,2,2,2,2,2,3\n\
,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,Position\n\
Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z,W,X,Y,Z,,X\n";

fn motive(units: &str, rows: &[&str]) -> String {
    let mut s = MOTIVE_HEAD.replace("{UNITS}", units);
    for r in rows {
        s.push_str(r);
        s.push('\n');
    }
    s
}

#[test]
fn motive_csv_in_millimetres_and_metres_becomes_z_up_with_dropouts() {
    let dir = tempfile::tempdir().unwrap();
    // Body A: identity, at (x, y_up, z) = (100, 1500, -200) mm → Z-up (0.1, 0.2, 1.5) m.
    // Body B: 90° about Motive's up axis (y) → 90° about z.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let rows_mm = [
        format!("0,0.000000,0,0,0,1,100,1500,-200,0.0001,0,{h},0,{h},-300,1200,400,0.0002,1"),
        "1,0.010000,0,0,0,1,110,1500,-200,0.0001,,,,,,,,,1".to_string(),
        format!("2,0.020000,0,0,0,1,120,1500,-200,0.0001,0,{h},0,{h},-300,1200,400,0.0002,1"),
    ];
    let rows_m: Vec<String> = ["0,0.0,0,0,0,1,0.1,1.5,-0.2,0,0,0,0,1,1,1,1,0"].iter().map(|s| s.to_string()).collect();
    for (units, rows) in [("Millimeters", rows_mm.to_vec()), ("Meters", rows_m)] {
        let csv = dir.path().join(format!("take-{units}.csv"));
        std::fs::write(&csv, motive(units, &rows.iter().map(String::as_str).collect::<Vec<_>>())).unwrap();
        let log = dir.path().join(format!("take-{units}.mcap"));
        let out = catbench(args!["import", csv, "-o", log, "--cable-length", "1.5"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let [a, b] = poses(&log);
        let f = |bits: [u64; 3]| bits.map(f64::from_bits);
        let close = |got: [f64; 3], want: [f64; 3]| got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-12);
        assert!(close(f(a[0].2), [0.1, 0.2, 1.5]), "{units}: A at {:?}", f(a[0].2));
        assert_eq!(a[0].0, 0);
        if units == "Millimeters" {
            assert_eq!(a.len(), 3);
            assert_eq!(b.len(), 2, "the blank frame of B is a dropout, not a zero pose");
            assert_eq!((a[1].0, b[1].0), (10_000_000, 20_000_000));
            assert!(close(f(a[1].2), [0.11, 0.2, 1.5]));
            assert!(close(f(b[0].2), [-0.3, -0.4, 1.2]), "B at {:?}", f(b[0].2));
            let q = b[0].3.map(f64::from_bits);
            assert!(q[0].abs() < 1e-15 && q[1].abs() < 1e-15 && (q[2] - h).abs() < 1e-15 && (q[3] - h).abs() < 1e-15, "{q:?}");
            assert!(String::from_utf8_lossy(&out.stdout).contains("1 dropouts"));
        }
    }
}

#[test]
fn a_bad_motive_file_is_one_line_naming_row_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (motive("Millimeters", &["0,0.0,0,0,0,1,1,2,x3,0,0,0,0,1,1,1,1,0,0"]), "take.csv:8", "cfA Position Z"),
        (MOTIVE_HEAD.replace("{UNITS}", "Inches"), "take.csv:1", "Length Units"),
        (MOTIVE_HEAD.replace("{UNITS}", "Meters").replace(",Name,", ",Nom,"), "take.csv:4", "Name"),
        (MOTIVE_HEAD.replace("{UNITS}", "Meters").replace("Quaternion", "XYZ"), "take.csv:1", "Rotation Type"),
    ];
    for (text, place, field) in cases {
        let csv = dir.path().join("take.csv");
        std::fs::write(&csv, text).unwrap();
        let log = dir.path().join("take.mcap");
        let out = catbench(args!["import", csv, "-o", log, "--body-a", "cfA", "--body-b", "cfB"]);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(place) && err.contains(field), "want {place} and {field} in: {err}");
    }
    // A body that is not in the file lists those that are.
    let csv = dir.path().join("take.csv");
    std::fs::write(&csv, motive("Meters", &[])).unwrap();
    let out = catbench(args!["import", csv, "-o", dir.path().join("x.mcap"), "--body-a", "cfZ"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cfZ not found") && err.contains("cfA, cfB"), "{err}");
}

#[test]
fn info_and_recover_report_on_a_cut_log() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("take.csv");
    let rows: Vec<String> = (0..3000).map(|i| format!("{i},{},0,0,0,1,{},1500,0,0,0,0,0,1,0,1500,800,0", i as f64 * 0.01, i)).collect();
    std::fs::write(&csv, motive("Millimeters", &rows.iter().map(String::as_str).collect::<Vec<_>>())).unwrap();
    let log = dir.path().join("take.mcap");
    assert!(catbench(args!["import", csv, "-o", log]).status.success());
    let info = catbench(args!["info", log]);
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(text.contains("/cf_a/pose") && text.contains("100.00 Hz") && text.contains("A: 3000 poses"), "{text}");
    assert!(text.contains("0 gaps") && text.contains("damage: no damage"), "{text}");
    // Cut the file in half: info still reads it and says what was lost; recover keeps it.
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let info = catbench(args!["info", cut]);
    assert!(info.status.success());
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(text.contains("damage:") && !text.contains("damage: no damage"), "{text}");
    let fixed = dir.path().join("fixed.mcap");
    let out = catbench(args!["recover", cut, "-o", fixed]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let kept: u64 = String::from_utf8_lossy(&out.stdout).lines().find_map(|l| l.strip_prefix("kept ")).unwrap().parse().unwrap();
    let n = FlightReader::open(&fixed).unwrap().count() as u64;
    assert_eq!(n, kept);
    assert!(kept > 0);
    let info = catbench(args!["info", fixed]);
    assert!(String::from_utf8_lossy(&info.stdout).contains("damage: no damage"));
}

/// A Motive export is a first-class input: `info` and `replay` read it
/// directly (each frame a NamedPoseArray on `/poses`, bodies by name), and
/// the replay equals the replay of its import.
#[test]
fn a_motive_csv_replays_directly_as_its_import_does() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("take.csv");
    // A at y = −0.5 m, B at +0.5 m, both 1.5 m up (Motive y), moving along x; B occluded once.
    let rows: Vec<String> = (0..500)
        .map(|i| {
            let (t, x) = (i as f64 * 0.01, i as f64);
            let b = if i == 250 { ",,,,,,,".to_string() } else { format!("0,0,0,1,{x},1500,-500,0") };
            format!("{i},{t},0,0,0,1,{x},1500,500,0,{b},0")
        })
        .collect();
    std::fs::write(&csv, motive("Millimeters", &rows.iter().map(String::as_str).collect::<Vec<_>>())).unwrap();
    let info = catbench(args!["info", &csv, "--json", "--body-a", "cfA", "--body-b", "cfB"]);
    assert!(info.status.success(), "{}", String::from_utf8_lossy(&info.stderr));
    let j: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(j["format"], "motive-csv");
    assert_eq!(j["topics"][0]["topic"], "/poses");
    assert_eq!(j["topics"][0]["messages"], 500);
    assert_eq!((j["dropouts"]["a"]["poses"].as_u64(), j["dropouts"]["b"]["non_finite"].as_u64()), (Some(500), Some(1)));
    let log = dir.path().join("take.mcap");
    assert!(catbench(args!["import", &csv, "-o", &log]).status.success());
    let replay = |input: &Path, bodies: bool, out: &str| -> serde_json::Value {
        let json = dir.path().join(out);
        let mut a = args!["replay", input, "--reference", "hover", "--cable-length", "1.5", "--cable-mass", "0.05", "-q", "--t0", "0", "--json", &json];
        if bodies {
            a.extend(args!["--body-a", "cfA", "--body-b", "cfB"]);
        }
        let out = catbench(a);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    let direct = replay(&csv, true, "direct.json");
    let imported = replay(&log, false, "imported.json");
    assert_eq!(direct["errors"], imported["errors"]);
    assert_eq!(direct["samples"], imported["samples"]);
    assert!(direct["samples"].as_u64().unwrap() >= 498, "{}", direct["samples"]);
}
