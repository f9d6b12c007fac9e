//! `catbench replay` never silent about time (issue 32): header stamps
//! that do not advance (`--stamps auto|header|log`), a run that gives up
//! more than 1 % of A's samples (a warning with what it saw), messages the
//! container still delivered out of order (`time_order` in `--json`), and
//! text files with rows out of time order (refused, exit 2).

use crate::cli_support;
use cli_support::{catbench, run, text};
use std::path::{Path, PathBuf};
use std::process::Output;

use record::msg::{self, Header};
use testkit::log::{HeaderStamps, SyntheticFlight, write_log};

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A 10 s flower (1200 samples of A) whose header stamps are all zero.
fn zeroed_log(dir: &Path) -> PathBuf {
    let path = dir.join("zeroed.mcap");
    let mut flight = SyntheticFlight::flower(10.0);
    flight.header_stamps = HeaderStamps::Zero;
    write_log(&path, &flight).unwrap();
    path
}

fn replay(log: &Path, json: &Path, flags: &[&str]) -> Output {
    run(catbench().arg("replay").arg(log).args(flags).arg("--json").arg(json))
}

#[test]
fn zeroed_header_stamps_replay_on_the_log_times_with_a_warning_per_stream() {
    let dir = tempfile::tempdir().unwrap();
    let log = zeroed_log(dir.path());
    let (auto, ordered) = (dir.path().join("auto.json"), dir.path().join("ordered.json"));
    let out = replay(&log, &auto, &[]);
    let err = text(&out.stderr);
    assert!(out.status.success(), "{err}");
    for topic in ["/cf_a/pose", "/cf_b/pose", "/catenary/setpoint"] {
        let want = format!("{topic}: 8 of the first 8 header stamps are zero or repeat the one before while log times advance; using log times (--stamps log)");
        assert!(err.contains(&want), "no warning for {topic}: {err}");
    }
    assert!(!err.contains("gave up"), "{err}");
    let j = json(&auto);
    // As the same flight with real stamps: every sample but the first (no B before it).
    assert_eq!((j["samples"].as_u64(), j["dropped"].as_u64()), (Some(1199), Some(1)));
    assert_eq!(j["stamps"], serde_json::json!({"pose_a": "log", "pose_b": "log", "setpoint": "log"}));
    assert!(text(&out.stdout).contains("; log times for pose_a, pose_b, setpoint"), "{}", text(&out.stdout));
    let mut real = SyntheticFlight::flower(10.0);
    real.header_stamps = HeaderStamps::Real;
    let real_log = dir.path().join("real.mcap");
    write_log(&real_log, &real).unwrap();
    let out = replay(&real_log, &ordered, &["-q"]);
    assert!(out.status.success() && text(&out.stderr).is_empty(), "{}", text(&out.stderr));
    let r = json(&ordered);
    assert_eq!(r["errors"], j["errors"], "log times are the real stamps: the same statistics");
    assert_eq!(r["stamps"], serde_json::json!({"pose_a": "header", "pose_b": "header", "setpoint": "header"}));
    // `--stamps log` on the real flight: the same numbers again, without a warning.
    let log_json = dir.path().join("log.json");
    let out = replay(&real_log, &log_json, &["--stamps", "log"]);
    assert!(out.status.success() && text(&out.stderr).is_empty(), "{}", text(&out.stderr));
    assert_eq!(json(&log_json)["errors"], r["errors"]);
}

#[test]
fn with_header_stamps_the_zeroed_flight_keeps_one_sample_and_warns_of_what_was_given_up() {
    let dir = tempfile::tempdir().unwrap();
    let log = zeroed_log(dir.path());
    let stats = dir.path().join("header.json");
    let out = replay(&log, &stats, &["--stamps", "header"]);
    let err = text(&out.stderr);
    assert!(out.status.success(), "{err}");
    let j = json(&stats);
    assert_eq!((j["samples"].as_u64(), j["skipped"]["duplicate_a"].as_u64()), (Some(1), Some(1199)));
    assert_eq!(j["stamps"]["pose_a"], "header");
    assert!(!err.contains("using log times"), "{err}");
    let want = "gave up 1,199 of A's 1,200 samples (99.9 %): 1,199 of A's stamps repeat the one before \
                (/cf_a/pose: 8 of the first 8 header stamps are zero or repeat the one before while log times advance; \
                `--stamps log` replays on them) (duplicate_a)";
    assert!(err.contains(want), "{err}");
    assert!(err.contains("zeroed.mcap: gave up"), "the warning names the log: {err}");
}

