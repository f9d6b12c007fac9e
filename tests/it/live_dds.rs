//! Live flights against a real DDS implementation: Eclipse Cyclone DDS (the
//! RMW ROS 2 ships), through its Python binding, plays the lab
//! (`tests/python/dds_lab.py`): two quadrotors' PoseStamped at 200 Hz, A
//! best-effort and B reliable, and a subscriber to `--publish`'s lowest
//! point.
//!
//! Every packet stays on 127.0.0.1: catbench runs with
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, Cyclone with a loopback-only
//! `CYCLONEDDS_URI`, each test on its own domain, and each checks that the
//! tx counters of every other interface did not move while it ran.
//!
//! No test sleeps to wait for an event: each waits on the event (a line on
//! a child's stdout, its exit) with a deadline that kills the child.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::Value;
use wait_timeout::ChildExt;

use crate::cli_support::{catbench, text};
use crate::python_support::python;

/// Cyclone DDS on the loopback interface only: no multicast, unicast discovery to 127.0.0.1.
pub const CYCLONEDDS_URI: &str = r#"<CycloneDDS><Domain><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer Address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>"#;

/// The most any one event may take.
const DEADLINE: Duration = Duration::from_secs(120);

/// The tx counters (packets, bytes) of every interface but loopback.
fn tx_counters() -> BTreeMap<String, (u64, u64)> {
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir("/sys/class/net").into_iter().flatten().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name == "lo" {
            continue;
        }
        let read = |f: &str| std::fs::read_to_string(entry.path().join("statistics").join(f)).ok().and_then(|s| s.trim().parse().ok()).unwrap_or(0);
        out.insert(name, (read("tx_packets"), read("tx_bytes")));
    }
    out
}

/// Run `f` and check that no packet left by any interface but loopback meanwhile.
pub fn loopback_only<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let before = tx_counters();
    let result = f();
    let after = tx_counters();
    assert_eq!(before, after, "{what}: packets left by a non-loopback interface (tx packets, bytes before vs after)");
    result
}

/// A child whose stdout lines arrive on a channel and whose stderr is kept.
pub struct Proc {
    name: String,
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
    stdout: Vec<String>,
    stderr: Arc<Mutex<String>>,
}

impl Proc {
    pub fn spawn(name: &str, mut cmd: Command) -> Proc {
        let mut child = cmd.stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap_or_else(|e| panic!("{name}: {e}"));
        let (tx, lines) = channel();
        let out = child.stdout.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let stderr = Arc::new(Mutex::new(String::new()));
        let (mut err, keep) = (child.stderr.take().unwrap(), stderr.clone());
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = err.read_to_string(&mut s);
            keep.lock().unwrap().push_str(&s);
        });
        Proc { name: name.into(), stdin: child.stdin.take(), child, lines, stdout: Vec::new(), stderr }
    }

    fn fail(&mut self, why: &str) -> ! {
        let _ = self.child.kill();
        let _ = self.child.wait();
        self.stderr_done();
        panic!("{}: {why}\nstdout: {:?}\nstderr: {}", self.name, self.stdout, self.stderr.lock().unwrap());
    }

    /// Wait for the line `want` on stdout (the deadline kills the child).
    pub fn expect(&mut self, want: &str) {
        let deadline = Instant::now() + DEADLINE;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    let done = line.trim() == want;
                    self.stdout.push(line);
                    if done {
                        return;
                    }
                }
                Err(_) => self.fail(&format!("no `{want}` line")),
            }
        }
    }

    /// Until the stderr reader has read to EOF (right after the exit).
    fn stderr_done(&self) {
        let deadline = Instant::now() + Duration::from_secs(10);
        while Arc::strong_count(&self.stderr) > 1 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5)); // poll interval of the reader's end
        }
    }

    pub fn say(&mut self, line: &str) {
        let stdin = self.stdin.as_mut().expect("stdin open");
        writeln!(stdin, "{line}").and_then(|_| stdin.flush()).unwrap_or_else(|e| panic!("{}: stdin: {e}", self.name));
    }

    pub fn close_stdin(&mut self) {
        self.stdin = None;
    }

    pub fn signal(&mut self, signal: &str) {
        Command::new("kill").args([&format!("-{signal}"), &self.child.id().to_string()]).status().unwrap();
    }

    /// Wait for the exit (the deadline kills the child): status, stdout, stderr.
    pub fn wait(mut self) -> (ExitStatus, String, String) {
        self.stdin = None;
        match self.child.wait_timeout(DEADLINE).unwrap() {
            Some(status) => {
                let rest: Vec<String> = self.lines.iter().collect();
                self.stdout.extend(rest);
                self.stderr_done();
                let stderr = self.stderr.lock().unwrap().clone();
                (status, self.stdout.join("\n"), stderr)
            }
            None => self.fail("did not exit"),
        }
    }
}

