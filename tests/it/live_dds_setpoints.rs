//! Live flights that follow the lab planner's setpoints (`record --ros2
//! --setpoint-a/--setpoint-b`), and `play --setpoint-a/--setpoint-b`, with
//! Cyclone DDS playing the lab (`tests/python/dds_lab.py`), on 127.0.0.1
//! only (see `live_dds`).

use serde_json::Value;

use crate::cli_support::{catbench, text};
use crate::live_dds::{
    Proc, catbench_live, check_received, decode, fly_following, lab, loopback_only, points, pose_list, poses, published, simulated, stamp_ns,
};
use crate::python_support::python;

const FOLLOW: [&str; 4] = ["--setpoint-a", "/cf1/setpoint", "--setpoint-b", "/cf2/setpoint"];

/// The sag of the symmetric catenary of length ℓ and half-span s, metres:
/// a from 2a sinh(s/a) = ℓ by bisection, then a (cosh(s/a) − 1).
fn sag(half_span: f64, length: f64) -> f64 {
    let (mut lo, mut hi) = (1e-3_f64, 1e3_f64);
    for _ in 0..200 {
        let a = 0.5 * (lo + hi);
        if 2.0 * a * (half_span / a).sinh() > length {
            lo = a;
        } else {
            hi = a;
        }
    }
    let a = 0.5 * (lo + hi);
    a * ((half_span / a).cosh() - 1.0)
}

fn f(v: &Value) -> f64 {
    f64::from_bits(v.as_u64().unwrap())
}

/// The yaw of a quaternion given as (x, y, z, w) bits.
fn yaw_of(bits: &[u64]) -> f64 {
    let [x, y, z, w] = [bits[3], bits[4], bits[5], bits[6]].map(f64::from_bits);
    (2.0 * (w * z + x * y)).atan2(w * w + x * x - y * y - z * z)
}

/// The quadrotor setpoints on `topic`: (stamp, frame, position bits, yaw).
fn quad_setpoints(log: &[Value], topic: &str) -> Vec<(i64, String, Vec<u64>, f64)> {
    log.iter()
        .filter(|m| m["topic"] == topic)
        .map(|m| {
            let (h, p) = (&m["msg"]["header"], &m["msg"]["position"]);
            let bits = [&p["x"], &p["y"], &p["z"]].iter().map(|v| v.as_u64().unwrap()).collect();
            (stamp_ns(h), h["frame_id"].as_str().unwrap().to_string(), bits, f(&m["msg"]["yaw"]))
        })
        .collect()
}

/// Each published planner setpoint is in the log, as it came: stamp, frame
/// and position bit for bit, the yaw of its orientation. The test stops
/// catbench once the lab has heard the last-but-one estimate, so only the
/// last pair may still have been on its way.
fn check_logged_setpoints(lab_out: &Value, logged: &[Value]) {
    for (which, topic) in [("setpoint_a", "/cf_a/setpoint"), ("setpoint_b", "/cf_b/setpoint")] {
        let sent = published(lab_out, which);
        let got = quad_setpoints(logged, topic);
        assert!(got.len() == sent.len() || got.len() + 1 == sent.len(), "{topic}: {} logged of {} published", got.len(), sent.len());
        for ((stamp, frame, position, yaw), (s_stamp, s_frame, s_bits)) in got.iter().zip(&sent) {
            assert_eq!((stamp, frame, &position[..]), (s_stamp, s_frame, &s_bits[..3]), "{topic}: as published, bit for bit");
            assert!((yaw - yaw_of(s_bits)).abs() < 1e-12, "{topic}: the yaw of the published orientation");
        }
    }
}

/// Every desired catenary is the one between a pair of the planner's
/// setpoints: A at (0, −s_A, 1.2), B at (0, s_B, 1.2) hang a symmetric
/// cable of half-span (s_A + s_B)/2 at its middle, its sag below 1.2 m.
fn check_desired(lab_out: &Value, logged: &[Value]) -> usize {
    let spans = |which: &str| -> Vec<f64> { pose_list(&lab_out["published"][which]).iter().map(|(_, _, b)| f64::from_bits(b[1]).abs()).collect() };
    let (s_a, s_b) = (spans("setpoint_a"), spans("setpoint_b"));
    let held = |list: &[f64], s: f64| list.iter().any(|v| (v - s).abs() < 1e-12);
    let desired: Vec<&Value> = logged.iter().filter(|m| m["topic"] == "/catenary/setpoint").map(|m| &m["msg"]).collect();
    for d in &desired {
        let (h, p) = (f(&d["half_span"]), &d["lowest_point"]);
        let (x, y, z) = (f(&p["x"]), f(&p["y"]), f(&p["z"]));
        assert!(held(&s_a, h - y) && held(&s_b, h + y), "half-span {h} at y {y}: a pair of published setpoints");
        assert!(x.abs() < 1e-12 && f(&d["yaw"]).abs() < 1e-12, "at x 0, yaw 0: {d}");
        assert!((z - (1.2 - sag(h, 2.0))).abs() < 1e-9, "z {z}: the sag of the catenary between the setpoints");
        assert_eq!([&d["velocity"]["x"], &d["half_span_rate"], &d["yaw_rate"]].map(f), [0.0; 3], "at rest");
    }
    desired.len()
}