/// A TUM file of `n` poses `step_ms` apart from 0, at `y`.
fn tum(path: &Path, n: usize, step_ms: u64, y: f64) -> PathBuf {
    let rows: String = (0..n).map(|k| format!("{}.{:03} 0 {y} 1 0 0 0 1\n", k as u64 * step_ms / 1000, k as u64 * step_ms % 1000)).collect();
    std::fs::write(path, rows).unwrap();
    path.to_path_buf()
}

#[test]
fn a_max_gap_below_the_gap_between_b_poses_warns_with_the_gap_measured() {
    let dir = tempfile::tempdir().unwrap();
    // A at 100 Hz for 5 s, B at 10 Hz to 5 s: only A's stamps on B's have a B.
    let a = tum(&dir.path().join("a.tum"), 500, 10, -0.5);
    let b = tum(&dir.path().join("b.tum"), 51, 100, 0.5);
    let stats = dir.path().join("s.json");
    let out = run(catbench().arg("replay").arg(&a).arg(&b).args(["--cable-length", "2", "--cable-mass", "0.01", "--reference", "hover", "--json"]).arg(&stats));
    let err = text(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_eq!(json(&stats)["samples"], 50);
    let want = "gave up 450 of A's 500 samples (90.0 %): 450 samples have no two B poses at most `--max-gap` apart around them: \
                B's poses are 100 ms apart (median); `--max-gap` is 0.05 s (no_bracketing_b)";
    assert!(err.contains(want), "{err}");
    // The measured gap, not a canned one: at 200 ms apart it says so.
    let b = tum(&dir.path().join("b5.tum"), 26, 200, 0.5);
    let out = run(catbench().arg("replay").arg(&a).arg(&b).args(["--cable-length", "2", "--cable-mass", "0.01", "--reference", "hover", "--max-gap", "0.15"]));
    assert!(text(&out.stderr).contains("B's poses are 200 ms apart (median); `--max-gap` is 0.15 s"), "{}", text(&out.stderr));
    // A gap wide enough gives up nothing, and says nothing.
    let out = run(catbench().arg("replay").arg(&a).arg(&b).args(["--cable-length", "2", "--cable-mass", "0.01", "--reference", "hover", "--max-gap", "0.25"]));
    assert!(out.status.success() && !text(&out.stderr).contains("gave up"), "{}", text(&out.stderr));
}

#[test]
fn a_trajectory_pair_with_a_row_out_of_order_is_refused_naming_the_file_and_row() {
    let dir = tempfile::tempdir().unwrap();
    let a = tum(&dir.path().join("a.tum"), 100, 10, -0.5);
    let b = dir.path().join("b.tum");
    // Row 4 goes back in time; row 6 does not parse (skipped and counted, as before).
    std::fs::write(&b, "0.00 0 0.5 1 0 0 0 1\n0.10 0 0.5 1 0 0 0 1\n0.30 0 0.5 1 0 0 0 1\n0.20 0 0.5 1 0 0 0 1\n0.40 0 0.5 1 0 0 0 1\nbad\n").unwrap();
    for cmd in ["replay", "info"] {
        let mut c = catbench();
        c.arg(cmd);
        if cmd == "replay" {
            c.arg(&a).arg(&b).args(["--cable-length", "2", "--reference", "hover"]);
        } else {
            c.arg(&b);
        }
        let out = run(&mut c);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{cmd}: one line: {err}");
        assert!(err.contains("b.tum:4: stamp 0.20 s is before row 3's 0.30 s"), "{cmd}: {err}");
        assert!(err.contains("out of time order") && err.contains("refused"), "{cmd}: {err}");
    }
    // EuRoC likewise (nanoseconds); a file in order with a bad line still replays.
    let euroc = dir.path().join("b.csv");
    std::fs::write(&euroc, "#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z\n0,0,0.5,1,1,0,0,0\n20000000,0,0.5,1,1,0,0,0\n10000000,0,0.5,1,1,0,0,0\n").unwrap();
    let out = run(catbench().arg("replay").arg(&a).arg(&euroc).args(["--cable-length", "2", "--reference", "hover"]));
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("b.csv:4: stamp 10000000 ns is before row 3's 20000000 ns"), "{}", text(&out.stderr));
    std::fs::write(&b, "0.00 0 0.5 1 0 0 0 1\nbad\n0.50 0 0.5 1 0 0 0 1\n1.00 0 0.5 1 0 0 0 1\n").unwrap();
    let out = run(catbench().arg("replay").arg(&a).arg(&b).args(["--cable-length", "2", "--reference", "hover", "--max-gap", "1"]));
    assert!(out.status.success(), "{}", text(&out.stderr));
}