pub fn lab_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/dds_lab.py")
}

/// `dds_lab.py ARGS --domain D` with the loopback-only Cyclone settings.
pub fn lab(py: &Path, domain: u16, args: &[&str]) -> Proc {
    lab_with(py, domain, CYCLONEDDS_URI, args)
}

/// `dds_lab.py ARGS --domain D` with the Cyclone settings `uri`.
pub fn lab_with(py: &Path, domain: u16, uri: &str, args: &[&str]) -> Proc {
    let mut cmd = Command::new(py);
    cmd.arg(lab_script()).args(args).args(["--domain", &domain.to_string()]).env("CYCLONEDDS_URI", uri);
    Proc::spawn("dds_lab", cmd)
}

/// catbench with ROS 2's loopback-only discovery and nothing of the caller's ROS settings.
pub fn catbench_live() -> Command {
    let mut cmd = catbench();
    cmd.env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST").env_remove("ROS_DOMAIN_ID").env_remove("ROS_STATIC_PEERS").env_remove("RERUN");
    cmd
}

/// `catbench record --ros2` of the lab's flight on `domain` into `out`, following `hover`.
pub fn record(domain: u16, out: &Path, extra: &[&str]) -> Proc {
    record_following(domain, out, &["--reference", "hover"], extra)
}

/// `catbench record --ros2` of the lab's flight, following what `following` names.
pub fn record_following(domain: u16, out: &Path, following: &[&str], extra: &[&str]) -> Proc {
    let mut cmd = record_command(domain, out, following, "60");
    cmd.args(extra);
    Proc::spawn("catbench record", cmd)
}

/// The command line of [`record_following`], waiting `wait` seconds for the topics.
pub fn record_command(domain: u16, out: &Path, following: &[&str], wait: &str) -> Command {
    let mut cmd = catbench_live();
    cmd.args(["record", "--ros2", "-o"]).arg(out).args(following);
    cmd.args(["--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose", "--cable-length", "2", "--cable-mass", "0.056"]);
    cmd.args(["--domain", &domain.to_string(), "--wait", wait]);
    cmd
}