#[test]
fn a_flight_that_follows_the_planners_setpoints_logs_them_and_errs_against_the_catenary_between_them() {
    let Some(py) = python() else { return };
    loopback_only("planner setpoints", || {
        let dir = tempfile::tempdir().unwrap();
        // Settings the log's metadata carries, so that a replay with no flags gives the live frames.
        let settings = ["--max-gap", "0.02", "--mocap-sigma", "0.001", "--cable-length-sigma", "0.01"];
        let (report, lab_out, log) = fly_following(&py, 55, dir.path(), 400, &FOLLOW, &[&FOLLOW[..], &settings].concat());
        let logged = decode(&py, &log);
        check_logged_setpoints(&lab_out, &logged);
        let desired = check_desired(&lab_out, &logged);
        assert!(desired >= 390, "{desired} desired catenaries for 400 poses of A\n{report}");
        assert!(report.contains(&format!("desired catenaries from the planner's setpoints: {desired}; 0 with")), "{report}");
        let sent = published(&lab_out, "setpoint_a").len();
        assert!(report.contains("A setpoint /cf1/setpoint: ") && report.contains(&format!("of {sent} received")), "{report}");
        // The desired lowest point of every frame, and a replay of the log, agree with the live run.
        let points = |log: &[Value], topic: &str| -> Vec<Value> { log.iter().filter(|m| m["topic"] == topic).map(|m| m["msg"].clone()).collect() };
        let replayed = dir.path().join("replayed.mcap");
        let out = catbench().arg("replay").arg(&log).arg("--mcap").arg(&replayed).arg("--quiet").output().unwrap();
        assert!(out.status.success(), "replay: {}", text(&out.stderr));
        let again = decode(&py, &replayed);
        for topic in ["/catenary/lowest_point", "/catenary/lowest_point_desired", "/catenary/lowest_point_covariance"] {
            assert!(points(&logged, topic).len() >= 390, "{topic}\n{report}");
            assert_eq!(points(&again, topic), points(&logged, topic), "{topic}: the replay of the log gives the live run's");
        }
        let info: Value = serde_json::from_slice(&catbench().arg("info").arg(&log).arg("--json").output().unwrap().stdout).unwrap();
        let params = &info["params"];
        assert_eq!(
            [&params["reference"], &params["max_gap_s"], &params["mocap_sigma_m"], &params["cable_length_sigma_m"]],
            ["planner", "0.02", "0.001", "0.01"],
            "{params}"
        );
    });
}

#[test]
fn play_publishes_a_logs_setpoints_as_a_planner_does() {
    let Some(py) = python() else { return };
    loopback_only("play setpoints", || {
        let dir = tempfile::tempdir().unwrap();
        let (log, logged) = simulated(&py, dir.path(), "flower", "2");
        let want = [quad_setpoints(&logged, "/cf_a/setpoint"), quad_setpoints(&logged, "/cf_b/setpoint")];
        assert!(want[0].len() > 100 && want[0].iter().any(|s| s.3 != 0.0), "the log has setpoints, with some yaw");
        let total = poses(&logged, "/cf_a/pose").len() + poses(&logged, "/cf_b/pose").len() + want[0].len() + want[1].len();
        let got_json = dir.path().join("got.json");
        let topics = ["--topic", "/cf1/pose", "--topic", "/cf2/pose", "--topic", "/cf1/setpoint", "--topic", "/cf2/setpoint"];
        let mut listener = lab(&py, 56, &[&["listen", got_json.to_str().unwrap(), "--count", &total.to_string()][..], &topics].concat());
        let mut cmd = catbench_live();
        cmd.arg("play").arg(&log).args(["--ros2", "--as-a", "/cf1/pose", "--as-b", "/cf2/pose", "--domain", "56", "--wait", "60", "--rate", "4"]).args(FOLLOW);
        let player = Proc::spawn("catbench play", cmd);
        listener.expect("matched");
        listener.expect("received");
        let (status, stdout, stderr) = player.wait();
        assert!(status.success(), "play: {stderr}");
        assert!(stdout.contains(&format!("published {} setpoints on /cf1/setpoint", want[0].len())), "{stdout}");
        let (lstatus, _, lerr) = listener.wait();
        assert!(lstatus.success(), "listener: {lerr}");
        let got: Value = serde_json::from_str(&std::fs::read_to_string(&got_json).unwrap()).unwrap();
        for (topic, want) in ["/cf1/setpoint", "/cf2/setpoint"].iter().zip(&want) {
            let heard = pose_list(&got[*topic]);
            assert_eq!(heard.len(), want.len(), "{topic}: every setpoint of the log");
            for ((stamp, frame, bits), (w_stamp, w_frame, w_position, w_yaw)) in heard.iter().zip(want) {
                assert_eq!((stamp, frame, &bits[..3]), (w_stamp, w_frame, &w_position[..]), "{topic}: in order, position bit for bit");
                assert!((yaw_of(bits) - w_yaw).abs() < 1e-12, "{topic}: the logged yaw");
            }
        }
    });
}

