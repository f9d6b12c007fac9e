//! The Rerun flags through the binary: `catbench replay LOG --rrd` writes a
//! file the real Rerun tools accept, with as many cable frames as a 30 Hz
//! scene of the replayed frames has; `--connect` streams to a live receiver;
//! `--connect` where nothing listens exits 2 with one line. A child that
//! hangs is killed at a generous bound (a timeout, not a speed check), and
//! no test waits for a time: each waits for a file's content with a deadline.

use crate::reliability;
use crate::rerun_support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use rerun_support as support;
use testkit::log::{SyntheticFlight, write_log};

fn catbench() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_catbench"));
    cmd.env_remove("RERUN");
    cmd
}

fn text(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

/// A 10 s synthetic flower flight log with ground truth.
fn flight_log(dir: &Path) -> PathBuf {
    let path = dir.join("flower.mcap");
    let mut flight = SyntheticFlight::flower(10.0);
    flight.truth = true;
    write_log(&path, &flight).unwrap();
    path
}

/// The bound on a child that should end by itself: past it, it hangs.
const HANG: Duration = Duration::from_secs(120);

#[test]
fn replay_connect_where_nothing_listens_exits_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let log = flight_log(dir.path());
    let url = format!("rerun+http://127.0.0.1:{}/proxy", support::free_port());
    let out = reliability::output_within(catbench().arg("replay").arg(&log).args(["--quiet", "--connect", &url]), HANG, "replay --connect");
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&url), "the error names the URL: {stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
}

#[test]
fn replay_connect_refuses_a_file_name_as_url() {
    let dir = tempfile::tempdir().unwrap();
    let log = flight_log(dir.path());
    let out = catbench().arg("replay").arg("--connect").arg(&log).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
}

#[test]
fn replay_rrd_is_verified_with_a_30_hz_scene_of_every_frame() {
    let Some(python) = support::python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = flight_log(dir.path());
    let (rrd, stats) = (dir.path().join("flight.rrd"), dir.path().join("stats.json"));
    let out = catbench().arg("replay").arg(&log).arg("--quiet").arg("--rrd").arg(&rrd).arg("--json").arg(&stats).output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    support::rrd_verify(&python, &rrd).expect("rerun rrd verify accepts the replay's file");

    let samples = serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&stats).unwrap()).unwrap()["samples"].as_u64().unwrap();
    let summary = support::summarize_thinned(&python, &rrd, 30.0);
    let entities = &summary["entities"];
    for path in support::SCENE_ENTITIES.iter().chain(&["/world/lowest_point/true", "/series/x/true"]) {
        assert!(entities.get(*path).is_some(), "{path} missing");
    }
    assert_eq!(entities["/series/x/estimated"]["scalar_count"].as_u64(), Some(samples), "every replayed frame is in the plots");
    let expected = summary["expected_scene_frames"].as_u64().unwrap();
    assert!((290..=310).contains(&expected), "about 30 Hz × 10 s: {expected}");
    assert_eq!(entities["/world/cable/estimated"]["rows"].as_u64(), Some(expected));
}

#[test]
fn replay_streams_to_a_live_receiver() {
    let Some(python) = support::python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = flight_log(dir.path());
    let saved = dir.path().join("live.rrd");
    let port = support::free_port();
    let receiver = support::Receiver::start(&python, &saved, port);
    let out = catbench().arg("replay").arg(&log).args(["--quiet", "--connect", &format!("rerun+http://127.0.0.1:{port}/proxy")]).output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    // The receiver writes as the stream arrives: wait until its file holds
    // every drawn frame, then kill it (it never exits by itself).
    let thin = ["--thin".to_owned(), "30".to_owned()];
    let complete = |s: &serde_json::Value| {
        support::SCENE_ENTITIES.iter().all(|p| s["entities"].get(*p).is_some()) && s["entities"]["/world/cable/estimated"]["rows"] == s["expected_scene_frames"]
    };
    let received = support::wait_until(Duration::from_secs(60), || support::try_summarize(&python, &saved, &thin).is_some_and(|s| complete(&s)));
    drop(receiver);
    assert!(received, "the receiver's file did not hold the scene within 60 s");
    let summary = support::summarize_thinned(&python, &saved, 30.0);
    let entities = &summary["entities"];
    for path in support::SCENE_ENTITIES {
        assert!(entities.get(path).is_some(), "{path} missing from the live stream");
    }
    assert_eq!(entities["/world/cable/estimated"]["rows"], summary["expected_scene_frames"]);
}

#[test]
fn ctrl_c_during_replay_leaves_a_complete_rrd_with_the_frames_so_far() {
    let Some(python) = support::python() else { return };
    let dir = tempfile::tempdir().unwrap();
    // Long enough (5 min, ≈ 36,000 frames) that the replay is still running when the signal comes.
    let log = dir.path().join("long.mcap");
    write_log(&log, &SyntheticFlight::flower(300.0)).unwrap();
    let (rrd, stats) = (dir.path().join("cut.rrd"), dir.path().join("cut.json"));
    let mut cmd = catbench();
    crate::reliability::default_signals(&mut cmd);
    let child = cmd
        .arg("replay")
        .arg(&log)
        .args(["--quiet", "--rrd-rate", "120", "--rrd"])
        .arg(&rrd)
        .arg("--json")
        .arg(&stats)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Signal once the first scene batches (500 drawn frames each) reached the file.
    let opened = support::wait_until(Duration::from_secs(60), || std::fs::metadata(&rrd).is_ok_and(|m| m.len() > 200_000));
    support::command("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(opened, "the .rrd was being written");
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The replay stops reading, replays what it read, and finishes every output.
    assert!(out.status.success() && stderr.contains("interrupted"), "status {:?}: {stderr}", out.status);
    let samples = serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&stats).unwrap()).unwrap()["samples"].as_u64().unwrap();
    support::rrd_verify(&python, &rrd).expect("an interrupted replay's .rrd has its footer");
    let summary = support::summarize_thinned(&python, &rrd, 120.0);
    let cable_rows = summary["entities"]["/world/cable/estimated"]["rows"].as_u64().unwrap();
    let series_rows = summary["entities"]["/series/x/estimated"]["scalar_count"].as_u64().unwrap();
    eprintln!("interrupted replay: exit {:?}, {cable_rows} frames drawn of ≈ 36,000", out.status.code());
    assert!(cable_rows < 35_000, "the replay was cut short: {cable_rows} frames drawn");
    assert_eq!(Some(cable_rows), summary["expected_scene_frames"].as_u64(), "every frame replayed so far is drawn and plotted");
    assert_eq!(series_rows, samples, "the .rrd has every frame the statistics have");
    assert_eq!(series_rows, cable_rows, "at 120 Hz every frame is drawn");
}

#[test]
fn replay_spawn_without_rerun_on_path_exits_2_with_the_install_hint() {
    let dir = tempfile::tempdir().unwrap();
    let log = flight_log(dir.path());
    let out = catbench().arg("replay").arg(&log).args(["--quiet", "--spawn"]).env("PATH", dir.path()).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("not on PATH") && stderr.contains("rerun-sdk==0.36.3"), "{stderr}");
}