/// Every message of a log as JSON (mcap + mcap-ros2-support; floats as bits).
pub fn decode(py: &Path, log: &Path) -> Vec<Value> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/record_decode.py");
    let out = Command::new(py).arg(script).arg("mcap").arg(log).output().unwrap();
    assert!(out.status.success(), "record_decode {}: {}", log.display(), text(&out.stderr));
    text(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

pub fn stamp_ns(header: &Value) -> i64 {
    header["stamp"]["sec"].as_i64().unwrap() * 1_000_000_000 + header["stamp"]["nanosec"].as_i64().unwrap()
}

/// The poses on `topic` as the lab writes them: (stamp, frame, 7 float bit patterns).
pub fn poses(log: &[Value], topic: &str) -> Vec<(i64, String, Vec<u64>)> {
    log.iter()
        .filter(|m| m["topic"] == topic)
        .map(|m| {
            let (p, q) = (&m["msg"]["pose"]["position"], &m["msg"]["pose"]["orientation"]);
            let bits = [&p["x"], &p["y"], &p["z"], &q["x"], &q["y"], &q["z"], &q["w"]].iter().map(|v| v.as_u64().unwrap()).collect();
            (stamp_ns(&m["msg"]["header"]), m["msg"]["header"]["frame_id"].as_str().unwrap().to_string(), bits)
        })
        .collect()
}

/// The points on `topic`: (stamp, 3 float bit patterns).
pub fn points(log: &[Value], topic: &str) -> Vec<(i64, Vec<u64>)> {
    log.iter()
        .filter(|m| m["topic"] == topic)
        .map(|m| {
            let p = &m["msg"]["point"];
            (stamp_ns(&m["msg"]["header"]), [&p["x"], &p["y"], &p["z"]].iter().map(|v| v.as_u64().unwrap()).collect())
        })
        .collect()
}

/// A simulated flight of `scenario` for `seconds` in `dir`, and every message of it (`decode`).
pub fn simulated(py: &Path, dir: &Path, scenario: &str, seconds: &str) -> (PathBuf, Vec<Value>) {
    let log = dir.join(format!("{scenario}.mcap"));
    let out = catbench().args(["simulate", "--scenario", scenario, "--duration", seconds, "--quiet", "-o"]).arg(&log).output().unwrap();
    assert!(out.status.success(), "simulate: {}", text(&out.stderr));
    let logged = decode(py, &log);
    (log, logged)
}

/// The lab's published poses of one quadrotor, as `poses` gives them.
pub fn published(lab_out: &Value, which: &str) -> Vec<(i64, String, Vec<u64>)> {
    pose_list(&lab_out["published"][which])
}

/// A JSON list of `{stamp_ns, frame_id, bits}` poses (dds_lab.py's).
pub fn pose_list(list: &Value) -> Vec<(i64, String, Vec<u64>)> {
    let pose = |p: &Value| {
        (
            p["stamp_ns"].as_i64().unwrap(),
            p["frame_id"].as_str().unwrap().to_string(),
            p["bits"].as_array().unwrap().iter().map(|b| b.as_u64().unwrap()).collect(),
        )
    };
    list.as_array().unwrap().iter().map(pose).collect()
}

pub fn received(lab_out: &Value) -> Vec<(i64, Vec<u64>)> {
    lab_out["received"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["stamp_ns"].as_i64().unwrap(), p["bits"].as_array().unwrap().iter().map(|b| b.as_u64().unwrap()).collect()))
        .collect()
}

/// The number after `key` in catbench's summary line of quadrotor `quad`.
pub fn summary_count(stdout: &str, quad: &str, key: &str) -> u64 {
    let line = stdout.lines().find(|l| l.trim_start().starts_with(&format!("{quad} "))).unwrap_or_else(|| panic!("no line for {quad} in {stdout}"));
    let before = line.split(key).next().unwrap_or_else(|| panic!("no {key:?} in {line}"));
    before
        .trim_end()
        .rsplit([' ', ';', ':'])
        .find(|w| !w.is_empty())
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("no count before {key:?} in {line}"))
}

/// One flight: the lab publishes `count` poses per quadrotor, catbench
/// records and publishes, the lab hears the lowest points back; catbench is
/// stopped by SIGTERM once the lab has heard the last estimate.
fn fly(py: &Path, domain: u16, dir: &Path, count: usize, faults: bool) -> (String, Value, PathBuf) {
    fly_following(py, domain, dir, count, if faults { &["--faults"] } else { &[] }, &["--reference", "hover"])
}

/// [`fly`], the lab given `lab_extra`, catbench following what `following` names.
pub fn fly_following(py: &Path, domain: u16, dir: &Path, count: usize, lab_extra: &[&str], following: &[&str]) -> (String, Value, PathBuf) {
    let (log, lab_json) = (dir.join("flight.mcap"), dir.join("lab.json"));
    let count = count.to_string();
    let mut args = vec!["flight", lab_json.to_str().unwrap(), "--a", "/cf1/pose", "--b", "/cf2/pose", "--count", &count, "--listen", "/catenary/lowest_point"];
    args.extend_from_slice(lab_extra);
    let (report, out) = run_flight(lab(py, domain, &args), record_following(domain, &log, following, &["--publish", "-v"]), &lab_json);
    (report, out, log)
}