/// A flight that follows nothing (no --reference, no --setpoint-a/-b: a
/// manual flight) is recorded, estimated and published all the same, and
/// says, once on stderr and in the summary, that there are no errors to
/// compute; its log holds no desired catenary, and a replay against any
/// trajectory gives the live lowest points.
#[test]
fn a_flight_that_follows_nothing_is_recorded_estimated_and_published_with_no_errors_to_compute() {
    let Some(py) = python() else { return };
    loopback_only("no reference", || {
        let dir = tempfile::tempdir().unwrap();
        let (report, lab_out, log) = fly_following(&py, 59, dir.path(), 300, &[], &[]);
        let said: Vec<&str> = report.lines().filter(|l| l.contains("no errors to compute")).collect();
        assert_eq!(said.len(), 2, "one warning line and one summary line\n{report}");
        assert!(said.iter().any(|l| l.contains("WARN") && l.contains("no --reference and no --setpoint-a/--setpoint-b")), "{report}");
        assert!(said.contains(&live::report::NOTHING_FOLLOWED), "{report}");
        let logged = decode(&py, &log);
        let count = |topic: &str| logged.iter().filter(|m| m["topic"] == topic).count();
        assert!(count("/cf_a/pose") >= 295 && count("/cf_b/pose") >= 295, "the poses are logged\n{report}");
        for nothing in ["/catenary/setpoint", "/catenary/lowest_point_desired", "/cf_a/setpoint", "/cf_b/setpoint"] {
            assert_eq!(count(nothing), 0, "{nothing}: nothing followed, nothing desired");
        }
        let live = points(&logged, "/catenary/lowest_point");
        assert!(live.len() >= 290, "{} lowest points of 300 poses\n{report}", live.len());
        assert_eq!(count("/catenary/state"), live.len(), "a state with every estimate");
        check_received(&lab_out, &live, &report);
        let info: Value = serde_json::from_slice(&catbench().arg("info").arg(&log).arg("--json").output().unwrap().stdout).unwrap();
        assert_eq!(info["params"]["reference"], "none", "{}", info["params"]);
        // The estimate needs no reference: a replay against any trajectory gives it, bit for bit.
        let replayed = dir.path().join("replayed.mcap");
        let out = catbench().arg("replay").arg(&log).args(["--reference", "hover", "--quiet", "--mcap"]).arg(&replayed).output().unwrap();
        assert!(out.status.success(), "replay: {}", text(&out.stderr));
        assert_eq!(points(&decode(&py, &replayed), "/catenary/lowest_point"), live, "the replay of the log gives the live lowest points");
        // And a replay of its own reference says there is none, in one line.
        let out = catbench().arg("replay").arg(&log).arg("--quiet").output().unwrap();
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.lines().any(|l| l.starts_with("catbench:") && l.contains("no /catenary/setpoint in the log")), "{stderr}");
    });
}

/// Flags that cannot make a flight are one line each, exit 2, before any packet is sent.
#[test]
fn setpoint_flags_that_cannot_make_a_flight_are_refused_in_one_line() {
    let cases: [(&[&str], &str); 3] = [
        (&["--setpoint-a", "/cf1/setpoint"], "--setpoint-a/--setpoint-b: give both"),
        (&["--setpoint-a", "/sp", "--setpoint-b", "/sp"], "both /sp"),
        (&[&FOLLOW[..], &["--reference", "hover"]].concat(), "give one of them"),
    ];
    for (flags, want) in cases {
        let dir = tempfile::tempdir().unwrap();
        let mut cmd = catbench_live();
        cmd.args(["record", "--ros2", "-o"]).arg(dir.path().join("f.mcap"));
        cmd.args(["--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose", "--cable-length", "2", "--domain", "58"]).args(flags);
        let out = cmd.output().unwrap();
        let stderr = text(&out.stderr);
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("catbench:")).collect();
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(errors.len() == 1 && errors[0].contains(want), "{flags:?}: {stderr}");
    }
}