#[test]
fn a_motive_take_with_frames_out_of_order_is_refused_by_replay_and_import() {
    let dir = tempfile::tempdir().unwrap();
    let seed = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/motive_csv/seed-take.csv")).unwrap();
    // Frames 2 and 3 (rows 10 and 11) swapped.
    let mut lines: Vec<&str> = seed.lines().collect();
    lines.swap(9, 10);
    let take = dir.path().join("take.csv");
    std::fs::write(&take, lines.join("\n") + "\n").unwrap();
    let replayed = run(catbench().arg("replay").arg(&take).args(["--body-a", "cfA", "--body-b", "cfB", "--cable-length", "1", "--reference", "hover"]));
    let imported = run(catbench().arg("import").arg(&take).arg("-o").arg(dir.path().join("take.mcap")));
    for (what, out) in [("replay", replayed), ("import", imported)] {
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{what}: {err}");
        assert!(err.contains("take.csv:11: column 2 (Time (Seconds)): 0.016667 s is before row 10's 0.025000 s"), "{what}: {err}");
        assert!(err.contains("out of time order") && err.contains("refused"), "{what}: {err}");
    }
}

/// A log whose A pose 3 is written before pose 2, in one chunk: read in
/// file order, the container hands it on late.
fn log_with_a_late_pose(path: &Path) {
    let mut w = record::LogWriter::create(path, &record::WriterOptions::default()).unwrap();
    let mut params = record::Params::new();
    (params.cable_length, params.cable_mass) = (Some(2.0), Some(0.01));
    w.write_metadata(record::topics::METADATA_NAME, params.to_metadata()).unwrap();
    let (a, b) = (w.channel_for::<msg::PoseStamped>(record::topics::POSE_A).unwrap(), w.channel_for::<msg::PoseStamped>(record::topics::POSE_B).unwrap());
    let pose = |stamp: i64, y: f64| {
        let p = msg::PoseStamped {
            header: Header::new(stamp, "world"),
            pose: msg::Pose { position: msg::Point { x: 0.0, y, z: 1.0 }, orientation: msg::Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 } },
        };
        let mut buf = Vec::new();
        record::cdr::encode_into(&p, &mut buf).unwrap();
        buf
    };
    let ms = 1_000_000i64;
    let mut order: Vec<i64> = (0..240).collect();
    order.swap(2, 3);
    for k in order {
        let t = 1_000 * ms + k * 10 * ms;
        w.write(a, 0, t as u64, t as u64, &pose(t, -0.5)).unwrap();
        w.write(b, 0, (t + 3 * ms) as u64, (t + 3 * ms) as u64, &pose(t + 3 * ms, 0.5)).unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn the_json_says_how_the_log_was_read_and_the_caption_counts_late_messages() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("late.mcap");
    log_with_a_late_pose(&log);
    let stats = dir.path().join("s.json");
    let out = replay(&log, &stats, &["--reference", "hover"]);
    let (stdout, err) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{err}");
    let j = json(&stats);
    assert_eq!(j["time_order"], serde_json::json!({"time_ordered": true, "method": "file-order", "late_messages": 2}));
    let raw = std::fs::read_to_string(&stats).unwrap();
    let at = |k: &str| raw.find(&format!("\"{k}\"")).unwrap();
    assert!(at("time_ordered") < at("method") && at("method") < at("late_messages"), "{raw}");
    assert_eq!(j["skipped"]["out_of_order_a"], 1);
    assert!(stdout.contains("; 2 messages out of time order (read by file-order)"), "{stdout}");
    assert!(err.contains("late.mcap: in time order; read by file-order, 2 messages still out of order"), "{err}");
    // A log in order: `time_order` says so, and the caption is as before.
    let ordered = dir.path().join("ordered.mcap");
    write_log(&ordered, &SyntheticFlight::flower(2.0)).unwrap();
    let out = replay(&ordered, &stats, &[]);
    assert!(out.status.success());
    assert_eq!(json(&stats)["time_order"], serde_json::json!({"time_ordered": true, "method": "file-order", "late_messages": 0}));
    assert!(!text(&out.stdout).contains("out of time order"));
}