/// The lab flies (once catbench's readers match) and hears the estimates
/// back; catbench is stopped by SIGTERM then. catbench's output and the
/// lab's `lab_json`.
pub fn run_flight(mut lab: Proc, mut rec: Proc, lab_json: &Path) -> (String, Value) {
    lab.expect("matched");
    lab.say("go");
    lab.expect("published");
    lab.expect("received");
    rec.signal("TERM");
    let (status, stdout, stderr) = rec.wait();
    assert!(status.success(), "catbench record: {status}: {stderr}");
    lab.close_stdin();
    let (lab_status, _, lab_err) = lab.wait();
    assert!(lab_status.success(), "dds_lab: {lab_status}: {lab_err}");
    let out: Value = serde_json::from_str(&std::fs::read_to_string(lab_json).unwrap()).unwrap();
    (format!("{stdout}\n{stderr}"), out)
}

/// What Cyclone heard back against the logged estimate: all of it, in
/// order, bit for bit; or, when catbench counted publications dropped by a
/// full send window, a subsequence of it with every missing one counted.
pub fn check_received(lab_out: &Value, live: &[(i64, Vec<u64>)], report: &str) {
    let got = received(lab_out);
    let line = report.lines().find(|l| l.trim_start().starts_with("published ")).unwrap_or_else(|| panic!("no publish line in {report}"));
    let number = |after: &str| -> u64 {
        line.split(after).nth(1).and_then(|r| r.split_whitespace().next()).and_then(|w| w.trim_start_matches('(').parse().ok()).unwrap()
    };
    let (published, dropped) = (number("published "), number("estimates ("));
    assert_eq!(got.len() as u64, published, "Cyclone received every estimate catbench published\n{report}");
    if dropped == 0 {
        assert_eq!(got, live, "Cyclone received the logged estimate, every one, in order, bit for bit");
    } else {
        let mut rest = live.iter();
        assert!(got.iter().all(|g| rest.any(|l| l == g)), "Cyclone received logged estimates, in order, bit for bit");
        assert!(published + dropped >= live.len() as u64, "every estimate not received was counted as dropped\n{report}");
    }
}

#[test]
fn a_live_flight_logs_every_pose_bit_for_bit_and_publishes_what_a_replay_of_its_log_gives() {
    let Some(py) = python() else { return };
    loopback_only("live flight", || {
        let dir = tempfile::tempdir().unwrap();
        // A known load on a fixed hook: the log's metadata carries it, so a replay with no flags gives the live frames.
        let following = ["--reference", "hover", "--load", "0.02", "--hook", "fixed:0.9"];
        let (report, lab_out, log) = fly_following(&py, 41, dir.path(), 400, &[], &following);
        let logged = decode(&py, &log);
        // Every pose, bit for bit, apart from the drops catbench counted (and says).
        for (quad, which, topic) in [("A", "a", "/cf_a/pose"), ("B", "b", "/cf_b/pose")] {
            let sent = published(&lab_out, which);
            let got = poses(&logged, topic);
            let counted = summary_count(&report, quad, "dropped (queue full)") + summary_count(&report, quad, "lost in transit");
            // The test stops catbench once the lab hears the last-but-one estimate;
            // a pose published just before that but not yet taken off the network
            // is not logged (a stop is a stop). Only the very last may be missing so.
            let accounted = got.len() as u64 + counted;
            let tail_in_flight = accounted + 1 == sent.len() as u64 && got.last() != sent.last();
            assert!(accounted == sent.len() as u64 || tail_in_flight, "{quad}: logged + counted drops = published\n{report}");
            let mut rest = sent.iter();
            assert!(got.iter().all(|g| rest.any(|s| s == g)), "{quad}: the log's poses are the published ones, in order, bit for bit");
            assert!(counted <= 2, "{quad}: {counted} poses dropped on loopback at 200 Hz\n{report}");
        }
        // The live estimate, the log and a later replay of the log agree bit for bit.
        let live = points(&logged, "/catenary/lowest_point");
        assert!(live.len() >= 390, "{} lowest points logged of 400 poses\n{report}", live.len());
        let markers = logged.iter().filter(|m| m["topic"] == "/catenary/marker").count();
        assert_eq!(markers, live.len(), "a /catenary/marker (decoded by mcap-ros2-support) with every estimate");
        let replayed = dir.path().join("replayed.mcap");
        let out = catbench().arg("replay").arg(&log).arg("--mcap").arg(&replayed).arg("--quiet").output().unwrap();
        assert!(out.status.success(), "replay: {}", text(&out.stderr));
        assert_eq!(points(&decode(&py, &replayed), "/catenary/lowest_point"), live, "the replay of the log gives the live lowest points");
        check_received(&lab_out, &live, &report);
        let info = catbench().arg("info").arg(&log).output().unwrap();
        assert!(info.status.success(), "info: {}", text(&info.stderr));
    });
}

#[test]
fn malformed_nan_and_backward_samples_are_counted_and_kept_out_of_the_estimate() {
    let Some(py) = python() else { return };
    loopback_only("faults", || {
        let dir = tempfile::tempdir().unwrap();
        let (report, lab_out, log) = fly(&py, 42, dir.path(), 300, true);
        let kinds: Vec<&str> = lab_out["faults"].as_array().unwrap().iter().map(|f| f["kind"].as_str().unwrap()).collect();
        assert_eq!(kinds, ["truncated", "nan", "backwards"], "the lab sent its faults");
        assert_eq!(summary_count(&report, "A", "malformed"), 1, "the truncated sample is counted\n{report}");
        assert!(report.contains("1 non_finite_pose_a") && report.contains("1 out_of_order_a"), "NaN and backward stamps are skipped and counted\n{report}");
        let logged = decode(&py, &log);
        let live = points(&logged, "/catenary/lowest_point");
        let nan = lab_out["faults"][1]["stamp_ns"].as_i64().unwrap();
        assert!(!live.iter().any(|(s, _)| *s == nan), "no estimate from the NaN pose");
        assert!(live.iter().all(|(_, b)| b.iter().all(|b| f64::from_bits(*b).is_finite())), "every estimate is finite");
        let replayed = dir.path().join("replayed.mcap");
        let out = catbench().arg("replay").arg(&log).arg("--mcap").arg(&replayed).arg("--quiet").output().unwrap();
        assert!(out.status.success(), "replay: {}", text(&out.stderr));
        assert_eq!(points(&decode(&py, &replayed), "/catenary/lowest_point"), live, "the replay of the log gives the live lowest points");
        check_received(&lab_out, &live, &report);
    });
}

#[test]
fn sigterm_mid_flight_leaves_a_finished_log_and_says_what_was_recorded() {
    let Some(py) = python() else { return };
    loopback_only("sigterm", || {
        let dir = tempfile::tempdir().unwrap();
        let (log, lab_json) = (dir.path().join("cut.mcap"), dir.path().join("lab.json"));
        let mut lab = lab(&py, 43, &["flight", lab_json.to_str().unwrap(), "--a", "/cf1/pose", "--b", "/cf2/pose", "--count", "4000"]);
        let mut rec = record(43, &log, &[]);
        lab.expect("matched");
        lab.say("go");
        lab.expect("half");
        rec.signal("TERM");
        let (status, stdout, stderr) = rec.wait();
        assert!(status.success(), "catbench record after SIGTERM: {status}: {stderr}");
        assert!(!stderr.contains("ERROR"), "a clean stop logs no error: {stderr}");
        lab.close_stdin();
        let _ = lab.wait();
        let out = catbench().arg("info").arg(&log).arg("--json").output().unwrap();
        assert!(out.status.success(), "info: {}", text(&out.stderr));
        let info: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(info["damage"]["clean"], Value::Bool(true), "no damage: {info}");
        let poses_a = info["topics"].as_array().unwrap().iter().find(|t| t["topic"] == "/cf_a/pose").map(|t| t["messages"].as_u64().unwrap()).unwrap_or(0);
        assert!((1..4000).contains(&poses_a), "{poses_a} poses of A: the flight was cut mid-way\n{stdout}");
        assert_eq!(info["damage"]["unfinished_files"], 0, "the log was finished (summary and indexes): {info}");
        assert!(stdout.contains("(interrupted)"), "the summary says why it ended: {stdout}");
        assert_eq!(summary_count(&stdout, "A", "poses logged"), poses_a, "the summary counts what the log holds: {stdout}");
    });
}

#[test]
fn a_topic_that_never_appears_is_named_with_its_domain_and_a_wrong_type_with_both_types() {
    let Some(py) = python() else { return };
    loopback_only("missing and wrong topics", || {
        let dir = tempfile::tempdir().unwrap();
        let mut cmd = catbench_live();
        cmd.args(["record", "--ros2", "-o"]).arg(dir.path().join("none.mcap"));
        cmd.args(["--pose-a", "/nobody/pose", "--pose-b", "/nobody_else/pose", "--reference", "hover", "--cable-length", "2", "--domain", "44", "--wait", "1"]);
        let (status, _, stderr) = Proc::spawn("catbench record", cmd).wait();
        assert_eq!(status.code(), Some(2), "{stderr}");
        let line = stderr.lines().find(|l| l.starts_with("catbench:")).unwrap_or_else(|| panic!("no error line: {stderr}"));
        assert!(line.contains("/nobody/pose") && line.contains("domain 44"), "{line}");
        assert!(!dir.path().join("none.mcap").exists(), "no log is left for a flight that never started");

        let mut wrong = lab(&py, 45, &["wrong-type", "/cf1/pose"]);
        wrong.expect("ready");
        let mut cmd = catbench_live();
        cmd.args(["record", "--ros2", "-o"]).arg(dir.path().join("wrong.mcap"));
        cmd.args(["--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose", "--reference", "hover", "--cable-length", "2", "--domain", "45", "--wait", "10"]);
        let (status, _, stderr) = Proc::spawn("catbench record", cmd).wait();
        wrong.close_stdin();
        let _ = wrong.wait();
        assert_eq!(status.code(), Some(2), "{stderr}");
        let line = stderr.lines().find(|l| l.starts_with("catbench:")).unwrap_or_else(|| panic!("no error line: {stderr}"));
        assert!(line.contains("/cf1/pose") && line.contains("geometry_msgs/msg/PointStamped") && line.contains("geometry_msgs/msg/PoseStamped"), "{line}");
    });
}

#[test]
fn play_publishes_every_pose_of_a_log_in_order_at_its_recorded_pace() {
    let Some(py) = python() else { return };
    loopback_only("play", || {
        let dir = tempfile::tempdir().unwrap();
        let (log, logged) = simulated(&py, dir.path(), "hover", "3");
        let (want_a, want_b) = (poses(&logged, "/cf_a/pose"), poses(&logged, "/cf_b/pose"));
        let log_times: Vec<u64> = logged.iter().filter(|m| m["topic"] == "/cf_a/pose").map(|m| m["log_time"].as_u64().unwrap()).collect();
        let got_json = dir.path().join("got.json");
        let total = (want_a.len() + want_b.len()).to_string();
        let mut listener = lab(&py, 46, &["listen", got_json.to_str().unwrap(), "--topic", "/cf1/pose", "--topic", "/cf2/pose", "--count", &total]);
        let mut cmd = catbench_live();
        cmd.arg("play").arg(&log).args(["--ros2", "--as-a", "/cf1/pose", "--as-b", "/cf2/pose", "--domain", "46", "--wait", "60"]);
        let player = Proc::spawn("catbench play", cmd);
        listener.expect("matched");
        listener.expect("received");
        let (status, stdout, stderr) = player.wait();
        assert!(status.success(), "play: {stderr}");
        assert!(stdout.contains(&format!("published {} poses on /cf1/pose", want_a.len())), "{stdout}");
        let (lstatus, _, lerr) = listener.wait();
        assert!(lstatus.success(), "listener: {lerr}");
        let got: Value = serde_json::from_str(&std::fs::read_to_string(&got_json).unwrap()).unwrap();
        let as_poses = |topic: &str| pose_list(&got[topic]);
        assert_eq!(as_poses("/cf1/pose"), want_a, "every pose of A, in order, bit for bit");
        assert_eq!(as_poses("/cf2/pose"), want_b, "every pose of B, in order, bit for bit");
        // The pace: the span between A's first and last arrivals against the log's.
        let arrivals: Vec<i64> = got["/cf1/pose"].as_array().unwrap().iter().map(|p| p["arrival_ns"].as_i64().unwrap()).collect();
        let played = (arrivals[arrivals.len() - 1] - arrivals[0]) as f64;
        let recorded = (log_times[log_times.len() - 1] - log_times[0]) as f64;
        assert!((played / recorded - 1.0).abs() <= 0.05, "played over {:.3} s, recorded over {:.3} s", played * 1e-9, recorded * 1e-9);
        // And no drift on the way: every arrival within 5 % of the span of its logged time.
        for (k, (arrival, logged)) in arrivals.iter().zip(&log_times).enumerate() {
            let (a, l) = ((arrival - arrivals[0]) as f64, (logged - log_times[0]) as f64);
            assert!((a - l).abs() <= 0.05 * recorded, "pose {k} of A arrived {:.1} ms off its logged pace", (a - l) * 1e-6);
        }
    });
}

/// Peak resident memory of a process, KiB (`VmHWM`).
fn peak_rss_kib(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status.lines().find_map(|l| l.strip_prefix("VmHWM:")).and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok()).unwrap_or(0)
}

#[test]
fn a_flood_is_dropped_and_counted_with_bounded_memory() {
    let Some(py) = python() else { return };
    loopback_only("flood", || {
        let dir = tempfile::tempdir().unwrap();
        let (log, lab_json) = (dir.path().join("flood.mcap"), dir.path().join("lab.json"));
        // As fast as the lab can publish (a 20 kHz pace), into a queue of 4 samples.
        let mut lab = lab(&py, 47, &["flight", lab_json.to_str().unwrap(), "--a", "/cf1/pose", "--b", "/cf2/pose", "--count", "20000", "--rate", "20000"]);
        let mut rec = record(47, &log, &["--queue", "4"]);
        lab.expect("matched");
        lab.say("go");
        lab.expect("published");
        let rss = peak_rss_kib(rec.child.id());
        rec.signal("TERM");
        let (status, report, stderr) = rec.wait();
        assert!(status.success(), "catbench record: {status}: {stderr}");
        lab.close_stdin();
        let _ = lab.wait();
        let lab_out: Value = serde_json::from_str(&std::fs::read_to_string(&lab_json).unwrap()).unwrap();
        println!("flood: peak RSS {rss} KiB\n{report}");
        let logged = decode(&py, &log);
        let mut dropped = 0;
        for (quad, which, topic) in [("A", "a", "/cf_a/pose"), ("B", "b", "/cf_b/pose")] {
            let sent = published(&lab_out, which);
            let got = poses(&logged, topic);
            let (queue, lost) = (summary_count(&report, quad, "dropped (queue full)"), summary_count(&report, quad, "lost in transit"));
            assert!(got.len() as u64 + queue + lost <= sent.len() as u64, "{quad}: logged + counted ≤ published\n{report}");
            let mut rest = sent.iter();
            assert!(got.iter().all(|g| rest.any(|s| s == g)), "{quad}: what was logged was published, in order, bit for bit");
            assert_eq!(summary_count(&report, quad, "poses logged"), got.len() as u64, "{quad}: the summary counts what the log holds\n{report}");
            dropped += queue;
        }
        assert!(dropped > 0, "a 4-sample queue under a flood dropped nothing?\n{report}");
        assert!(rss > 0 && rss < 300 * 1024, "peak RSS {rss} KiB under a flood of 40,000 samples");
    });
}
